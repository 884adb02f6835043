"""Independent check of a gait: re-simulation of its cycle by another integrator.

Any result (a step, a step with its apex off the stance foot, a stride, n steps) is
checked the same way: its cycle is rebuilt from ``result.period``
(:func:`slipcop_ocp.cycle.cycle_of_period`), started at the apex state
:func:`slipcop_ocp.cycle.start_state` (``x = apex_offset``, stance COP at the origin) and
integrated segment by segment over the gait's **own** phase durations with SUNDIALS
CVODES (Adams-Moulton, variable order, through CasADi), with the cycle's resets
(:func:`slipcop_ocp.cycle.reset`) between the segments. Per-leg stiffness, mu, touchdown
angle and touchdown COP speed come from ``result.legs`` when the result has the block,
else both legs are the result's one leg. The equations are the paper's
(:func:`slipcop_ocp.model.stance_dynamics`); what is independent is the numerical
method: neither the collocation nor the shooting solvers' integrator (scipy DOP853 with
events located by ``solve_ivp``, :mod:`slipcop_ocp.simulate`) nor their event code is
used here.

Each segment is checked like this:

1. the segment is integrated over ``tau`` in ``[0, 1]`` with ``ds/dtau = T f(s)`` and the
   gait's duration ``T`` as a parameter, so one integrator per number of legs in stance
   (built once per output grid, cached) serves every gait; its output grid holds
   :data:`EVENT_GRID` uniform points and the gait's own trajectory nodes;
2. the segment's terminal event ``g`` (:func:`slipcop_ocp.cycle.event_value`: touchdown
   ``y - sin(theta_B)``, lift-off of the trailing leg ``L_A - 1``, apex ``yd``) is
   located by Newton on the event time, ``t* = t - g / (dg/ds . f)``, with a short
   integration from ``T`` to ``t*`` while the correction is larger than
   :data:`LINEAR_EVENT_STEP` (below it the linear update ``s + f dt`` is exact to
   ~1e-16); the next segment starts at ``t*``, from the event state, so
   ``phase_durations`` are the event times and ``duration_error`` is real;
3. every event that would end the segment earlier is sought from the segment's data (its
   end kind and ``through_apex``), :func:`earlier_events`:

   - single stance to a touchdown: the touchdown itself, ``flight_before_touchdown``
     (the stance leg longer than its rest length) and ``no_touchdown`` (``yd`` turning
     upward; in a segment that runs through an apex, only after ``yd`` has fallen
     through 0: the ``after_apex`` rule);
   - double stance: the lift-off itself and ``front_leg_liftoff_first`` (the leading
     leg lifting off first);
   - single stance to the apex: the apex itself and ``flight_before_apex``.

   Each is checked for a crossing, in its direction, between consecutive points of the
   output grid (from ``<= 0`` to ``> 0`` times its direction, so an event that starts at
   zero and moves the wrong way at once, such as ``yd`` rising from an apex that is a
   height minimum, counts at ``t = 0``); the first such crossing (linear interpolation)
   fails the gait and the message names it. A crossing and return between two grid
   points (within 1/:data:`EVENT_GRID` of the segment) is not seen.

   **Ties** (:func:`first_crossing`, the one rule): a crossing of the segment's *end*
   event at a time in the last :data:`END_WINDOW` of the segment is that end, wherever
   the grid's points fall; the end is then located by Newton (step 2) and its distance
   from the given end is the ``duration_error``. So an end met a hair before the given
   end, as every re-simulated end may be, is never an "earlier" event: the verdict does
   not depend on the method's node times, which join the grid (a saved
   ``trajectory.csv`` has 12 significant digits, so its last node can fall 1e-10 before
   the end; the judge's in-memory gait and ``slipcop-ocp verify`` of its files agree).

Recorded for every cycle (the ``verification`` object of ``solution.json``; every field
is present, null where the check stopped before it):

- ``periodicity_error``: the cycle's five components
  (:func:`slipcop_ocp.cycle.periodicity_error`, ``[xd - xd0, (x - f) - a, y - y0, yd,
  fd - fd0]``) at the located end, and ``periodicity_residual`` its max |component|;
- ``max_state_error``: largest difference between the method's trajectory and the
  re-simulation at the method's own nodes (each segment compared from its own start);
- ``phase_durations``: the located event times, and ``duration_error``, the largest
  difference from the method's;
- ``passed``: ``periodicity_residual <= periodicity_tolerance`` and
  ``duration_error <= duration_tolerance`` (``verification.*`` of the config; defaults
  1e-6 and 1e-5; both recorded), and no earlier event; ``message`` says which;
- ``integrator``: ``"cvodes"``; ``rtol``: the config's ``verification.rtol``. CVODES
  controls the local error; its global error over a phase, measured against DOP853 at
  rtol 1e-12, is about 10x its ``reltol``, so it runs at ``reltol = rtol /``
  :data:`GLOBAL_ERROR_FACTOR` and ``abstol = atol /`` :data:`GLOBAL_ERROR_FACTOR` to make
  the recorded ``rtol`` the accuracy of the check.

:func:`verify_saved` re-runs the check on saved results of any period
(``slipcop-ocp verify``).
"""

