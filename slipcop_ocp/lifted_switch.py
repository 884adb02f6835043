"""Switching through a lifted cycle: the branch that leaves a special point of a symmetric
branch, found as a simple branch point of a larger cycle.

A symmetric gait of equal legs is a gait of larger cycles too: completed to a full step
(``cycle.steps(1)``, apex offset 0) or doubled into a stride (``cycle.steps(2)``). Where a
multiplier of the symmetric branch reaches -1 (:mod:`slipcop_ocp.period_doubling`), or +1
without a fold with a mode that moves the apex offset (:mod:`slipcop_ocp.
symmetry_breaking`), the lifted branch of the same gaits meets another branch of the
larger cycle at a simple branch point (the sign of its bordered determinant changes), and
:func:`~slipcop_ocp.branches.switch_branch` takes it there. :func:`lifted_branch` is that
one procedure for both:

1. lift the gait of the regular row next to the special point onto the larger cycle
   (:func:`~slipcop_ocp.cold_start.repeated_step_guess`: the half step completed and
   repeated) and correct it there (Newton on the lifted system);
2. follow the lifted branch in the parent's parameter across the special point (to
   :data:`LIFTED_SPAN` neighbour gaps past it), where the engine finds its
   ``branch_point``: a detection independent of the parent's multiplier;
3. locate that sign change again on the parent's gaits, lifted (:func:`_relocate`: the
   engine's corrector may land on the crossing branch next to the point);
4. switch there onto the other branch, followed both ways over the parent's range.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from . import cycle as cyc
from .arclength.linalg import SingularMatrix, det_sign, factorize
from .arclength.protocol import jacobian_csc
from .arclength.special import BRANCH_POINT, KIND_CROSSING
from .branches import LAM_TOL, BranchProblem, BranchResult, branch_row, follow, switch_branch
from .cold_start import repeated_step_guess
from .config import Config, to_dict
from .solver import GaitSolver, transcription_structure

LIFTED_SPAN = 1.5  # the lifted branch is followed this many neighbour gaps past the point
LIFTED_POINTS = 20
_SOLVERS: dict = {}  # one solver per structure and solver options, built once


class NotOffered(ValueError):
    """The branch or its row has no switch onto a branch of a larger cycle (the message
    says why)."""


def cached_solver(config: Config, cycle: cyc.Cycle | None = None,
                  xd_row: bool = False) -> GaitSolver:
    """The collocation solver of ``config``'s structure on ``cycle`` (default: the
    config's), built on first use and kept: every switch of a structure shares it."""
    key = (transcription_structure(config, cycle, xd_row=xd_row),
           json.dumps(to_dict(config)["solver"], sort_keys=True))
    if key not in _SOLVERS:
        _SOLVERS[key] = GaitSolver(config, cycle, xd_row=xd_row)
    return _SOLVERS[key]


def regular_neighbour(result: BranchResult, index: int) -> int:
    """The regular converged row nearest to row ``index`` (the one before it on a tie)."""
    lam = result.rows[index]["parameter_value"]
    regular = [j for j, r in enumerate(result.rows) if not r["special"]
               and result.gaits[j].converged and r["parameter_value"] != lam]
    if not regular:
        raise NotOffered(f"no regular converged row next to row {index}")
    return min(regular, key=lambda k: (abs(k - index), k > index))


def _lifted_point(result: BranchResult, rows: tuple, problem, lam: float):
    """``u`` of the lifted problem at the parent's gait at ``lam`` (corrected by the
    parent's solver from the line through its rows ``rows``, then lifted as the start
    is), or None if the parent's gait fails there."""
    parent = result.problem
    a, b = (result.branch.points[i] for i in rows)
    u = a.u + (b.u - a.u) * (lam - a.lam) / (b.lam - a.lam)
    gait = parent.solver.solve(parent.config_at(lam), warm_start={"x": parent.w(u, lam)})
    if not gait.converged:
        return None
    w, _ = repeated_step_guess(problem.solver, problem.config_at(lam), step=gait)
    return None if w is None else problem.u_of(w)


def _determinant_sign(problem, u, lam) -> int:
    """The sign of ``det G_u`` of the lifted system (0 where it is singular): along a
    branch that does not turn it is the bordered determinant's sign (times that of
    ``t_lam``, which keeps its sign)."""
    try:
        return det_sign(factorize(jacobian_csc(problem, u, lam)[0]))
    except SingularMatrix:
        return 0


