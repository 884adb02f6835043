"""An independent re-implementation of one SLIP / SLIP_COP step, for the tests.

Written from the paper's equations (3)-(6) without importing slipcop_ocp, and
integrated with a different method (scipy's implicit Radau, tight tolerances) so
that agreement with the package is evidence, not an echo of the same code.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp


def _rhs(t, s, k, mu, legs):
    x, xd, y, yd = s[:4]
    ax, ay = 0.0, -1.0
    out = [xd, 0.0, yd, 0.0]
    for i in range(legs):
        f, fd = s[4 + 2 * i], s[5 + 2 * i]
        L = math.hypot(x - f, y)
        F = k * (1.0 - L)
        ax += F * (x - f) / L
        ay += F * y / L
        out += [fd, mu * F * (x - f) / L]
    out[1], out[3] = ax, ay
    return out


def step(apex_speed, apex_height, theta0_deg, k, mu=0.0, fd_apex=0.0, fd_touchdown=0.0,
         rtol=1e-11, atol=1e-13):
    """Simulate apex -> touchdown -> lift-off -> apex.

    Returns (apex error [xd, x - f_l, y, yd, fd], phase durations, final state).
    ``mu`` and the COP speeds are 0 for SLIP.
    """
    th = math.radians(theta0_deg)

    def touchdown(t, s, *_):
        return s[2] - math.sin(th)

    def liftoff(t, s, *_):
        return math.hypot(s[0] - s[4], s[2]) - 1.0

    def apex(t, s, *_):
        return s[3]

    for ev, d in ((touchdown, -1), (liftoff, 1), (apex, -1)):
        ev.terminal, ev.direction = True, d
    durations = []
    s = [0.0, apex_speed, apex_height, 0.0, 0.0, fd_apex]
    r = solve_ivp(_rhs, (0, 10), s, method="Radau", rtol=rtol, atol=atol, events=touchdown,
                  args=(k, mu, 1))
    durations.append(r.t_events[0][0])
    s = list(r.y_events[0][0]) + [r.y_events[0][0][0] + math.cos(th), fd_touchdown]
    r = solve_ivp(_rhs, (0, 10), s, method="Radau", rtol=rtol, atol=atol, events=liftoff,
                  args=(k, mu, 2))
    durations.append(r.t_events[0][0])
    e = r.y_events[0][0]
    s = list(e[:4]) + [e[6], e[7]]
    r = solve_ivp(_rhs, (0, 10), s, method="Radau", rtol=rtol, atol=atol, events=apex,
                  args=(k, mu, 1))
    durations.append(r.t_events[0][0])
    x, xd, y, yd, f, fd = r.y_events[0][0]
    error = np.array([xd - apex_speed, x - f, y - apex_height, yd, fd - fd_apex])
    return error, np.array(durations), r.y_events[0][0]


def resimulate(gait, **tolerances):
    """Re-simulate a ``GaitResult`` from its apex: ``(apex error, phase durations)``."""
    error, durations, _ = step(gait.apex_speed, gait.apex_height,
                               math.degrees(gait.touchdown_angle_rad), gait.stiffness,
                               mu=gait.mu or 0.0, fd_apex=gait.cop_speed_apex,
                               fd_touchdown=gait.cop_speed_touchdown, **tolerances)
    return error, durations

