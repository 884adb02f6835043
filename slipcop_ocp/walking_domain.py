"""The paper's walking-domain relations (Table 2), as functions of the apex speed.

All quantities are non-dimensional: the apex speed ``xd`` in units of sqrt(g L0),
the touchdown angle in radians, COP speeds in units of sqrt(g L0).

- touchdown angle ``theta0 = 0.36 xd^3 + 0.25 xd^2 - 0.84 xd + 1.57``
- COP speed lower bound ``fd_LB = 0.21 xd - 0.002``
- COP speed upper bound ``fd_UB = 0.74 xd + 0.22``

The coefficients are defaults; a config may replace each relation
(``walking_domain.*``) or give a fixed value instead (``touchdown_angle_deg``,
``cop.lower_bound``, ``cop.upper_bound``).
"""

from __future__ import annotations

import numpy as np

TOUCHDOWN_ANGLE_COEFFS = (0.36, 0.25, -0.84, 1.57)  # highest power first
COP_SPEED_LOWER_COEFFS = (0.21, -0.002)
COP_SPEED_UPPER_COEFFS = (0.74, 0.22)

#: Walking-speed classes of the paper (footnote 2), m/s, lower edge inclusive.
SPEED_CLASSES_MPS = (
    ("very slow", 0.70, 1.12),
    ("slow", 1.12, 1.31),
    ("normal", 1.31, 1.58),
    ("fast", 1.58, 1.76),
    ("very fast", 1.76, 2.19),
)


def touchdown_angle_rad(apex_speed, coeffs=TOUCHDOWN_ANGLE_COEFFS):
    """Table 2 touchdown angle theta0 (radians) at a non-dimensional apex speed."""
    return float(np.polyval(coeffs, apex_speed))


def cop_speed_bounds(apex_speed, lower_coeffs=COP_SPEED_LOWER_COEFFS,
                     upper_coeffs=COP_SPEED_UPPER_COEFFS):
    """Table 2 bounds ``(fd_LB, fd_UB)`` on the COP speed at a non-dimensional apex speed."""
    return float(np.polyval(lower_coeffs, apex_speed)), float(np.polyval(upper_coeffs, apex_speed))


def speed_class(walking_speed_mps: float) -> str | None:
    """The paper's speed class of a walking speed in m/s, or None outside 0.7-2.19 m/s."""
    for name, lo, hi in SPEED_CLASSES_MPS:
        if lo <= walking_speed_mps < hi or (name == "very fast" and walking_speed_mps == hi):
            return name
    return None
