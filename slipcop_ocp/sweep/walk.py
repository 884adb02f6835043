"""The grid walk of one line: gaits grid point by grid point, warm-started.

The lines of an objective COP rule (``cop.selection``: ``min_stiffness``,
``target_mean_speed``, ``target_cop_distance``) are walked, not traced as branches: their
gaits are optima of the NLP, not roots of a square system, so the arclength engine cannot
follow them (:class:`~slipcop_ocp.sweep.lines.WalkedLine` runs a :class:`GridWalk` and
turns its outcomes into rows). A walk over a :class:`~.plan.LineSpec`

1. solves its *seed* point from the default initial guess (the config's branch
   selection: ``stiffness.guess``, ``cop.touchdown_speed_guess``);
2. walks from the seed to one end of the grid and then from the seed to the other,
   each solve warm-started (primal and dual values, IPOPT's warm-start options) by
   the same NLP, built once per line, with the primal vector predicted by a secant
   step through the last two converged gaits;
3. controls the step: if a solve fails, the step towards the next grid point is
   halved, down to ``grid spacing / 2**sweep.step_halvings``; converged sub-steps are
   continuation points (not output rows), after which the step grows back;
4. when even the smallest step fails, records the grid point as *the end (or fold)
   of the branch*, re-seeds there from the default guess, and goes on, so a gap in
   existence does not end the line.

Every grid point yields exactly one :class:`PointOutcome`, converged or not; no
exception of a solve escapes (it becomes the point's failure text).

The solver can be the collocation :class:`~slipcop_ocp.solver.GaitSolver` or any
object with the same ``solve(config, warm_start=None)`` method whose results carry
``warm_start = {"x": ...}`` (e.g. :class:`slipcop_ocp.shooting.ShootingSolver`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..config import Config, from_dict
from .plan import LineSpec


@dataclass
class PointOutcome:
    """The result of one grid point of a line.

    ``how`` says how the point was reached: ``seed`` (default guess at the line's
    seed), ``warm`` (continuation from the neighbour), ``reseed`` (default guess after
    the continuation failed), ``resume`` (cold solve guessed from the neighbouring
    finished gait of an interrupted sweep). ``attempts``, ``total_iterations`` and
    ``total_solve_time_s`` count every solve spent on the point, sub-steps and failed
    tries included; ``note`` explains a failure (where the branch ends or folds).
    """

    index: int
    value: float
    config: Config
    result: object | None
    how: str
    attempts: int = 0
    total_iterations: int = 0
    total_solve_time_s: float = 0.0
    note: str | None = None

    @property
    def converged(self) -> bool:
        return self.result is not None and self.result.status == "converged"


def with_guesses(config: Config, stiffness: float, cop_speed_touchdown: float | None) -> Config:
    """A copy whose default guess aims at a known gait (its stiffness and touchdown COP
    speed), used to resume a line next to a finished gait."""
    st = dataclasses.replace(config.stiffness,
                             guess=float(np.clip(stiffness, config.stiffness.lower,
                                                 config.stiffness.upper)))
    cop = config.cop
    if config.model == "slip_cop" and cop_speed_touchdown is not None:
        cop = dataclasses.replace(cop, touchdown_speed_guess=float(cop_speed_touchdown))
    return dataclasses.replace(config, stiffness=st, cop=cop)


@dataclass
class _Track:
    """Continuation state of one direction: the last converged gaits (parameter value
    and warm start), or a finished neighbour to guess from after a resume."""

    history: list = field(default_factory=list)  # [(value, warm_start)], at most two
    anchor: tuple | None = None  # (stiffness, cop_speed_touchdown) of the last gait
    resumed: bool = False  # the anchor is a finished gait of an interrupted run

    def push(self, value, result):
        self.history = (self.history + [(value, result.warm_start)])[-2:]
        self.anchor = (float(result.stiffness), float(result.cop_speed_touchdown))
        self.resumed = False

    def predict(self, value) -> dict:
        """Warm start at ``value``: the last warm start with its primal vector replaced
        by the secant extrapolation through the last two gaits (duals kept)."""
        s1, w1 = self.history[-1]
        warm = dict(w1)
        if len(self.history) == 2:
            s0, w0 = self.history[0]
            x0, x1 = np.asarray(w0["x"], float), np.asarray(w1["x"], float)
            if x0.shape == x1.shape and s1 != s0:
                warm["x"] = x1 + (value - s1) / (s1 - s0) * (x1 - x0)
        return warm


def _failure_text(result) -> str:
    if result is None:
        return "no result"
    return result.failure or result.status


class GridWalk:
    """Runs one :class:`LineSpec` with one solver (built by the caller, once).

    Parameters
    ----------
    line : LineSpec
    solver : object
        ``solver.solve(config, warm_start=None) -> GaitResult``.
    done : dict, optional
        ``{index: (converged, stiffness, cop_speed_touchdown)}`` of points already
        finished (resume): they are not solved again.
    """

    def __init__(self, line: LineSpec, solver, done: dict | None = None):
        self.line = line
        self.solver = solver
        self.done = dict(done or {})
        self.base = from_dict(line.base, source=f"sweep line {line.line_id}")
        values = np.asarray(line.values, float)
        spacing = np.min(np.abs(np.diff(values))) if len(values) > 1 else 1.0
        self.min_step = spacing / 2 ** line.step_halvings

    # -- one solve, never raising ------------------------------------------------------
    def _solve(self, config, warm_start, outcome: PointOutcome):
        outcome.attempts += 1
        try:
            result = self.solver.solve(config, warm_start=warm_start)
        except Exception as exc:  # a failed point is a row, never a crashed sweep
            outcome.note = f"solver raised {type(exc).__name__}: {exc}"
            return None
        outcome.total_iterations += max(int(result.iterations), 0)
        outcome.total_solve_time_s += float(result.solve_time_s)
        result.branch = self.line.branch
        return result

    # -- reaching one grid point -----------------------------------------------------
    def _continue(self, track: _Track, target: float, outcome: PointOutcome):
        """Warm continuation from the track's last gait to ``target`` with step halving;
        returns the converged result at ``target`` or None (and the track is cleared)."""
        current = track.history[-1][0]
        step = target - current
        last = None
        while True:
            trial = target if abs(target - (current + step)) < 1e-12 else current + step
            try:
                config = self.line.config_at_value(trial, self.base)
            except ValueError as exc:  # e.g. the height leaves (sin(theta0), 1)
                outcome.note = f"no valid config at {trial:.6g}: {exc}"
                config = None
            result = (self._solve(config, track.predict(trial), outcome)
                      if config is not None else None)
            if result is not None and result.converged:
                track.push(trial, result)
                if trial == target:
                    return result
                current = trial
                remaining = target - current
                step = math.copysign(min(abs(2 * step), abs(remaining)), remaining)
                continue
            last = result if result is not None else last
            step /= 2
            if abs(step) < self.min_step * (1 - 1e-9):
                break
        name = self.line.parameter_name()
        outcome.note = (f"branch ends or folds between {name} {current:.6g} (last gait) and "
                        f"{target:.6g}: continuation failed down to step {self.min_step:.3g} "
                        f"({_failure_text(last)})")
        track.history = []
        return None

    def _cold(self, track: _Track, config: Config, outcome: PointOutcome, how: str):
        # Beyond a gap the line re-seeds from the default guess aimed at its last gait
        # (stiffness, touchdown COP speed): that keeps to the branch, and skips the
        # stiffness scan of a guess without a stiffness.
        if track.anchor is not None:
            config = with_guesses(config, *track.anchor)
            how = "resume" if track.resumed else how
        outcome.how = how
        result = self._solve(config, None, outcome)
        if result is not None and result.converged:
            track.push(outcome.value, result)
        return result

    def _point(self, index: int, track: _Track, how_cold: str) -> PointOutcome:
        value = float(self.line.values[index])
        outcome = PointOutcome(index, value, None, None, how_cold)
        try:
            outcome.config = self.line.config_at_value(value, self.base)
        except ValueError as exc:
            outcome.note = f"no valid config: {exc}"
            track.history = []
            return outcome
        if track.history:
            outcome.how = "warm"
            result = self._continue(track, value, outcome)
            if result is not None:
                outcome.result = result
                return outcome
            how_cold = "reseed"
        note = outcome.note
        result = self._cold(track, outcome.config, outcome, how_cold)
        outcome.result = result
        if result is not None and not result.converged:
            cold = f"{outcome.how} from the default guess failed ({_failure_text(result)})"
            outcome.note = f"{note}; {cold}" if note else f"no gait: {cold}"
        elif result is not None:
            outcome.note = f"{note}; re-seeded" if note else None
        return outcome

    # -- the whole line ----------------------------------------------------------------
    def run(self, emit) -> int:
        """Solve every unfinished grid point, seed first, then towards the upper end,
        then from the seed towards the lower end; ``emit(outcome)`` for each.

        Returns
        -------
        int
            Number of outcomes emitted.
        """
        n = len(self.line.values)
        seed = self.line.seed_index
        emitted = 0
        seed_track = _Track()
        if seed in self.done:
            self._restore(seed_track, seed)
        else:
            outcome = self._point(seed, seed_track, "seed")
            emit(outcome)
            emitted += 1
        for indices in (range(seed + 1, n), range(seed - 1, -1, -1)):
            track = _Track(list(seed_track.history), seed_track.anchor, seed_track.resumed)
            for i in indices:
                if i in self.done:
                    self._restore(track, i)
                    continue
                emit(self._point(i, track, "reseed"))
                emitted += 1
        return emitted

    def _restore(self, track: _Track, index: int):
        converged, stiffness, cop_td = self.done[index]
        track.history = []
        track.anchor = (stiffness, cop_td) if converged and np.isfinite(stiffness) else None
        track.resumed = track.anchor is not None


__all__ = ["PointOutcome", "GridWalk", "with_guesses"]
