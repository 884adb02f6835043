"""Event-driven simulation of one apex-to-apex step (the independent integrator).

Each phase is integrated with an adaptive Runge-Kutta method (scipy ``solve_ivp``,
DOP853 by default) and ends at an event located by the integrator: touchdown
(``y = sin(theta0)``), lift-off (``L_r = 1``) and apex (``yd = 0``). Events that mean
the motion is not a walking step (the stance leg leaves the ground in single stance,
the COM turns upward before touchdown, the front leg lifts off first) end the
simulation with a status naming them.

This module is used to verify collocation gaits, to build the default initial
guess, and by the shooting baseline.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from . import gait
from .model import STEP_PHASES, Phase, leg_forces, leg_length, stance_dynamics

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
MAX_PHASE_TIME = 20.0  # non-dimensional; a walking phase lasts well under 5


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


def _event(fun, terminal=True, direction=0.0):
    fun.terminal = terminal
    fun.direction = direction
    return fun


def _phase_events(phase: Phase, sin_td: float):
    """Terminal events of a phase as ``(name, function)``; the first one ends the phase."""
    def stance_liftoff(i):
        return lambda t, s: leg_length(s[0], s[2], s[4 + 2 * i]) - 1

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
) -> StepSimulation:
    """Simulate one step from the apex with the given parameters.

    Parameters
    ----------
    conditions : GaitConditions
        Model, mu, apex speed and height, touchdown angle.
    stiffness, cop_speed_apex, cop_speed_touchdown : float
        Relative stiffness ``k``, right COP speed at the apex, left COP speed at
        touchdown (both ignored, i.e. zero, for SLIP).
    rtol, atol : float
        Integrator tolerances.
    method : str
        ``solve_ivp`` method.
    initial_state : array_like, optional
        Phase-1 state to start from instead of the nominal apex (used for the
        linearised return map).

    Returns
    -------
    StepSimulation
    """
    c = conditions
    state, cop_speed_apex, cop_speed_touchdown = step_start(
        c, cop_speed_apex, cop_speed_touchdown, initial_state)
    sin_td, cos_td = gait.touchdown_trig(c.touchdown_angle_rad)
    mu = c.mu_value
    phases = []
    t0 = 0.0
    for phase in STEP_PHASES:
        if phase.name == "double_stance":
            state = np.array(gait.touchdown_reset(state, sin_td, cos_td, cop_speed_touchdown))
        elif phase.name == "single_stance_2":
            state = np.array(gait.liftoff_reset(state))
        names, events = zip(*_phase_events(phase, sin_td))

        def rhs(t, s, phase=phase):
            return stance_dynamics(phase, s, stiffness, mu, c.cop_moves)

        status, t_end, end_state, t_rel, states, sol = integrate_phase(
            rhs, state, events, names, len(state), method=method, rtol=rtol, atol=atol)
        phases.append(PhaseSimulation(phase, t0 + t_rel, states, sol.sol, t0))
        t0 += t_end
        state = end_state
        if status != "ok":
            return StepSimulation(f"{phase.name}: {status}", phases, None)
    err = np.array(gait.periodicity_error(state, c.apex_speed, c.apex_height, cop_speed_apex))
    return StepSimulation("ok", phases, err)


def phase_leg_forces(phase_sim: PhaseSimulation, stiffness: float) -> dict:
    """Leg force magnitudes along a simulated phase, ``{leg: array}``."""
    s = phase_sim.states.T
    return {leg: np.asarray(v) for leg, v in leg_forces(phase_sim.phase, s, stiffness).items()}
