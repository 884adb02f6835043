"""`slipcop-ocp solve` end to end: files, schema, exit codes."""

import csv
import json

from conftest import TABLE1, run_cli

REQUIRED = ["model", "mu", "method", "status", "solver_status", "iterations", "solve_time_s",
            "apex_speed", "apex_height", "touchdown_angle_rad", "stiffness", "cop_speed_apex",
            "cop_speed_touchdown", "phase_durations", "periodicity_error", "package_version",
            "config", "verification"]




def test_solve_writes_solution_and_trajectory(tmp_path):
    out = tmp_path / "t1"
    r = run_cli("solve", TABLE1["slipcop_mu1"], "--out", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "converged" in r.stdout and "k=11.61" in r.stdout
    sol = json.loads((out / "solution.json").read_text())
    for key in REQUIRED:
        assert key in sol, key
    assert sol["method"] == "collocation" and sol["model"] == "slip_cop" and sol["mu"] == 1
    assert len(sol["phase_durations"]) == 3 and len(sol["periodicity_error"]) == 5
    assert sol["config"]["cop"]["apex_speed"] == 0.087
    with open(out / "trajectory.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["t", "phase", "x", "xd", "y", "yd", "f_r", "fd_r", "f_l", "fd_l",
                             "F_r", "F_l"]
    assert {r["phase"] for r in rows} == {"1", "2", "3"}
    t = [float(r["t"]) for r in rows]
    assert t == sorted(t)
    # trajectory.csv keeps 12 significant digits
    assert abs(t[-1] - sum(sol["phase_durations"])) < 1e-10
    # swing legs carry no force
    assert all(float(r["F_l"]) == 0.0 for r in rows if r["phase"] == "1")
    assert all(float(r["F_r"]) == 0.0 for r in rows if r["phase"] == "3")


def test_failed_solve_is_written_and_exits_1(tmp_path):
    out = tmp_path / "fail"
    r = run_cli("solve", TABLE1["slip"], "--set", "solver.max_iter=1", "--out", out, cwd=tmp_path)
    assert r.returncode == 1
    sol = json.loads((out / "solution.json").read_text())
    assert sol["status"] == "failed"
    assert sol["solver_status"] == "Maximum_Iterations_Exceeded"
    assert sol["failure"].startswith("solver:")


def test_nlp_is_built_once_and_resolved_warm():
    from slipcop_ocp import GaitSolver, load_config

    cfg = load_config(TABLE1["slipcop_mu1"])
    solver = GaitSolver(cfg)
    first = solver.solve(cfg)
    nlp = solver._solvers[False]
    neighbour = solver.solve(cfg.with_apex(speed=0.34), warm_start=first.warm_start)
    assert solver._solvers[False] is nlp  # no rebuild
    assert neighbour.status == "converged"
    assert neighbour.solver_status == "Newton_Converged"  # a warm step is a Newton correction
    assert abs(neighbour.stiffness - first.stiffness) < 2.0  # same branch, a nearby gait
