"""`slipcop-ocp solve` end to end: files, schema, exit codes."""

import csv
import json
import os
import stat

import pytest
from conftest import ROOT, TABLE1, run_cli, run_main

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


def test_nlp_is_built_once_and_resolved_warm(monkeypatch):
    import casadi

    from slipcop_ocp import GaitSolver, load_config

    built = []
    real = casadi.nlpsol

    def counting_nlpsol(*args, **kwargs):
        built.append(args[:2])
        return real(*args, **kwargs)

    monkeypatch.setattr(casadi, "nlpsol", counting_nlpsol)
    cfg = load_config(TABLE1["slipcop_mu1"])
    solver = GaitSolver(cfg)
    first = solver.solve(cfg)
    neighbour = solver.solve(cfg.with_apex(speed=0.34), warm_start=first.warm_start)
    after_two = len(built)
    assert 1 <= after_two <= 2  # one cold and at most one warm-start NLP
    third = solver.solve(cfg.with_apex(speed=0.345), warm_start=neighbour.warm_start)
    again = solver.solve(cfg)
    assert len(built) == after_two  # no rebuild for further warm or cold solves
    assert neighbour.status == third.status == again.status == "converged"
    assert neighbour.solver_status == "Newton_Converged"  # a warm step is a Newton correction
    assert abs(neighbour.stiffness - first.stiffness) < 2.0  # same branch, a nearby gait
    assert again.stiffness == pytest.approx(first.stiffness, rel=1e-9)


# -- issue 11: output folders ------------------------------------------------------------

@pytest.fixture
def no_solve(monkeypatch):
    """Make solving fail loudly: the checks of the output folder must come first."""
    import slipcop_ocp.shooting
    import slipcop_ocp.solver

    def refuse(config):
        raise AssertionError("solved before the output folder was checked")

    monkeypatch.setattr(slipcop_ocp.solver, "solve", refuse)
    monkeypatch.setattr(slipcop_ocp.shooting, "shoot", refuse)


@pytest.mark.parametrize("command", ["solve", "shoot"])
def test_existing_run_folder_is_refused_before_solving(command, tmp_path, table1_gaits,
                                                       no_solve, capsys):
    from slipcop_ocp.cli import EXIT_BAD_INPUT, main

    out = tmp_path / "run"
    table1_gaits["slip"].save(out)
    before = {n: (out / n).read_bytes() for n in ("solution.json", "trajectory.csv")}
    code = main([command, str(TABLE1["slipcop_mu1"]), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT
    assert "holds solution.json and trajectory.csv" in err and "--overwrite" in err
    assert {n: (out / n).read_bytes() for n in before} == before


def test_overwrite_replaces_the_run_folder(tmp_path, table1_gaits, capsys):
    from slipcop_ocp.cli import EXIT_OK, main

    out = tmp_path / "run"
    table1_gaits["slip"].save(out)
    assert main(["solve", str(TABLE1["slipcop_mu1"]), "--out", str(out), "--overwrite"]) \
        == EXIT_OK
    sol = json.loads((out / "solution.json").read_text())
    assert sol["model"] == "slip_cop" and sol["mu"] == 1


def _unwritable(tmp_path, kind):
    if kind == "existing-file":
        path = tmp_path / "afile"
        path.write_text("x")
        return path, "exists and is not a folder"
    if kind == "under-a-file":
        (tmp_path / "afile").write_text("x")
        return tmp_path / "afile" / "run", "cannot be written"
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    return folder / "run", "cannot be written"


@pytest.mark.parametrize("kind", ["existing-file", "under-a-file", "read-only"])
@pytest.mark.parametrize("command", ["solve", "shoot"])
def test_unusable_out_is_bad_input_before_solving(command, kind, tmp_path, no_solve, capsys):
    from slipcop_ocp.cli import EXIT_BAD_INPUT, main

    out, words = _unwritable(tmp_path, kind)
    code = main([command, str(TABLE1["slip"]), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT
    assert str(out) in err and "key '--out'" in err and words in err


def test_compare_and_sweep_out_naming_a_file_is_bad_input(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    example = ROOT / "examples" / "shooting_baseline_results.csv"
    r = run_main("compare", example, example, "--out", afile, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "not a folder" in r.stderr
    r = run_main("sweep", ROOT / "configs" / "quick_sweep.yaml", "--out", afile, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert afile.read_text() == "x"
    (tmp_path / "sw").mkdir()
    # one row: a table without rows is refused before --out is looked at (issue 22)
    (tmp_path / "sw" / "sweep.csv").write_text("row_id,status,model,apex_speed\n"
                                               "r1,converged,slip,0.335\n")
    r = run_main("report", tmp_path / "sw", "--out", afile, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "not a folder" in r.stderr and afile.read_text() == "x"


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o077], ids=["022", "027", "077"])
def test_saved_files_respect_the_umask(tmp_path, table1_gaits, umask):
    old = os.umask(umask)
    try:
        table1_gaits["slip"].save(tmp_path / "run")
        with open(tmp_path / "other.txt", "w") as fh:  # any other output
            fh.write("x")
    finally:
        os.umask(old)
    expected = 0o666 & ~umask
    assert stat.S_IMODE((tmp_path / "other.txt").stat().st_mode) == expected
    for name in ("solution.json", "trajectory.csv"):
        assert stat.S_IMODE((tmp_path / "run" / name).stat().st_mode) == expected, name
