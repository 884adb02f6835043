"""The stride problem (unequal legs) by event-driven shooting, and the stride return map.

:func:`simulate_stride` integrates the five stride phases (:data:`~slipcop_ocp.model.
STRIDE_PHASES`) with scipy DOP853 and located events (:func:`slipcop_ocp.simulate.
integrate_phase`), each leg with its own stiffness and COP mode. Its end state gives the
same five-component stride error as the collocation's (:func:`slipcop_ocp.stride.
stride_error`), and :class:`StrideShootingSolver` solves the same imposed components
(:data:`slipcop_ocp.stride.IMPOSED`) in the same unknowns (:func:`slipcop_ocp.stride.
stride_unknowns`) by Newton's method with a central finite-difference Jacobian (step
:data:`FD_STEP`; the integration runs at ``shooting.rtol``) and a backtracking line
search, integrating at ``shooting.rtol /`` :data:`TOLERANCE_FACTOR`. Converged:
``max |r| <= shooting.tol`` and the last Newton step below
``shooting.step_tol`` (relative), as for the step.

Guess: the collocation's homotopy start (the doubled step gait of the right leg's
parameters, :meth:`slipcop_ocp.stride.StrideSolver.step_guess`) is not used; the shooting
starts from the step gait found by step shooting, with ``a = 0``, and follows the same
homotopy in the left leg's stiffness scale and touchdown angle (and its COP mode, which
the equations take as a real number).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from . import gait
from .config import Config
from .model import STRIDE_PHASES, leg_length, stance_dynamics
from .problem import cop_apex_bounds
from .simulate import integrate_phase
from .stride import (
    StridePhaseTrajectory,
    check_square,
    step_config,
    stride_error,
    stride_parameters,
    stride_result,
    stride_structure,
    stride_unknowns,
)

FD_STEP = 1e-6
# The stride system of SLIP_COP is ill-conditioned near equal legs (smallest singular value
# of the collocated Jacobian ~2e-4 of the largest 58 at scale 0.8, mu = 1; it is singular
# at equal legs, docs/formulation.md): an integration error of rtol moves k by ~1e3 rtol.
# The stride shooting therefore integrates at shooting.rtol / this (1e-12 by default).
TOLERANCE_FACTOR = 100.0
TRAJECTORY_POINTS = 61
LINE_SEARCH_HALVINGS = 10
HOMOTOPY_MIN_STEP = 1.0 / 64
SUCCESS = "Converged"


@dataclass
class StrideSimulation:
    status: str
    phases: list  # (phase, t from stride start, states, dense sol, t_start)
    end_state: np.ndarray | None
    durations: list


def _events(ip, phase, sin_r, sin_l):
    def lift(i):
        def g(t, s):
            return leg_length(s[0], s[2], s[4 + 2 * i]) - 1
        g.terminal, g.direction = True, 1
        return g

    def height(h):
        def g(t, s):
            return s[2] - h
        g.terminal, g.direction = True, -1
        return g

    def yd(direction):
        def g(t, s):
            return s[3]
        g.terminal, g.direction = True, direction
        return g

    if ip == 0:
        return [("touchdown_l", height(sin_l)), ("flight_before_touchdown", lift(0)),
                ("no_touchdown", yd(1))]
    if ip == 2:  # through the left apex: the COM rises first, yd falls through 0 once
        return [("touchdown_r", height(sin_r)), ("flight_before_touchdown", lift(0))]
    if ip in (1, 3):
        return [("liftoff", lift(0)), ("front_leg_liftoff_first", lift(1))]
    return [("apex", yd(-1)), ("flight_before_apex", lift(0))]


def simulate_stride(config: Config, params: dict, blend: float = 1.0, *, start=None,
                    rtol=None, atol=None) -> StrideSimulation:
    """Simulate the stride of ``config`` with unknowns ``params`` (DOP853, events).

    ``start``: ``(xd, y, fd_r)`` at the starting apex instead of the config's (the
    return map's perturbations)."""
    xd0, y0, th_r, th_l, scale, fd0 = stride_parameters(config, blend)
    if start is not None:
        xd0, y0, fd0 = start
    cop = config.model == "slip_cop"
    if not cop:
        fd0 = 0.0
    k = {"r": params["stiffness"], "l": scale * params["stiffness"]}
    mu_r = float(config.mu or 0)
    # the homotopy blends the left COP mode too (the equations take any real mu)
    mu = {"r": mu_r, "l": mu_r + blend * (float(config.left_mu or 0) - mu_r)} if cop else 0.0
    sin_r, cos_r, sin_l, cos_l = math.sin(th_r), math.cos(th_r), math.sin(th_l), math.cos(th_l)
    fd_l = params.get("cop_speed_touchdown_left", 0.0)
    fd_r = params.get("cop_speed_touchdown_right", 0.0)
    sh = config.shooting
    rtol = rtol or sh.rtol / TOLERANCE_FACTOR
    atol = atol or sh.atol / TOLERANCE_FACTOR
    s = np.array([params["apex_offset"], xd0, y0, 0.0, 0.0, fd0], float)
    phases, durations, t0 = [], [], 0.0
    for ip, phase in enumerate(STRIDE_PHASES):
        if ip > 0:
            s = np.array(gait.stride_phase_start(ip, s, (sin_l, cos_l, fd_l),
                                                 (sin_r, cos_r, fd_r)), float)
        names, events = zip(*_events(ip, phase, sin_r, sin_l))

        def rhs(t, z, phase=phase):
            return stance_dynamics(phase, z, k, mu, cop)

        status, t_end, z_end, t_rel, states, sol = integrate_phase(
            rhs, s, events, names, phase.n_states, rtol=rtol, atol=atol)
        phases.append((phase, t0 + t_rel, states, sol.sol, t0))
        durations.append(t_end)
        t0 += t_end
        s = z_end
        if status != "ok":
            return StrideSimulation(f"{phase.name}: {status}", phases, None, durations)
    return StrideSimulation("ok", phases, s, durations)


