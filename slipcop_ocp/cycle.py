"""The gait cycle: a sequence of segments with their terminal events and resets, and a closure.

Every gait of the package is one :class:`Cycle` (the model of COCO's hybrid periodic
orbits): a list of :class:`Segment` s, each a contact phase (which legs are on the ground)
that ends at its terminal :class:`Event`; the next segment starts from the end state by
the reset of that event; the :attr:`Cycle.closure` says what closes the cycle. One
collocation transcription (:mod:`slipcop_ocp.transcription`), one shooting baseline
(:mod:`slipcop_ocp.shooting`) and one independent verification (:mod:`slipcop_ocp.verify`)
take any cycle. The cycles the package uses are data built here, not classes:

- :func:`half_step`: the symmetric half step (apex -> left touchdown -> the symmetric point
  of double stance), closed by the reversibility conditions; the gait system of a
  symmetric step (``docs/formulation.md``);
- :func:`steps` ``(1)``: the full step from an apex to the next, on equal legs, closed by
  periodicity with the legs relabelled (the left leg of the end is the right leg of the
  start); with the apex offset ``a = x - f`` free it finds the asymmetric period-1 gaits;
  ``closure="open"`` makes it the step map (the apex state is an input);
- :func:`steps` ``(2)``: the stride (two steps, per-leg parameters: unequal legs, and the
  period-2 gaits of equal legs);
- :func:`steps` ``(n)``: n steps (period n), the same machinery.

Events and resets (non-dimensional: lengths / L0, time / sqrt(L0/g)):

========================  =====================================  =============================
event                     zero of                                reset into the next segment
========================  =====================================  =============================
``touchdown`` of leg B    ``y - sin(theta_B)`` (downward)        B's COP placed at
                                                                 ``x + cos(theta_B)`` with
                                                                 speed ``b_B``, B leading
``liftoff`` of leg A      ``L_A - 1`` (the trailing leg)         A's COP states dropped
``apex``                  ``yd`` (downward)                      (end of the cycle)
``symmetric_point``       ``yd``, ``2x - f_r - f_l``,            (end of the half step)
                          [``fd_r - fd_l``]
========================  =====================================  =============================

A flight segment (running) would be a segment with no leg in stance ending at a
touchdown; it is not built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import gait
from .gait import GaitConditions
from .model import LEGS, STEP_PHASES, Phase

EVENTS = ("touchdown", "liftoff", "apex", "symmetric_point")
CLOSURES = ("symmetric_point", "periodic", "open")
OTHER_LEG = {"r": "l", "l": "r"}
# components of the periodicity error of a cycle closed at an apex, in order
PERIODICITY_COMPONENTS = gait.PERIODICITY_COMPONENTS
# the closure rows imposed per model (the others follow; docs/formulation.md)
IMPOSED = {"slip": ("x_minus_f", "y"), "slip_cop": ("x_minus_f", "xd", "y", "fd")}
EQUAL_COP_ROW = "equal_touchdown_cop_speeds"


@dataclass(frozen=True)
class Event:
    """The event that ends a segment: ``kind`` (one of :data:`EVENTS`) of ``leg``."""

    kind: str
    leg: str | None = None


@dataclass(frozen=True)
class Segment:
    """One contact phase of a cycle.

    Attributes
    ----------
    name : str
        The phase's name in results and trajectory files.
    stance : tuple of str
        Legs on the ground in state order (in double stance the trailing leg first).
    end : Event
        The terminal event.
    guard : bool
        No touchdown of the swing leg before the end (``y >= sin theta``, a path
        inequality of the collocation): the segment from the starting apex only; later
        single stances may rise through the touchdown height after a lift-off below it.
    through_apex : bool
        The segment passes an apex with no event there (single stance between two steps):
        its ``yd`` may rise only after it has fallen through 0.
    """

    name: str
    stance: tuple
    end: Event
    guard: bool = False
    through_apex: bool = False

    @property
    def phase(self) -> Phase:
        return Phase(self.name, self.stance)


@dataclass(frozen=True)
class Cycle:
    """A gait cycle: segments, closure and the number of steps it spans.

    Attributes
    ----------
    name : str
        ``"half_step"``, ``"step"``, ``"stride"`` or ``"<n>_steps"``.
    segments : tuple of Segment
    closure : str
        ``"symmetric_point"``: the half step's reversibility conditions; ``"periodic"``:
        the section state at the end equals the start (legs relabelled when the cycle has
        an odd number of steps); ``"open"``: nothing imposed (a return map).
    n_steps : int
        Steps of the cycle (the half step stands for one).
    """

    name: str
    segments: tuple
    closure: str
    n_steps: int

    @property
    def phases(self) -> tuple:
        return tuple(s.phase for s in self.segments)

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    @property
    def relabelled(self) -> bool:
        """Whether the stance leg at the end is the other leg (an odd number of steps)."""
        return self.n_steps % 2 == 1

    @property
    def touchdown_legs(self) -> tuple:
        """The legs that touch down in the cycle, each once, in order of first touchdown."""
        out = []
        for s in self.segments:
            if s.end.kind == "touchdown" and s.end.leg not in out:
                out.append(s.end.leg)
        return tuple(out)

    @property
    def per_leg(self) -> bool:
        """Whether both legs touch down (each has its own touchdown COP speed)."""
        return len(self.touchdown_legs) == 2

    @property
    def period(self) -> str:
        """What a result of this cycle is periodic over (``GaitResult.period``)."""
        return period_name(self.n_steps)


def period_name(n_steps: int) -> str:
    """``"step"``, ``"stride"`` or ``"<n>_steps"``: what a gait is periodic over."""
    return {1: "step", 2: "stride"}.get(n_steps, f"{n_steps}_steps")


def steps_of_period(period: str) -> int:
    """The inverse of :func:`period_name`."""
    if period == "step":
        return 1
    if period == "stride":
        return 2
    head, _, tail = str(period).partition("_")
    if tail != "steps" or not head.isdigit() or int(head) < 3:
        raise ValueError(f"unknown period {period!r}; allowed: step, stride, <n>_steps")
    return int(head)


def half_step() -> Cycle:
    """Apex on the right leg -> left touchdown -> the symmetric point of double stance."""
    return Cycle("half_step", (
        Segment("single_stance_1", ("r",), Event("touchdown", "l"), guard=True),
        Segment("double_stance", ("r", "l"), Event("symmetric_point")),
    ), "symmetric_point", 1)


def _names(n: int) -> list:
    if n == 1:  # the paper's step
        return [p.name for p in STEP_PHASES]
    if n == 2:
        return ["single_stance_r", "double_stance_rl", "single_stance_l", "double_stance_lr",
                "single_stance_r_end"]
    out = []
    leg = "r"
    for j in range(n):
        other = OTHER_LEG[leg]
        out += [f"single_stance_{j + 1}_{leg}", f"double_stance_{j + 1}_{leg}{other}"]
        leg = other
    return out + [f"single_stance_end_{leg}"]


def steps(n: int = 1, closure: str = "periodic") -> Cycle:
    """``n`` steps from an apex on the right leg to the apex ``n`` steps later.

    Step ``j`` is single stance on leg A until B touches down, then double stance (A, B)
    until A lifts off; the single stance between two steps runs through its apex (no event
    there); the last single stance ends at the apex ``yd = 0``. ``2 n + 1`` segments.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"a cycle has at least one step, not {n!r}")
    n = int(n)
    names = _names(n)
    segments, leg = [], "r"
    for j in range(n):
        other = OTHER_LEG[leg]
        segments.append(Segment(names[2 * j], (leg,), Event("touchdown", other), guard=j == 0,
                                through_apex=j > 0))
        segments.append(Segment(names[2 * j + 1], (leg, other), Event("liftoff", leg)))
        leg = other
    segments.append(Segment(names[-1], (leg,), Event("apex"), through_apex=False))
    name = {1: "step", 2: "stride"}.get(n, f"{n}_steps")
    return Cycle(name, tuple(segments), closure, n)


