"""Branches of gaits by pseudo-arclength continuation (issue 10): ``slipcop_ocp.branches``
and ``slipcop-ocp continue``.

Each test checks a property that does not come from the code under test: a value computed
independently (issue 2's k = 53.1182 of the high-stiffness Table 1 SLIP gait), the
smallest singular value of the gait system's Jacobian by a dense SVD of the solver's own
Newton system, and stability from the variational equations (not the collocation
Jacobian the branch uses).
"""

from __future__ import annotations

import csv
import json
from importlib import resources

import numpy as np
import pytest
from asymmetric_step import apex_map_multipliers
from conftest import TABLE1, run_cli, run_main

from slipcop_ocp import load_config
from slipcop_ocp.arclength.special import is_multiplier_crossing
from slipcop_ocp.branches import BRANCH_COLUMNS, trace
from slipcop_ocp.config import ConfigError, from_dict
from slipcop_ocp.schema import typed_row, validate
from slipcop_ocp.stability import stability

BRANCH_ROW = json.loads(resources.files("slipcop_ocp").joinpath(
    "schemas", "branch_row.schema.json").read_text())

HIGH_K_AT_0335 = 53.1182  # issue 2: the second SLIP gait of Table 1's conditions


@pytest.fixture(scope="module")
def speed_branch(slip_speed_branch):
    """The issue's acceptance branch: SLIP, height 0.986, theta0 = 76.33 deg, speed up
    (round the fold and back down to 0.30)."""
    return slip_speed_branch


def test_speed_branch_folds_and_returns_on_the_high_stiffness_gait(speed_branch):
    rows = speed_branch.rows
    assert speed_branch.ok and speed_branch.branch.stop_reasons == ["range"]
    assert rows[0]["stiffness"] == pytest.approx(28.56, abs=0.05)  # the Table 1 gait
    folds = [r["index"] for r in speed_branch.specials("fold")]
    assert len(folds) == 1
    back = [r for r in rows if r["index"] > folds[0] and r["target"] == 0.335]
    assert len(back) == 1, "the branch must come back through apex speed 0.335"
    assert back[0]["parameter_value"] == 0.335
    assert back[0]["stiffness"] == pytest.approx(HIGH_K_AT_0335, abs=1e-3)
    assert back[0]["gait_status"] == "converged"
    # and it leaves the range at its lower end, on the way down in speed
    assert rows[-1]["special"] == "end" and rows[-1]["parameter_value"] == 0.30


def _jacobian_sigma_min(gait) -> float:
    """Smallest singular value of dG/du at a gait, by a dense SVD of the solver's system."""
    from slipcop_ocp.solver import GaitSolver

    config = from_dict(gait.config)
    solver = GaitSolver(config)
    tr = solver.transcription
    w = gait.warm_start["x"]
    system = solver.newton_system
    G = system.evaluate(w[tr.free_index], w[tr.fixed_index], solver.parameters(config))
    assert np.max(np.abs(G)) < 1e-8
    return float(np.linalg.svd(system.jacobian().toarray(), compute_uv=False)[-1])


def test_fold_row_has_vanishing_tangent_lam_and_a_singular_jacobian(speed_branch):
    (fold,) = speed_branch.specials("fold")
    i = fold["index"]
    before, after = speed_branch.rows[i - 1], speed_branch.rows[i + 1]
    assert before["tangent_lam"] > 0 > after["tangent_lam"]
    assert abs(fold["tangent_lam"]) < 1e-6
    # lam is extremal at the fold: its neighbours lie below it
    assert fold["parameter_value"] > max(before["parameter_value"], after["parameter_value"])
    s_fold = _jacobian_sigma_min(speed_branch.gaits[i])
    s_next = _jacobian_sigma_min(speed_branch.gaits[i - 1])
    assert s_fold < 1e-6 * s_next, (s_fold, s_next)


