"""Event-driven simulation of one apex-to-apex step, optionally with its sensitivities.

Each phase is integrated with an adaptive Runge-Kutta method (scipy ``solve_ivp``,
DOP853 by default) and ends at an event located by the integrator: touchdown
(``y = sin(theta0)``), lift-off (``L_r = 1``) and apex (``yd = 0``). Events that mean
the motion is not a walking step (the stance leg leaves the ground in single stance,
the COM turns upward before touchdown, the front leg lifts off first) end the
simulation with a status naming them.

With ``sensitivities=True`` the same step loop integrates, together with the states,
the sensitivity matrix ``S = d state / d q`` of the phase state with respect to

    q = (x0, xd0, y0, yd0, f_r0, fd_r0, k, fd_touchdown)      (:data:`SENSITIVITY_COLUMNS`)

i.e. the initial phase-1 state, the stiffness and the touchdown COP speed. Inside a
phase ``dS/dt = (df/ds) S + (df/dq)`` (:func:`variational_rhs`). At an event
``g(s) = 0`` ending a phase the event time moves with ``q``:
``dt*/dq = -(g_s S) / (g_s f)``, and the state at the event has sensitivity
``S + f dt*/dq`` (the saltation correction for a smooth reset); the touchdown and lift-off
resets are then applied to ``S`` by the chain rule. The result is exact to the
integration tolerance, unlike a finite difference, and costs one augmented
integration instead of one integration per column.

This module builds the default initial guess, and is the step map of the shooting
solver (with sensitivities: the Jacobian of the apex error) and of the Floquet analysis
(the Jacobian of the apex return map). The verification (:mod:`slipcop_ocp.verify`)
deliberately uses another integrator and its own event location.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from . import gait
from .model import STEP_PHASES, Phase, leg_forces, leg_length, stance_dynamics

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
MAX_PHASE_TIME = 20.0  # non-dimensional; a walking phase lasts well under 5

SENSITIVITY_COLUMNS = ("x0", "xd0", "y0", "yd0", "f_r0", "fd_r0", "k", "fd_touchdown")
N_Q = len(SENSITIVITY_COLUMNS)
K_COLUMN = SENSITIVITY_COLUMNS.index("k")
FD_TOUCHDOWN_COLUMN = SENSITIVITY_COLUMNS.index("fd_touchdown")


@dataclass
class PhaseSimulation:
    """The simulated trajectory of one phase (time relative to the step start)."""

    phase: Phase
    t: np.ndarray
    states: np.ndarray  # (n_times, n_states)
    sol: object = field(repr=False, default=None)  # dense output, time relative to phase start
    t_start: float = 0.0

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def sample(self, t_step):
        """States at step times ``t_step`` (inside this phase), from the dense output."""
        return self.sol(np.asarray(t_step) - self.t_start).T


@dataclass
class StepSimulation:
    """Result of :func:`simulate_step`."""

    status: str  # "ok" or the name of the event that ended the step early
    phases: list
    periodicity_error: np.ndarray | None  # five components, None unless status == "ok"

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def phase_durations(self) -> list:
        return [p.duration for p in self.phases]

    @property
    def final_state(self) -> np.ndarray:
        return self.phases[-1].states[-1]


@dataclass
class StepSensitivity:
    """A simulated step and the sensitivities of its event states and durations.

    Attributes
    ----------
    simulation : StepSimulation
        The step itself (states only), as :func:`simulate_step` returns it without
        sensitivities.
    end_states : list of ndarray
        State at the end of each simulated phase (touchdown, lift-off, apex), before
        the next phase's reset.
    end_jacobians : list of ndarray
        ``d end_state / d q`` per phase, shape ``(n_states, 8)``, event-time corrected.
    duration_jacobians : ndarray
        ``d T_p / d q``, shape ``(n_phases, 8)``.
    """

    simulation: StepSimulation
    end_states: list
    end_jacobians: list
    duration_jacobians: np.ndarray

    @property
    def ok(self) -> bool:
        return self.simulation.ok

    @property
    def final_state(self) -> np.ndarray:
        return self.end_states[-1]

    @property
    def final_jacobian(self) -> np.ndarray:
        return self.end_jacobians[-1]


def variational_rhs(phase, state, S, k, mu, cop_moves):
    """``(ds/dt, dS/dt)`` of a phase: the dynamics and its variational equations.

    Written out by hand (numpy, vectorised over the columns of ``S``) because a CasADi
    function call from Python costs ~70 us, several times the whole evaluation here;
    ``tests/test_shooting.py`` checks it against CasADi's Jacobian of
    :func:`~slipcop_ocp.model.stance_dynamics`.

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
    for i in range(len(phase.stance)):
        jf = 4 + 2 * i
        u = x - state[jf]
        L2 = u * u + y * y
        L = L2**0.5
        c = 1.0 / L - 1.0
        L3 = L2 * L
        fx, fy = k * c * u, k * c * y
        fx_u, fxy, fy_y = k * (c - u * u / L3), -k * u * y / L3, k * (c - y * y / L3)
        du = S[0] - S[jf]
        dfx = fx_u * du + fxy * S[2]
        dfy = fxy * du + fy_y * S[2]
        dfx[K_COLUMN] += fx / k
        dfy[K_COLUMN] += fy / k
        ax += fx
        ay += fy
        dax += dfx
        day += dfy
        ds[jf] = state[jf + 1]
        dS[jf] = S[jf + 1]
        if cop_moves:
            ds[jf + 1] = mu * fx
            dS[jf + 1] = mu * dfx
        else:
            ds[jf + 1] = 0.0
            dS[jf + 1] = 0.0
    ds[1], ds[3] = ax, ay
    dS[1], dS[3] = dax, day
    return ds, dS


