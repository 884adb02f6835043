"""The continuation parameters: config keys as ``lam``, and what they move.

A branch problem's parameter ``lam`` is one config key (config units). This module is the
one place where a key maps onto the conditions of a gait (the apex speed, height and
touchdown angles, the left stiffness scale, the apex COP speed) and onto their
lam-derivatives, by the chain rule through the Table 2 relations where the config uses
them (theta0(v), the COP bounds and an ``apex_speed_fraction`` apex COP speed), through
a speed line's height fraction, and through a fixed apex energy (``apex.energy``: the apex
speed ``sqrt(2 (E - y))`` follows the height and the energy, so ``apex.height`` and
``apex.energy`` move the speed and whatever Table 2 relation reads it).
:meth:`ParameterMap.values` gives both by the names of a transcription's parameter and
decision vectors, so that a branch problem fills its vectors by name, never by position.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..config import (
    TABLE2,
    Config,
    ConfigError,
    apex_energy,
    cop_bounds_at,
    speed_at_energy,
    touchdown_angle_at,
    with_legs,
)
from ..walking_domain import touchdown_angle_rad

#: the left leg's stiffness scale ``k_l / k_r``: the parameter of the asymmetry study
SCALE_PARAMETER = "legs.left.stiffness_scale"
#: the continuation parameters of a step branch (equal legs), config keys
CONTINUATION_PARAMETERS = ("apex.speed", "apex.height", "touchdown_angle_deg",
                           "cop.apex_speed", "apex.energy")
#: the continuation parameters of a stride branch (unequal legs, or equal legs with the
#: unequal-legs rows: the period-2 branches)
STRIDE_CONTINUATION_PARAMETERS = (SCALE_PARAMETER, "apex.speed", "apex.height")
# largest arclength step per parameter: lam in degrees moves ~57x faster than in radians
DS_MAX = {"apex.speed": 0.1, "apex.height": 0.1, "touchdown_angle_deg": 1.0,
          "cop.apex_speed": 0.1, SCALE_PARAMETER: 0.05, "apex.energy": 0.05}
LAM_TOL = 1e-9  # location tolerance of special points, in the parameter's units
#: the names of the right leg's touchdown angle in the step's and the stride's parameter
#: vectors (transcription.PARAMETERS, stride.STRIDE_PARAMETERS)


def dpoly(coeffs, x) -> float:
    """The derivative of the polynomial ``coeffs`` (numpy order) at ``x``."""
    return float(np.polyval(np.polyder(np.asarray(coeffs, float)), x))


def config_value(config: Config, parameter: str) -> float:
    """The value of a continuation parameter in a config (config units)."""
    return float({"apex.speed": lambda: config.apex.speed,
                  "apex.height": lambda: config.apex.height,
                  "apex.energy": lambda: apex_energy(config),
                  "touchdown_angle_deg": lambda: math.degrees(config.touchdown_angle_rad),
                  "cop.apex_speed": lambda: config.cop.apex_speed,
                  SCALE_PARAMETER: lambda: config.legs.left.stiffness_scale}[parameter]())


class ParameterMap:
    """A config with one key as the continuation parameter ``lam``.

    Parameters
    ----------
    config : Config
        The base config; every other condition stays at its value.
    parameter : str
        A config key of ``allowed``.
    height_fraction : float, optional
        ``apex.speed`` only: the apex height follows the speed at this fraction f of the
        interval (sin(theta0), 1), y = sin(theta0) + f (1 - sin(theta0)) with theta0 at
        lam (a speed line of the sweep); default: the config's height, fixed.
    allowed : tuple of str
        The keys this kind of branch offers.

    Notes
    -----
    With ``apex.energy`` set in the config (or as the parameter) the apex speed is
    ``sqrt(2 (E - y))`` at every lam: ``apex.height`` moves it, ``touchdown_angle_deg``
    does not, and ``apex.speed`` is refused (a speed at a fixed energy and height is not
    free).

    Raises
    ------
    ConfigError
        ``parameter`` not in ``allowed`` (the key ``--parameter``), or ``apex.speed`` at a
        fixed ``apex.energy``.
    """

    def __init__(self, config: Config, parameter: str, height_fraction: float | None = None,
                 allowed: tuple = CONTINUATION_PARAMETERS):
        if parameter not in allowed:
            what = (f"unknown key {parameter!r}" if allowed is CONTINUATION_PARAMETERS else
                    f"{parameter!r} for a stride (unequal legs)")
            raise ConfigError(config.source, "--parameter", what, " | ".join(allowed))
        if height_fraction is not None and parameter != "apex.speed":
            raise ValueError("height_fraction needs the parameter apex.speed")
        if parameter == "apex.speed" and config.apex.energy is not None:
            raise ConfigError(config.source, "--parameter", "apex.speed with apex.energy "
                              f"{config.apex.energy!r} set (the energy fixes the speed at "
                              "each height)", "apex.energy, apex.height, touchdown_angle_deg")
        # the energy that sets the apex speed (None: the speed is the config's or lam)
        self.energy = (config.apex.energy if parameter != "apex.energy"
                       else apex_energy(config))
        self.config, self.parameter, self.allowed = config, parameter, allowed
        self.height_fraction = height_fraction
        self._values = None  # (lam, values(lam)): a corrector step asks twice per lam

    def value(self, config: Config | None = None) -> float:
        """The parameter's value in a config (default: the base config)."""
        return config_value(config or self.config, self.parameter)

    def config_at(self, lam: float) -> Config:
        """The base config with the parameter at ``lam``.

        Not validated for the apex and COP keys: a corrected point may lie just outside
        the config's rules (an apex COP speed below the Table 2 bound, say) on the step
        that crosses a bound; the admissibility margins, not the config, end the branch
        there. The stiffness scale is validated (the asymmetry study always was).
        """
        cfg, lam = self.config, float(lam)
        if self.parameter == "apex.speed":
            return replace(cfg, apex=replace(cfg.apex, speed=lam, height=self._height(lam)))
        if self.parameter in ("apex.height", "apex.energy"):
            energy = lam if self.parameter == "apex.energy" else cfg.apex.energy
            return replace(cfg, apex=replace(cfg.apex, height=self._height(lam),
                                             speed=self._speed(lam), energy=energy))
        if self.parameter == "touchdown_angle_deg":
            return replace(cfg, touchdown_angle_deg=lam)
        if self.parameter == SCALE_PARAMETER:
            return with_legs(cfg, stiffness_scale=lam)
        return replace(cfg, cop=replace(cfg.cop, apex_speed=lam))

    def _energy(self, lam):
        return float(lam) if self.parameter == "apex.energy" else self.energy

    def _speed(self, lam):
        if self.parameter == "apex.speed":
            return lam
        if self.energy is None:
            return self.config.apex.speed
        return speed_at_energy(self._energy(lam), self._height(lam))

    def _d_speed(self, lam) -> float:
        """d speed / d lam: 1 for the speed itself; at a fixed energy, from
        speed^2 / 2 = E - y, -1/speed in the height and 1/speed in the energy."""
        if self.parameter == "apex.speed":
            return 1.0
        if self.energy is None:
            return 0.0
        sign = {"apex.height": -1.0, "apex.energy": 1.0}.get(self.parameter, 0.0)
        speed = self._speed(lam)
        return sign / speed if speed > 0 else math.nan

    def _height(self, lam) -> float:
        if self.parameter == "apex.height":
            return float(lam)
        if self.height_fraction is None:
            return self.config.apex.height
        s = math.sin(touchdown_angle_at(self.config, self._speed(lam)))
        return s + self.height_fraction * (1.0 - s)

    def conditions(self, lam: float) -> tuple[tuple, tuple]:
        """The apex speed, apex height and (right) touchdown angle at lam, and their
        lam-derivatives: ``((speed, height, theta), (d_speed, d_height, d_theta))``."""
        cfg, key = self.config, self.parameter
        speed, d_speed = self._speed(lam), self._d_speed(lam)
        height = self._height(lam)
        if key == "touchdown_angle_deg":
            theta, d_theta = math.radians(lam), math.pi / 180
        else:
            theta = touchdown_angle_at(cfg, speed)
            d_theta = (dpoly(cfg.walking_domain.touchdown_angle_coeffs, speed) * d_speed
                       if cfg.touchdown_angle_deg == TABLE2 else 0.0)
        d_height = float(key == "apex.height")
        if self.height_fraction is not None:  # y = s + f (1 - s), s = sin(theta0(lam))
            d_height = (1.0 - self.height_fraction) * math.cos(theta) * d_theta
        return (speed, height, theta), (d_speed, d_height, d_theta)

    def left_angle(self, lam, theta_r, d_theta_r) -> tuple[float, float]:
        """The left touchdown angle and its lam-derivative: the right one when
        ``legs.left.touchdown_angle_deg`` is null, the Table 2 relation when it is
        ``table2``, else fixed."""
        cfg = self.config
        left = cfg.legs.left.touchdown_angle_deg
        if left is None:
            return theta_r, d_theta_r
        if left == TABLE2:
            speed = self._speed(lam)
            coeffs = cfg.walking_domain.touchdown_angle_coeffs
            d = dpoly(coeffs, speed) * self._d_speed(lam)
            return touchdown_angle_rad(speed, coeffs), d
        return math.radians(left), 0.0

    def cop_bounds(self, lam: float) -> tuple[float, float, float, float]:
        """Table 2 (or configured) COP bounds at lam and their lam derivatives."""
        cfg, speed = self.config, self._speed(lam)
        lo, hi = cop_bounds_at(cfg, speed)
        d_speed = self._d_speed(lam)
        dlo = dpoly(cfg.walking_domain.cop_speed_lower_coeffs, speed) * d_speed \
            if cfg.cop.lower_bound == TABLE2 else 0.0
        dhi = dpoly(cfg.walking_domain.cop_speed_upper_coeffs, speed) * d_speed \
            if cfg.cop.upper_bound == TABLE2 else 0.0
        return lo, hi, dlo, dhi

    def cop_speed_apex(self, lam: float) -> tuple[float, float]:
        """The apex COP speed at lam and its lam-derivative (0, 0 for SLIP): lam itself,
        the configured fixed value, or a fraction of the COP bounds at lam."""
        cfg = self.config
        if cfg.model == "slip":
            return 0.0, 0.0
        if self.parameter == "cop.apex_speed":
            return float(lam), 1.0
        if cfg.cop.selection == "fixed_apex_speed":
            return float(cfg.cop.apex_speed), 0.0
        lo, hi, dlo, dhi = self.cop_bounds(lam)
        f = cfg.cop.apex_speed_fraction
        return lo + f * (hi - lo), dlo + f * (dhi - dlo)

    def values(self, lam: float) -> dict:
        """``{name: (value, d value / d lam)}`` of what lam moves, by the names of the
        parameter and decision vectors (``transcription.PARAMETERS``,
        the layouts' fixed scalars). The stiffness scale
        moves only itself; a key moves the apex conditions, both touchdown angles and
        the apex COP speed (``cop_speed_touchdown``, fixed for SLIP, is 0). The last
        lam's values are kept (read them, do not change them)."""
        lam = float(lam)
        if self._values is None or self._values[0] != lam:
            self._values = (lam, self._values_at(lam))
        return self._values[1]

    def _values_at(self, lam: float) -> dict:
        out = {"cop_speed_apex": self.cop_speed_apex(lam)}
        if self.config.model == "slip":  # the COP speeds of SLIP: fixed at 0
            out.update({name: (0.0, 0.0) for name in (
                "cop_speed_touchdown", "cop_speed_touchdown_left", "cop_speed_touchdown_right")})
        if self.parameter == SCALE_PARAMETER:
            out["stiffness_scale"] = (float(lam), 1.0)
            return out
        (speed, height, theta), (d_speed, d_height, d_theta) = self.conditions(lam)
        out.update({"apex_speed": (speed, d_speed), "apex_height": (height, d_height),
                    "touchdown_angle_rad": (theta, d_theta),
                    "touchdown_angle_left_rad": self.left_angle(lam, theta, d_theta)})
        return out


__all__ = ["CONTINUATION_PARAMETERS", "DS_MAX", "LAM_TOL", "ParameterMap", "SCALE_PARAMETER",
           "STRIDE_CONTINUATION_PARAMETERS", "config_value", "dpoly"]
