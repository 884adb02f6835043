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


# -- issue 11: damaged files are bad input (exit 2), reported one by one ----------------------

DAMAGED = {
    "truncated": lambda text: text[: len(text) // 2],
    "empty": lambda text: "",
    "list": lambda text: "[1, 2, 3]\n",
    "version": lambda text: text.replace('"schema_version": 1', '"schema_version": 99'),
    "no-stiffness": lambda text: json.dumps({k: v for k, v in json.loads(text).items()
                                             if k != "stiffness"}),
}


@pytest.mark.parametrize("damage", list(DAMAGED), ids=list(DAMAGED))
def test_damaged_solution_is_a_clear_load_error(saved, damage):
    from slipcop_ocp.result import ResultFileError, load_result

    path = saved["collocation-slip"]
    path.write_text(DAMAGED[damage](path.read_text()))
    with pytest.raises(ResultFileError) as err:
        load_result(path)
    assert str(path) in str(err.value)
    expected = {"truncated": "not valid JSON", "empty": "empty file",
                "list": "expected a JSON object", "version": "unknown schema version 99",
                "no-stiffness": "missing required field 'stiffness'"}[damage]
    assert expected in str(err.value)


def test_verify_tree_reports_every_file_and_lists_the_unreadable(saved, tmp_path, capsys):
    from slipcop_ocp.cli import EXIT_BAD_INPUT, main

    bad = {}
    for name in ("truncated", "empty", "list"):
        folder = tmp_path / "bad" / name
        folder.mkdir(parents=True)
        text = saved["collocation-slip"].read_text()
        bad[name] = folder / "solution.json"
        bad[name].write_text(DAMAGED[name](text))
    code = main(["verify", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == EXIT_BAD_INPUT
    for path in list(saved.values()) + list(bad.values()):
        assert f"{path}:" in out  # every file reported, the good ones verified
    assert out.count("passed: periodicity residual") == 3
    assert "3 of 6 passed, 0 failed, 3 unreadable" in out
    assert "3 of 6 file(s) could not be read" in err
    for path in bad.values():
        assert str(path) in err


def test_cli_verify_truncated_file_exits_2_without_traceback(saved, tmp_path):
    path = saved["shooting-slip"]
    path.write_text(path.read_text()[:100])
    r = run_cli("verify", path, cwd=tmp_path)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and "not valid JSON" in r.stderr
