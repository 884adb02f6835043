"""Symmetry breaking at +1: the asymmetric period-1 branch of equal legs.

A gait of the symmetric half step (``gait.cycle: symmetric_step``) has its apex above the
stance foot (apex offset ``a = x - f = 0``). Where a real multiplier of its step map
passes +1 and the branch does not turn (a ``branch_point`` of kind ``+1``) with a mode
that moves the apex offset, gaits of equal legs whose apex is not above the stance foot
(``a != 0``, period one step, unequal single stances) leave the symmetric branch. The half
step cannot see them: it imposes ``a = 0``. The full step with the apex offset free
(``cycle.steps(1)``, ``gait.cycle: step``) has both families: its symmetric gaits form a
branch too, and there the +1 point is a simple branch point (its bordered determinant
changes sign), where the asymmetric branch crosses it. Where the mode is symmetric (at the
crossing it meets the trivial multiplier of the energy: the symmetric gaits at fixed
stiffness turn in energy) the full step stays regular and no asymmetric branch leaves; the
switch then says so (``ok`` False). The two halves of the asymmetric branch, one on either
side of the crossing, have apex offsets of opposite sign; they are not mirror images of
each other (the step with a fixed touchdown angle is not time-reversible once the lift-off
angle differs from it), and one side is stable where the symmetric gaits are not (an
exchange of stability).

:func:`asymmetric_branch` (by :func:`slipcop_ocp.lifted_switch.lifted_branch`, as
:func:`slipcop_ocp.period_doubling.period_two_branch`):

1. completes the symmetric gait of the regular row next to the +1 point to a full step
   (apex offset 0) and corrects it (Newton on the full step);
2. follows the full step's branch of symmetric gaits in the half step's parameter across
   the +1 point, where the engine finds its ``branch_point``: an independent detection
   of the half step's +1 crossing;
3. switches there (:func:`slipcop_ocp.branches.switch_branch`) onto the asymmetric
   branch, both halves, followed over the half-step branch's range.

Offered where the full step is square (SLIP; SLIP_COP mu = 0 with a fixed apex COP
speed: docs/formulation.md), in every step-branch parameter.
"""

from __future__ import annotations

from .arclength.special import BRANCH_POINT, KIND_PLUS
from .branches import BranchResult, GaitBranchProblem
from .config import Config, ConfigError, from_dict, to_dict
from .lifted_switch import NotOffered, cached_solver, lifted_branch

PLUS_ONE = (BRANCH_POINT, KIND_PLUS)  # (special, kind) of a +1 point without a fold


def symmetry_breakings(result: BranchResult) -> list[int]:
    """Rows of the half-step branch ``result`` where a real multiplier passes +1 without
    a fold (``special`` ``branch_point``, ``kind`` ``+1``)."""
    return result.special_indices(*PLUS_ONE)


def full_step_config(config: Config) -> Config:
    """``config`` on the full step (``gait.cycle: step``) from apex offset 0.

    Raises
    ------
    NotOffered
        The full step refuses the config (its message names the key and why).
    """
    raw = to_dict(config)
    raw.setdefault("gait", {})["cycle"] = "step"
    raw["gait"]["apex_offset_guess"] = 0.0
    try:
        return from_dict(raw, source=config.source)
    except ConfigError as exc:
        raise NotOffered(f"no full step for this branch: {exc}") from None


def _check(result: BranchResult, index: int) -> Config:
    """The full-step config of a branch whose row ``index`` can be switched at."""
    problem = result.problem
    if not isinstance(problem, GaitBranchProblem) or problem.solver.cycle.name != "half_step":
        raise NotOffered("an asymmetric switch needs a branch of the symmetric half step "
                         "traced by collocation (gait.cycle: symmetric_step, --method "
                         "collocation)")
    step_config = full_step_config(result.config)
    row = result.rows[index]
    if (row["special"], str(row["kind"])) != PLUS_ONE:
        raise NotOffered(f"row {index} is not a +1 branch point (special branch_point, kind "
                         f"+1): {row['special'] or 'regular'} {row['kind']}".rstrip())
    return step_config


def asymmetric_branch(result: BranchResult, index: int, *,
                      max_points: int = 100) -> BranchResult:
    """The branch of asymmetric period-1 gaits (apex offset free) leaving the half-step
    branch ``result`` at row ``index`` (a +1 branch point), both halves, over the half-step
    branch's range.

    Parameters
    ----------
    result : BranchResult
        A branch of the symmetric half step traced by collocation (:func:`~slipcop_ocp.
        branches.trace`) in ``apex.speed``, ``apex.height``, ``touchdown_angle_deg`` or
        ``cop.apex_speed``.
    index : int
        A row of :func:`symmetry_breakings`.
    max_points : int
        Points per half.

    Returns
    -------
    BranchResult
        Rows of full steps with their ``apex_offset``, the first row of ``status``
        ``switch`` the branch point; ``notes`` give the full step's branch point and its
        distance in the parameter from the half step's +1 point. ``ok`` False with the
        reason in ``notes`` if the completed step did not correct or the full step has no
        branch point there.

    Raises
    ------
    NotOffered
        ``index`` is not a +1 branch point, the branch is not a collocated half step
        (a shooting branch, a full step, a stride), or the full step refuses the config
        (SLIP_COP mu = 1, or a SLIP_COP apex COP speed that is not fixed).
    """
    step_config = _check(result, index)

    def full_step(config):
        return GaitBranchProblem(full_step_config(config), result.parameter,
                                 cached_solver(step_config),
                                 height_fraction=result.problem.height_fraction)

    out = lifted_branch(result, index, full_step, point="+1 point of the half-step branch",
                        lifted="full-step", max_points=max_points)
    if not out.ok:
        out.notes.append("no branch of asymmetric period-1 gaits crosses the symmetric ones "
                         "there: the crossing multiplier's mode is symmetric (docs/"
                         "continue.md, 'Symmetry breaking')")
    return out


__all__ = ["NotOffered", "PLUS_ONE", "asymmetric_branch", "full_step_config",
           "symmetry_breakings"]