@cache
def _event_gradient(phase_index: int, half_step: bool = False) -> ca.Function:
    """Gradient of the event that ends a phase (touchdown, lift-off or, in a half step,
    the symmetric point ``yd = 0`` of double stance, apex)."""
    phase = STEP_PHASES[phase_index]
    s = ca.SX.sym("s", phase.n_states)
    sl = [s[i] for i in range(phase.n_states)]
    g = {"single_stance_1": lambda: gait.touchdown_event(sl, 0.0),
         "double_stance": lambda: sl[3] if half_step else gait.liftoff_event(sl),
         "single_stance_2": lambda: gait.apex_event(sl)}[phase.name]()
    return ca.Function("event_gradient", [s], [ca.gradient(g, s)])


def _touchdown_reset_jacobian(S_end: np.ndarray) -> np.ndarray:
    """Sensitivity after ``touchdown_reset``: ``f_l = x + cos(theta0)``, ``fd_l = fd_td``."""
    out = np.zeros((8, N_Q))
    out[:6] = S_end
    out[6] = S_end[0]
    out[7, FD_TOUCHDOWN_COLUMN] = 1.0
    return out


def _liftoff_reset_jacobian(S_end: np.ndarray) -> np.ndarray:
    return S_end[[0, 1, 2, 3, 6, 7]]


def _event(fun, terminal=True, direction=0.0):
    fun.terminal = terminal
    fun.direction = direction
    return fun


def _phase_events(phase: Phase, sin_td: float, half_step: bool = False):
    """Terminal events of a phase as ``(name, function)``; the first one ends the phase.

    In a half step, double stance ends at its symmetric point: ``yd = 0`` with the COM
    rising again (the lowest point), before either leg lifts off.
    """
    def stance_liftoff(i):
        return lambda t, s: leg_length(s[0], s[2], s[4 + 2 * i]) - 1

    if half_step and phase.name == "double_stance":
        return [
            ("symmetric_point", _event(lambda t, s: s[3], direction=1)),
            ("liftoff_before_symmetric_point", _event(stance_liftoff(0), direction=1)),
            ("front_leg_liftoff_first", _event(stance_liftoff(1), direction=1)),
        ]

    if phase.name == "single_stance_1":
        return [
            ("touchdown", _event(lambda t, s: gait.touchdown_event(s, sin_td), direction=-1)),
            ("flight_before_touchdown", _event(stance_liftoff(0), direction=1)),
            ("no_touchdown", _event(lambda t, s: s[3], direction=1)),
        ]
    if phase.name == "double_stance":
        return [
            ("liftoff", _event(stance_liftoff(0), direction=1)),
            ("front_leg_liftoff_first", _event(stance_liftoff(1), direction=1)),
        ]
    return [
        ("apex", _event(lambda t, s: gait.apex_event(s), direction=-1)),
        ("flight_before_apex", _event(stance_liftoff(0), direction=1)),
    ]


