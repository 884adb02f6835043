"""Independent check of a stride gait (unequal legs) and its judge.

The stride's apex state (``x = a``, ``f_r = 0``) and parameters (``k_r``, ``k_l``, both
touchdown COP speeds) are integrated phase by phase over the method's own five phase
durations with SUNDIALS CVODES (Adams, through CasADi), as :mod:`slipcop_ocp.verify` does
for a step: each phase's end event (left touchdown ``y = sin theta_l``, right lift-off,
right touchdown ``y = sin theta_r``, left lift-off, apex ``yd = 0``) is located by Newton
on the event time, the next phase starts there, and every event that would end a phase
early (stance leg lifting off, the COM turning upward before a touchdown, the leading leg
lifting off first) is sought on a grid of ``EVENT_GRID`` points per phase, by the step's
rule (:func:`slipcop_ocp.verify.first_crossing`, ties included). Neither the collocation
nor the shooting integrator (scipy DOP853) is used.

``passed``: the five-component stride error ``[xd - xd0, (x - f_r) - a, y - y0, yd,
fd_r - fd0]`` at the located end is within ``verification.periodicity_tolerance`` and the
located event times within ``verification.duration_tolerance`` of the method's.

:func:`judge_stride` then sets the status like :func:`slipcop_ocp.judge.judge`: the
method's own error first (``METHOD_ERROR_TOLERANCE``), then this re-simulation, then the
Floquet multipliers of the stride map (the collocation's own, by the implicit-function
theorem, :meth:`slipcop_ocp.stride.StrideSolver.return_map`; for the shooting baseline,
finite differences of its DOP853 stride map on the section,
:func:`slipcop_ocp.stride_shooting.stride_return_map`) and the per-leg metrics.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from . import gait
from .config import VerificationConfig
from .model import STRIDE_PHASES, Phase, leg_length, stance_dynamics
from .stability import floquet
from .verify import EVENT_GRID, cvodes_grid, first_crossing

INTEGRATOR = "cvodes"
GLOBAL_ERROR_FACTOR = 10.0
EVENT_NEWTON_ITERATIONS = 8
LINEAR_EVENT_STEP = 1e-7
_GENERIC = {1: Phase("one", ("a",)), 2: Phase("two", ("a", "b"))}


@lru_cache(maxsize=64)
def _integrator(n_legs: int, grid: tuple, reltol: float, abstol: float) -> ca.Function:
    """``(s0, [k_a, k_b, mu_a, mu_b, T]) -> states on grid`` (legs in state order)."""
    phase = _GENERIC[n_legs]
    n = phase.n_states
    s = ca.SX.sym("s", n)
    p = ca.SX.sym("p", 5)
    f = ca.vertcat(*stance_dynamics(phase, [s[i] for i in range(n)], {"a": p[0], "b": p[1]},
                                    {"a": p[2], "b": p[3]}, True))
    return cvodes_grid("verify_stride_phase", s, p, p[4] * f, grid, reltol, abstol)


class _Leg:
    """Per-phase stiffness and COP mode in state order."""

    def __init__(self, phase, k, mu):
        self.phase = phase
        ks = [k[leg] for leg in phase.stance] + [0.0] * (2 - len(phase.stance))
        ms = [mu[leg] for leg in phase.stance] + [0.0] * (2 - len(phase.stance))
        self.p = ks + ms
        self.k, self.mu = k, mu

    def rate(self, s):
        return np.asarray(stance_dynamics(self.phase, s, self.k, self.mu, True), float)


def _end_event(ip, s, sin_r, sin_l):
    grad = np.zeros(len(s))
    if ip in (0, 2):
        grad[2] = 1.0
        return s[2] - (sin_l if ip == 0 else sin_r), grad
    if ip in (1, 3):
        L = leg_length(s[0], s[2], s[4])
        grad[0], grad[2], grad[4] = (s[0] - s[4]) / L, s[2] / L, -(s[0] - s[4]) / L
        return L - 1, grad
    grad[3] = 1.0
    return s[3], grad


def _earlier_events(ip, S, sin_r, sin_l):
    first = leg_length(S[0], S[2], S[4]) - 1
    if ip in (0, 2):
        h = sin_l if ip == 0 else sin_r
        return [("touchdown", -1, S[2] - h, True), ("flight_before_touchdown", 1, first, False),
                ("no_touchdown", 1, S[3], False) if ip == 0 else
                ("no_touchdown", 1, S[3], "after_apex")]
    if ip in (1, 3):
        return [("liftoff", 1, first, True),
                ("front_leg_liftoff_first", 1, leg_length(S[0], S[2], S[6]) - 1, False)]
    return [("apex", -1, S[3], True), ("flight_before_apex", 1, first, False)]


def _first_crossing(ip, tau, S, sin_r, sin_l, duration):
    """The first event crossed inside the phase, or None: the step's rule
    (:func:`slipcop_ocp.verify.first_crossing`, ties included)."""
    events = []
    for name, direction, g, kind in _earlier_events(ip, S, sin_r, sin_l):
        after = -1
        if kind == "after_apex":  # single stance l passes its apex: yd may only fall first
            apex = np.flatnonzero(S[3][:-1] * S[3][1:] <= 0)
            after = apex[0] if apex.size else len(g)
        events.append((name, direction, g, kind is True, after))
    return first_crossing(events, tau, duration)


def _locate(ip, leg, s_end, duration, sin_r, sin_l, tol):
    t, s = duration, s_end
    n_legs = len(leg.phase.stance)
    for _ in range(EVENT_NEWTON_ITERATIONS):
        g, grad = _end_event(ip, s, sin_r, sin_l)
        rate = float(grad @ leg.rate(s))
        if rate == 0.0 or not math.isfinite(rate):
            return None, None, "its end event is not crossed"
        dt = -g / rate
        if abs(dt) <= LINEAR_EVENT_STEP:
            s = s + leg.rate(s) * dt
            t += dt
            if abs(dt) <= 1e-14 * (1 + t) or abs(_end_event(ip, s, sin_r, sin_l)[0]) <= 1e-15:
                return t, s, None
            continue
        if abs(dt) > 0.5 * duration:
            return None, None, f"its end event is {dt:+.3g} from the given end"
        F = _integrator(n_legs, (0.0, 1.0), tol.rtol / GLOBAL_ERROR_FACTOR,
                        tol.atol / GLOBAL_ERROR_FACTOR)
        s = np.asarray(F(s, leg.p + [dt]), float)[:, -1]
        t += dt
    return t, s, None


def verify_stride(result, tolerances: VerificationConfig | None = None) -> dict:
    """Re-simulate a stride result with CVODES and judge it (module docstring)."""
    raw = (result.config or {}).get("verification") or {}
    tol = tolerances or VerificationConfig(**raw)
    out = {"periodicity_tolerance": tol.periodicity_tolerance,
           "duration_tolerance": tol.duration_tolerance, "rtol": tol.rtol,
           "integrator": INTEGRATOR, "periodicity_residual": None, "periodicity_error": None,
           "duration_error": None, "phase_durations": []}
    legs = result.legs
    durations = np.asarray(result.phase_durations, float)
    if durations.shape != (5,) or not np.all(np.isfinite(durations)) or np.any(durations <= 0):
        out.update(passed=False, message="failed: the phase durations are not five positive "
                   "numbers")
        return out
    cop = result.model == "slip_cop"
    k = {"r": legs["right"]["stiffness"], "l": legs["left"]["stiffness"]}
    mu = {"r": float(legs["right"]["mu"] or 0) if cop else 0.0,
          "l": float(legs["left"]["mu"] or 0) if cop else 0.0}
    th_r, th_l = legs["right"]["touchdown_angle_rad"], legs["left"]["touchdown_angle_rad"]
    sin_r, cos_r, sin_l, cos_l = math.sin(th_r), math.cos(th_r), math.sin(th_l), math.cos(th_l)
    fd0 = result.cop_speed_apex if cop else 0.0
    fd_l = legs["left"]["cop_speed_touchdown"] if cop else 0.0
    fd_r = legs["right"]["cop_speed_touchdown"] if cop else 0.0
    a = legs["apex_offset"]
    s = np.array([a, result.apex_speed, result.apex_height, 0.0, 0.0, fd0], float)
    grid = np.linspace(0.0, 1.0, EVENT_GRID + 1)
    F_args = (tol.rtol / GLOBAL_ERROR_FACTOR, tol.atol / GLOBAL_ERROR_FACTOR)
    for ip, phase in enumerate(STRIDE_PHASES):
        if ip > 0:
            s = np.array(gait.stride_phase_start(ip, s, (sin_l, cos_l, fd_l),
                                                 (sin_r, cos_r, fd_r)), float)
        leg = _Leg(phase, k, mu)
        T = float(durations[ip])
        try:
            S = np.asarray(_integrator(len(phase.stance), tuple(grid), *F_args)(s, leg.p + [T]),
                           float)
        except RuntimeError as exc:
            out.update(passed=False, message=f"failed: {phase.name}: integrator failed "
                       f"({str(exc).splitlines()[0]})")
            return out
        early = _first_crossing(ip, grid, S, sin_r, sin_l, T)
        if early is not None:
            out.update(passed=False, message=f"failed: re-simulation is not a walking stride: "
                       f"{phase.name}: {early[0]} at t = {early[1]:.6g} into the phase")
            return out
        t_end, s, why = _locate(ip, leg, S[:, -1], T, sin_r, sin_l, tol)
        if why is not None:
            out.update(passed=False, message=f"failed: {phase.name}: {why}")
            return out
        out["phase_durations"].append(float(t_end))
    from .stride import stride_error

    error = np.array(stride_error(s, result.apex_speed, result.apex_height, a, fd0), float)
    residual = float(np.max(np.abs(error)))
    d_err = float(np.max(np.abs(np.subtract(out["phase_durations"], durations))))
    passed = residual <= tol.periodicity_tolerance and d_err <= tol.duration_tolerance
    verdict = "passed" if passed else "failed"
    out.update(passed=bool(passed), periodicity_residual=residual,
               periodicity_error=error.tolist(), duration_error=d_err,
               message=f"{verdict}: stride periodicity residual {residual:.2e} (tolerance "
                       f"{tol.periodicity_tolerance:.0e}), phase durations within "
                       f"{d_err:.2e} (tolerance {tol.duration_tolerance:.0e})")
    return out


def stride_trivial_multipliers(model: str, mu, equal_legs: bool,
                               equal_cop_speeds: bool = False) -> tuple:
    """Multipliers of the stride map that its structure fixes.

    SLIP: 1 (energy). SLIP_COP mu = 0: 0 (the right COP speed is set anew at touchdown).
    With equal legs SLIP_COP also has the step's 1 (the conserved quantities of
    :mod:`slipcop_ocp.stability`); with unequal legs those are not conserved (measured:
    0.9967 for mu = 1 at scale 0.8), so that multiplier counts, except for mu = 0 on the
    branch with both touchdown COP speeds equal (``equal_cop_speeds``): there the energy in
    the frame moving with the COPs is conserved (multiplier 1 to 1e-9).
    """
    if model == "slip":
        return (1.0,)
    if equal_legs or (mu == 0 and equal_cop_speeds):
        return (1.0, 0.0) if mu == 0 else (1.0,)
    return (0.0,) if mu == 0 else ()


EQUAL_COP_SPEEDS = 1e-6  # |b_l - b_r| below this: the mu = 0 branch with equal COP speeds


def equal_cop_speeds(legs) -> bool:
    return abs(legs["left"]["cop_speed_touchdown"]
               - legs["right"]["cop_speed_touchdown"]) < EQUAL_COP_SPEEDS


def stride_floquet(M, model, mu, equal_legs, equal_cops=False) -> tuple:
    """``(multipliers as [re, im] by decreasing modulus, stable)`` of a stride map."""
    return floquet(M, model, mu,
                   trivial=stride_trivial_multipliers(model, mu, equal_legs, equal_cops))


def judge_stride(result, success: bool, return_map=None):
    """Set a stride result's status: the judge of :mod:`slipcop_ocp.judge` with the
    stride's re-simulation, Floquet multipliers of the stride map and per-leg metrics.

    ``return_map``: a callable giving the method's own stride map on the section (the
    collocation's, by the implicit-function theorem); default, and for the shooting
    baseline, finite differences of its DOP853 stride map."""
    from functools import partial

    from .judge import judge

    return judge(result, success, verifier=verify_stride,
                 on_converged=partial(_stride_extras, return_map=return_map),
                 error_name="stride error")


def _stride_extras(result, return_map=None):
    from .simulate import cycle_return_map
    from .symmetry import leg_metrics

    M = cycle_return_map(result) if return_map is None else return_map()
    if M is not None:
        equal = (result.legs["stiffness_scale"] == 1.0
                 and result.legs["left"]["mu"] == result.legs["right"]["mu"])
        result.floquet_multipliers, result.stable = stride_floquet(
            M, result.model, result.mu, equal, equal_cop_speeds(result.legs))
    result.legs = {**result.legs, **leg_metrics(result)}


__all__ = ["judge_stride", "stride_floquet", "stride_trivial_multipliers", "verify_stride"]
