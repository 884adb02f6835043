"""An asymmetric period-1 SLIP gait found independently of the package (scipy only).

At apex speed 0.366, apex height 0.986 and theta0 = 76.33 deg, SLIP has, besides its
symmetric gaits (apex above the stance foot), a period-1 gait whose apex is behind the
stance foot: started from the apex offset ``a = x - f = -0.04`` and ``k = 40``, Newton
(forward-difference Jacobian) on ``x - f_l = a, y = y0`` at the next apex, in
``(k, a)``, finds ``k = 41.557``, ``a = -0.0372`` (from ``k = 28.67`` it finds the
symmetric gait, ``a = 0`` to 1e-11). The step is integrated here with scipy's DOP853
and its own event location (``solve_ivp`` events), from the paper's equations written
out again below; no module of the package is used. SLIP conserves energy, so ``xd``
returns to ``xd0`` at the next apex without being imposed (checked in the tests).

:func:`gait_result_of` wraps the gait as the package's one-step result (its builder and
trajectory class only), as a shooting method would hand it to the judge;
:func:`periodic_gait` finds the period-1 gait at other conditions (``fsolve`` on the same
step).
"""

import functools
import math

import numpy as np
from conftest import TABLE1
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from slipcop_ocp import load_config
from slipcop_ocp.cycle import steps
from slipcop_ocp.judge import gait_result
from slipcop_ocp.result import PhaseTrajectory

APEX_SPEED, APEX_HEIGHT, THETA0_DEG = 0.366, 0.986, 76.33
START = (40.0, -0.04)  # (k, a) Newton starts from
RTOL, ATOL = 1e-12, 1e-13
NODES = 9  # trajectory points per phase handed to the verification
FD = 1e-7  # forward-difference step of the Newton Jacobian (noise ~RTOL / FD ~ 1e-5)


def _rhs(t, z, k, feet):
    x, xd, y, yd = z
    ax, ay = 0.0, -1.0
    for f in feet:
        L = math.hypot(x - f, y)
        force = k * (1 - L)
        ax += force * (x - f) / L
        ay += force * y / L
    return [xd, ax, yd, ay]


def _terminal(fun, direction):
    fun.terminal, fun.direction = True, direction
    return fun


def step(k, a, xd0=APEX_SPEED, y0=APEX_HEIGHT, theta0_deg=THETA0_DEG):
    """``(end state, f_l, durations, [(t, states (n, 4), feet)] per phase)`` of the SLIP
    step from the apex ``(x, xd, y, yd) = (a, xd0, y0, 0)`` over the stance foot at 0,
    the left leg touching down at ``theta0_deg``."""
    s, c = math.sin(math.radians(theta0_deg)), math.cos(math.radians(theta0_deg))
    z, t0, feet = [a, xd0, y0, 0.0], 0.0, [0.0]
    ends = [_terminal(lambda t, z, *p: z[2] - s, -1),  # left touchdown y = sin theta0
            _terminal(lambda t, z, *p: math.hypot(z[0], z[2]) - 1, 1),  # right lift-off
            _terminal(lambda t, z, *p: z[3], -1)]  # apex
    durations, phases = [], []
    for i, end in enumerate(ends):
        sol = solve_ivp(_rhs, (0.0, 5.0), z, method="DOP853", rtol=RTOL, atol=ATOL,
                        events=end, args=(k, feet), dense_output=True)
        T = float(sol.t_events[0][0])
        t = np.linspace(0.0, T, NODES)
        phases.append((t0 + t, sol.sol(t).T, list(feet)))
        durations.append(T)
        t0 += T
        z = sol.y_events[0][0]
        if i < 2:  # the left foot placed at touchdown; the right one leaves at lift-off
            feet = [0.0, z[0] + c] if i == 0 else feet[1:]
    return z, feet[0], durations, phases