def _relocate(result: BranchResult, rows: tuple, problem, segment: BranchResult,
              bp: int) -> None:
    """Locate the branch point ``bp`` of the lifted ``segment`` again on the parent's
    gaits, lifted (:func:`_lifted_point`), by bisection of the sign of the lifted
    Jacobian's determinant between the regular points on either side to :data:`LAM_TOL`,
    and put it in ``segment`` (its point, row and gait).

    The engine locates the sign change along its corrector's path, and near a crossing of
    two branches that are almost tangent (the lifted gaits and those crossing them differ
    in a few unknowns of hundreds) the corrector can land on the other branch, where the
    sign differs: the change is then found at that jump, off the point (measured: 1e-4 deg
    on a touchdown-angle branch). The parent's system is regular there, so its gaits
    lifted stay on the lifted branch of symmetric gaits. Left as it is if a lifted gait
    fails or the sign does not change between those points."""
    points = segment.branch.points
    regular = [i for i, r in enumerate(segment.rows) if not r["special"]]
    before = max((i for i in regular if i < bp), default=None)
    after = min((i for i in regular if i > bp), default=None)
    if before is None or after is None:
        return
    lo, hi = points[before].lam, points[after].lam
    s_lo = _determinant_sign(problem, points[before].u, lo)
    if s_lo == _determinant_sign(problem, points[after].u, hi) or s_lo == 0:
        return
    while abs(hi - lo) > LAM_TOL:
        mid = 0.5 * (lo + hi)
        u_mid = _lifted_point(result, rows, problem, mid)
        if u_mid is None:
            return
        s_mid = _determinant_sign(problem, u_mid, mid)
        if s_mid == 0:
            lo = hi = mid
        elif s_mid == s_lo:
            lo = mid
        else:
            hi = mid
    lam_star = 0.5 * (lo + hi)
    u_star = _lifted_point(result, rows, problem, lam_star)
    if u_star is None:
        return
    point = replace(points[bp], u=u_star, lam=lam_star,
                    data={**points[bp].data, "relocated_from": points[bp].lam})
    points[bp] = point
    segment.gaits[bp] = problem.gait(u_star, lam_star)
    segment.rows[bp] = branch_row(problem, bp, point, segment.gaits[bp])


def lifted_branch(result: BranchResult, index: int, lift: Callable[[Config], BranchProblem],
                  *, point: str, lifted: str, max_points: int = 100) -> BranchResult:
    """The branch of the larger cycle that leaves the special row ``index`` of
    ``result`` (the module docstring), followed both ways over ``result``'s range.

    Parameters
    ----------
    result : BranchResult
        The symmetric branch (a step branch traced by collocation).
    index : int
        Its special row (checked by the caller).
    lift : callable
        ``lift(config) -> problem``: the branch problem of the larger cycle with
        ``result``'s parameter, for ``result``'s branch config.
    point, lifted : str
        What the special point and the lifted branch are called in the notes.
    max_points : int
        Points per half of the switched branch.

    Returns
    -------
    BranchResult
        The switched branch (the first row of ``status`` ``switch`` the branch point);
        ``notes`` give the lifted branch's branch point and its distance in the parameter
        from the special point. ``ok`` False with the reason in ``notes`` if the lifted
        gait did not correct or no branch point was found.
    """
    t0 = time.perf_counter()
    lam_special = float(result.rows[index]["parameter_value"])
    j = regular_neighbour(result, index)
    lam_j = float(result.rows[j]["parameter_value"])
    problem = lift(result.config)
    cfg_j = problem.config_at(lam_j)
    guess, _ = repeated_step_guess(problem.solver, cfg_j, step=result.gaits[j])
    start = problem.solver.solve(cfg_j, warm_start={"x": guess})
    out = BranchResult(parameter=result.parameter, start=start, config=cfg_j)
    if not start.converged:
        out.notes.append(f"the {lifted} gait at {result.parameter}={lam_j:.10g} did not "
                         f"correct: {start.failure}")
        return out
    u0 = problem.adopt(start)
    gap = abs(lam_special - lam_j)
    far = lam_special + np.sign(lam_special - lam_j) * LIFTED_SPAN * gap
    lo, hi = sorted((lam_j, far))
    options = {k: v for k, v in result.options.items()
               if k not in ("lam_range", "ds", "targets", "max_points", "progress")}
    segment = BranchResult(parameter=result.parameter, start=start, config=cfg_j)
    follow(problem, u0, lam_j, "up" if lam_special > lam_j else "down",
           {**options, "lam_range": (lo, hi), "ds": 0.5 * gap, "max_points": LIFTED_POINTS,
            "lam_tol": LAM_TOL}, segment, result.parameter, branch_row)
    # a change of the bordered determinant's sign; the lifted branch's own multiplier
    # may pass +1 there too (a branch point of kind +1), but only the determinant says
    # that another branch of the larger cycle crosses
    points = segment.special_indices(BRANCH_POINT, KIND_CROSSING)
    if not points:
        out.notes += segment.notes + [f"no branch point on the {lifted} branch over "
                                      f"[{lo:.10g}, {hi:.10g}] (its bordered determinant "
                                      f"keeps its sign)"]
        return out
    bp = min(points, key=lambda i: abs(segment.rows[i]["parameter_value"] - lam_special))
    _relocate(result, (j, index), problem, segment, bp)
    lam_bp = float(segment.rows[bp]["parameter_value"])
    segment.options = {**segment.options, "lam_range": result.options["lam_range"],
                       "max_points": max_points}
    switched = switch_branch(segment, bp)
    switched.notes.insert(0, f"{point} at {result.parameter}={lam_special:.10g}; branch "
                             f"point of the {lifted} branch at {lam_bp:.10g} (difference "
                             f"{abs(lam_bp - lam_special):.2g})")
    switched.wall_time_s = time.perf_counter() - t0
    return switched


__all__ = ["LIFTED_POINTS", "LIFTED_SPAN", "NotOffered", "cached_solver", "lifted_branch",
           "regular_neighbour"]
