"""Branches of stride gaits in ``legs.left.stiffness_scale`` (the asymmetry study).

:class:`StrideBranchProblem` offers the square stride system (:class:`~slipcop_ocp.
stride.StrideTranscription`, the unequal-legs rows) to the pseudo-arclength engine
(:mod:`slipcop_ocp.arclength`) with ``lam`` one of :data:`STRIDE_BRANCH_PARAMETERS`
(``legs.left.stiffness_scale``, the asymmetry study; ``apex.speed`` or ``apex.height``,
the stride sweep's lines and ``slipcop-ocp continue`` on a config with unequal legs);
every other condition stays at the config's value. ``u`` is the decision vector with the
stiffness divided by :data:`~slipcop_ocp.branches.STIFFNESS_SCALE`; ``G_lam = dG/dp
dp/dlam`` (chain rule through the Table 2 relations, as for the step).
Hooks: ``admissible`` (bounds and inequality rows), ``monitor`` (the stride's Floquet
multipliers from the judge) and ``fallback`` (the stride solver at fixed lam).

Start: SLIP and SLIP_COP mu = 0 at the config's scale. SLIP_COP mu = 1: the stride rows of
unequal legs are singular at equal legs, where two stride branches cross (a branch point,
``docs/formulation.md``); a start at scale 1 is moved to the lower end of the range (far
from the branch point), else below 1 by :data:`START_OFFSETS`, and the branch is traced
from there (up from the range's lower end, both ways from a start inside it), past scale 1
by :data:`BRANCH_POINT_MARGIN` so that the branch point is bracketed (noted in the
result). :func:`slipcop_ocp.branches.switch_branch` then follows the other branch
through it (:func:`slipcop_ocp.arclength.switch`), both ways from equal legs.

:func:`trace_stride` returns a :class:`~slipcop_ocp.branches.BranchResult` whose rows have
:data:`STRIDE_BRANCH_COLUMNS` (per-leg stiffness, apex offset, the five durations and the
symmetry indices of :mod:`slipcop_ocp.symmetry`); ``slipcop-ocp continue --parameter
legs.left.stiffness_scale`` calls it. :func:`asymmetry_figure` draws the study.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from .branches import DS_MAX as BRANCH_DS_MAX
from .branches import (
    LAM_TOL,
    PARAMETER_LABELS,
    SPECIAL_MARKERS,
    STIFFNESS_LABEL,
    STIFFNESS_SCALE,
    BranchResult,
    GaitBranchProblem,
    _dpoly,
    branch_system,
    follow,
    marker_kind,
    switch_branch,
)
from .config import TABLE2, Config, ConfigError, writable_dir
from .leg_asymmetry import LEG_METRICS
from .result import write_provenance
from .stride import (
    APEX_OFFSET_BOUNDS,
    StrideSolver,
    stride_parameters,
    with_legs,
)
from .stride_check import equal_cop_speeds, stride_trivial_multipliers
from .transcription import DURATION_BOUNDS
from .walking_domain import touchdown_angle_rad

PARAMETER = "legs.left.stiffness_scale"
#: parameters of a stride branch (config keys, config units)
STRIDE_BRANCH_PARAMETERS = (PARAMETER, "apex.speed", "apex.height")
START_OFFSETS = (0.05, 0.1)  # SLIP_COP mu = 1: starts below 1 tried after the range's end
# SLIP_COP mu = 1: the branch is traced this far past equal legs, so that the branch point
# there (at scale 1 to the discretisation error) is bracketed and can be switched at
BRANCH_POINT_MARGIN = 0.01
DS_MAX = 0.05
STRIDE_BRANCH_COLUMNS = (
    ("index", "parameter", "parameter_value", "status", "special", "kind", "stiffness",
     "stiffness_left", "apex_offset", "cop_speed_apex", "cop_speed_touchdown",
     "cop_speed_touchdown_right", "t1", "t2", "t3", "t4", "t5", "periodicity_residual",
     "max_floquet_modulus", "stable")
    + tuple(f"si_{m}" for m in LEG_METRICS) + tuple(f"ratio_{m}" for m in LEG_METRICS)
    + ("iterations", "ds", "gait_status", "note"))


class StrideBranchProblem:
    """The stride system of ``config`` with ``parameter`` as lam.

    Parameters
    ----------
    config : Config
        A stride config (unequal legs; or equal legs with a ``solver`` built with
        ``unequal_rows``, as for the period-2 branches of :mod:`slipcop_ocp.
        period_doubling`); every other condition stays at its value.
    parameter : str
        One of :data:`STRIDE_BRANCH_PARAMETERS`: ``legs.left.stiffness_scale`` (the
        asymmetry study), ``apex.speed`` (with the Table 2 relations where the config
        uses them: theta0(v), the COP bounds and an ``apex_speed_fraction`` apex COP
        speed) or ``apex.height``.
    solver : StrideSolver, optional
        Reused if given (it must have the config's stride structure).
    height_fraction : float, optional
        ``apex.speed`` only: the apex height follows the speed at this fraction of
        (sin(theta0_r), 1), as on a sweep's speed line.

    The speed, height and right touchdown angle and their lam-derivatives come from
    :meth:`GaitBranchProblem.conditions` (the one mapping of both problems); the left
    touchdown angle follows the right one when ``legs.left.touchdown_angle_deg`` is
    null, the Table 2 relation when it is ``table2``, and is fixed otherwise.
    """

    def __init__(self, config: Config, parameter: str = PARAMETER,
                 solver: StrideSolver | None = None, height_fraction: float | None = None):
        if parameter not in STRIDE_BRANCH_PARAMETERS:
            raise ConfigError(config.source, "--parameter", f"{parameter!r} for a stride "
                              "(unequal legs)", " | ".join(STRIDE_BRANCH_PARAMETERS))
        if height_fraction is not None and parameter != "apex.speed":
            raise ValueError("height_fraction needs the parameter apex.speed")
        self.config, self.parameter = config, parameter
        self.height_fraction = height_fraction
        self.solver = solver or StrideSolver(config)
        tr = self.transcription = self.solver.transcription
        if tr.structure.equal_legs:
            raise ValueError("the branch needs the stride rows of unequal legs")
        self.n = tr.layout.size
        self.scale = np.ones(self.n)
        self.k_index = int(tr.layout.indices("stiffness"))
        self.scale[self.k_index] = STIFFNESS_SCALE
        self._system = branch_system(self.solver)
        self._entry_scale = np.repeat(self.scale, np.diff(self._system.pattern[0]))
        names = np.array(tr.constraint_names).astype(str)
        self._ineq = ~tr.equality
        # the trailing leg's last collocation point in double stance is its lift-off (L = 1
        # by the event row when the end is collocated): no margin there
        s = tr.structure
        lift = {f"double_stance_rl[{s.intervals[1] - 1}].compressed{s.degree}.r",
                f"double_stance_lr[{s.intervals[3] - 1}].compressed{s.degree}.l"}
        self._over = np.array([i for i, n in enumerate(names)
                               if ".compressed" in n and n not in lift], int)
        self._early = np.flatnonzero(np.char.find(names, ".above_td") >= 0)
        self._durations = tr.layout.indices("durations").ravel()
        self._p0 = stride_parameters(config)
        self.trivial_multipliers = stride_trivial_multipliers(config.model, config.mu, False)
        self.gaits = {}
        self._last = None

    # -- the parameter: the step problem's mapping, plus the left leg ---------------
    conditions = GaitBranchProblem.conditions
    _speed = GaitBranchProblem._speed
    _height = GaitBranchProblem._height
    cop_bounds = GaitBranchProblem.cop_bounds
    fixed = GaitBranchProblem.fixed
    _key = staticmethod(GaitBranchProblem._key)

    def value(self, config: Config | None = None) -> float:
        """The parameter's value in a config (default: the base config)."""
        config = config or self.config
        if self.parameter == PARAMETER:
            return float(config.legs.left.stiffness_scale)
        return GaitBranchProblem.value(self, config)

    def adopt(self, start) -> np.ndarray:
        """``u`` of the converged stride ``start`` the branch begins at; its COP speeds
        fix the trivial multipliers (mu = 0 with equal touchdown COP speeds conserves the
        energy in the COPs' frame: a multiplier 1 that does not count for stability)."""
        cfg = self.config
        self.trivial_multipliers = stride_trivial_multipliers(
            cfg.model, cfg.mu, False, equal_cop_speeds(start.legs))
        return self.u_of(start.warm_start["x"])

    def config_at(self, lam) -> Config:
        """The base config with the parameter at ``lam`` (the scale: validated, as the
        asymmetry study always did; the apex keys: not validated, as for the step)."""
        if self.parameter == PARAMETER:
            return with_legs(self.config, stiffness_scale=float(lam))
        return GaitBranchProblem.config_at(self, lam)

    def parameters(self, lam) -> tuple[np.ndarray, np.ndarray]:
        """``p(lam)`` (:data:`~slipcop_ocp.stride.STRIDE_PARAMETERS`) and ``dp/dlam``."""
        p, dp = self._p0.copy(), np.zeros(len(self._p0))
        if self.parameter == PARAMETER:
            p[4], dp[4] = lam, 1.0
            return p, dp
        (p[0], p[1], p[2]), (dp[0], dp[1], dp[2]) = self.conditions(lam)
        p[3], dp[3] = self._left_angle(lam, p[2], dp[2])
        if self.config.model == "slip_cop":  # the apex COP speed fd0 (fixed or Table 2)
            c, dc = self.fixed(lam)
            p[5], dp[5] = c[0], dc[0]
        return p, dp

    def _left_angle(self, lam, theta_r, d_theta_r) -> tuple[float, float]:
        cfg = self.config
        left = cfg.legs.left.touchdown_angle_deg
        if left is None:
            return theta_r, d_theta_r
        if left == TABLE2:
            speed = self._speed(lam)
            coeffs = cfg.walking_domain.touchdown_angle_coeffs
            d = _dpoly(coeffs, speed) if self.parameter == "apex.speed" else 0.0
            return touchdown_angle_rad(speed, coeffs), d
        return math.radians(left), 0.0

    def p(self, lam):
        return self.parameters(lam)[0]

    def w(self, u, lam=None):
        return np.asarray(u, float) * self.scale

    def u_of(self, w):
        return np.asarray(w, float) / self.scale

    def stiffness(self, u) -> float:
        return float(u[self.k_index] * STIFFNESS_SCALE)

    def linearize(self, u, lam):
        """``(G, nonzeros of Ju in jacobian_pattern, G_lam)`` from one evaluation."""
        p, dp = self.parameters(lam)
        G, J, G_lam = self._system.evaluate_all(self.w(u), p, dp)
        return G, J * self._entry_scale, G_lam

    residual = GaitBranchProblem.residual
    jacobian = GaitBranchProblem.jacobian
    jacobian_pattern = GaitBranchProblem.jacobian_pattern

    def admissible(self, u, lam):
        tr = self.transcription
        # the bounds at lam (Table 2 moves them with the speed); the scale moves none
        cfg = self.config if self.parameter == PARAMETER else self.config_at(lam)
        w, p = self.w(u), self.p(lam)
        vals = tr.layout.unpack(w)
        k = vals["stiffness"]
        out = [("stiffness_lower", k - cfg.stiffness.lower),
               ("stiffness_upper", cfg.stiffness.upper - k),
               ("left_stiffness_lower", p[4] * k - cfg.stiffness.lower),
               ("apex_offset", APEX_OFFSET_BOUNDS[1] - abs(vals["apex_offset"]))]
        T = w[self._durations]
        out += [("duration_lower", float(T.min() - DURATION_BOUNDS[0])),
                ("duration_upper", float(DURATION_BOUNDS[1] - T.max()))]
        if cfg.model == "slip_cop":
            for side, (lo, hi) in (("left", cfg.left_cop_bounds), ("right", cfg.cop_bounds)):
                b = vals[f"cop_speed_touchdown_{side}"]
                out += [(f"cop_speed_touchdown_{side}_lower", b - lo),
                        (f"cop_speed_touchdown_{side}_upper", hi - b)]
            if self.parameter != PARAMETER and cfg.cop.selection == "fixed_apex_speed":
                lo, hi = cfg.cop_bounds  # a fixed apex COP speed leaves a moving interval
                out += [("cop_speed_apex_lower", p[5] - lo), ("cop_speed_apex_upper", hi - p[5])]
            out.append(("cop_speed_nonnegative",
                        float(w[tr.cop_speed_state_index].min())))
        g = np.asarray(tr.constraints(w, p)).ravel()
        out.append(("leg_over_length", float(np.min(tr.ubg[self._over] - g[self._over]))))
        if self._early.size:
            out.append(("early_touchdown", float(np.min(g[self._early] - tr.lbg[self._early]))))
        return [(n, float(m)) for n, m in out]

    def gait(self, u, lam):
        key = self._key(u, lam)
        if key not in self.gaits:
            cfg = self.config_at(lam)
            self.gaits[key] = self.solver.judged(cfg, self.w(u), self.p(lam),
                                                 "Newton_Converged", 0, 0.0, True)
        return self.gaits[key]

    def monitor(self, u, lam, Ju):
        mu = self.gait(u, lam).floquet_multipliers or self._last
        self._last = mu
        return np.array([complex(re, im) for re, im in mu])

    def fallback(self, u_pred, lam):
        res = self.solver.solve(self.config_at(lam), x0=self.w(u_pred))
        if res.warm_start is None or res.status != "converged":
            return None
        return self.u_of(res.warm_start["x"])


class StrideBranchResult(BranchResult):
    """A branch of strides; rows carry :data:`STRIDE_BRANCH_COLUMNS`."""

    columns = STRIDE_BRANCH_COLUMNS


def _row(problem, i, point, gait, judged_after=False) -> dict:
    legs = gait.legs or {}
    ver = gait.verification or {}
    mods = [abs(complex(*m)) for m in (gait.floquet_multipliers or [])]
    row = {"index": i, "parameter": problem.parameter, "parameter_value": point.lam,
           "status": point.status, "special": point.special or "",
           "kind": point.data.get("kind", ""), "stiffness": gait.stiffness,
           "stiffness_left": legs.get("left", {}).get("stiffness"),
           "apex_offset": legs.get("apex_offset"), "cop_speed_apex": gait.cop_speed_apex,
           "cop_speed_touchdown": gait.cop_speed_touchdown,
           "cop_speed_touchdown_right": legs.get("right", {}).get("cop_speed_touchdown"),
           "periodicity_residual": ver.get("periodicity_residual", ""),
           "max_floquet_modulus": max(mods) if mods else float("nan"),
           "stable": gait.stable if gait.stable is not None else "",
           "iterations": point.iterations, "ds": point.ds, "gait_status": gait.status,
           "note": point.data.get("note", "") if gait.converged else
           f"gait not verified: {gait.failure}"}
    row.update({f"t{j + 1}": float(v) for j, v in enumerate(gait.phase_durations)})
    for m in LEG_METRICS:
        row[f"si_{m}"] = legs.get("symmetry_index", {}).get(m, float("nan"))
        row[f"ratio_{m}"] = legs.get("ratio", {}).get(m, float("nan"))
    return row


def trace_stride(config: Config, lo: float, hi: float, *, direction: str = "down",
                 max_points: int = 100, targets=None, progress=None, ds: float = 0.01,
                 ds_max: float | None = None, **options) -> StrideBranchResult:
    """Trace the stride branch through ``config``'s gait in the left stiffness scale."""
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
        solver = StrideSolver(base, unequal_rows=True)
        if base.stride:
            start = solver.solve(base)
        else:  # SLIP at equal legs: the unequal-legs rows are regular there
            start = StrideSolver(base).solve(base)
            if start.converged:
                start = solver.solve(base, x0=start.warm_start["x"])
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
        from .config import ConfigError

        raise ConfigError(config.source, "--range", f"the start {PARAMETER}={start_scale:g} "
                          f"lies outside [{lo:g}, {hi:g}]", "a range containing the start")
    scale0 = start_scale
    result = StrideBranchResult(parameter=PARAMETER, start=start, config=base, notes=notes)
    if not start.converged:
        result.notes.append(f"the start gait failed: {start.failure}")
        result.wall_time_s = time.perf_counter() - t0
        return result
    problem = StrideBranchProblem(base, solver=solver)
    u0 = problem.adopt(start)
    kwargs = dict(lam_range=(lo, hi), ds=ds, ds_max=ds_max or DS_MAX, max_points=max_points,
                  targets=targets, lam_tol=LAM_TOL, progress=progress, **options)
    follow(problem, u0, scale0, direction, kwargs, result, PARAMETER, _row)
    result.wall_time_s = time.perf_counter() - t0
    return result


def trace_stride_conditions(config: Config, parameter: str, lo: float, hi: float, *,
                            direction: str = "up", max_points: int = 100, targets=None,
                            solver: StrideSolver | None = None, progress=None,
                            ds: float = 0.01, ds_max: float | None = None,
                            height_fraction: float | None = None,
                            **options) -> StrideBranchResult:
    """Trace the stride branch through ``config``'s stride (unequal legs) in
    ``apex.speed`` or ``apex.height`` over [lo, hi] (``slipcop-ocp continue`` on a config
    with unequal legs; :func:`slipcop_ocp.branches.trace` checks the arguments).

    The start is the config's stride, solved cold (the homotopy from the doubled step
    gait); ``solver`` is reused when its structure fits. Rows: :data:`STRIDE_BRANCH_COLUMNS`.
    """
    t0 = time.perf_counter()
    if solver is None or solver.structure != solver._structure(config):
        solver = StrideSolver(config)
    start = solver.solve(config)
    result = StrideBranchResult(parameter=parameter, start=start, config=config)
    if not start.converged:
        result.notes.append(f"the start gait failed: {start.failure}")
        result.wall_time_s = time.perf_counter() - t0
        return result
    problem = StrideBranchProblem(config, parameter, solver, height_fraction=height_fraction)
    u0 = problem.adopt(start)
    kwargs = dict(lam_range=(lo, hi), ds=ds, ds_max=ds_max or BRANCH_DS_MAX[parameter],
                  max_points=max_points, targets=targets, lam_tol=LAM_TOL, progress=progress,
                  **options)
    follow(problem, u0, problem.value(), direction, kwargs, result, parameter, _row)
    result.wall_time_s = time.perf_counter() - t0
    return result


def asymmetry_figure(results: dict, fig=None):
    """Per-leg stiffness and symmetry indices against the left stiffness scale.

    ``results``: ``{label: StrideBranchResult}``, one per model. The colour is the
    branch; the line style the leg (k_r solid, k_l dashed); unstable strides lie under a
    light band of the branch's colour (no marker, so it clashes with neither line
    style); special points marked, each kind with its own marker (no text labels, so
    none overlaps a curve). One legend below the panels. Returns the Figure.
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    fig = fig or plt.figure(figsize=(11, 8.2), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    shown = (("step_length_m", "step length"), ("stance_time_s", "stance time"),
             ("peak_vertical_grf_bw", "peak vertical GRF"))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles, kinds, unstable_drawn = [], [], False
    for c, (label, res) in zip(colors, results.items()):
        rows = [r for r in res.rows if r["gait_status"] == "converged"]
        if not rows:
            continue
        handles.append(Line2D([], [], color=c, lw=2, label=label))
        x = np.array([r["parameter_value"] for r in rows])
        unstable = np.array([r["stable"] is not True for r in rows])
        curves = [(axes[0, 0], "stiffness", "-"), (axes[0, 0], "stiffness_left", "--")]
        curves += [(ax, f"si_{m}", "-") for ax, (m, _) in zip(axes.ravel()[1:], shown)]
        for ax, column, style in curves:
            y = np.array([r[column] for r in rows], float)
            ax.plot(x, y, style, color=c, lw=1.4)
            if unstable.any():
                ax.plot(x, np.where(unstable, y, np.nan), "-", color=c, lw=7, alpha=0.18,
                        solid_capstyle="butt")
                unstable_drawn = True
            for i, r in enumerate(rows):
                kind = marker_kind(r)
                if kind in SPECIAL_MARKERS and kind not in ("start", "target", "end"):
                    marker, mcolor, _ = SPECIAL_MARKERS[kind]
                    ax.plot(x[i], y[i], marker, color=mcolor, mfc="none", ms=8, mew=1.6,
                            zorder=5)
                    if kind not in kinds:
                        kinds.append(kind)
    handles += [Line2D([], [], color="0.3", ls="-", label="k_r (right leg)"),
                Line2D([], [], color="0.3", ls="--", label="k_l (left leg)")]
    if unstable_drawn:
        handles.append(Line2D([], [], color="0.3", lw=7, alpha=0.18, label="unstable strides"))
    handles += [Line2D([], [], ls="none", marker=SPECIAL_MARKERS[k][0], mfc="none", mew=1.6,
                       color=SPECIAL_MARKERS[k][1], label=SPECIAL_MARKERS[k][2]) for k in kinds]
    axes[0, 0].set_title("leg stiffness (k_r solid, k_l dashed)", fontsize=10)
    axes[0, 0].set_ylabel(STIFFNESS_LABEL)
    for ax, (_, title) in zip(axes.ravel()[1:], shown):
        ax.set_title(f"symmetry index of the {title}", fontsize=10)
        ax.set_ylabel("SI = 2 |R - L| / (R + L)")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(PARAMETER_LABELS[PARAMETER])
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=9,
               frameon=False)
    return fig


__all__ = ["PARAMETER", "STRIDE_BRANCH_COLUMNS", "STRIDE_BRANCH_PARAMETERS",
           "StrideBranchProblem", "StrideBranchResult", "asymmetry_section", "asymmetry_study",
           "asymmetry_figure", "trace_stride", "trace_stride_conditions"]


STUDY_RANGE = (0.6, 1.0)


STUDY_FILES = ("asymmetry.json", "asymmetry.md", "asymmetry.png")


def check_study_out(out, overwrite: bool = False) -> Path:
    """Refuse, before any work, a folder ``out`` that holds a study (unless ``overwrite``)
    or cannot be written; create it."""
    out = Path(out)
    held = [name for name in STUDY_FILES if (out / name).exists()]
    if held and not overwrite:
        raise ConfigError(out, "--out", f"holds {', '.join(held)} (an asymmetry study was "
                          "written here)", "another --out, or --overwrite to replace it")
    return writable_dir(out)


def asymmetry_study(config: Config, out, *, scale_range=STUDY_RANGE, max_points: int = 80,
                    progress=None, overwrite: bool = False) -> dict:
    """Trace the stride branch in the left stiffness scale for every ``sweep.models``
    entry of ``config`` over ``scale_range`` (from the config's scale, equal legs by
    default, down), and the other branch at every branch point it finds
    (:func:`~slipcop_ocp.branches.switch_branch`, label ``"<model> (switched)"``); write
    ``asymmetry.png``,
    ``asymmetry.md`` (the special points), ``<model>/branch.csv`` and
    ``<model>/switched/branch.csv`` into ``out``.

    Raises
    ------
    ConfigError
        ``out`` holds a study and ``overwrite`` is false, or cannot be written; checked
        before anything is traced.
    """
    from .sweep import entry_config

    out = check_study_out(out, overwrite)
    results = {}
    for i in range(len(config.sweep.models)):
        cfg = entry_config(config, i)
        label = cfg.model.upper() + ("" if cfg.mu is None else f" mu={cfg.mu}")
        res = trace_stride(cfg, *scale_range, direction="down", max_points=max_points,
                           progress=progress)
        folder = out / (cfg.model + ("" if cfg.mu is None else f"_mu{cfg.mu}"))
        found = {label: res}
        if res.ok and res.specials("branch_point"):  # the other branch through it
            found[f"{label} (switched)"] = switch_branch(res)
        for name, r in found.items():
            results[name] = r
            sub = folder if r is res else folder / "switched"
            sub.mkdir(parents=True, exist_ok=True)
            r.write_csv(sub / "branch.csv")
    fig = asymmetry_figure(results)
    fig.savefig(out / "asymmetry.png", dpi=120)
    lines = ["# Asymmetry study: stride branches in legs.left.stiffness_scale", "",
             "| model | scale | special | k_r | k_l | apex offset | stable | note |",
             "|---|---|---|---|---|---|---|---|"]
    for label, res in results.items():
        for r in res.rows:
            if r["special"]:
                lines.append(f"| {label} | {r['parameter_value']:.6f} | {r['special']} | "
                             f"{r['stiffness']:.6f} | {r['stiffness_left'] or float('nan'):.6f}"
                             f" | {r['apex_offset'] or 0:.3e} | {r['stable']} | {r['note']} |")
    lines += ["", "Notes:", ""] + [f"- {label}: {n}" for label, res in results.items()
                                   for n in res.notes]
    (out / "asymmetry.md").write_text("\n".join(lines) + "\n")
    (out / "asymmetry.json").write_text(json.dumps(study_summary(results), indent=1) + "\n")
    write_provenance(out)
    return results


SUMMARY_KEYS = ("parameter_value", "special", "kind", "stiffness", "stiffness_left",
                "apex_offset", "stable", "max_floquet_modulus", "si_step_length_m",
                "si_stance_time_s", "si_peak_vertical_grf_bw", "note")


def study_summary(results) -> dict:
    """The numbers the docs quote, per model: first and last point, special points, and
    the range of the largest Floquet modulus (``asymmetry.json``, read by
    ``docs/generate.py``)."""
    def row(r):
        return {k: _plain(r.get(k)) for k in SUMMARY_KEYS}

    out = {}
    for label, res in results.items():
        regular = [r for r in res.rows if r.get("max_floquet_modulus") not in (None, "")]
        mods = [float(r["max_floquet_modulus"]) for r in regular]
        out[label] = {"first": row(res.rows[0]), "last": row(res.rows[-1]),
                      "specials": [row(r) for r in res.rows if r["special"]],
                      "points": len(res.rows),
                      "max_floquet_modulus_range": [min(mods), max(mods)] if mods else None,
                      "notes": list(res.notes)}
    return out


def _plain(v):
    if isinstance(v, (bool, str)) or v is None:
        return v
    try:
        v = float(v)
    except (TypeError, ValueError):
        return str(v)
    return v if math.isfinite(v) else None


def asymmetry_section(study_dir, out) -> list:
    """Markdown lines of the report's asymmetry section from a study folder (its figure is
    copied into ``out``); [] if the folder holds no study."""
    import shutil

    study_dir, out = Path(study_dir), Path(out)
    table = study_dir / "asymmetry.md"
    if not table.exists():
        return []
    shutil.copyfile(study_dir / "asymmetry.png", out / "asymmetry.png")
    body = table.read_text().split("\n", 2)[2]
    return ["## Unequal legs: the asymmetry study", "",
            "Stride gaits (docs/asymmetry.md) along `legs.left.stiffness_scale` "
            "(k_l / k_r) from equal legs, one branch per model; special points below.", "",
            "![asymmetry](asymmetry.png)", "", body]


def main(argv=None) -> int:
    import argparse

    from .config import load_config

    parser = argparse.ArgumentParser(prog="python -m slipcop_ocp.stride_branches",
                                     description=asymmetry_study.__doc__)
    parser.add_argument("config")
    parser.add_argument("--out", default=None)
    parser.add_argument("--max-points", type=int, default=80)
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the study in an existing --out")
    args = parser.parse_args(argv)
    try:
        config = load_config(args.config)
        out = args.out or config.output.dir or "runs/asymmetry"
        results = asymmetry_study(config, out, max_points=args.max_points,
                                  overwrite=args.overwrite)
    except ConfigError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    for label, res in results.items():
        specials = [(r["special"], round(r["parameter_value"], 6)) for r in res.rows
                    if r["special"]]
        print(f"{label}: {len(res.rows)} points, special points {specials}")
    print(f"wrote {out}/asymmetry.png, {out}/asymmetry.md and {out}/asymmetry.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
