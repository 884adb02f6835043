"""Stride sweeps and stride branches in an apex condition (issue 13, unequal legs).

A tiny stride sweep end to end (the CLI): its rows are verified strides with the per-leg
columns, the symmetry columns are the formula applied to the leg columns (an identity),
one landed row agrees with an independent cold solve of its point by the stride shooting
(the shooting baseline), and what a stride sweep cannot do is bad input. Then
``continue --parameter apex.speed`` on unequal legs: the stride branch, its chain rule.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from conftest import ROOT, TABLE1, csv_rows, run_cli, run_main

from slipcop_ocp import load_config
from slipcop_ocp.leg_asymmetry import LEG_METRICS, ZERO
from slipcop_ocp.schema import solution_schema, sweep_row_schema, typed_row, validate
from slipcop_ocp.sweep import plan_lines
from slipcop_ocp.sweep.table import COLUMNS, STRIDE_VALUES

# sweep.csv writes 12 significant digits: an identity between its columns holds to a few
# units in the 12th digit of the values involved (SI divides by R + L ~ 2 R)
CSV_REL = 1e-10
METHODS_TOL = 1e-8  # collocation vs the shooting baseline, as in tests/test_stride.py


def tiny_stride_sweep() -> dict:
    """SLIP with a left leg at 0.8 of the right's stiffness, three walking speeds."""
    raw = yaml.safe_load((ROOT / "configs" / "stride_sweep.yaml").read_text())
    raw["sweep"].update(models=[{"model": "slip", "branch": "low_stiffness"}],
                        walking_speed_min_mps=0.9, walking_speed_max_mps=1.1,
                        walking_speed_points=3, seed_walking_speed_mps=0.9)
    return raw


@pytest.fixture(scope="module")
def stride_sweep_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("stride_sweep")
    path = tmp / "tiny_stride_sweep.yaml"
    path.write_text(yaml.safe_dump(tiny_stride_sweep()))
    out = tmp / "out"
    proc = run_cli("sweep", path, "--out", out, "--jobs", "1")
    rows = csv_rows(out / "sweep.csv")
    return path, out, proc, rows


def test_stride_sweep_rows_are_verified_strides_with_per_leg_columns(stride_sweep_run):
    path, out, proc, rows = stride_sweep_run
    assert proc.returncode == 0, proc.stderr
    config = load_config(path)
    assert len(rows) == 3 and [int(r["point"]) for r in rows] == [0, 1, 2]
    schema = sweep_row_schema()
    assert list(schema["required"]) == list(COLUMNS)  # the documented, stable columns
    for r in rows:
        assert validate(typed_row(r, schema), schema) == [], r["row_id"]
        assert r["status"] == "converged" and r["period"] == "stride", r["row_id"]
        assert float(r["periodicity_residual"]) < config.verification.periodicity_tolerance
        assert int(r["n_segments"]) == 5  # the stride's five phases: t_1 .. t_5
        for c in STRIDE_VALUES:
            if c == "ratio_cop_travel_m":  # SLIP's COP does not travel: no ratio
                assert r[c] == "" and abs(float(r["cop_travel_m_right"])) < ZERO
            else:
                assert r[c] != "", (r["row_id"], c)
        assert float(r["stiffness_left"]) == pytest.approx(0.8 * float(r["stiffness"]),
                                                           rel=CSV_REL)
        gait = json.loads((out / r["gait_dir"] / "solution.json").read_text())
        assert validate(gait, solution_schema()) == [] and gait["period"] == "stride"
        table = np.loadtxt(out / r["gait_dir"] / "trajectory.csv", delimiter=",", skiprows=1)
        assert sorted(set(table[:, 1].astype(int))) == [1, 2, 3, 4, 5]
        # the durations are the phases of the trajectory written beside the row: phase
        # k + 1 starts (its first node, tau = 0) when t_1 + ... + t_k have passed
        starts = [table[table[:, 1] == k, 0].min() for k in range(2, 6)]
        assert np.cumsum([float(r[f"t_{k}"]) for k in range(1, 5)]) == pytest.approx(
            starts, rel=CSV_REL)