@functools.cache
def asymmetric_gait():
    """``(k, a)`` of the asymmetric gait (module docstring)."""
    def residual(p):
        z, f_l, _, _ = step(*p)
        return np.array([z[0] - f_l - p[1], z[2] - APEX_HEIGHT])

    p = np.array(START)
    for _ in range(12):
        r = residual(p)
        if np.max(np.abs(r)) < 1e-13:
            break
        J = np.column_stack([(residual(p + FD * e) - r) / FD for e in np.eye(2)])
        p = p - np.linalg.solve(J, r)
    assert np.max(np.abs(residual(p))) < 1e-12
    return float(p[0]), float(p[1])


def periodicity(k, a, xd0, y0, theta0_deg) -> np.ndarray:
    """``(x - f_l - a, y - y0, xd - xd0)`` at the apex after the step from ``(k, a)``."""
    z, f_l, _, _ = step(k, a, xd0, y0, theta0_deg)
    return np.array([z[0] - f_l - a, z[2] - y0, z[1] - xd0])


def periodic_gait(k0, a0, xd0, y0, theta0_deg) -> tuple:
    """``(k, a)`` of the period-1 gait at ``(xd0, y0, theta0_deg)`` that ``fsolve`` finds
    from ``(k0, a0)``, closing ``x - f_l = a`` and ``y = y0`` (``xd`` follows by energy;
    :func:`periodicity` checks it). Converged is the residual at the integration's noise
    (1e-12, as :func:`asymmetric_gait`): ``fsolve`` may report no progress (``ier = 5``)
    when it sits on the solution, its step below rounding but above ``xtol`` relative
    (measured: residual 2e-16 with ``ier = 5`` at a period doubling of height 0.9865)."""
    sol, info, ier, msg = fsolve(lambda v: periodicity(v[0], v[1], xd0, y0, theta0_deg)[:2],
                                 [k0, a0], xtol=1e-13, full_output=True)
    assert ier == 1 or np.max(np.abs(info["fvec"])) < 1e-12, msg
    return float(sol[0]), float(sol[1])


def gait_result_of(k=None, a=None):
    """``(config, one-step result)`` of the scipy step at ``(k, a)`` (default: the
    asymmetric gait), with scipy's trajectory at :data:`NODES` points per phase and its
    own apex error; not judged."""
    cfg = load_config(TABLE1["slip"], [f"apex.speed={APEX_SPEED}",
                                       f"apex.height={APEX_HEIGHT}",
                                       f"touchdown_angle_deg={THETA0_DEG}"])
    if k is None:
        k, a = asymmetric_gait()
    z, f_l, durations, phases = step(k, a)
    trajectory = []
    for segment, (t, states, feet) in zip(steps(1).segments, phases):
        cop = [np.column_stack([np.full(len(t), f), np.zeros(len(t))]) for f in feet]
        trajectory.append(PhaseTrajectory(segment.name, t, np.hstack([states] + cop)))
    error = [z[1] - APEX_SPEED, z[0] - f_l - a, z[2] - APEX_HEIGHT, z[3], 0.0]
    return cfg, gait_result(cfg, "shooting", stiffness=k, cop_speed_apex=0.0,
                            cop_speed_touchdown=0.0, phase_durations=durations,
                            periodicity_error=error, trajectory=trajectory,
                            solver_status="Converged", iterations=0, solve_time_s=0.0,
                            period="step", apex_offset=a)


def apex_map_multipliers(k: float, speed: float, height: float = APEX_HEIGHT, h: float = 1e-5):
    """Eigenvalues of the central-difference Jacobian (step ``h``: truncation ~h^2,
    integration noise ~RTOL / h) of the apex map ``(a, xd, y) -> (x - f_l, xd, y)`` of
    the SLIP step from the apex over the stance foot at ``(k, speed, height)``."""
    def next_apex(z):
        end, f_l, _, _ = step(k, z[0], z[1], z[2])
        return np.array([end[0] - f_l, end[1], end[2]])

    z0 = np.array([0.0, speed, height])
    M = np.column_stack([(next_apex(z0 + h * e) - next_apex(z0 - h * e)) / (2 * h)
                         for e in np.eye(3)])
    return np.linalg.eigvals(M)
