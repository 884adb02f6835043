"""The gait problem both methods take: model, conditions, unknowns, COP bounds, selection.

A config describes one periodic walking gait to find. What a solver needs of it, whatever
its numerical method (collocation or shooting), is here and only here:

- :class:`GaitStructure`: what fixes the shape of the problem (model, mu, how one gait
  of a family is selected); anything else is a parameter or a bound;
- :func:`conditions_of`: what is held fixed (apex speed and height, theta0);
- :func:`cop_apex_bounds`: the bounds of the apex COP speed that implement
  ``cop.selection`` (equal ends: the apex COP speed is fixed);
- :func:`unknown_names`: the gait's unknown parameters, ``k`` and the COP speeds the
  selection leaves free.

How one gait is selected (``cop.selection``, SLIP_COP only):

- ``fixed_apex_speed``: the apex COP speed is fixed to ``cop.apex_speed``;
- ``apex_speed_fraction`` (default): fixed to ``fd_LB + fraction (fd_UB - fd_LB)``;
- ``target_mean_speed``: free in the bounds; minimise (mean COP speed over a
  stance - ``cop.target_mean_speed``)^2;
- ``target_cop_distance``: free in the bounds; minimise (COP travel over a stance, D_COP -
  ``cop.target_cop_distance_m / L0``)^2;
- ``min_stiffness``: free in the bounds; minimise the stiffness.

With the apex COP speed fixed the problem is square (as many equations as unknowns, see
``docs/formulation.md``); with it free, an objective picks one member of a one-parameter
family. All quantities are non-dimensional (lengths / L0, time / sqrt(L0/g)).
"""

from __future__ import annotations

from dataclasses import dataclass

from . import cycle as cyc
from .config import Config
from .gait import GaitConditions

OBJECTIVES = ("none", "target_mean_speed", "target_cop_distance", "min_stiffness")
# the apex COP speed tried first when the selection leaves it free: near the lower bound,
# where the walking gaits of both COP modes exist over the widest speed range
FREE_APEX_COP_GUESS_FRACTION = 0.125


@dataclass(frozen=True)
class GaitStructure:
    """What fixes a gait problem's shape, whatever the method.

    Attributes
    ----------
    model : {"slip", "slip_cop"}
    mu : int or None
    objective : str
        One of :data:`OBJECTIVES`: ``"none"`` when the selection fixes the apex COP speed
        (a square system), else the objective that selects one gait of the family.
    """

    model: str
    mu: int | None
    objective: str

    @property
    def cop_moves(self) -> bool:
        return self.model == "slip_cop"

    @property
    def square(self) -> bool:
        """True when the equations determine the gait (no objective)."""
        return self.objective == "none"


def structure_of(config: Config) -> GaitStructure:
    sel = config.cop.selection
    objective = "none"
    if config.model == "slip_cop" and sel in OBJECTIVES[1:]:
        objective = sel
    return GaitStructure(config.model, config.mu, objective)


def config_cycle(config: Config) -> cyc.Cycle:
    """The cycle a config's gait is sought on: a stride for unequal legs, else
    ``gait.cycle`` (the symmetric half step, or the full step with the apex offset free)."""
    if config.stride:
        return cyc.steps(2)
    if config.gait.cycle == "step":
        return cyc.steps(1)
    return cyc.half_step()


def check_square(config: Config) -> None:
    """A periodic cycle needs a fixed apex COP speed (SLIP, or a fixing selection)."""
    if not structure_of(config).square:
        raise ValueError(f"cop.selection {config.cop.selection!r} leaves the apex COP speed "
                         "free; a periodic cycle (the full step, the stride) needs it fixed: "
                         "use fixed_apex_speed or apex_speed_fraction")


def leg_conditions(config: Config, blend: float = 1.0) -> tuple:
    """``(apex speed, apex height, theta_r, theta_l, stiffness scale)``: the left leg's
    touchdown angle and stiffness scale moved by ``blend`` in [0, 1] from the right leg's
    values (0) to the configured ones (1), the homotopy of a stride's cold start."""
    th_r, th_l = config.touchdown_angle_rad, config.left_touchdown_angle_rad
    scale = config.legs.left.stiffness_scale
    return (config.apex.speed, config.apex.height, th_r, th_r + blend * (th_l - th_r),
            1.0 + blend * (scale - 1.0))


def conditions_of(config_or_result) -> GaitConditions:
    """The held-fixed conditions of a config or of a :class:`~slipcop_ocp.result.GaitResult`."""
    c = config_or_result
    if isinstance(c, Config):
        return GaitConditions(c.model, c.mu, c.apex.speed, c.apex.height,
                              c.touchdown_angle_rad)
    return GaitConditions(c.model, c.mu, c.apex_speed, c.apex_height, c.touchdown_angle_rad)


def cop_apex_bounds(config: Config) -> tuple:
    """Bounds of the apex COP speed that implement ``cop.selection`` (equal = fixed)."""
    if config.model == "slip":
        return (0.0, 0.0)
    lo, hi = config.cop_bounds
    sel = config.cop.selection
    if sel == "fixed_apex_speed":
        return (config.cop.apex_speed, config.cop.apex_speed)
    if sel == "apex_speed_fraction":
        v = lo + config.cop.apex_speed_fraction * (hi - lo)
        return (v, v)
    return (lo, hi)


def cop_touchdown_bounds(config: Config) -> tuple:
    return (0.0, 0.0) if config.model == "slip" else tuple(config.cop_bounds)


def apex_cop_speed_guess(config: Config) -> float:
    """The apex COP speed a cold start begins with (the fixed value when it is fixed)."""
    lo, hi = cop_apex_bounds(config)
    if lo == hi:
        return lo
    if config.cop.apex_speed_guess is not None:
        return config.cop.apex_speed_guess
    return lo + FREE_APEX_COP_GUESS_FRACTION * (hi - lo)


def unknown_names(config: Config) -> tuple:
    """The gait's unknown parameters, in vector order (the one place they are named)."""
    if config.model == "slip":
        return ("stiffness",)
    lo, hi = cop_apex_bounds(config)
    if lo == hi:
        return ("stiffness", "cop_speed_touchdown")
    return ("stiffness", "cop_speed_apex", "cop_speed_touchdown")


__all__ = ["GaitStructure", "OBJECTIVES", "apex_cop_speed_guess", "check_square",
           "conditions_of", "config_cycle", "leg_conditions",
           "cop_apex_bounds", "cop_touchdown_bounds", "structure_of", "unknown_names"]
