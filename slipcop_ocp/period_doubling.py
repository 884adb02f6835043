"""Symmetry breaking of equal legs: the period-2 stride branch at a period doubling.

Where a Floquet multiplier of a (symmetric) step gait passes -1 along a step branch (a
``period_doubling`` point, kind ``-1``), a branch of asymmetric gaits of equal legs leaves it:
gaits periodic over a stride but not over a step (a "limp" of a symmetric walker, apex
offset ``a != 0``, alternating step lengths). Over a stride the doubled step's multipliers
are squared, so there the stride system (:class:`~slipcop_ocp.branches.
StrideBranchProblem`, equal legs with the unequal-legs rows, regular there for SLIP and
SLIP_COP mu = 0) has a simple branch point: a pitchfork whose two halves (``a > 0``,
``a < 0``) are images of each other under the exchange of the legs.

:func:`period_two_branch` (by :func:`slipcop_ocp.lifted_switch.lifted_branch`, the one
procedure of :mod:`slipcop_ocp.symmetry_breaking` too):

1. doubles the step gait of the regular row next to the period doubling into a stride and
   corrects it (Newton on the stride system);
2. follows that doubled branch in the step branch's parameter across the period doubling,
   where the engine finds the stride's ``branch_point`` (its bordered determinant changes
   sign: an independent detection of the step's ``-1`` crossing);
3. switches there (:func:`slipcop_ocp.branches.switch_branch`) onto the period-2 branch,
   followed both ways over the step branch's range.

SLIP_COP mu = 1 is not offered: its stride rows are singular at every equal-legs gait
(docs/formulation.md), so the period doubling is not an isolated branch point there.
"""

from __future__ import annotations

from . import cycle as cyc
from .arclength.special import PERIOD_DOUBLING
from .branches import (
    STRIDE_CONTINUATION_PARAMETERS,
    BranchResult,
    GaitBranchProblem,
    StrideBranchProblem,
)
from .lifted_switch import NotOffered, cached_solver, lifted_branch


def period_doublings(result: BranchResult) -> list[int]:
    """Rows of ``result`` where a step multiplier passes -1."""
    return result.special_indices(PERIOD_DOUBLING)


def _check(result: BranchResult, index: int) -> None:
    row = result.rows[index]
    if row["special"] != PERIOD_DOUBLING:
        raise NotOffered(f"row {index} is not a period doubling (a multiplier through -1): "
                         f"{row['special'] or 'regular'} {row['kind']}")
    if not isinstance(result.problem, GaitBranchProblem):
        raise NotOffered("a period-2 switch needs a step branch traced by collocation")
    if result.parameter not in STRIDE_CONTINUATION_PARAMETERS:
        raise NotOffered(f"the stride branch is not offered in {result.parameter}: "
                         f"{' | '.join(STRIDE_CONTINUATION_PARAMETERS[1:])}")
    cfg = result.config
    if cfg.model == "slip_cop" and cfg.mu == 1:
        raise NotOffered("SLIP_COP mu = 1: the equal-legs stride rows are singular at every "
                         "symmetric gait (slipcop-ocp help formulation)")


def period_two_branch(result: BranchResult, index: int, *,
                      max_points: int = 100) -> BranchResult:
    """The period-2 stride branch leaving the step branch ``result`` at row ``index`` (a
    period doubling), followed both ways over the step branch's range.

    Returns
    -------
    BranchResult
        Rows with the per-leg columns (:func:`~slipcop_ocp.branches.branch_row`), equal
        legs, the first row of ``status`` ``switch`` the branch point; ``notes`` give the doubled
        branch's branch point and its distance in the parameter from the step's -1 point.
        ``ok`` False with the reason in ``notes`` if no stride branch point was found.

    Raises
    ------
    NotOffered
        ``index`` is not a period doubling, or the branch or model has no stride branch.
    """
    _check(result, index)

    def doubled(config):
        solver = cached_solver(config, cyc.steps(2), xd_row=True)
        return StrideBranchProblem(config, result.parameter, solver,
                                   height_fraction=result.problem.height_fraction)

    return lifted_branch(result, index, doubled, point="period doubling of the step branch",
                         lifted="doubled stride", max_points=max_points)


__all__ = ["NotOffered", "period_doublings", "period_two_branch"]