def _outside(gait) -> int:
    """Nontrivial multipliers outside the unit circle, from the variational equations (not
    the branch's collocation Jacobian); the trivial 1 is the one nearest to 1."""
    mu = sorted((complex(*m) for m in stability(gait)[0]), key=lambda m: abs(m - 1.0))
    return sum(abs(m) > 1.0 for m in mu[1:])


def test_crossing_rows_have_a_multiplier_crossing_between_neighbours(speed_branch):
    rows = [r for r in speed_branch.rows if is_multiplier_crossing(r["special"], r["kind"])]
    assert rows, "the SLIP speed branch changes stability on its way round the fold"
    for row in rows:
        i = row["index"]
        before, after = (speed_branch.gaits[j] for j in (i - 1, i + 1))
        # one real multiplier (two for a pair) more or fewer outside the circle, whatever
        # the stability on either side (a period doubling of an unstable gait)
        assert abs(_outside(before) - _outside(after)) == (2 if row["kind"] == "complex"
                                                           else 1), row["parameter_value"]
        assert abs(row["max_floquet_modulus"] - 1) < 1e-6 or not row["stable"]
        assert row["kind"] in ("+1", "-1", "complex")


def test_trace_refuses_bad_input():
    config = load_config(TABLE1["slip"])
    with pytest.raises(ConfigError, match="unknown key"):
        trace(config, "apex.sped", 0.3, 0.4)
    with pytest.raises(ConfigError, match="below"):
        trace(config, "apex.speed", 0.4, 0.3)
    with pytest.raises(ConfigError, match="needs model slip_cop"):
        trace(config, "cop.apex_speed", 0.0, 0.3)


