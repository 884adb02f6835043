"""The branches that leave a traced branch: one dispatch for every kind of switch.

A traced :class:`~slipcop_ocp.branches.BranchResult` has three kinds of rows another
branch leaves from, each with its own switch:

==============  =========================================  ==================================
name            the row                                    the branch followed from it
==============  =========================================  ==================================
``switched``    ``branch_point`` of kind ``crossing``:     the other branch of the same
                the bordered determinant changes sign      system through it
                                                           (:func:`~slipcop_ocp.branches.
                                                           switch_branch`)
``period2``     ``period_doubling`` (a step multiplier     the period-2 stride branch of
                through -1)                                equal legs (:func:`~slipcop_ocp.
                                                           period_doubling.
                                                           period_two_branch`)
``asymmetric``  ``branch_point`` of kind ``+1`` on a       the asymmetric full steps (apex
                symmetric half-step branch (on another     offset free, :func:`~slipcop_ocp.
                cycle it is recorded, not followed)        symmetry_breaking.
                                                           asymmetric_branch`)
==============  =========================================  ==================================

The row a branch was switched onto at (``status`` ``switch``, its first row as its
parent saw it) is where it leaves its parent, not a new switch point:
:func:`switch_points` leaves it out, so a switched branch never switches straight back.
``slipcop-ocp continue --switch`` follows every switch point of its branch
(:func:`follow_switch`), and ``slipcop-ocp atlas`` does so recursively.
"""

from __future__ import annotations

from collections.abc import Callable

from .arclength.special import BRANCH_POINT, KIND_CROSSING
from .branches import BranchResult, switch_branch
from .period_doubling import NotOffered, period_doublings, period_two_branch
from .symmetry_breaking import asymmetric_branch, symmetry_breakings

#: the names of the switches, in the order :func:`switch_points` lists a row's switches
SWITCH_NAMES = ("switched", "period2", "asymmetric")


def crossings(result: BranchResult) -> list[int]:
    """Rows of ``result`` where two branches of its system cross (``branch_point`` of kind
    ``crossing``)."""
    return result.special_indices(BRANCH_POINT, KIND_CROSSING)


def _half_step(result: BranchResult) -> bool:
    """Whether ``result`` is a branch of the symmetric half step (its +1 branch points
    are where the asymmetric full steps leave)."""
    cycle = getattr(getattr(result.problem, "solver", None), "cycle", None)
    return cycle is not None and cycle.name == "half_step"


def switch_points(result: BranchResult) -> list[tuple[int, str]]:
    """``(row, name)`` of every switch point of ``result``, by row (the module docstring
    gives the names); the row the branch was switched onto at is left out."""
    found = [(i, "switched") for i in crossings(result)]
    found += [(i, "period2") for i in period_doublings(result)]
    if _half_step(result):
        found += [(i, "asymmetric") for i in symmetry_breakings(result)]
    return sorted(((i, name) for i, name in found if result.rows[i]["status"] != "switch"),
                  key=lambda p: (p[0], SWITCH_NAMES.index(p[1])))


def follow_switch(result: BranchResult, index: int, name: str, *, max_points: int = 100,
                  progress: Callable | None = None) -> BranchResult:
    """The branch leaving ``result`` at row ``index`` by the switch ``name``.

    Parameters
    ----------
    result : BranchResult
        A traced branch (:func:`~slipcop_ocp.branches.trace` or a branch followed from
        one).
    index : int
        A row of :func:`switch_points`.
    name : {"switched", "period2", "asymmetric"}
    max_points : int
        Points per half of a period-2 or asymmetric branch (a ``switched`` branch has the
        engine options of ``result``, its ``max_points`` with them).
    progress : callable, optional
        Called with every point of the new branch (an :class:`~slipcop_ocp.arclength.
        Point`): as it is found for ``switched``; for ``period2`` and ``asymmetric``, whose
        switches take no callback, once the branch is followed.

    Returns
    -------
    BranchResult
        Followed both ways from the switch point over ``result``'s range; ``ok`` False
        with the reason in ``notes`` when no point of the new branch was found.

    Raises
    ------
    NotOffered
        ``(index, name)`` is not a switch point of ``result``, or the model or the branch
        has no such branch (the message says why).
    """
    if name not in SWITCH_NAMES:
        raise ValueError(f"unknown switch {name!r}: {' | '.join(SWITCH_NAMES)}")
    if (index, name) not in switch_points(result):
        row = result.rows[index]
        raise NotOffered(f"row {index} ({row['special'] or 'regular'} {row['kind']}, status "
                         f"{row['status']}) is not a {name} switch point")
    if name == "switched":
        return switch_branch(result, index, progress=progress)
    switch = period_two_branch if name == "period2" else asymmetric_branch
    other = switch(result, index, max_points=max_points)
    if progress is not None and other.ok:
        for point in other.branch.points:
            progress(point)
    return other


__all__ = ["SWITCH_NAMES", "crossings", "follow_switch", "switch_points"]
