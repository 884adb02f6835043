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

import numpy as np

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


SYMMETRY_CONDITIONS = ("yd", "x_centred", "fd")


def symmetric_point_conditions(state, cop_moves: bool):
    """Conditions for a double-stance state to be its own mirror image (mid double stance).

    The equations are reversible: ``t -> -t`` with the mirror ``x -> 2c - x`` about a
    point ``c`` and the legs swapped maps solutions to solutions (``xd`` and ``fd`` keep
    their sign, ``yd`` changes it). A double-stance state is fixed by that map when
    ``yd = 0``, the COM is midway between the COPs (``2 x - f_r - f_l = 0``, then
    ``c = x``) and, for SLIP_COP, both COPs move at one speed (``fd_r - fd_l = 0``).
    """
    x, yd, f_r, fd_r, f_l, fd_l = state[0], state[3], state[4], state[5], state[6], state[7]
    out = [yd, 2 * x - f_r - f_l]
    if cop_moves:
        out.append(fd_r - fd_l)
    return out


def mirror_states(states, centre: float) -> np.ndarray:
    """The mirror image about ``x = centre`` of phase states (rows), legs swapped.

    A single-stance state ``(x, xd, y, yd, f, fd)`` of one leg maps to the same layout of
    the other leg; a double-stance state ``(..., f_r, fd_r, f_l, fd_l)`` maps to one with
    the two legs' COP states exchanged. Time reversal is the caller's (reverse the rows).
    """
    s = np.atleast_2d(np.asarray(states, float))
    out = np.empty_like(s)
    out[:, 0] = 2 * centre - s[:, 0]
    out[:, 1] = s[:, 1]
    out[:, 2] = s[:, 2]
    out[:, 3] = -s[:, 3]
    cop = s[:, 4:].reshape(len(s), -1, 2)[:, ::-1]  # legs swapped
    out[:, 4::2] = 2 * centre - cop[:, :, 0]
    out[:, 5::2] = cop[:, :, 1]
    return out


__all__ = [
    "GaitConditions",
    "MODELS",
    "PERIODICITY_COMPONENTS",
    "STEP_PHASES",
    "apex_event",
    "apex_state",
    "liftoff_event",
    "mirror_states",
    "symmetric_point_conditions",
    "liftoff_reset",
    "periodicity_error",
    "touchdown_event",
    "touchdown_reset",
    "touchdown_trig",
]