def test_cli_continue_writes_the_branch(tmp_path):
    out = tmp_path / "branch"
    proc = run_cli("continue", TABLE1["slip"], "--parameter", "apex.speed", "--range",
                   "0.33", "0.40", "--max-points", "12", "--out", out)
    assert proc.returncode == 0, proc.stderr
    with open(out / "branch.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert set(BRANCH_COLUMNS) <= set(rows[0])
    assert len(rows) == 12
    for r in rows:  # the documented row schema (schemas/branch_row.schema.json)
        assert validate(typed_row(r, BRANCH_ROW), BRANCH_ROW) == [], r["index"]
        assert int(r["n_segments"]) == 3  # a step: single, double, single stance
    assert [float(r["parameter_value"]) for r in rows][:3] == sorted(
        float(r["parameter_value"]) for r in rows[:3])
    assert (out / "branch.png").stat().st_size > 0
    assert (out / "gaits" / "0000" / "solution.json").is_file()
    assert len(list((out / "gaits").iterdir())) == 12
    for r in rows:  # one truth: the gait file records its row's correction (issue 22)
        gait = json.loads((out / "gaits" / f"{int(r['index']):04d}" / "solution.json")
                          .read_text())
        assert gait["iterations"] == int(r["iterations"])
        assert gait["solve_time_s"] == pytest.approx(float(r["solve_time_s"]), rel=1e-9)
        # the point's total holds its correction and its gait's judging (issue 21)
        assert float(r["total_time_s"]) >= float(r["solve_time_s"]) + float(
            r["judge_time_s"]) - 1e-9
    # an existing non-empty folder is refused without --overwrite
    again = run_cli("continue", TABLE1["slip"], "--parameter", "apex.speed", "--range",
                    "0.33", "0.40", "--max-points", "3", "--out", out)
    assert again.returncode == 2 and "--overwrite" in again.stderr


@pytest.mark.parametrize("args, message", [
    (["--parameter", "apex.sped", "--range", "0.3", "0.4"], "unknown key"),
    pytest.param(["--parameter", "apex.speed", "--range", "0.4", "0.3"], "below",
                 marks=pytest.mark.slow),
    (["--parameter", "apex.speed", "--range", "0.34", "0.4"], "outside"),
    (["--parameter", "apex.speed", "--range", "0.3", "0.4", "--method", "newton"],
     "unknown method"),
], ids=["unknown-key", "lo-above-hi", "start-outside", "unknown-method"])
def test_cli_continue_bad_input_exits_2(tmp_path, args, message):
    proc = run_main("continue", TABLE1["slip"], *args, "--out", tmp_path / "x")
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr


def test_parameter_derivative_follows_table2_by_the_chain_rule():
    """G_lam on an apex-speed branch with theta0 and the apex COP speed from Table 2 (the
    ``apex_speed_fraction`` selection) against central differences of the solver's own
    system at configs built by the config module (its Table 2 relations)."""
    from slipcop_ocp.branches import GaitBranchProblem
    from slipcop_ocp.config import to_dict
    from slipcop_ocp.solver import GaitSolver

    raw = to_dict(load_config(TABLE1["slipcop_mu0"]))
    raw["touchdown_angle_deg"] = "table2"
    raw["cop"].update(selection="apex_speed_fraction", apex_speed_fraction=0.1)
    config = from_dict(raw)
    solver = GaitSolver(config)
    gait = solver.solve(config)
    assert gait.converged
    tr, h = solver.transcription, 1e-6

    def G(speed):
        c = config.with_apex(speed=speed)
        lbx, _ = solver.bounds(c)
        w = gait.warm_start["x"].copy()
        w[tr.fixed_index] = lbx[tr.fixed_index]
        return solver.newton_system.evaluate(w[tr.free_index], w[tr.fixed_index],
                                             solver.parameters(c))

    problem = GaitBranchProblem(config, "apex.speed", solver)
    lam = config.apex.speed
    _, G_lam = problem.jacobian(problem.u_of(gait.warm_start["x"]), lam)
    fd = (G(lam + h) - G(lam - h)) / (2 * h)
    assert np.max(np.abs(G_lam - fd)) < 1e-6 * np.max(np.abs(fd))
    # p(lam) and the fixed apex COP speed c(lam), filled by name, are the solver's
    # parameter vector and fixed bounds of the config at lam (the config module's Table 2)
    at = config.with_apex(speed=lam + 0.003)
    assert problem.parameters(lam + 0.003)[0] == pytest.approx(solver.parameters(at),
                                                                rel=1e-13)
    lbx, ubx = solver.bounds(at)
    assert problem.fixed(lam + 0.003)[0] == pytest.approx(lbx[tr.fixed_index], rel=1e-13)
    assert np.array_equal(lbx[tr.fixed_index], ubx[tr.fixed_index])  # fixed by the bounds
    # the chain rule matters here: the apex-speed column of dG/dp alone is far off
    u = gait.warm_start["x"][tr.free_index]
    c = gait.warm_start["x"][tr.fixed_index]
    dG_dp = np.asarray(tr.square(u, c, solver.parameters(config))[3].full())
    assert np.max(np.abs(dG_dp[:, 0] - fd)) > 1e-2 * np.max(np.abs(fd))


@pytest.mark.slow
def test_trace_speed_branch_example(tmp_path):
    import subprocess
    import sys

    from conftest import ROOT

    fig = tmp_path / "branch.png"
    r = subprocess.run([sys.executable, ROOT / "examples" / "trace_speed_branch.py", "--out",
                        fig], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "fold: apex speed 0.3698" in r.stdout
    assert fig.stat().st_size > 10_000


@pytest.mark.slow
def test_shooting_branch_agrees_with_collocation_at_the_fold(speed_branch):
    """The same branch with the shooting solver's own corrector (an independent
    discretisation: adaptive integration, not collocation) folds at the same speed."""
    config = load_config(TABLE1["slip"])
    shot = trace(config, "apex.speed", 0.30, 0.40, direction="up", max_points=200,
                 targets=[0.335], method="shooting")
    (fold_s,) = shot.specials("fold")
    (fold_c,) = speed_branch.specials("fold")
    assert fold_s["parameter_value"] == pytest.approx(fold_c["parameter_value"], abs=1e-6)
    assert fold_s["stiffness"] == pytest.approx(fold_c["stiffness"], abs=1e-4)
    back = [r for r in shot.rows if r["target"] == 0.335 and r["tangent_lam"] < 0]
    assert back and back[0]["stiffness"] == pytest.approx(HIGH_K_AT_0335, abs=1e-3)


# --- issue 18: its special points by kind, against the scipy step map -------------------

# the scipy map's multipliers at a located point: the row's k and lam carry the
# collocation error (~1e-8), the differences ~1e-6; 1e-4 is far below the distance of the
# next multiplier (> 0.2 at every point checked)
FD_TOL = 1e-4


def _nearest(mu, value):
    return mu[int(np.argmin(np.abs(mu - value)))]


def _rows(branch, special):
    return [(i, r) for i, r in enumerate(branch.rows) if r["special"] == special]


def test_both_period_doublings_of_the_slip_branch_are_found(slip_speed_branch):
    branch = slip_speed_branch
    doublings = _rows(branch, "period_doubling")
    # the second lies inside an unstable stretch (another multiplier is below -1 there)
    assert len(doublings) == 2, [r["parameter_value"] for _, r in doublings]
    for i, row in doublings:
        assert row["kind"] == "-1" and row["status"] == "located"
        lam, k = row["parameter_value"], row["stiffness"]
        assert 0.30 < lam < 0.32
        # located: the package's multiplier is -1 to the location tolerance's effect
        mu = np.asarray(branch.branch.points[i].data["multipliers"])
        assert abs(_nearest(mu, -1.0) + 1.0) < 1e-6
        # independent: the scipy map has a multiplier -1 there...
        assert abs(_nearest(apex_map_multipliers(k, lam), -1.0) + 1.0) < FD_TOL
        # ...and one real multiplier passes -1 between the neighbouring rows
        below = [sum(1 for m in apex_map_multipliers(branch.rows[j]["stiffness"],
                                                  branch.rows[j]["parameter_value"])
                     if abs(m.imag) < 1e-9 and m.real < -1) for j in (i - 1, i + 1)]
        assert abs(below[0] - below[1]) == 1, below
        assert not branch.rows[i - 1]["stable"] and not branch.rows[i + 1]["stable"]


def test_the_plus_one_point_is_a_branch_point_not_a_fold(slip_speed_branch):
    branch = slip_speed_branch
    (i, row), = [(i, r) for i, r in _rows(branch, "branch_point") if r["kind"] == "+1"]
    lam, k = row["parameter_value"], row["stiffness"]
    assert lam == pytest.approx(0.362939, abs=1e-6)
    # the branch goes on through it (a fold has tangent_lam 0 and is its own row)
    assert abs(row["tangent_lam"]) > 1e-2
    (fold,) = branch.specials("fold")
    assert abs(fold["parameter_value"] - lam) > 1e-3
    # independent: the scipy map has a second multiplier 1 (besides the energy's) there,
    # real, and one real multiplier above 1 on one side only
    mu = apex_map_multipliers(k, lam)
    near_one = sorted(mu, key=lambda m: abs(m - 1.0))[:2]
    assert all(abs(m - 1.0) < 10 * FD_TOL for m in near_one), mu
    above = [sum(1 for m in apex_map_multipliers(branch.rows[j]["stiffness"],
                                              branch.rows[j]["parameter_value"])
                 if abs(m.imag) < 1e-9 and m.real > 1 + 1e-3) for j in (i - 1, i + 1)]
    assert sorted(above) == [0, 1], above


def test_specials_have_a_kind_and_no_duplicates(slip_speed_branch):
    specials = [r for r in slip_speed_branch.rows if r["special"]]
    assert {r["special"] for r in specials} == {"branch_point", "fold", "neimark_sacker",
                                                "period_doubling", "end"}
    assert all(r["kind"] for r in specials)
    keys = [(r["special"], round(r["parameter_value"], 8)) for r in specials]
    assert len(keys) == len(set(keys))
    (ns,) = slip_speed_branch.specials("neimark_sacker")
    assert ns["kind"] == "complex"
