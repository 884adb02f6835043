"""Tracing branches: :func:`trace` (the Python API of ``slipcop-ocp continue``),
:func:`trace_stride` and :func:`trace_stride_conditions` (branches of strides),
:func:`follow` (one problem from one point) and :func:`switch_branch` (the other branch
through a branch point).

Strides in the left stiffness scale start at the config's scale for SLIP and SLIP_COP
mu = 0. SLIP_COP mu = 1: the stride rows of unequal legs are singular at equal legs,
where two stride branches cross (a branch point, ``docs/formulation.md``); a start at
scale 1 is moved to the lower end of the range (far from the branch point), else below 1
by :data:`START_OFFSETS`, and the branch is traced from there (up from the range's lower
end, both ways from a start inside it), past scale 1 by :data:`BRANCH_POINT_MARGIN` so
that the branch point is bracketed (noted in the result). :func:`switch_branch` then
follows the other branch through it (:func:`slipcop_ocp.arclength.switch`), both ways
from equal legs.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from .. import arclength
from .. import cycle as cyc
from ..arclength.special import BRANCH_POINT, KIND_CROSSING
from ..config import Config, ConfigError, from_dict, to_dict, with_legs
from ..result import GaitResult
from ..shooting import ShootingSolver
from ..solver import GaitSolver, transcription_structure
from .parameters import (
    CONTINUATION_PARAMETERS,
    DS_MAX,
    LAM_TOL,
    SCALE_PARAMETER,
    STRIDE_CONTINUATION_PARAMETERS,
    config_value,
)
from .problem import GaitBranchProblem, StrideBranchProblem
from .shooting import SHOOTING_STEP_TOL, ShootingBranchProblem
from .table import BranchResult, branch_row

METHODS = ("collocation", "shooting")
START_OFFSETS = (0.05, 0.1)  # SLIP_COP mu = 1: starts below 1 tried after the range's end
# SLIP_COP mu = 1: the branch is traced this far past equal legs, so that the branch point
# there (at scale 1 to the discretisation error) is bracketed and can be switched at
BRANCH_POINT_MARGIN = 0.01


def to_square_config(config: Config, parameter: str, start: GaitResult) -> tuple[Config, str]:
    """The config a branch follows, and a note if it had to be changed.

    SLIP_COP with an objective selection (``target_mean_speed``, ``min_stiffness``) is not a
    square system, and the ``cop.apex_speed`` family needs the apex COP speed fixed: both
    switch to ``fixed_apex_speed`` at the start gait's apex COP speed.
    """
    if config.model != "slip_cop":
        return config, ""
    sel = config.cop.selection
    if sel == "fixed_apex_speed" or (sel == "apex_speed_fraction"
                                     and parameter != "cop.apex_speed"):
        return config, ""
    raw = to_dict(config)
    raw["cop"]["selection"] = "fixed_apex_speed"
    raw["cop"]["apex_speed"] = float(start.cop_speed_apex)
    note = (f"cop.selection {sel} replaced by fixed_apex_speed at the start gait's apex COP "
            f"speed {start.cop_speed_apex:.10g} along the branch")
    return from_dict(raw, source=config.source), note


def _check_start(config, parameter, lam0, lo, hi):
    if not lo <= lam0 <= hi:
        raise ConfigError(config.source, "--range", f"the start value {parameter}={lam0:.10g} "
                          f"lies outside [{lo:g}, {hi:g}]", "a range containing the start value")


def _check(config, parameter, lo, hi, direction, method, max_points):
    """Refuse bad arguments of :func:`trace` (ConfigError naming the option)."""
    source, stride = config.source, config.stride
    if parameter == SCALE_PARAMETER:
        if method != "collocation":
            raise ConfigError(source, "--method", f"{method!r} for {parameter}",
                              "collocation (the stride branch)")
        return
    if stride and parameter not in STRIDE_CONTINUATION_PARAMETERS:
        raise ConfigError(source, "--parameter", f"{parameter!r} for a stride (unequal legs, "
                          "legs.left.*)", " | ".join(STRIDE_CONTINUATION_PARAMETERS[1:]
                                                     + (SCALE_PARAMETER,)))
    if parameter not in CONTINUATION_PARAMETERS:
        raise ConfigError(source, "--parameter", f"unknown key {parameter!r}",
                          " | ".join(CONTINUATION_PARAMETERS))
    if method not in METHODS:
        raise ConfigError(source, "--method", f"unknown method {method!r}", " | ".join(METHODS))
    if stride and method != "collocation":
        raise ConfigError(source, "--method", f"{method!r} for a stride (unequal legs, "
                          "legs.left.*): stride branches are traced by collocation",
                          "collocation (the default)")
    if direction not in ("up", "down", "both"):
        raise ConfigError(source, "--direction", f"unknown direction {direction!r}",
                          "up | down | both")
    if not lo < hi:
        raise ConfigError(source, "--range", f"LO={lo:g} must be below HI={hi:g}",
                          "LO < HI")
    if parameter == "cop.apex_speed" and config.model != "slip_cop":
        raise ConfigError(source, "--parameter", "cop.apex_speed needs model slip_cop",
                          "apex.speed | apex.height | touchdown_angle_deg")
    if max_points < 1:
        raise ConfigError(source, "--max-points", f"got {max_points}", "an integer >= 1")
    if parameter != "cop.apex_speed" or config.cop.selection == "fixed_apex_speed":
        _check_start(config, parameter, config_value(config, parameter), lo, hi)


def trace(config: Config, parameter: str, lo: float, hi: float, *, direction: str = "up",
          max_points: int = 100, method: str = "collocation", targets=None,
          solver: GaitSolver | None = None, progress: Callable | None = None,
          ds: float = 0.01, ds_max: float | None = None, **options) -> BranchResult:
    """Trace the branch of gaits through ``config``'s gait in ``parameter`` over [lo, hi].

    Parameters
    ----------
    config : Config
    parameter : str
        One of :data:`~slipcop_ocp.branches.parameters.CONTINUATION_PARAMETERS` (config
        units), or ``legs.left.stiffness_scale``: the branch of stride gaits (unequal
        legs, :func:`trace_stride`). A config with unequal legs (``config.stride``) is
        traced as a stride branch in ``apex.speed`` or ``apex.height`` too
        (:func:`trace_stride_conditions`, collocation only; rows with the per-leg
        columns).
    lo, hi : float
        The branch stops where it leaves [lo, hi]; the start value must lie inside.
    direction : ``"up"``, ``"down"`` or ``"both"``
    max_points : int
        Points per direction (special and target points included).
    method : ``"collocation"`` or ``"shooting"`` (:class:`~slipcop_ocp.branches.shooting.
        ShootingBranchProblem`: the shooting solver's unknowns, equations and Jacobian;
        G_lam by finite differences)
    targets : sequence of float, optional
        Parameter values to land on exactly each time the branch crosses them.
    solver : GaitSolver, optional
        Reused for the start and the branch when its structure fits.
    progress : callable, optional
        Called with every point (an :class:`arclength.Point`).
    ds, ds_max, options : passed on to :func:`slipcop_ocp.arclength.continuation`.

    Returns
    -------
    BranchResult
        ``ok`` False (no branch) if the start gait failed.

    Raises
    ------
    ConfigError
        Unknown parameter, method or direction, ``lo >= hi``, start outside [lo, hi],
        ``cop.apex_speed`` on SLIP, a stride in another parameter or by shooting.
    """
    _check(config, parameter, lo, hi, direction, method, max_points)
    if parameter == SCALE_PARAMETER:  # unequal legs: the stride branch
        return trace_stride(config, lo, hi, direction=direction, max_points=max_points,
                            targets=targets, progress=progress, ds=ds, ds_max=ds_max,
                            **options)
    if config.stride:
        return trace_stride_conditions(config, parameter, lo, hi, direction=direction,
                                       max_points=max_points, targets=targets,
                                       progress=progress, ds=ds, ds_max=ds_max, **options)
    t_start = time.perf_counter()
    if method == "shooting":
        Solver, Problem = ShootingSolver, ShootingBranchProblem
        options = {"tol": config.shooting.tol, "step_tol": SHOOTING_STEP_TOL, **options}
        solver = Solver(config)
    else:
        Solver, Problem = GaitSolver, GaitBranchProblem
        if solver is None or solver.structure != transcription_structure(config):
            solver = GaitSolver(config)
    start = solver.solve(config)
    branch_config, note = to_square_config(config, parameter, start)
    result = BranchResult(parameter=parameter, start=start, config=branch_config)
    if note:
        result.notes.append(note)
    if not start.converged:
        result.notes.append(f"the start gait failed: {start.failure}")
        result.wall_time_s = time.perf_counter() - t_start
        return result
    if branch_config is not config:
        solver = Solver(branch_config)
        start = solver.solve(branch_config, warm_start={"x": start.warm_start["x"]})
        if not start.converged:
            result.notes.append(f"the start gait failed in the branch config: {start.failure}")
            result.wall_time_s = time.perf_counter() - t_start
            return result
    problem = Problem(branch_config, parameter, solver)
    lam0 = problem.value(branch_config)
    _check_start(config, parameter, lam0, lo, hi)
    u0 = problem.u_of(start.warm_start["x"])
    kwargs = dict(lam_range=(lo, hi), ds=ds, ds_max=ds_max or DS_MAX[parameter],
                  max_points=max_points, targets=targets, lam_tol=LAM_TOL,
                  progress=progress, **options)
    follow(problem, u0, lam0, direction, kwargs, result, parameter, branch_row)
    result.wall_time_s = time.perf_counter() - t_start
    return result


def trace_stride(config: Config, lo: float, hi: float, *, direction: str = "down",
                 max_points: int = 100, targets=None, progress=None, ds: float = 0.01,
                 ds_max: float | None = None, **options) -> BranchResult:
    """Trace the stride branch through ``config``'s gait in the left stiffness scale
    (the module docstring says where it starts for SLIP_COP mu = 1)."""
    t0 = time.perf_counter()
    scale0 = config.legs.left.stiffness_scale
    notes = []
    # the unequal-legs rows of SLIP_COP mu = 1 are singular at equal legs (mu = 0 uses the
    # equal-COP-speed rows, regular at every scale)
    singular = (config.model == "slip_cop" and scale0 == 1.0 and config.mu == 1
                and config.left_mu == 1)
    # mu = 1 from equal legs: start far from the branch point (the range's lower end)
    starts = ([lo] + [scale0 - o for o in START_OFFSETS]) if singular else [scale0]
    for start_scale in starts:
        base = with_legs(config, stiffness_scale=start_scale)
        solver = GaitSolver(base, cyc.steps(2), xd_row=True)
        if base.stride:
            start = solver.solve(base)
        else:  # SLIP at equal legs: the unequal-legs rows are regular there
            start = GaitSolver(base, cyc.steps(2)).solve(base)
            if start.converged:
                start = solver.solve(base, warm_start={"x": start.warm_start["x"]})
        if start.converged:
            break
    if singular:
        # from the range's lower end only up; the branch point at equal legs is passed by
        # BRANCH_POINT_MARGIN when the range reaches it
        direction = "up" if start_scale == lo else "both"
        if hi >= 1.0:
            hi = max(hi, 1.0 + BRANCH_POINT_MARGIN)
        notes.append(f"SLIP_COP mu = 1: the stride system is singular at equal legs (a branch "
                     f"point); the branch starts at scale {start_scale:g} and is traced "
                     f"{'up' if direction == 'up' else 'both ways'} to {hi:g}")
    if not lo <= start_scale <= hi:
        raise ConfigError(config.source, "--range", f"the start {SCALE_PARAMETER}="
                          f"{start_scale:g} lies outside [{lo:g}, {hi:g}]",
                          "a range containing the start")
    result = BranchResult(parameter=SCALE_PARAMETER, start=start, config=base, notes=notes)
    if not start.converged:
        result.notes.append(f"the start gait failed: {start.failure}")
        result.wall_time_s = time.perf_counter() - t0
        return result
    problem = StrideBranchProblem(base, solver=solver)
    u0 = problem.adopt(start)
    kwargs = dict(lam_range=(lo, hi), ds=ds, ds_max=ds_max or DS_MAX[SCALE_PARAMETER],
                  max_points=max_points, targets=targets, lam_tol=LAM_TOL, progress=progress,
                  **options)
    follow(problem, u0, start_scale, direction, kwargs, result, SCALE_PARAMETER, branch_row)
    result.wall_time_s = time.perf_counter() - t0
    return result


def trace_stride_conditions(config: Config, parameter: str, lo: float, hi: float, *,
                            direction: str = "up", max_points: int = 100, targets=None,
                            solver: GaitSolver | None = None, progress=None,
                            ds: float = 0.01, ds_max: float | None = None,
                            height_fraction: float | None = None,
                            **options) -> BranchResult:
    """Trace the stride branch through ``config``'s stride (unequal legs) in
    ``apex.speed`` or ``apex.height`` over [lo, hi] (``slipcop-ocp continue`` on a config
    with unequal legs; :func:`trace` checks the arguments).

    The start is the config's stride, solved cold (the homotopy from the doubled step
    gait); ``solver`` is reused when its structure fits.
    """
    t0 = time.perf_counter()
    if solver is None or solver.structure != transcription_structure(config, cyc.steps(2)):
        solver = GaitSolver(config, cyc.steps(2))
    start = solver.solve(config)
    result = BranchResult(parameter=parameter, start=start, config=config)
    if not start.converged:
        result.notes.append(f"the start gait failed: {start.failure}")
        result.wall_time_s = time.perf_counter() - t0
        return result
    problem = StrideBranchProblem(config, parameter, solver, height_fraction=height_fraction)
    u0 = problem.adopt(start)
    kwargs = dict(lam_range=(lo, hi), ds=ds, ds_max=ds_max or DS_MAX[parameter],
                  max_points=max_points, targets=targets, lam_tol=LAM_TOL, progress=progress,
                  **options)
    follow(problem, u0, problem.value(), direction, kwargs, result, parameter, branch_row)
    result.wall_time_s = time.perf_counter() - t0
    return result


def follow(problem, u0, lam0, direction, kwargs, result, label, row=branch_row):
    """Trace the branch of ``problem`` from ``(u0, lam0)`` ``up``, ``down`` or ``both``
    and fill ``result``: its branch, notes, one row (``row(problem, i, point, gait,
    judged_after)``) and one judged gait per point (a gait branch or a stride branch
    alike)."""
    if direction == "both":
        branch = arclength.continuation_both(problem, u0, lam0, **kwargs)
    else:
        branch = arclength.continuation(problem, u0, lam0,
                                        direction=+1 if direction == "up" else -1, **kwargs)
    _fill(result, problem, branch, label, row)
    result.options = dict(kwargs)
    return result


def _fill(result, problem, branch, label, row):
    result.branch, result.problem, result.row_builder = branch, problem, row
    result.notes += branch.notes
    for i, point in enumerate(branch.points):
        judged_after = problem._key(point.u, point.lam) not in problem.gaits
        gait = problem.gait(point.u, point.lam)
        gait.branch = f"{label}[{i}]"
        # the gait records the correction of its point (one truth with the row)
        gait.iterations = point.iterations
        gait.solve_time_s = float(point.data.get("solve_time_s", 0.0))
        result.rows.append(row(problem, i, point, gait, judged_after))
        result.gaits.append(gait)


def switch_branch(result: BranchResult, index: int | None = None,
                  ds: float = 0.01, progress: Callable | None = None) -> BranchResult:
    """The other branch through a branch point of a traced branch, both ways from it.

    Parameters
    ----------
    result : BranchResult
        A branch from :func:`trace` (a gait or a stride branch).
    index : int, optional
        Row of the branch point; default: the first ``branch_point`` row where two
        branches of the traced system cross (kind ``crossing``; a ``+1`` branch point of a
        symmetric half step is switched onto the full step,
        :func:`slipcop_ocp.symmetry_breaking.asymmetric_branch`).
    ds : float
        Distance of the first point of each half from the branch point
        (:func:`slipcop_ocp.arclength.switch`).
    progress : callable, optional
        Called with every point of the new branch; default: ``result``'s own.

    Returns
    -------
    BranchResult
        Over the same range and options; its rows run from one end of the new branch
        through the branch point (``status`` ``switch``) to the other. ``ok`` False, with
        the reason in ``notes``, when there is no branch point or no half could be
        switched onto.
    """
    t0 = time.perf_counter()
    out = type(result)(parameter=result.parameter, start=result.start, config=result.config)
    crossings = result.special_indices(BRANCH_POINT, KIND_CROSSING)
    if index is None:
        index = next(iter(crossings), None)
    if index not in crossings:
        out.notes.append("no branch point where two branches cross to switch at")
        return out
    at = f"{result.parameter}={result.rows[index]['parameter_value']:.10g}"
    options = dict(result.options)
    lam_range = options.pop("lam_range")
    options.pop("ds", None)
    if progress is not None:
        options["progress"] = progress
    halves = []
    for side in (-1, +1):
        try:
            halves.append(arclength.switch(result.problem, result.branch, index,
                                           lam_range=lam_range, ds=ds, side=side, **options))
        except arclength.SwitchFailed as exc:
            out.notes.append(f"switch at {at}, side {side:+d}: {exc}")
    if halves:
        branch = halves[0] if len(halves) == 1 else arclength.Branch.join(*halves)
        out.notes.append(f"switched at the branch point at {at}")
        _fill(out, result.problem, branch, f"{result.parameter} switched", result.row_builder)
        out.options = result.options
    out.wall_time_s = time.perf_counter() - t0
    return out


__all__ = ["BRANCH_POINT_MARGIN", "METHODS", "START_OFFSETS", "follow", "switch_branch",
           "to_square_config", "trace", "trace_stride", "trace_stride_conditions"]