from __future__ import annotations

import math
from functools import cache, lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from . import cycle as cyc
from .config import VerificationConfig
from .gait import PERIODICITY_COMPONENTS
from .model import Phase, leg_length, stance_dynamics
from .result import load_result

INTEGRATOR = "cvodes"
EVENT_GRID = 40  # uniform output intervals per segment on which earlier events are sought
# an end-event crossing in this last fraction of a segment is the segment's end (ties: the
# module docstring): one uniform grid interval, whatever other points the grid has
END_WINDOW = 1.0 / EVENT_GRID
LINEAR_EVENT_STEP = 1e-7  # event-time corrections below this use s + f dt (error ~f' dt^2)
EVENT_NEWTON_ITERATIONS = 8
GLOBAL_ERROR_FACTOR = 10.0  # CVODES reltol = rtol / this (see the module docstring)
NODE_DIGITS = 10  # node times (as fractions of the phase) are rounded to this for the cache
# the integrators' legs in state order ("a" first: in double stance the trailing leg)
_GENERIC = {1: Phase("one_leg", ("a",)), 2: Phase("two_legs", ("a", "b"))}


def tolerances_of(result) -> VerificationConfig:
    raw = (result.config or {}).get("verification") or {}
    return VerificationConfig(**raw)


# -- the gait's parameters ---------------------------------------------------------------

# -- the integrators -------------------------------------------------------------------

@lru_cache(maxsize=64)
def _segment_integrator(n_legs: int, grid: tuple, reltol: float, abstol: float) -> ca.Function:
    """``(s0, [k_a, k_b, mu_a, mu_b, T]) -> states on grid`` of a segment with ``n_legs``
    stance legs (in state order; the second pair is unused in single stance).

    ``ds/dtau = T f(s)`` on ``tau`` in ``[0, 1]`` by CVODES (Adams, functional iteration:
    the stance dynamics are not stiff); the output has one column per grid point
    (``grid[0] = 0``: the initial state). SLIP is SLIP_COP with ``mu = 0`` and COP speeds
    0 (then ``fdd = mu Fx = 0`` exactly), so one integrator serves every model.
    """
    phase = _GENERIC[n_legs]
    n = phase.n_states
    s = ca.SX.sym("s", n)
    p = ca.SX.sym("p", 5)
    f = ca.vertcat(*stance_dynamics(phase, [s[i] for i in range(n)], {"a": p[0], "b": p[1]},
                                    {"a": p[2], "b": p[3]}, True))
    opts = {"abstol": abstol, "reltol": reltol, "linear_multistep_method": "adams",
            "nonlinear_solver_iteration": "functional", "max_num_steps": 20000}
    integ = ca.integrator(f"verify_{n_legs}_legs", "cvodes", {"x": s, "p": p, "ode": p[4] * f},
                          0.0, list(grid), opts)
    s0, pp = ca.MX.sym("s0", n), ca.MX.sym("p", 5)
    return ca.Function(f"verify_{n_legs}_legs_grid", [s0, pp], [integ(x0=s0, p=pp)["xf"]])


class _Stance:
    """A segment's legs with their stiffness and COP mode, in state order."""

    def __init__(self, segment, params: cyc.CycleParameters):
        self.phase = segment.phase
        legs = self.phase.stance
        pad = [0.0] * (2 - len(legs))
        self.p = ([params.k[leg] for leg in legs] + pad
                  + [params.mu[leg] for leg in legs] + pad)
        self.k, self.mu = params.k, params.mu

    def rate(self, s) -> np.ndarray:
        return np.asarray(stance_dynamics(self.phase, s, self.k, self.mu, True), float)

    def integrate(self, grid, s0, duration, tol) -> np.ndarray:
        """States ``(n_states, len(grid))`` started at ``s0``, over ``duration``."""
        F = _segment_integrator(len(self.phase.stance), tuple(grid),
                                tol.rtol / GLOBAL_ERROR_FACTOR, tol.atol / GLOBAL_ERROR_FACTOR)
        return np.asarray(F(s0, self.p + [duration]), float)


