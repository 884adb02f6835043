"""The apex-to-apex walking step: conditions, phase resets, events, periodicity.

One step (paper Fig. 2, Algorithm 1), non-dimensional:

1. ``single_stance_1`` on the right leg from the apex (``x = f_r = 0``, ``yd = 0``,
   ``y = apex_height``, ``xd = apex_speed``, ``fd_r = cop_speed_apex``) until the left
   leg touches down at ``y = sin(theta0)``;
2. ``double_stance``: the left COP is placed at ``f_l = x + cos(theta0)`` with speed
   ``fd_l = cop_speed_touchdown``; until the right leg lifts off (``L_r = 1``);
3. ``single_stance_2`` on the left leg until the next apex (``yd = 0``).

The functions are generic over numeric and CasADi arguments, so the collocation NLP
and the event-driven simulator share them. Angles enter through ``sin(theta0)`` and
``cos(theta0)`` so that the caller chooses numeric or symbolic trigonometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .model import STEP_PHASES, leg_length

MODELS = ("slip", "slip_cop")

PERIODICITY_COMPONENTS = ("xd", "x_minus_f", "y", "yd", "fd")


@dataclass(frozen=True)
class GaitConditions:
    """What is held fixed while a periodic gait is sought.

    Parameters
    ----------
    model : {"slip", "slip_cop"}
    mu : float or None
        COP mode of SLIP_COP (0 or 1); None for SLIP.
    apex_speed : float
        Forward COM speed at apex, in units of sqrt(g L0).
    apex_height : float
        COM height at apex, in units of L0; must lie in (sin(theta0), 1).
    touchdown_angle_rad : float
        Leg angle theta0 to the ground at touchdown, radians.
    """

    model: str
    mu: float | None
    apex_speed: float
    apex_height: float
    touchdown_angle_rad: float

    @property
    def cop_moves(self) -> bool:
        return self.model == "slip_cop"

    @property
    def mu_value(self) -> float:
        return float(self.mu) if self.cop_moves else 0.0


def apex_state(apex_speed, apex_height, cop_speed_apex):
    """Initial state of ``single_stance_1``: COM above the right COP at the origin."""
    return [0.0 * apex_speed, apex_speed, apex_height, 0.0 * apex_speed, 0.0 * apex_speed,
            cop_speed_apex]


def touchdown_reset(state, sin_td, cos_td, cop_speed_touchdown):
    """Start of ``double_stance`` from the end of ``single_stance_1``.

    The left COP is placed ``cos(theta0)`` ahead of the COM (the leg is at rest
    length when ``y = sin(theta0)``).
    """
    del sin_td  # touchdown height is an event condition, not part of the reset
    x = state[0]
    return list(state[:6]) + [x + cos_td, cop_speed_touchdown]


def liftoff_reset(state):
    """Start of ``single_stance_2``: the right leg leaves, its COP states are dropped."""
    return list(state[:4]) + [state[6], state[7]]


def touchdown_event(state, sin_td):
    """Zero when the swing (left) leg reaches the ground: ``y - sin(theta0)``."""
    return state[2] - sin_td


def liftoff_event(state):
    """Zero when the right leg is back at rest length: ``L_r - 1`` (its force is 0)."""
    return leg_length(state[0], state[2], state[4]) - 1


def apex_event(state):
    """Zero at apex: ``yd``."""
    return state[3]


def periodicity_error(final_state, apex_speed, apex_height, cop_speed_apex):
    """The paper's apex-to-apex error (Algorithm 1), five components.

    ``[xd - xd_0, x - f_l, y - y_0, yd - yd_0, fd_l(end) - fd_r(start)]`` where the
    final state is the end of ``single_stance_2`` and ``yd_0 = 0``.
    """
    x, xd, y, yd, f_l, fd_l = final_state[:6]
    return [xd - apex_speed, x - f_l, y - apex_height, yd, fd_l - cop_speed_apex]


def touchdown_trig(theta0_rad: float):
    return math.sin(theta0_rad), math.cos(theta0_rad)


__all__ = [
    "GaitConditions",
    "MODELS",
    "PERIODICITY_COMPONENTS",
    "STEP_PHASES",
    "apex_event",
    "apex_state",
    "liftoff_event",
    "liftoff_reset",
    "periodicity_error",
    "touchdown_event",
    "touchdown_reset",
    "touchdown_trig",
]