def integrate_phase(rhs, z0, events, names, n_states, *, method="DOP853", rtol=DEFAULT_RTOL,
                    atol=DEFAULT_ATOL):
    """Integrate one phase from ``z0`` until its first terminal event.

    ``z`` may carry more than the ``n_states`` phase states (e.g. sensitivities); the
    returned ``states`` hold only the phase states. ``events`` are ``solve_ivp`` events,
    ``names[i]`` names event ``i``; event 0 is the phase's regular end.

    Returns
    -------
    status : str
        ``"ok"`` if event 0 ended the phase, else the name of what ended it.
    t_end : float
    z_end : ndarray
        The full integrated vector at ``t_end``.
    t_rel, states : ndarray
        Times (from the phase start) and phase states of the accepted steps, ending at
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


def step_start(conditions, cop_speed_apex, cop_speed_touchdown, initial_state=None):
    """``(phase-1 state, fd_apex, fd_touchdown)`` of a step; COP speeds are 0 for SLIP."""
    c = conditions
    if not c.cop_moves:
        cop_speed_apex = cop_speed_touchdown = 0.0
    if initial_state is None:
        state = np.array(gait.apex_state(c.apex_speed, c.apex_height, cop_speed_apex), float)
    else:
        state = np.asarray(initial_state, float)
    return state, cop_speed_apex, cop_speed_touchdown


def simulate_step(
    conditions: gait.GaitConditions,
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
):
    """Simulate one step (or its first half) from the apex with the given parameters.

    Parameters
    ----------
    conditions : GaitConditions
        Model, mu, apex speed and height, touchdown angle.
    stiffness, cop_speed_apex, cop_speed_touchdown : float
        Relative stiffness ``k``, right COP speed at the apex, left COP speed at
        touchdown (both ignored, i.e. zero, for SLIP).
    rtol, atol : float
        Integrator tolerances. With sensitivities the error control covers them too,
        so they are accurate to about ``rtol`` relative to their own size.
    method : str
        ``solve_ivp`` method.
    initial_state : array_like, optional
        Phase-1 state to start from instead of the nominal apex (used for the
        linearised return map).
    sensitivities : bool
        Also integrate the variational equations (see the module docstring).
    half_step : bool
        Stop at the symmetric point of double stance (``yd = 0``, the COM rising again):
        the shooting's half step (see ``docs/formulation.md``). The periodicity error is
        then None: the caller imposes the symmetric-point conditions.

    Returns
    -------
    StepSimulation, or StepSensitivity if ``sensitivities``
        If the step is not a walking step, ``status`` (``simulation.status``) says why
        and the lists hold only the phases simulated.
    """
    c = conditions
    state, cop_speed_apex, cop_speed_touchdown = step_start(
        c, cop_speed_apex, cop_speed_touchdown, initial_state)
    sin_td, cos_td = gait.touchdown_trig(c.touchdown_angle_rad)
    mu = c.mu_value
    S = None
    if sensitivities:
        S = np.zeros((6, N_Q))
        S[:, :6] = np.eye(6)
    phases, end_states, end_jacs, dur_jacs = [], [], [], []
    t0 = 0.0

    def finish(status, error):
        simulation = StepSimulation(status, phases, error)
        if not sensitivities:
            return simulation
        return StepSensitivity(simulation, end_states, end_jacs,
                               np.array(dur_jacs).reshape(-1, N_Q))

    for ip, phase in enumerate(STEP_PHASES[:2] if half_step else STEP_PHASES):
        if phase.name == "double_stance":
            state = np.array(gait.touchdown_reset(state, sin_td, cos_td, cop_speed_touchdown))
            S = None if S is None else _touchdown_reset_jacobian(S)
        elif phase.name == "single_stance_2":
            state = np.array(gait.liftoff_reset(state))
            S = None if S is None else _liftoff_reset_jacobian(S)
        n = phase.n_states
        names, events = zip(*_phase_events(phase, sin_td, half_step))
        if S is None:
            def rhs(t, s, phase=phase):
                return stance_dynamics(phase, s, stiffness, mu, c.cop_moves)

            z0 = state
        else:
            def rhs(t, z, phase=phase, n=n):
                ds, dS = variational_rhs(phase, z[:n], z[n:].reshape(n, N_Q), stiffness, mu,
                                         c.cop_moves)
                return np.concatenate([ds, dS.ravel()])

            events = [_on_states(ev, n) for ev in events]
            z0 = np.concatenate([state, S.ravel()])
        status, t_end, z_end, t_rel, states, sol = integrate_phase(
            rhs, z0, events, names, n, method=method, rtol=rtol, atol=atol)
        dense = sol.sol if S is None else _states_only(sol.sol, n)
        phases.append(PhaseSimulation(phase, t0 + t_rel, states, dense, t0))
        t0 += t_end
        state = z_end[:n]
        if status != "ok":
            return finish(f"{phase.name}: {status}", None)
        if S is not None:
            S = z_end[n:].reshape(n, N_Q)
            f_end = np.asarray(stance_dynamics(phase, state, stiffness, mu, c.cop_moves),
                               float)
            g_s = np.asarray(_event_gradient(ip, half_step)(state)).ravel()
            dt = -(g_s @ S) / (g_s @ f_end)
            S = S + np.outer(f_end, dt)
            end_jacs.append(S.copy())
            dur_jacs.append(dt)
        end_states.append(state.copy())
    if half_step:
        return finish("ok", None)
    err = np.array(gait.periodicity_error(state, c.apex_speed, c.apex_height, cop_speed_apex))
    return finish("ok", err)


def simulate_step_sensitivity(conditions, stiffness, cop_speed_apex, cop_speed_touchdown, *,
                              rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
                              initial_state=None) -> StepSensitivity:
    """:func:`simulate_step` with ``sensitivities=True`` (DOP853)."""
    return simulate_step(conditions, stiffness, cop_speed_apex, cop_speed_touchdown, rtol=rtol,
                         atol=atol, initial_state=initial_state, sensitivities=True)


def _on_states(event, n):
    def wrapped(t, z):
        return event(t, z[:n])

    wrapped.terminal, wrapped.direction = event.terminal, event.direction
    return wrapped


def _states_only(dense, n):
    def sample(t):
        return dense(t)[:n]

    return sample


def phase_leg_forces(phase_sim: PhaseSimulation, stiffness: float) -> dict:
    """Leg force magnitudes along a simulated phase, ``{leg: array}``."""
    s = phase_sim.states.T
    return {leg: np.asarray(v) for leg, v in leg_forces(phase_sim.phase, s, stiffness).items()}