def test_symmetry_columns_are_the_formula_of_the_leg_columns(stride_sweep_run):
    *_, rows = stride_sweep_run
    for r in rows:
        for m in LEG_METRICS:
            right, left = float(r[f"{m}_right"]), float(r[f"{m}_left"])
            if max(abs(right), abs(left)) < ZERO:
                assert float(r[f"si_{m}"]) == 0.0
                continue
            si = 2 * abs(right - left) / (right + left)
            assert float(r[f"si_{m}"]) == pytest.approx(si, abs=4 * CSV_REL), (r["row_id"], m)
            assert float(r[f"ratio_{m}"]) == pytest.approx(left / right, rel=4 * CSV_REL)
        assert float(r["si_step_length_m"]) > 1e-2  # unequal legs walk asymmetrically


def test_a_landed_row_agrees_with_the_shooting_baseline(stride_sweep_run):
    """The row of the second speed, reached by the continuation from the seed, against a
    cold solve of the same point by the stride shooting (the shooting baseline: DOP853
    event-driven simulation and its own Newton, sharing no code with the collocation)."""
    from slipcop_ocp.shooting import ShootingSolver

    path, _, _, rows = stride_sweep_run
    row = next(r for r in rows if r["point"] == "1")
    assert row["continuation"] == "branch"
    (line,) = plan_lines(load_config(path))
    cfg = line.config_at(1)
    assert cfg.apex.speed == pytest.approx(float(row["apex_speed"]), rel=CSV_REL)
    baseline = ShootingSolver(cfg).solve(cfg)
    assert baseline.converged, baseline.failure
    assert abs(baseline.legs["right"]["stiffness"] - float(row["stiffness"])) < METHODS_TOL
    assert abs(baseline.legs["left"]["stiffness"] - float(row["stiffness_left"])) \
        < METHODS_TOL


@pytest.mark.parametrize("command,sets,key", [
    ("sweep", ["sweep.families=true"], "sweep.families"),
    ("sweep", ["sweep.method=shooting"], "sweep.method"),
    ("continue", ["--parameter", "apex.speed", "--range", "0.3", "0.4", "--method",
                  "shooting"], "--method"),
], ids=["families", "sweep-shooting", "continue-shooting"])
def test_what_a_stride_cannot_do_is_bad_input(tmp_path, command, sets, key):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(tiny_stride_sweep()))
    out = tmp_path / "out"
    args = (["--set", *sets] if command == "sweep" else
            ["--set", "legs.left.stiffness_scale=0.8", *sets])
    proc = run_main(command, path if command == "sweep" else TABLE1["slip"], *args,
                   "--out", out)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert key in proc.stderr and "allowed" in proc.stderr and "Traceback" not in proc.stderr
    assert str(path if command == "sweep" else TABLE1["slip"]) in proc.stderr
    assert not out.exists()


@pytest.mark.slow  # 12 s; the stride branch's chain rule and the CLI's continue run by default
def test_continue_in_apex_speed_on_unequal_legs_follows_the_stride_branch(tmp_path):
    """``continue --parameter apex.speed`` with ``legs.left.stiffness_scale`` set: the
    stride branch; its end gait agrees with a cold collocation solve of that point (the
    homotopy from the doubled step gait, not the continuation)."""
    from slipcop_ocp.solver import solve as solve_stride

    out = tmp_path / "branch"
    proc = run_cli("continue", TABLE1["slip"], "--set", "legs.left.stiffness_scale=0.8",
                   "--parameter", "apex.speed", "--range", "0.335", "0.345", "--out", out,
                   "--no-progress")
    assert proc.returncode == 0, proc.stderr
    rows = csv_rows(out / "branch.csv")
    assert "stiffness_left" in rows[0] and "si_step_length_m" in rows[0]
    assert {r["parameter"] for r in rows} == {"apex.speed"}
    assert all(r["gait_status"] == "converged" for r in rows)
    for r in rows:
        assert float(r["stiffness_left"]) == pytest.approx(0.8 * float(r["stiffness"]),
                                                           rel=1e-9)
    end = rows[-1]
    assert end["special"] == "end" and float(end["parameter_value"]) == pytest.approx(0.345)
    direct = solve_stride(load_config(TABLE1["slip"], ["legs.left.stiffness_scale=0.8",
                                                       "apex.speed=0.345"]))
    assert direct.converged and abs(direct.stiffness - float(end["stiffness"])) < 1e-8


