"""Step-length control: grow on easy steps, shrink on hard or failed ones."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class StepControl:
    """Step-length rules, all steps within ``[ds_min, ds_max]``.

    Attributes
    ----------
    ds_min, ds_max : float
        Smallest and largest step length.
    grow, shrink : float
        Factors applied after an easy step and after a hard or failed one.
    easy, hard : int
        A converged step with ``<= easy`` Newton iterations is easy; ``>= hard`` is hard
        (counted as with a step-size test: the corrector's ``tested_iterations``).
    max_turn_deg : float
        A step whose tangent turns by more than this is rejected like a failed one
        (unless already at ``ds_min``), so one step does not jump over a sharp turn.
    max_multiplier_move : float
        A step on which a multiplier moves farther than this in the complex plane is
        rejected like a failed one (unless already at ``ds_min``): the special-point
        counts compare the multipliers at the ends of a step, and a multiplier that moves
        little cannot cross the unit circle and come back unseen, except close to it
        (where the step is refined, :func:`~.special.multiplier_crossings`).
    """

    ds_min: float = 1e-6
    ds_max: float = 0.1
    grow: float = 1.5
    shrink: float = 0.5
    easy: int = 3
    hard: int = 6
    max_turn_deg: float = 30.0
    max_multiplier_move: float = 0.2

    def __post_init__(self):
        if not 0 < self.ds_min <= self.ds_max:
            raise ValueError(f"need 0 < ds_min <= ds_max, got {self.ds_min}, {self.ds_max}")

    def clip(self, ds: float) -> float:
        return min(max(ds, self.ds_min), self.ds_max)

    def after_success(self, ds: float, iterations: int) -> float:
        """Next step after a converged one with ``iterations`` Newton steps."""
        if iterations <= self.easy:
            return self.clip(ds * self.grow)
        if iterations >= self.hard:
            return self.clip(ds * self.shrink)
        return ds

    def after_failure(self, ds: float) -> float | None:
        """A smaller step to retry with, or ``None`` when ``ds`` is already ``ds_min``."""
        if ds <= self.ds_min * (1 + 1e-12):
            return None
        return max(ds * self.shrink, self.ds_min)

    def too_sharp(self, t_old, t_new, ds: float) -> bool:
        """Whether the tangent turned by more than ``max_turn_deg`` on a step above ``ds_min``."""
        cos = float(t_old @ t_new)
        return ds > self.ds_min * (1 + 1e-12) and cos < math.cos(math.radians(self.max_turn_deg))

    def moved_too_far(self, move: float, ds: float) -> bool:
        """Whether a multiplier moved by more than ``max_multiplier_move`` on a step above
        ``ds_min``."""
        return ds > self.ds_min * (1 + 1e-12) and move > self.max_multiplier_move