# -- the events ------------------------------------------------------------------------

@cache
def _event_function(kind: str, leg, n_states: int) -> ca.Function:
    """``(s, sin theta of the event's leg) -> (g, dg/ds)`` of a terminal event, from
    :func:`slipcop_ocp.cycle.event_value` (the cycle's own equation)."""
    s = ca.SX.sym("s", n_states)
    h = ca.SX.sym("sin_td")
    legs = cyc.Legs({"r": h, "l": h}, {"r": 0, "l": 0}, {"r": 0, "l": 0})
    g = cyc.event_value(cyc.Event(kind, leg), [s[i] for i in range(n_states)], legs)
    return ca.Function(f"event_{kind}", [s, h], [g, ca.jacobian(g, s)])


def _end_event(segment, s, legs: cyc.Legs):
    """``(g, grad g)`` of the event that ends ``segment`` at the state ``s`` (numpy)."""
    end = segment.end
    h = legs.sin[end.leg] if end.kind == "touchdown" else 0.0
    g, grad = _event_function(end.kind, end.leg, len(s))(s, h)
    return float(g), np.asarray(grad, float).ravel()


def earlier_events(segment, S, legs: cyc.Legs) -> list:
    """``[(name, direction, values, is_end, after)]`` of a segment on its grid states
    ``S`` (n, m), for :func:`first_crossing` (module docstring, step 3)."""
    stance_leg = leg_length(S[0], S[2], S[4]) - 1  # the stance (or trailing) leg
    kind = segment.end.kind
    if kind == "touchdown":
        after = -1
        if segment.through_apex:  # yd rises after the lift-off; it may only fall first
            apex = np.flatnonzero(S[3][:-1] * S[3][1:] <= 0)
            after = int(apex[0]) if apex.size else S.shape[1]
        return [("touchdown", -1, S[2] - legs.sin[segment.end.leg], True, -1),
                ("flight_before_touchdown", 1, stance_leg, False, -1),
                ("no_touchdown", 1, S[3], False, after)]
    if kind == "liftoff":
        return [("liftoff", 1, stance_leg, True, -1),
                ("front_leg_liftoff_first", 1, leg_length(S[0], S[2], S[6]) - 1, False, -1)]
    if kind == "apex":
        return [("apex", -1, S[3], True, -1), ("flight_before_apex", 1, stance_leg, False, -1)]
    raise ValueError(f"a segment ending at {kind!r} is not re-simulated")


def first_crossing(events, tau, duration):
    """The first event crossed inside a segment, ``(name, t)``, or None (module docstring,
    step 3, and its rule for ties).

    Parameters
    ----------
    events : iterable of ``(name, direction, values, is_end, after)``
        An event's values on the grid, the direction in which a crossing counts, whether
        it is the segment's end event, and the grid index after which its crossings count
        (-1: all).
    tau : array
        The grid, fractions of the segment in [0, 1].
    duration : float
        The segment's given duration.
    """
    first = None
    for name, direction, g, is_end, after in events:
        g = direction * np.asarray(g, float)
        crossed = np.flatnonzero((g[:-1] <= 0) & (g[1:] > 0))
        crossed = crossed[crossed > after]
        if not crossed.size:
            continue
        i = crossed[0]
        t = duration * (tau[i] + (tau[i + 1] - tau[i]) * g[i] / (g[i] - g[i + 1]))
        if is_end and t >= duration * (1.0 - END_WINDOW):
            continue  # the end itself (a later crossing of it is later still)
        if first is None or t < first[1]:
            first = (name, float(t))
    return first


def _locate_end(segment, stance: _Stance, s_end, duration, legs, tol):
    """Newton on the event time from the segment's given end: ``(t*, s(t*), None)`` or
    ``(None, None, reason)``."""
    t, s = duration, s_end
    for _ in range(EVENT_NEWTON_ITERATIONS):
        g, grad = _end_event(segment, s, legs)
        rate = float(grad @ stance.rate(s))
        if rate == 0.0 or not math.isfinite(rate):
            return None, None, "its end event is not crossed (dg/dt = 0)"
        dt = -g / rate
        if abs(dt) <= LINEAR_EVENT_STEP:
            s = s + stance.rate(s) * dt
            t += dt
            g, _ = _end_event(segment, s, legs)
            if abs(dt) <= 1e-14 * (1.0 + t) or abs(g) <= 1e-15:
                return t, s, None
            continue
        if abs(dt) > 0.5 * duration:
            return None, None, f"its end event is {dt:+.3g} from the given end"
        s = stance.integrate((0.0, 1.0), s, dt, tol)[:, -1]
        t += dt
    return t, s, None


