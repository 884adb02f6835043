"""Symmetry breaking of equal legs: the period-2 stride branch at a period doubling.

Where a Floquet multiplier of a (symmetric) step gait passes -1 along a step branch (a
``period_doubling`` point, kind ``-1``), a branch of asymmetric gaits of equal legs leaves it:
gaits periodic over a stride but not over a step (a "limp" of a symmetric walker, apex
offset ``a != 0``, alternating step lengths). Over a stride the doubled step's multipliers
are squared, so there the stride system (:class:`~slipcop_ocp.branches.
StrideBranchProblem`, equal legs with the unequal-legs rows, regular there for SLIP and
SLIP_COP mu = 0) has a simple branch point: a pitchfork whose two halves (``a > 0``,
``a < 0``) are images of each other under the exchange of the legs.

:func:`period_two_branch`:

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

import json
import time

import numpy as np

from . import cycle as cyc
from .arclength.special import PERIOD_DOUBLING
from .branches import (
    LAM_TOL,
    STRIDE_CONTINUATION_PARAMETERS,
    BranchResult,
    GaitBranchProblem,
    StrideBranchProblem,
    branch_row,
    follow,
    switch_branch,
)
from .cold_start import repeated_step_guess
from .config import to_dict
from .solver import GaitSolver, transcription_structure

DOUBLED_SPAN = 1.5  # the doubled branch is followed this many neighbour gaps past the PD
DOUBLED_POINTS = 20
_SOLVERS: dict = {}  # one stride solver per structure and solver options, built once


def _stride_solver(config) -> GaitSolver:
    """The stride's solver with the unequal-legs rows (``xd_row``) for ``config``'s
    structure."""
    key = (transcription_structure(config, cyc.steps(2), xd_row=True),
           json.dumps(to_dict(config)["solver"], sort_keys=True))
    if key not in _SOLVERS:
        _SOLVERS[key] = GaitSolver(config, cyc.steps(2), xd_row=True)
    return _SOLVERS[key]


class NotOffered(ValueError):
    """The branch or its row has no period-2 switch (the message says why)."""


def period_doublings(result: BranchResult) -> list[int]:
    """Rows of ``result`` where a step multiplier passes -1."""
    return [i for i, r in enumerate(result.rows)
            if r["special"] == PERIOD_DOUBLING]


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
    t0 = time.perf_counter()
    step_problem = result.problem
    lam_pd = float(result.rows[index]["parameter_value"])
    regular = [j for j, r in enumerate(result.rows) if not r["special"]
               and result.gaits[j].converged and r["parameter_value"] != lam_pd]
    if not regular:
        raise NotOffered("no regular converged row next to the period doubling")
    j = min(regular, key=lambda k: (abs(k - index), k > index))
    lam_j = float(result.rows[j]["parameter_value"])
    cfg_j = step_problem.config_at(lam_j)
    solver = _stride_solver(cfg_j)
    guess, _ = repeated_step_guess(solver, cfg_j, step=result.gaits[j])
    doubled = solver.solve(cfg_j, warm_start={"x": guess})
    out = BranchResult(parameter=result.parameter, start=doubled, config=cfg_j)
    if not doubled.converged:
        out.notes.append(f"the doubled step at {result.parameter}={lam_j:.10g} did not "
                         f"correct: {doubled.failure}")
        return out
    problem = StrideBranchProblem(cfg_j, result.parameter, solver,
                                  height_fraction=step_problem.height_fraction)
    u0 = problem.adopt(doubled)
    gap = abs(lam_pd - lam_j)
    far = lam_pd + np.sign(lam_pd - lam_j) * DOUBLED_SPAN * gap
    lo, hi = sorted((lam_j, far))
    options = {k: v for k, v in result.options.items()
               if k not in ("lam_range", "ds", "targets", "max_points", "progress")}
    segment = BranchResult(parameter=result.parameter, start=doubled, config=cfg_j)
    follow(problem, u0, lam_j, "up" if lam_pd > lam_j else "down",
           {**options, "lam_range": (lo, hi), "ds": 0.5 * gap, "max_points": DOUBLED_POINTS,
            "lam_tol": LAM_TOL}, segment, result.parameter, branch_row)
    points = [i for i, r in enumerate(segment.rows) if r["special"] == "branch_point"]
    if not points:
        out.notes += segment.notes + [f"no branch point on the doubled stride branch over "
                                      f"[{lo:.10g}, {hi:.10g}]"]
        return out
    bp = min(points, key=lambda i: abs(segment.rows[i]["parameter_value"] - lam_pd))
    lam_bp = float(segment.rows[bp]["parameter_value"])
    segment.options = {**segment.options, "lam_range": result.options["lam_range"],
                       "max_points": max_points}
    period2 = switch_branch(segment, bp)
    period2.notes.insert(0, f"period doubling of the step branch at {result.parameter}="
                            f"{lam_pd:.10g}; branch point of the doubled stride branch at "
                            f"{lam_bp:.10g} (difference {abs(lam_bp - lam_pd):.2g})")
    period2.wall_time_s = time.perf_counter() - t0
    return period2


__all__ = ["NotOffered", "period_doublings", "period_two_branch"]