def _residual_of(config, params, sim, blend=1.0):
    xd0, y0, _, _, _, fd0 = stride_parameters(config, blend)
    if config.model == "slip":
        fd0 = 0.0
    err = stride_error(sim.end_state, xd0, y0, params["apex_offset"], fd0)
    rows = []
    for name in stride_structure(config).imposed:
        if name == "equal_touchdown_cop_speeds":
            rows.append(params["cop_speed_touchdown_left"] - params["cop_speed_touchdown_right"])
        else:
            rows.append(err[gait.PERIODICITY_COMPONENTS.index(name)])
    return np.array(err, float), np.array(rows)


class StrideShootingSolver:
    """Shooting for the stride problem; same unknowns as the collocation's."""

    method = "shooting"
    stride = True

    def __init__(self, config: Config):
        check_square(config)
        self.names = stride_unknowns(config.model)
        self.build_time_s = 0.0

    def params(self, x) -> dict:
        return dict(zip(self.names, (float(v) for v in x)))

    def bounds(self, config: Config):
        from .stride import APEX_OFFSET_BOUNDS

        lo = {"stiffness": config.stiffness.lower, "apex_offset": APEX_OFFSET_BOUNDS[0]}
        hi = {"stiffness": config.stiffness.upper, "apex_offset": APEX_OFFSET_BOUNDS[1]}
        if config.model == "slip_cop":
            lo["cop_speed_touchdown_left"], hi["cop_speed_touchdown_left"] = \
                config.left_cop_bounds
            lo["cop_speed_touchdown_right"], hi["cop_speed_touchdown_right"] = \
                config.cop_bounds
        return (np.array([lo[n] for n in self.names]), np.array([hi[n] for n in self.names]))

    def residual(self, config, x, blend=1.0):
        p = self.params(x)
        sim = simulate_stride(config, p, blend)
        if sim.status != "ok":
            return None, sim
        return _residual_of(config, p, sim, blend)[1], sim

    def jacobian(self, config, x, blend=1.0):
        cols = []
        for j in range(len(x)):
            h = FD_STEP * (1 + abs(x[j]))
            xp, xm = np.array(x, float), np.array(x, float)
            xp[j] += h
            xm[j] -= h
            rp, _ = self.residual(config, xp, blend)
            rm, _ = self.residual(config, xm, blend)
            if rp is None or rm is None:
                return None
            cols.append((rp - rm) / (2 * h))
        return np.array(cols).T

    def newton(self, config, x, blend=1.0):
        sh = config.shooting
        lb, ub = self.bounds(config)
        x = np.clip(np.asarray(x, float), lb, ub)
        r, sim = self.residual(config, x, blend)
        for it in range(sh.max_iter + 1):
            if r is None:
                return x, it, f"Not_A_Walking_Stride: {sim.status}"
            J = self.jacobian(config, x, blend)
            if J is None:
                return x, it, "Not_A_Walking_Stride (finite difference)"
            try:
                dx = np.linalg.solve(J, -r)
            except np.linalg.LinAlgError:
                return x, it, "Singular_Jacobian"
            if np.max(np.abs(r)) <= sh.tol and np.max(np.abs(dx)) <= sh.step_tol * (
                    1 + np.max(np.abs(x))):
                return x, it, SUCCESS
            if it == sh.max_iter:
                break
            lam, norm0 = 1.0, np.linalg.norm(r)
            for _ in range(LINE_SEARCH_HALVINGS):
                trial = np.clip(x + lam * dx, lb, ub)
                rt, st = self.residual(config, trial, blend)
                if rt is not None and np.linalg.norm(rt) < (1 - 1e-4 * lam) * norm0:
                    x, r, sim = trial, rt, st
                    break
                lam /= 2
            else:
                # at the integration noise floor a full step that does not reduce ||r||
                # is accepted when the residual is already below the tolerance
                if np.max(np.abs(r)) <= sh.tol:
                    return x, it, SUCCESS
                return x, it, "Line_Search_Failed"
        return x, sh.max_iter, "Maximum_Iterations_Exceeded"

    def step_start(self, config: Config) -> np.ndarray:
        from .shooting import shoot

        step = shoot(step_config(config))
        if not step.converged:
            raise RuntimeError(f"the step gait (the homotopy's start) failed: {step.failure}")
        vals = {"stiffness": step.stiffness, "apex_offset": 0.0,
                "cop_speed_touchdown_left": step.cop_speed_touchdown,
                "cop_speed_touchdown_right": step.cop_speed_touchdown}
        return np.array([vals[n] for n in self.names], float)

    def solve(self, config: Config, warm_start: dict | None = None, x0=None):
        t0 = time.perf_counter()
        iterations = 0
        if warm_start is not None or x0 is not None:
            x = warm_start["x"] if warm_start is not None else x0
            x, iterations, status = self.newton(config, x)
        else:
            x = self.step_start(config)
            blend, step, prev, status = 0.0, 1.0, None, SUCCESS
            while blend < 1.0:
                target = min(1.0, blend + step)
                guess = x if prev is None else x + (x - prev[1]) * (target - blend) / (
                    blend - prev[0])
                x_new, it, st = self.newton(config, guess, target)
                iterations += it
                if st == SUCCESS:
                    prev, x, blend = (blend, x), x_new, target
                    step = min(1.0, step * 2)
                    continue
                step /= 2
                if step < HOMOTOPY_MIN_STEP:
                    status = f"{st} (homotopy stalled at blend {blend:.4f})"
                    break
        elapsed = time.perf_counter() - t0
        return self.result(config, x, status, iterations, elapsed)

    def result(self, config, x, status, iterations, elapsed):
        from .stride_check import judge_stride

        p = self.params(x)
        sim = simulate_stride(config, p)
        trajectory = []
        if sim.status == "ok":
            for phase, t, _states, dense, t_start in sim.phases:
                tt = np.linspace(t[0], t[-1], TRAJECTORY_POINTS)
                trajectory.append(StridePhaseTrajectory(phase.name, tt,
                                                        dense(tt - t_start).T))
            error = _residual_of(config, p, sim)[0]
        else:
            error = [math.nan] * 5
        durations = sim.durations + [math.nan] * (5 - len(sim.durations))
        res = stride_result(config, self.method, p, durations, error, trajectory, status,
                            iterations, elapsed, warm={"x": np.array(x, float)})
        return judge_stride(res, success=status == SUCCESS and sim.status == "ok")


