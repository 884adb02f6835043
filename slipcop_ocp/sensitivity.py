"""One event-driven step with its first-order sensitivities (variational equations).

The step of :mod:`slipcop_ocp.simulate` is integrated together with the sensitivity
matrix ``S = d state / d q`` of the phase state with respect to

    q = (x0, xd0, y0, yd0, f_r0, fd_r0, k, fd_touchdown)      (:data:`SENSITIVITY_COLUMNS`)

i.e. the initial phase-1 state, the stiffness and the touchdown COP speed. Inside a
phase ``dS/dt = (df/ds) S + (df/dq)``; the Jacobians are generated once per phase by
CasADi from the same :func:`~slipcop_ocp.model.stance_dynamics` the collocation uses.
At an event ``g(s) = 0`` ending a phase the event time moves with ``q``:
``dt*/dq = -(g_s S) / (g_s f)``, and the state at the event has sensitivity
``S + f dt*/dq`` (the saltation correction for a smooth reset); the touchdown and lift-off
resets are then applied to ``S`` by the chain rule. The result is exact to the
integration tolerance, unlike a finite difference, and costs one augmented
integration instead of one integration per column.

Used by the shooting solver (Jacobian of the apex error) and by the Floquet analysis
(Jacobian of the apex return map).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from . import gait
from .model import STEP_PHASES, stance_dynamics
from .simulate import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    PhaseSimulation,
    StepSimulation,
    _phase_events,
    integrate_phase,
    step_start,
)

SENSITIVITY_COLUMNS = ("x0", "xd0", "y0", "yd0", "f_r0", "fd_r0", "k", "fd_touchdown")
N_Q = len(SENSITIVITY_COLUMNS)
K_COLUMN = SENSITIVITY_COLUMNS.index("k")
FD_TOUCHDOWN_COLUMN = SENSITIVITY_COLUMNS.index("fd_touchdown")


@dataclass
class StepSensitivity:
    """A simulated step and the sensitivities of its event states and durations.

    Attributes
    ----------
    simulation : StepSimulation
        The step itself (states only), as :func:`~slipcop_ocp.simulate.simulate_step`
        returns it.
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
def _event_gradient(phase_index: int) -> ca.Function:
    """Gradient of the walking event that ends a phase (touchdown, lift-off, apex)."""
    phase = STEP_PHASES[phase_index]
    s = ca.SX.sym("s", phase.n_states)
    sl = [s[i] for i in range(phase.n_states)]
    g = {"single_stance_1": lambda: gait.touchdown_event(sl, 0.0),
         "double_stance": lambda: gait.liftoff_event(sl),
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


def simulate_step_sensitivity(
    conditions: gait.GaitConditions,
    stiffness: float,
    cop_speed_apex: float,
    cop_speed_touchdown: float,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    initial_state=None,
) -> StepSensitivity:
    """Simulate one step (DOP853, events) with the sensitivities w.r.t. ``q``.

    Parameters are those of :func:`~slipcop_ocp.simulate.simulate_step`. The error
    control of the integrator covers the sensitivities too, so they are accurate to
    about ``rtol`` relative to their own size.

    Returns
    -------
    StepSensitivity
        If the step is not a walking step, ``simulation.status`` says why and the
        lists hold only the phases simulated.
    """
    c = conditions
    state, cop_speed_apex, cop_speed_touchdown = step_start(
        c, cop_speed_apex, cop_speed_touchdown, initial_state)
    sin_td, cos_td = gait.touchdown_trig(c.touchdown_angle_rad)
    mu = c.mu_value
    S = np.zeros((6, N_Q))
    S[:, :6] = np.eye(6)
    phases, end_states, end_jacs, dur_jacs = [], [], [], []
    t0 = 0.0
    status = "ok"
    for ip, phase in enumerate(STEP_PHASES):
        if phase.name == "double_stance":
            state = np.array(gait.touchdown_reset(state, sin_td, cos_td, cop_speed_touchdown))
            S = _touchdown_reset_jacobian(S)
        elif phase.name == "single_stance_2":
            state = np.array(gait.liftoff_reset(state))
            S = _liftoff_reset_jacobian(S)
        n = phase.n_states

        def rhs(t, z, phase=phase, n=n):
            ds, dS = variational_rhs(phase, z[:n], z[n:].reshape(n, N_Q), stiffness, mu,
                                     c.cop_moves)
            return np.concatenate([ds, dS.ravel()])

        names, events = zip(*_phase_events(phase, sin_td))
        wrapped = [_on_states(ev, n) for ev in events]
        z0 = np.concatenate([state, S.ravel()])
        status, t_end, z_end, t_rel, states, sol = integrate_phase(
            rhs, z0, wrapped, names, n, method="DOP853", rtol=rtol, atol=atol)
        phases.append(PhaseSimulation(phase, t0 + t_rel, states, _states_only(sol.sol, n), t0))
        t0 += t_end
        state = z_end[:n]
        if status != "ok":
            return StepSensitivity(StepSimulation(f"{phase.name}: {status}", phases, None),
                                   end_states, end_jacs, np.array(dur_jacs).reshape(-1, N_Q))
        S = z_end[n:].reshape(n, N_Q)
        f_end = np.asarray(stance_dynamics(phase, state, stiffness, mu, c.cop_moves), float)
        g_s = np.asarray(_event_gradient(ip)(state)).ravel()
        dt = -(g_s @ S) / (g_s @ f_end)
        S = S + np.outer(f_end, dt)
        end_states.append(state.copy())
        end_jacs.append(S.copy())
        dur_jacs.append(dt)
    err = np.array(gait.periodicity_error(state, c.apex_speed, c.apex_height, cop_speed_apex))
    return StepSensitivity(StepSimulation("ok", phases, err), end_states, end_jacs,
                           np.array(dur_jacs))


def _on_states(event, n):
    def wrapped(t, z):
        return event(t, z[:n])

    wrapped.terminal, wrapped.direction = event.terminal, event.direction
    return wrapped


def _states_only(dense, n):
    def sample(t):
        return dense(t)[:n]

    return sample