def cycle_of_period(period: str, closure: str = "periodic") -> Cycle:
    """The apex-to-apex cycle of a result's ``period``."""
    return steps(steps_of_period(period), closure)


def phase_named(name: str) -> Phase:
    """The contact phase of a segment name of any cycle built here."""
    for cycle in (steps(1), steps(2)):
        for s in cycle.segments:
            if s.name == name:
                return s.phase
    parts = name.split("_")
    legs = parts[-1]
    if parts[:2] in (["single", "stance"], ["double", "stance"]) and set(legs) <= {"r", "l"}:
        return Phase(name, tuple(legs))
    raise ValueError(f"no segment of a cycle is called {name!r}")


# -- the cycle's equations, for numeric and symbolic arguments ---------------------------

@dataclass(frozen=True)
class Legs:
    """Per-leg values the events and resets need: ``sin`` / ``cos`` of each leg's touchdown
    angle and each leg's touchdown COP speed (dicts keyed by ``"r"``, ``"l"``)."""

    sin: dict
    cos: dict
    cop_speed_touchdown: dict


def start_state(apex_offset, apex_speed, apex_height, cop_speed_apex) -> list:
    """The state at the starting apex: stance COP at the origin, ``x = a``, ``yd = 0``."""
    zero = 0 * apex_speed
    return [apex_offset, apex_speed, apex_height, zero, zero, cop_speed_apex]