def shoot_stride(config: Config, warm_start: dict | None = None, solver=None):
    """The stride gait of a config by shooting, judged like the collocation's."""
    solver = solver or StrideShootingSolver(config)
    return solver.solve(config, warm_start=warm_start)


def stride_return_map(result, h: float = 1e-6) -> np.ndarray | None:
    """``M = dP/dz`` of the stride return map on the section ``yd = 0`` of right single
    stance, ``z = (x - f_r, xd, y[, fd_r])``, parameters fixed; central finite
    differences of :func:`simulate_stride` at rtol 1e-12. None if a stride fails."""
    from .config import from_dict

    cfg = from_dict(result.config)
    legs = result.legs
    params = {"stiffness": result.stiffness, "apex_offset": legs["apex_offset"],
              "cop_speed_touchdown_left": legs["left"]["cop_speed_touchdown"],
              "cop_speed_touchdown_right": legs["right"]["cop_speed_touchdown"]}
    n = 3 if cfg.model == "slip" else 4
    z0 = np.array([legs["apex_offset"], cfg.apex.speed, cfg.apex.height,
                   cop_apex_bounds(cfg)[0]])[:n]

    def P(z):
        start = (z[1], z[2], z[3] if n == 4 else 0.0)
        sim = simulate_stride(cfg, {**params, "apex_offset": float(z[0])}, start=start,
                              rtol=1e-12, atol=1e-14)
        if sim.status != "ok":
            return None
        e = sim.end_state
        return np.array([e[0] - e[4], e[1], e[2], e[5]])[:n]

    cols = []
    for j in range(n):
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        a, b = P(zp), P(zm)
        if a is None or b is None:
            return None
        cols.append((a - b) / (2 * h))
    return np.array(cols).T


__all__ = ["StrideShootingSolver", "shoot_stride", "simulate_stride", "stride_return_map"]