@pytest.mark.parametrize("left", [None, "table2"], ids=["as-right", "table2"])
def test_stride_speed_derivative_is_the_chain_rule(left):
    """G_lam of the stride in apex.speed (Table 2: theta0(v) for the right leg, the left
    leg's angle by its own rule, the COP bounds and the apex COP speed at a fraction of
    them, the height at a line fraction) against a central difference of the residual."""
    from slipcop_ocp import cycle
    from slipcop_ocp.branches import StrideBranchProblem
    from slipcop_ocp.solver import GaitSolver
    from slipcop_ocp.transcription import PARAMETERS

    sets = ["legs.left.stiffness_scale=0.8", "touchdown_angle_deg=table2",
            "cop.selection=apex_speed_fraction", "cop.apex_speed_fraction=0.1"]
    if left is not None:
        sets.append(f"legs.left.touchdown_angle_deg={left}")
    cfg = load_config(TABLE1["slipcop_mu0"], sets)
    solver = GaitSolver(cfg, cycle.steps(2))
    w = solver.solve(cfg).warm_start["x"]
    problem = StrideBranchProblem(cfg, "apex.speed", solver, height_fraction=0.5)
    u, lam, h = problem.u_of(w), cfg.apex.speed, 1e-6
    _, G_lam = problem.jacobian(u, lam)
    fd = (problem.residual(u, lam + h) - problem.residual(u, lam - h)) / (2 * h)
    # central difference: error O(h^2 G''') ~ 1e-12 plus rounding ~1e-16 / h ~ 1e-10
    assert np.max(np.abs(G_lam - fd)) < 1e-7 * max(1.0, np.max(np.abs(G_lam)))
    assert np.max(np.abs(G_lam)) > 1.0  # the speed moves the rows
    # p(lam), filled by name, is the stride's parameter vector of the config at lam (built
    # by the config module's own relations: theta0(v), the left angle, the COP bounds)
    at = lam + 0.003
    assert problem.parameters(at)[0] == pytest.approx(
        solver.parameters(problem.config_at(at)), rel=1e-13, abs=1e-15)
    c_at, _ = problem.fixed(at)  # the apex COP speed, a fixed scalar, at its fraction
    assert c_at == pytest.approx(solver.bounds(problem.config_at(at))[0][
        solver.transcription.fixed_index], rel=1e-13, abs=1e-15)
    names = {n: i for i, n in enumerate(PARAMETERS)}
    if left is None:  # the left angle follows the right one
        p = problem.parameters(lam)[0]
        assert p[names["touchdown_angle_left_rad"]] == p[names["touchdown_angle_rad"]]


@pytest.mark.slow
def test_shipped_stride_sweep_and_its_report(tmp_path):
    out = tmp_path / "stride_sweep"
    proc = run_cli("sweep", ROOT / "configs" / "stride_sweep.yaml", "--out", out,
                   "--jobs", "2")
    assert proc.returncode == 0, proc.stderr
    rows = csv_rows(out / "sweep.csv")
    assert rows and all(r["period"] == "stride" and r["status"] == "converged" for r in rows)
    proc = run_cli("report", out, "--out", out / "report")
    assert proc.returncode == 0, proc.stderr
    md = (out / "report" / "report.md").read_text()
    assert "## Unequal legs: the stride sweep" in md and "Not drawn for strides" in md
    assert (out / "report" / "stride_legs.png").stat().st_size > 10000
