"""The grid walk of a line (the lines of an objective COP rule): the secant predictor, the
step halving down to ``sweep.step_halvings``, the branch end and re-seed past a gap, and
resume, with a pretend solver whose answers are known exactly (no NLP)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import CONFIGS

from slipcop_ocp.config import from_dict, load_config, to_dict
from slipcop_ocp.result import GaitResult
from slipcop_ocp.sweep import plan_lines
from slipcop_ocp.sweep.plan import LineSpec
from slipcop_ocp.sweep.walk import GridWalk


class LinearGaitSolver:
    """Pretend solver: the 'gait' at apex height y is x(y) = [y, 2y, 3y]; it exists for
    y outside (gap_low, gap_high) and is found only from a guess within 0.05 of it (a
    cold solve always finds it). Records every warm guess."""

    def __init__(self, gap):
        self.gap, self.guesses = gap, []

    def solve(self, config, warm_start=None):
        y = config.apex.height
        x = np.array([y, 2 * y, 3 * y])
        exists = not self.gap[0] < y < self.gap[1]
        close = True
        if warm_start is not None:
            self.guesses.append((y, np.array(warm_start["x"])))
            close = np.max(np.abs(warm_start["x"] - x)) < 0.05
        ok = exists and close
        return GaitResult(model="slip", mu=None, method="fake",
                          status="converged" if ok else "failed",
                          solver_status="ok" if ok else "no", iterations=1, solve_time_s=0.0,
                          apex_speed=config.apex.speed, apex_height=y,
                          touchdown_angle_rad=config.touchdown_angle_rad, stiffness=1.0,
                          cop_speed_apex=0.0, cop_speed_touchdown=0.0,
                          phase_durations=[1, 1, 1], periodicity_error=[0] * 5,
                          cop_bounds=[0, 0], config={}, failure=None if ok else "no gait",
                          warm_start={"x": x, "lam_x": 0, "lam_g": 0})


def height_line(values, seed, halvings=2):
    cfg = from_dict({"model": "slip", "touchdown_angle_deg": 76.33,
                     "apex": {"speed": 0.335, "height": 0.986}})
    return LineSpec("height-test", "height", "slip", "b", to_dict(cfg), tuple(values), 0.335,
                    seed, step_halvings=halvings)


def heights_of(line, fractions):
    cfg = from_dict(line.base)
    low = math.sin(cfg.touchdown_angle_rad)
    return [low + f * (1 - low) for f in fractions]


def test_secant_predictor_is_exact_on_a_linear_branch():
    values = [0.1, 0.2, 0.3, 0.4, 0.5]
    line = height_line(values, seed=0)
    solver = LinearGaitSolver(gap=(2, 3))
    outcomes = []
    GridWalk(line, solver).run(outcomes.append)
    assert [o.index for o in outcomes] == [0, 1, 2, 3, 4]
    assert [o.how for o in outcomes] == ["seed"] + ["warm"] * 4
    # from the third point on the secant through two gaits of a linear branch is exact
    for y, guess in solver.guesses[1:]:
        assert guess == pytest.approx([y, 2 * y, 3 * y], abs=1e-12)


def test_gap_halves_the_step_records_the_branch_end_and_reseeds_beyond():
    values = [0.1, 0.3, 0.5, 0.7, 0.9]
    line = height_line(values, seed=2, halvings=2)
    ys = heights_of(line, values)
    # no gait between the heights of fractions 0.6 and 0.8: the point 0.7 has none
    gap = (ys[2] + 0.5 * (ys[3] - ys[2]), ys[3] + 0.5 * (ys[4] - ys[3]))
    outcomes = {}
    n = GridWalk(line, LinearGaitSolver(gap)).run(
        lambda o: outcomes.setdefault(o.index, o))
    assert n == 5 and sorted(outcomes) == [0, 1, 2, 3, 4]
    end = outcomes[3]
    assert not end.converged and end.how == "reseed"
    # the half step reached 0.6, the edge of the gap: the last gait of the branch
    assert "branch ends or folds" in end.note and "0.6 (last gait)" in end.note
    # tries: full step 0.2 (fails), half step (converges at 0.6), the remaining 0.1
    # (fails), 0.05 (fails), 0.025 is below spacing/4 = 0.05: stop; then one re-seed
    assert end.attempts == 5
    beyond = outcomes[4]
    assert beyond.converged and beyond.how == "reseed"
    assert outcomes[1].converged and outcomes[0].converged


@pytest.mark.parametrize("halvings, attempts, last", [
    (0, 2, "0.5"),  # the full step fails; its half is below the grid spacing: re-seed
    (1, 4, "0.6"),  # 0.2 fails, 0.1 reaches 0.6, the remaining 0.1 fails, 0.05 < 0.1
    (2, 5, "0.6"),  # ... and 0.05 fails too, 0.025 < 0.05
], ids=["no-halving", "one-halving", "two-halvings"])
def test_step_halvings_bound_the_smallest_step(halvings, attempts, last):
    """``sweep.step_halvings`` is read: the smallest step tried before the re-seed is
    the grid spacing / 2**halvings (the tries counted by hand from the rule)."""
    values = [0.1, 0.3, 0.5, 0.7, 0.9]
    line = height_line(values, seed=2, halvings=halvings)
    ys = heights_of(line, values)
    gap = (ys[2] + 0.5 * (ys[3] - ys[2]), ys[3] + 0.5 * (ys[4] - ys[3]))
    outcomes = {}
    GridWalk(line, LinearGaitSolver(gap)).run(lambda o: outcomes.setdefault(o.index, o))
    end = outcomes[3]
    assert end.attempts == attempts and f"{last} (last gait)" in end.note
    assert f"down to step {0.2 / 2 ** halvings:.3g}" in end.note


def test_the_config_key_reaches_every_line():
    config = load_config(CONFIGS / "quick_sweep.yaml", ["sweep.step_halvings=3"])
    lines = plan_lines(config)
    assert lines and {line.step_halvings for line in lines} == {3}


def test_resume_skips_finished_points_and_guesses_from_the_neighbour():
    values = [0.1, 0.3, 0.5, 0.7]
    line = height_line(values, seed=1)
    done = {1: (True, 20.0, None), 2: (False, math.nan, None)}
    outcomes = []
    GridWalk(line, LinearGaitSolver(gap=(2, 3)), done).run(outcomes.append)
    assert sorted(o.index for o in outcomes) == [0, 3]
    how = {o.index: o.how for o in outcomes}
    assert how == {0: "resume", 3: "reseed"}  # 2 had no gait: nothing to guess from
    resumed = next(o for o in outcomes if o.index == 0)
    assert resumed.config.stiffness.guess is None  # the line's own config is untouched