# -- the check ---------------------------------------------------------------------------

def _node_taus(pt, duration):
    if pt is None or len(pt.t) == 0 or duration <= 0:
        return np.zeros(0)
    tau = (np.asarray(pt.t, float) - float(pt.t[0])) / duration
    return np.round(np.clip(tau, 0.0, 1.0), NODE_DIGITS)


def _grid(node_taus) -> tuple:
    grid = np.union1d(np.linspace(0.0, 1.0, EVENT_GRID + 1), node_taus)
    return tuple(float(v) for v in grid)


def _noun(cycle) -> str:
    """What a cycle is called in messages."""
    return {"step": "step", "stride": "stride"}.get(cycle.name,
                                                      f"cycle of {cycle.n_steps} steps")


def resimulate(result, tol: VerificationConfig) -> dict:
    """Re-simulate the cycle of a result over its own phase durations (see the module).

    Returns
    -------
    dict
        ``status`` (``"ok"`` or ``"<segment>: <reason>"``), ``phase_durations`` (located
        event times of the segments reached), ``final_state`` (at the located end),
        ``max_state_error`` and the per-segment ``states`` on ``grids``.
    """
    cycle = result.cycle
    params = cyc.result_parameters(result)
    trajectory = list(result.trajectory or [])
    s = cyc.result_start(result)
    out = {"status": "ok", "phase_durations": [], "final_state": None,
           "max_state_error": None, "states": [], "grids": []}
    worst = None
    for i, segment in enumerate(cycle.segments):
        if i > 0:
            s = np.array(cyc.reset(cycle.segments[i - 1].end, s, params.legs), float)
        stance = _Stance(segment, params)
        duration = float(result.phase_durations[i])
        pt = trajectory[i] if i < len(trajectory) else None
        taus = _node_taus(pt, duration)
        grid = _grid(taus)
        try:
            S = stance.integrate(grid, s, duration, tol)
        except RuntimeError as exc:
            out["status"] = f"{segment.name}: integrator failed ({str(exc).splitlines()[0]})"
            return out
        out["states"].append(S)
        out["grids"].append(np.array(grid))
        if not np.all(np.isfinite(S)):
            out["status"] = f"{segment.name}: the re-simulation is not finite"
            return out
        if taus.size:
            cols = np.searchsorted(grid, taus)
            err = float(np.max(np.abs(S[:, cols].T - np.asarray(pt.states, float))))
            worst = err if worst is None else max(worst, err)
            out["max_state_error"] = worst
        early = first_crossing(earlier_events(segment, S, params.legs), np.array(grid),
                               duration)
        if early is not None:
            out["status"] = (f"{segment.name}: {early[0]} at t = {early[1]:.6g} into the "
                             f"phase, before its end at {duration:.6g}")
            return out
        t_end, s, why = _locate_end(segment, stance, S[:, -1], duration, params.legs, tol)
        if why is not None:
            out["status"] = f"{segment.name}: {why}"
            return out
        out["phase_durations"].append(float(t_end))
    out["final_state"] = s
    return out


