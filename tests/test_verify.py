"""`slipcop-ocp verify` on saved results (collocation and shooting), and wrong ones."""

import json

import pytest
from conftest import run_cli

from slipcop_ocp.verify import verify_saved


@pytest.fixture
def saved(tmp_path, table1_gaits):
    from conftest import TABLE1

    from slipcop_ocp import load_config, shoot

    paths = {}
    for name in ("slip", "slipcop_mu1"):
        paths[f"collocation-{name}"] = table1_gaits[name].save(tmp_path / "c" / name)
    paths["shooting-slip"] = shoot(load_config(TABLE1["slip"])).save(tmp_path / "s" / "slip")
    return paths


def _tamper(path, factor):
    data = json.loads(path.read_text())
    data["stiffness"] *= factor
    path.write_text(json.dumps(data))


def test_cli_verify_passes_saved_collocation_and_shooting_results(saved, tmp_path):
    for key in ("collocation-slipcop_mu1", "shooting-slip"):
        r = run_cli("verify", saved[key].parent, cwd=tmp_path)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "passed: periodicity residual" in r.stdout
        assert "max state error" in r.stdout and "phase durations" in r.stdout


def test_stiffness_changed_by_one_percent_fails_with_a_clear_message(saved, tmp_path):
    path = saved["collocation-slip"]
    _tamper(path, 1.01)
    r = run_cli("verify", path, cwd=tmp_path)
    assert r.returncode == 1
    assert "failed: periodicity residual" in r.stdout
    assert "does not return to its apex" in r.stdout
    _, ver = verify_saved(path)
    # a 1 % stiffness error moves the next apex by ~1e-3 (d(x - f)/dk ~ 3e-3 per unit k)
    assert not ver["passed"] and ver["periodicity_residual"] > 1e-4


def test_verify_a_folder_reports_each_result(saved, tmp_path):
    _tamper(saved["shooting-slip"], 0.99)
    r = run_cli("verify", tmp_path, cwd=tmp_path)
    assert r.returncode == 1
    assert "2 of 3 passed" in r.stdout


def test_verify_missing_path_is_bad_input(tmp_path):
    r = run_cli("verify", tmp_path / "nothing", cwd=tmp_path)
    assert r.returncode == 2
    assert "no solution.json" in r.stderr