def reset(event: Event, state, legs: Legs) -> list:
    """The start of the next segment from the end ``state`` of a segment ended by ``event``."""
    if event.kind == "touchdown":
        b = event.leg
        return gait.touchdown_reset(state, legs.sin[b], legs.cos[b], legs.cop_speed_touchdown[b])
    if event.kind == "liftoff":
        return gait.liftoff_reset(state)
    raise ValueError(f"no segment follows the event {event.kind!r}")


def event_value(event: Event, state, legs: Legs):
    """Zero of a (scalar) terminal event at ``state``; the symmetric point is a vector
    (:func:`closure_rows`) and has none."""
    if event.kind == "touchdown":
        return gait.touchdown_event(state, legs.sin[event.leg])
    if event.kind == "liftoff":
        return gait.liftoff_event(state)  # the trailing leg is first in double stance
    if event.kind == "apex":
        return gait.apex_event(state)
    raise ValueError(f"the event {event.kind!r} has no scalar zero")


def periodicity_error(end, apex_offset, apex_speed, apex_height, cop_speed_apex) -> list:
    """``[xd - xd0, (x - f) - a, y - y0, yd, fd - fd0]`` at the end of a cycle closed at an
    apex, ``f, fd`` of the stance leg there (the right leg of the start, relabelled)."""
    x, xd, y, yd, f, fd = end[:6]
    return [xd - apex_speed, x - f - apex_offset, y - apex_height, yd, fd - cop_speed_apex]


@dataclass(frozen=True)
class CycleParameters:
    """Per-leg values of a cycle (dicts keyed by ``"r"``, ``"l"``).

    Attributes
    ----------
    k, mu, touchdown_angle_rad, cop_speed_touchdown : dict
        Each leg's relative stiffness, COP mode (any real number: a homotopy blends it),
        touchdown angle and touchdown COP speed (0 for SLIP).
    cop_moves : bool
        False for SLIP (fixed pivots).
    """

    k: dict
    mu: dict
    touchdown_angle_rad: dict
    cop_speed_touchdown: dict
    cop_moves: bool

    @property
    def legs(self) -> Legs:
        th = self.touchdown_angle_rad
        return Legs({g: math.sin(th[g]) for g in LEGS}, {g: math.cos(th[g]) for g in LEGS},
                    dict(self.cop_speed_touchdown))

    @classmethod
    def equal_legs(cls, conditions: GaitConditions, stiffness, cop_speed_touchdown):
        """Both legs alike: the conditions' mu and angle, one stiffness and COP speed."""
        c = conditions
        b = float(cop_speed_touchdown) if c.cop_moves else 0.0
        return cls({g: float(stiffness) for g in LEGS}, {g: c.mu_value for g in LEGS},
                   {g: c.touchdown_angle_rad for g in LEGS}, {g: b for g in LEGS},
                   c.cop_moves)


