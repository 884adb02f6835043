"""Event-driven simulation of any gait cycle, optionally with its variational equations.

A cycle (:mod:`slipcop_ocp.cycle`: segments, terminal events, resets) is integrated
segment by segment with an adaptive Runge-Kutta method (scipy ``solve_ivp``, DOP853 by
default); each segment ends at its terminal event located by the integrator (touchdown
``y = sin(theta_B)``, lift-off ``L_A = 1`` of the trailing leg, apex ``yd = 0``, or the
symmetric point ``yd = 0`` of double stance), and the next one starts from the event's
reset (:func:`slipcop_ocp.cycle.reset`). Events that mean the motion is not a walking
gait (the stance leg leaves the ground in single stance, the COM turns upward before a
touchdown from the apex, the leading leg lifts off first) end the simulation with a
status naming them. Each leg has its own stiffness, COP mode, touchdown angle and
touchdown COP speed (:class:`CycleParameters`).

With ``sensitivities=True`` the same loop integrates, with the states, the sensitivity
matrix ``S = d state / d q`` with respect to (:data:`SENSITIVITY_COLUMNS`)

    q = (x0, xd0, y0, yd0, f0, fd0, k_r, k_l, b_r, b_l)

the start state of the first segment, each leg's stiffness and each leg's touchdown COP
speed. Inside a segment ``dS/dt = (df/ds) S + (df/dq)`` (:func:`variational_rhs`). At the
event ``g(s) = 0`` that ends it the event time moves with ``q``:
``dT/dq = -(g_s S) / (g_s f)`` (:func:`event_gradient` gives ``g_s``), and the end state
has the sensitivity ``S + f dT/dq``; the reset is then applied to it by the chain rule
(:func:`reset_jacobian`). Each segment runs on its own clock from 0, so this is the whole
saltation: the next segment's vector field enters through its own integration. The result
is exact to the integration tolerance, unlike a finite difference, and costs one augmented
integration instead of one integration per column.

Used by the default initial guess (:func:`simulate_step`), the shooting baseline (the
residuals of any cycle and their exact Jacobian, :mod:`slipcop_ocp.shooting`) and the
Floquet analysis (:func:`cycle_return_map`). The verification (:mod:`slipcop_ocp.verify`)
deliberately uses another integrator and its own event location.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from . import cycle as cycles
from .config import ShootingConfig
from .cycle import CycleParameters
from .gait import GaitConditions
from .model import Phase, leg_length, per_leg, stance_dynamics

DEFAULT_RTOL = ShootingConfig.rtol
DEFAULT_ATOL = ShootingConfig.atol
MAX_PHASE_TIME = 20.0  # non-dimensional; a walking phase lasts well under 5

START_COLUMNS = ("x0", "xd0", "y0", "yd0", "f0", "fd0")
SENSITIVITY_COLUMNS = START_COLUMNS + ("k_r", "k_l", "b_r", "b_l")
N_Q = len(SENSITIVITY_COLUMNS)
COLUMN = {name: i for i, name in enumerate(SENSITIVITY_COLUMNS)}
K_COLUMNS = {"r": COLUMN["k_r"], "l": COLUMN["k_l"]}
B_COLUMNS = {"r": COLUMN["b_r"], "l": COLUMN["b_l"]}
# the section z = (x - f, xd, y[, fd]) at the start: columns of q (the start COP is at 0)
SECTION_COLUMNS = {"slip": (0, 1, 2), "slip_cop": (0, 1, 2, 5)}


@dataclass
class PhaseSimulation:
    """The simulated trajectory of one segment (time relative to the cycle start)."""

    phase: Phase
    t: np.ndarray
    states: np.ndarray  # (n_times, n_states)
    sol: object = field(repr=False, default=None)  # dense output, time relative to phase start
    t_start: float = 0.0

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def sample(self, t_cycle):
        """States at cycle times ``t_cycle`` (inside this segment), from the dense output."""
        return self.sol(np.asarray(t_cycle) - self.t_start).T


@dataclass
class CycleSimulation:
    """Result of :func:`simulate_cycle`.

    Attributes
    ----------
    status : str
        ``"ok"``, or ``"<segment>: <event>"`` naming what ended the cycle early.
    phases : list of PhaseSimulation
        The segments simulated.
    end_states : list of ndarray
        The state at the end event of each simulated segment, before the reset.
    periodicity_error : ndarray or None
        ``[xd - xd0, (x - f) - (x0 - f0), y - y0, yd, fd - fd0]`` at the end of a cycle that
        ends at an apex (:func:`slipcop_ocp.cycle.periodicity_error`), relative to the start
        state; None otherwise or unless ``status == "ok"``.
    end_jacobians : list of ndarray or None
        With sensitivities: ``d end_state / d q`` per segment, shape ``(n_states, N_Q)``,
        event-time corrected, before the reset.
    duration_jacobians : ndarray or None
        With sensitivities: ``d T_p / d q``, shape ``(n_segments, N_Q)``.
    """

    status: str
    phases: list
    end_states: list
    periodicity_error: np.ndarray | None = None
    end_jacobians: list | None = None
    duration_jacobians: np.ndarray | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def phase_durations(self) -> list:
        return [p.duration for p in self.phases]

    @property
    def final_state(self) -> np.ndarray:
        return self.end_states[-1]

    @property
    def final_jacobian(self) -> np.ndarray:
        return self.end_jacobians[-1]

    @property
    def simulation(self) -> CycleSimulation:
        """The simulation itself (the view :func:`simulate_step_sensitivity`'s callers
        read its ``status`` through)."""
        return self


# the step's simulation under its historical name (the initial guesses)
StepSimulation = CycleSimulation


def variational_rhs(phase, state, S, k, mu, cop_moves):
    """``(ds/dt, dS/dt)`` of a segment: the dynamics and its variational equations.

    ``k`` and ``mu`` are one value or ``{"r": .., "l": ..}``; the stiffness column of
    each leg is its own (:data:`K_COLUMNS`). Written out by hand (numpy, vectorised over
    the columns of ``S``) because a CasADi function call from Python costs ~70 us,
    several times the whole evaluation here; ``tests/test_shooting.py`` checks it against
    CasADi's Jacobian of :func:`~slipcop_ocp.model.stance_dynamics`.

    For a stance leg with ``u = x - f`` and ``L = sqrt(u^2 + y^2)`` the force
    components are ``Fx = k (1/L - 1) u`` and ``Fy = k (1/L - 1) y``, so
    ``dFx/du = k ((1/L - 1) - u^2/L^3)``, ``dFx/dy = dFy/du = -k u y / L^3``,
    ``dFy/dy = k ((1/L - 1) - y^2/L^3)``, ``d/df = -d/du`` and ``d/dk = F/k``.
    """
    x, xd, y, yd = state[0], state[1], state[2], state[3]
    ds = np.empty(len(state))
    dS = np.empty_like(S)
    ds[0], ds[2] = xd, yd
    dS[0], dS[2] = S[1], S[3]
    ax, ay = 0.0, -1.0
    dax = np.zeros(S.shape[1])
    day = np.zeros(S.shape[1])
    for i, leg in enumerate(phase.stance):
        kl, jf = per_leg(k, leg), 4 + 2 * i
        u = x - state[jf]
        L2 = u * u + y * y
        L = L2**0.5
        c = 1.0 / L - 1.0
        L3 = L2 * L
        fx, fy = kl * c * u, kl * c * y
        fx_u, fxy, fy_y = kl * (c - u * u / L3), -kl * u * y / L3, kl * (c - y * y / L3)
        du = S[0] - S[jf]
        dfx = fx_u * du + fxy * S[2]
        dfy = fxy * du + fy_y * S[2]
        dfx[K_COLUMNS[leg]] += fx / kl
        dfy[K_COLUMNS[leg]] += fy / kl
        ax += fx
        ay += fy
        dax += dfx
        day += dfy
        ds[jf] = state[jf + 1]
        dS[jf] = S[jf + 1]
        m = per_leg(mu, leg) if cop_moves else 0.0
        ds[jf + 1] = m * fx
        dS[jf + 1] = m * dfx
    ds[1], ds[3] = ax, ay
    dS[1], dS[3] = dax, day
    return ds, dS


def event_value(event: cycles.Event, state, legs: cycles.Legs):
    """Zero of a segment's terminal event; the symmetric point's is ``yd`` (its other
    conditions are the half step's closure rows)."""
    if event.kind == "symmetric_point":
        return state[3]
    return cycles.event_value(event, state, legs)


def event_gradient(event: cycles.Event, state) -> np.ndarray:
    """``dg/ds`` of :func:`event_value` (touchdown: ``e_y``; lift-off of the trailing leg:
    ``(u/L, 0, y/L, 0, -u/L, 0, ...)``; apex and symmetric point: ``e_yd``)."""
    g = np.zeros(len(state))
    if event.kind == "touchdown":
        g[2] = 1.0
    elif event.kind == "liftoff":
        u, y = state[0] - state[4], state[2]
        L = leg_length(state[0], y, state[4])
        g[0], g[2], g[4] = u / L, y / L, -u / L
    else:
        g[3] = 1.0
    return g


def reset_jacobian(event: cycles.Event, S: np.ndarray) -> np.ndarray:
    """Sensitivity after the reset of ``event`` (:func:`slipcop_ocp.cycle.reset`):
    touchdown of B appends ``f_B = x + cos(theta_B)`` and ``fd_B = b_B``, lift-off drops
    the trailing leg's COP states."""
    if event.kind == "touchdown":
        b_row = np.zeros((1, S.shape[1]))
        b_row[0, B_COLUMNS[event.leg]] = 1.0
        return np.vstack([S, S[:1], b_row])
    if event.kind == "liftoff":
        return S[[0, 1, 2, 3, 6, 7]]
    raise ValueError(f"no segment follows the event {event.kind!r}")


def _terminal(fun, direction):
    fun.terminal, fun.direction = True, direction
    return fun


def segment_events(segment: cycles.Segment, legs: cycles.Legs) -> list:
    """The terminal events of a segment as ``(name, solve_ivp event)``; the first is its
    regular end, the others mean the motion is not a walking gait.

    Single stance to a touchdown: the touchdown, the stance leg at rest length (flight)
    and, from the starting apex (not a segment ``through_apex``, whose COM first rises),
    the COM turning upward. Double stance: the trailing leg's lift-off (or, in the half
    step, the symmetric point ``yd = 0`` rising, before either lift-off), the leading leg
    lifting off first. Single stance to the apex: the apex, flight.
    """
    end = segment.end

    def regular(t, s):
        return event_value(end, s, legs)

    def liftoff(i):
        return _terminal(lambda t, s: leg_length(s[0], s[2], s[4 + 2 * i]) - 1, 1)

    def yd_rising(t, s):
        return s[3]

    if end.kind == "touchdown":
        out = [("touchdown", _terminal(regular, -1)), ("flight_before_touchdown", liftoff(0))]
        if not segment.through_apex:
            out.append(("no_touchdown", _terminal(yd_rising, 1)))
        return out
    if end.kind == "liftoff":
        return [("liftoff", _terminal(regular, 1)), ("front_leg_liftoff_first", liftoff(1))]
    if end.kind == "symmetric_point":
        return [("symmetric_point", _terminal(regular, 1)),
                ("liftoff_before_symmetric_point", liftoff(0)),
                ("front_leg_liftoff_first", liftoff(1))]
    return [("apex", _terminal(regular, -1)), ("flight_before_apex", liftoff(0))]


def integrate_phase(rhs, z0, events, names, n_states, *, method="DOP853", rtol=DEFAULT_RTOL,
                    atol=DEFAULT_ATOL):
    """Integrate one segment from ``z0`` until its first terminal event.

    ``z`` may carry more than the ``n_states`` segment states (e.g. sensitivities); the
    returned ``states`` hold only the segment states. ``events`` are ``solve_ivp`` events,
    ``names[i]`` names event ``i``; event 0 is the segment's regular end.

    Returns
    -------
    status : str
        ``"ok"`` if event 0 ended the segment, else the name of what ended it.
    t_end : float
    z_end : ndarray
        The full integrated vector at ``t_end``.
    t_rel, states : ndarray
        Times (from the segment start) and states of the accepted steps, ending at
        ``t_end``.
    sol : OdeSolution
        Dense output of the full vector.
    """
    sol = solve_ivp(rhs, (0.0, MAX_PHASE_TIME), z0, method=method, rtol=rtol, atol=atol,
                    events=list(events), dense_output=True)
    hit = [i for i, te in enumerate(sol.t_events) if len(te)]
    if sol.status == 1 and hit:
        first = min(hit, key=lambda i: sol.t_events[i][0])
        t_end = float(sol.t_events[first][0])
        z_end = sol.y_events[first][0]
        status = "ok" if first == 0 else names[first]
    else:
        t_end, z_end = float(sol.t[-1]), sol.y[:, -1]
        status = f"no_{names[0]}" if sol.status == 0 else f"integrator_failed: {sol.message}"
    keep = sol.t < t_end
    t_rel = np.concatenate([sol.t[keep], [t_end]])
    states = np.vstack([sol.y[:n_states, keep].T, z_end[:n_states]])
    return status, t_end, z_end, t_rel, states, sol


def simulate_cycle(cycle: cycles.Cycle, params: CycleParameters, start, *,
                   rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
                   method: str = "DOP853", sensitivities: bool = False) -> CycleSimulation:
    """Simulate ``cycle`` from the state ``start`` of its first segment.

    Parameters
    ----------
    cycle : Cycle
        Any cycle of :mod:`slipcop_ocp.cycle` (its closure is not imposed here).
    params : CycleParameters
    start : array_like
        ``(x, xd, y, yd, f, fd)`` of the first segment's stance leg
        (:func:`slipcop_ocp.cycle.start_state` at an apex).
    rtol, atol : float
        Integrator tolerances; with sensitivities the error control covers them too, so
        they are accurate to about ``rtol`` relative to their own size.
    method : str
        ``solve_ivp`` method.
    sensitivities : bool
        Also integrate the variational equations (module docstring).

    Returns
    -------
    CycleSimulation
        If the motion is not a walking gait, ``status`` says why and the lists hold only
        the segments simulated.
    """
    state = np.asarray(start, float)
    legs, k, mu, cop = params.legs, params.k, params.mu, params.cop_moves
    S = None
    if sensitivities:
        S = np.zeros((6, N_Q))
        S[:, :6] = np.eye(6)
    phases, end_states, end_jacs, dur_jacs = [], [], [], []
    t0, status, previous = 0.0, "ok", None
    for seg in cycle.segments:
        if previous is not None:
            state = np.array(cycles.reset(previous, state, legs), float)
            S = None if S is None else reset_jacobian(previous, S)
        phase, n = seg.phase, len(seg.phase.state_names)
        names, events = zip(*segment_events(seg, legs))
        if S is None:
            def rhs(t, s, phase=phase):
                return stance_dynamics(phase, s, k, mu, cop)

            z0 = state
        else:
            def rhs(t, z, phase=phase, n=n):
                ds, dS = variational_rhs(phase, z[:n], z[n:].reshape(n, N_Q), k, mu, cop)
                return np.concatenate([ds, dS.ravel()])

            events = [_on_states(ev, n) for ev in events]
            z0 = np.concatenate([state, S.ravel()])
        seg_status, t_end, z_end, t_rel, states, sol = integrate_phase(
            rhs, z0, events, names, n, method=method, rtol=rtol, atol=atol)
        dense = sol.sol if S is None else _states_only(sol.sol, n)
        phases.append(PhaseSimulation(phase, t0 + t_rel, states, dense, t0))
        t0 += t_end
        state = z_end[:n]
        if seg_status != "ok":
            status = f"{seg.name}: {seg_status}"
            break
        if S is not None:
            S = z_end[n:].reshape(n, N_Q)
            f_end = np.asarray(stance_dynamics(phase, state, k, mu, cop), float)
            g_s = event_gradient(seg.end, state)
            dt = -(g_s @ S) / (g_s @ f_end)
            S = S + np.outer(f_end, dt)
            end_jacs.append(S.copy())
            dur_jacs.append(dt)
        end_states.append(state.copy())
        previous = seg.end
    error = None
    if status == "ok" and cycle.segments[-1].end.kind == "apex":
        s0 = np.asarray(start, float)
        error = np.array(cycles.periodicity_error(state, s0[0] - s0[4], s0[1], s0[2], s0[5]))
    if not sensitivities:
        return CycleSimulation(status, phases, end_states, error)
    return CycleSimulation(status, phases, end_states, error, end_jacs,
                           np.array(dur_jacs).reshape(-1, N_Q))


def _on_states(event, n):
    def wrapped(t, z):
        return event(t, z[:n])

    wrapped.terminal, wrapped.direction = event.terminal, event.direction
    return wrapped


def _states_only(dense, n):
    def sample(t):
        return dense(t)[:n]

    return sample


# -- the symmetric step (the initial guesses, examples, tests) -------------------------

def step_start(conditions, cop_speed_apex, cop_speed_touchdown, initial_state=None):
    """``(start state, fd_apex, fd_touchdown)`` of a step; COP speeds are 0 for SLIP."""
    c = conditions
    if not c.cop_moves:
        cop_speed_apex = cop_speed_touchdown = 0.0
    if initial_state is None:
        state = np.array(cycles.start_state(0.0, c.apex_speed, c.apex_height, cop_speed_apex),
                         float)
    else:
        state = np.asarray(initial_state, float)
    return state, cop_speed_apex, cop_speed_touchdown


def simulate_step(
    conditions: GaitConditions,
    stiffness: float,
    cop_speed_apex: float,
    cop_speed_touchdown: float,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = "DOP853",
    initial_state=None,
    sensitivities: bool = False,
    half_step: bool = False,
) -> CycleSimulation:
    """Simulate one step of equal legs (or its first half) from the apex.

    :func:`simulate_cycle` of ``cycle.steps(1)`` (or ``cycle.half_step()``) with both
    legs' parameters from the conditions.

    Parameters
    ----------
    conditions : GaitConditions
        Model, mu, apex speed and height, touchdown angle.
    stiffness, cop_speed_apex, cop_speed_touchdown : float
        Relative stiffness ``k``, right COP speed at the apex, left COP speed at
        touchdown (both ignored, i.e. zero, for SLIP).
    initial_state : array_like, optional
        Start state instead of the nominal apex (the linearised return map's checks).
    sensitivities : bool
        Also integrate the variational equations; the stiffness of the step is then the
        sum of the columns ``k_r`` and ``k_l``.
    half_step : bool
        Stop at the symmetric point of double stance: the shooting's half step
        (``docs/formulation.md``); the periodicity error is then None.
    """
    state, _, cop_speed_touchdown = step_start(conditions, cop_speed_apex, cop_speed_touchdown,
                                               initial_state)
    cycle = cycles.half_step() if half_step else cycles.steps(1, "open")
    params = CycleParameters.equal_legs(conditions, stiffness, cop_speed_touchdown)
    return simulate_cycle(cycle, params, state, rtol=rtol, atol=atol, method=method,
                          sensitivities=sensitivities)


def simulate_step_sensitivity(conditions, stiffness, cop_speed_apex, cop_speed_touchdown, *,
                              rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
                              initial_state=None) -> CycleSimulation:
    """:func:`simulate_step` with ``sensitivities=True`` (DOP853)."""
    return simulate_step(conditions, stiffness, cop_speed_apex, cop_speed_touchdown, rtol=rtol,
                         atol=atol, initial_state=initial_state, sensitivities=True)


# -- a result's cycle ------------------------------------------------------------------

def section_map(sim: CycleSimulation, model: str) -> np.ndarray:
    """``M = dz_end / dz0`` on the section ``z = (x - f, xd, y[, fd])`` from a simulation
    with sensitivities of a cycle that ends at an apex (its stance leg first)."""
    cols = list(SECTION_COLUMNS[model])
    rows = cycles.section_rows(sim.final_jacobian)[:len(cols)]
    return np.array([r[cols] for r in rows])


def cycle_return_map(result, rtol: float | None = None, atol: float | None = None):
    """The return map ``M = dP/dz`` of a result's cycle on the section
    ``z = (x - f, xd, y[, fd])`` at the apex, its parameters (stiffness, touchdown COP
    speeds) held fixed, from the variational equations.

    The cycle is the result's ``period`` (:func:`slipcop_ocp.cycle.cycle_of_period`), from
    its apex with its ``apex_offset``, per-leg parameters from its ``legs`` block; the
    tolerances default to the result's ``shooting.rtol`` / ``shooting.atol``.

    Raises
    ------
    ValueError
        If the result's cycle is not a walking gait.
    """
    raw = (result.config or {}).get("shooting") or {}
    sim = simulate_cycle(cycles.cycle_of_period(result.period, "open"),
                         cycles.result_parameters(result), cycles.result_start(result),
                         rtol=rtol or raw.get("rtol", DEFAULT_RTOL),
                         atol=atol or raw.get("atol", DEFAULT_ATOL), sensitivities=True)
    if not sim.ok:
        raise ValueError(f"the gait's {result.period} is not a walking gait: {sim.status}")
    return section_map(sim, result.model)


__all__ = ["B_COLUMNS", "COLUMN", "CycleSimulation", "K_COLUMNS", "N_Q", "PhaseSimulation",
           "SECTION_COLUMNS", "SENSITIVITY_COLUMNS", "cycle_return_map", "event_gradient",
           "integrate_phase", "reset_jacobian", "section_map", "segment_events",
           "simulate_cycle", "simulate_step", "simulate_step_sensitivity", "variational_rhs"]