def verify(result, tolerances: VerificationConfig | None = None) -> dict:
    """Re-simulate a :class:`~slipcop_ocp.result.GaitResult` of any cycle and judge it.

    Returns
    -------
    dict
        The ``verification`` object of ``solution.json`` (see the module docstring): the
        same fields for every cycle, with a human-readable ``message``.
    """
    tol = tolerances or tolerances_of(result)
    out = {"periodicity_tolerance": tol.periodicity_tolerance,
           "duration_tolerance": tol.duration_tolerance, "rtol": tol.rtol,
           "integrator": INTEGRATOR, "passed": False, "periodicity_residual": None,
           "periodicity_error": None, "max_state_error": None, "phase_durations": [],
           "duration_error": None}
    cycle = result.cycle
    durations = np.asarray(result.phase_durations, float)
    if (durations.shape != (cycle.n_segments,) or not np.all(np.isfinite(durations))
            or np.any(durations <= 0)):
        out["message"] = (f"failed: the phase durations are not {cycle.n_segments} positive "
                          f"numbers (the {cycle.n_segments} segments of a {_noun(cycle)})")
        return out
    sim = resimulate(result, tol)
    out.update(max_state_error=sim["max_state_error"], phase_durations=sim["phase_durations"])
    if sim["status"] != "ok":
        out["message"] = (f"failed: re-simulation is not a walking {_noun(cycle)}: "
                          f"{sim['status']}")
        return out
    a, xd0, y0, _, _, fd0 = cyc.result_start(result)
    error = np.array(cyc.periodicity_error(sim["final_state"], a, xd0, y0, fd0), float)
    residual = float(np.max(np.abs(error)))
    duration_error = float(np.max(np.abs(np.subtract(sim["phase_durations"], durations))))
    passed = residual <= tol.periodicity_tolerance and duration_error <= tol.duration_tolerance
    if passed:
        message = (f"passed: periodicity residual {residual:.2e} <= "
                   f"{tol.periodicity_tolerance:.0e}, phase durations within "
                   f"{duration_error:.2e} <= {tol.duration_tolerance:.0e}")
    else:
        bad = []
        if not residual <= tol.periodicity_tolerance:
            bad.append(f"periodicity residual {residual:.3e} > {tol.periodicity_tolerance:.0e} "
                       f"(the re-simulated {_noun(cycle)} does not return to its apex)")
        if not duration_error <= tol.duration_tolerance:
            bad.append(f"phase durations differ by {duration_error:.3e} > "
                       f"{tol.duration_tolerance:.0e}")
        message = "failed: " + "; ".join(bad)
    out.update(passed=bool(passed), periodicity_residual=residual,
               periodicity_error=error.tolist(), duration_error=duration_error,
               message=message)
    return out


def saved_results(path) -> list:
    """``solution.json`` files at ``path``: the file itself, the one in a run folder, or
    every one below a folder (recursively, e.g. a sweep's ``gaits/``), sorted."""
    path = Path(path)
    if path.is_file():
        return [path]
    if (path / "solution.json").is_file():
        return [path / "solution.json"]
    return sorted(path.rglob("solution.json")) if path.is_dir() else []


def verify_saved(path) -> tuple:
    """Load a saved result and re-run :func:`verify` on it (its own recorded tolerances).

    Returns
    -------
    (GaitResult, dict)
        The result as saved and the fresh verification.

    Raises
    ------
    slipcop_ocp.result.ResultFileError
        The file is missing, empty, truncated, not a JSON object, of an unknown
        ``schema_version`` or not matching the schema (``slipcop-ocp verify`` reports it
        and goes on with the next file; exit code 2).
    """
    result = load_result(path)  # any period: its cycle's segments
    return result, verify(result)  # a failed solve's null durations fail its first check


def verification_report(result, ver: dict) -> str:
    """The figures of a verification, one per line, for the command line."""
    mu = "" if result.mu is None else f" mu={result.mu}"
    lines = [f"{result.method} {result.model}{mu} apex_speed={result.apex_speed:g} "
             f"apex_height={result.apex_height:g} k={result.stiffness:.10g} "
             f"fd_apex={result.cop_speed_apex:.10g} "
             f"fd_touchdown={result.cop_speed_touchdown:.10g} (saved status: {result.status})"]
    params, offset = cyc.result_parameters(result), cyc.result_apex_offset(result)
    if result.period != "step" or result.legs or offset:
        lines.append(f"  {result.period}: apex_offset={offset:.10g} "
                     f"k_r={params.k['r']:.10g} k_l={params.k['l']:.10g} "
                     f"fd_touchdown_r={params.legs.cop_speed_touchdown['r']:.10g} "
                     f"fd_touchdown_l={params.legs.cop_speed_touchdown['l']:.10g}")

    def fig(name, value, fmt=".3e"):
        if value is not None:
            lines.append(f"  {name:<22s} {value:{fmt}}")

    fig("periodicity residual", ver.get("periodicity_residual"))
    if ver.get("periodicity_error") is not None:
        lines.append("  apex error             " + " ".join(
            f"{n}={v:+.2e}" for n, v in zip(PERIODICITY_COMPONENTS, ver["periodicity_error"])))
    fig("max state error", ver.get("max_state_error"))
    fig("duration error", ver.get("duration_error"))
    if ver.get("phase_durations"):
        lines.append("  phase durations        " + ", ".join(
            f"{v:.9f}" for v in ver["phase_durations"]) + " (simulated)")
    lines.append(f"  {ver['message']}")
    return "\n".join(lines)