def result_parameters(result) -> CycleParameters:
    """The per-leg parameters of a gait result: its ``legs`` block when it has one, else
    equal legs (the one reading of a result's parameters, for the shooting's variational
    equations and for the verification)."""
    cop = result.model == "slip_cop"
    legs = result.legs
    if not legs:
        cond = GaitConditions(result.model, result.mu, result.apex_speed, result.apex_height,
                              result.touchdown_angle_rad)
        return CycleParameters.equal_legs(cond, result.stiffness, result.cop_speed_touchdown)
    side = {"r": legs["right"], "l": legs["left"]}
    return CycleParameters({g: float(side[g]["stiffness"]) for g in LEGS},
                           {g: float(side[g]["mu"] or 0) if cop else 0.0 for g in LEGS},
                           {g: float(side[g]["touchdown_angle_rad"]) for g in LEGS},
                           {g: float(side[g]["cop_speed_touchdown"]) if cop else 0.0
                            for g in LEGS}, cop)


def result_apex_offset(result) -> float:
    """``x - f`` at a result's starting apex (that of its ``legs`` block when it has one:
    files written before the top-level field record it there only)."""
    return float((result.legs or {}).get("apex_offset", result.apex_offset) or 0.0)


def result_start(result) -> np.ndarray:
    """The state at a result's starting apex, with its apex offset and apex COP speed."""
    fd0 = float(result.cop_speed_apex) if result.model == "slip_cop" else 0.0
    return np.array(start_state(result_apex_offset(result), float(result.apex_speed),
                                float(result.apex_height), fd0), float)


def section_rows(J_end) -> list:
    """Rows ``(x - f, xd, y, fd)`` of a Jacobian of the end state ``(x, xd, y, yd, f, fd)``
    of a cycle closed at an apex (the section of every return map; SLIP takes the first
    three)."""
    return [J_end[0] - J_end[4], J_end[1], J_end[2], J_end[5]]


def imposed_rows(model: str, cycle: Cycle, mu_right, mu_left, equal_legs: bool,
                 xd_row: bool = False) -> tuple:
    """Names of the closure rows a periodic cycle imposes (the others follow).

    SLIP: ``x - f = a`` and ``y = y0`` (energy makes ``xd`` follow). SLIP_COP: ``x - f``,
    ``xd``, ``y``, ``fd``; except (unless ``xd_row``) at equal legs and for mu = 0 on both
    legs, where the energy in the frame moving with the COPs makes ``xd`` follow once both
    touchdown COP speeds are equal: a cycle with both legs touching down imposes
    ``b_l = b_r`` in place of ``xd = xd0``, a cycle with one touchdown drops the row
    (``docs/formulation.md``).
    """
    if model == "slip":
        return IMPOSED["slip"]
    if not xd_row and (equal_legs or (mu_right == 0 and mu_left == 0)):
        rows = ("x_minus_f", "y", "fd")
        return rows + ((EQUAL_COP_ROW,) if cycle.per_leg else ())
    return IMPOSED["slip_cop"]


def touchdown_speed_names(cycle: Cycle) -> tuple:
    """Names of the cycle's touchdown COP speed unknowns: one (``cop_speed_touchdown``) when
    only the left leg touches down, else one per leg (``cop_speed_touchdown_left``,
    ``cop_speed_touchdown_right``)."""
    if not cycle.per_leg:
        return ("cop_speed_touchdown",)
    return ("cop_speed_touchdown_left", "cop_speed_touchdown_right")


def touchdown_speed_of_leg(cycle: Cycle) -> dict:
    """``{leg: name of its touchdown COP speed unknown}`` (both legs; the right leg of a
    one-touchdown cycle shares the left's: equal legs)."""
    names = touchdown_speed_names(cycle)
    if len(names) == 1:
        return {"l": names[0], "r": names[0]}
    return {"l": names[0], "r": names[1]}


__all__ = ["CLOSURES", "Cycle", "CycleParameters", "EQUAL_COP_ROW", "EVENTS", "Event",
           "IMPOSED", "Legs", "result_apex_offset", "result_parameters", "result_start",
           "section_rows",
           "PERIODICITY_COMPONENTS", "Segment", "cycle_of_period", "event_value",
           "half_step", "imposed_rows", "period_name", "phase_named", "periodicity_error", "reset",
           "start_state", "steps", "steps_of_period", "touchdown_speed_names",
           "touchdown_speed_of_leg"]
