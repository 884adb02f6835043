"""Config validation: clear errors naming the file and key, exit code 2, nothing written."""

from pathlib import Path

import pytest
import yaml
from conftest import ROOT, TABLE1, run_cli

from slipcop_ocp.cli import main
from slipcop_ocp.config import ConfigError, config_reference, load_config

BAD = [
    # (changes to the SLIP_COP mu=1 Table 1 config, key named, words of the allowed domain)
    ({"colour": "red"}, "colour", "unknown key"),
    ({"apex": {"speed": 0.335, "height": 0.986, "spead": 1}}, "apex.spead", "unknown key"),
    ({"apex": {"speed": "fast", "height": 0.986}}, "apex.speed", "wrong type"),
    ({"apex": {"speed": 0.335, "height": 1.0}}, "apex.height", "(sin(theta0), 1)"),
    ({"apex": {"speed": 0.335, "height": 0.95}}, "apex.height", "(sin(theta0), 1)"),
    ({"mu": 2}, "mu", "0 or 1"),
    ({"model": "slip"}, "mu", "null"),
    ({"model": "slipp"}, "model", "slip | slip_cop"),
    ({"touchdown_angle_deg": 95}, "touchdown_angle_deg", "(0, 90)"),
    ({"transcription": {"scheme": "chebyshev"}}, "transcription.scheme", "radau | legendre"),
    ({"transcription": {"intervals": [4, 4]}}, "transcription.intervals", "list of three"),
    ({"cop": {"selection": "fixed_apex_speed", "apex_speed": 0.9}}, "cop.apex_speed",
     "a number in"),
    ({"stiffness": {"lower": 50, "upper": 20}}, "stiffness.upper", "stiffness.lower"),
]


def _write(tmp_path, changes):
    raw = yaml.safe_load(Path(TABLE1["slipcop_mu1"]).read_text())
    raw.update(changes)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.mark.parametrize("changes,key,allowed", BAD, ids=[b[1] for b in BAD])
def test_bad_config_is_refused_by_the_api(tmp_path, changes, key, allowed):
    path = _write(tmp_path, changes)
    with pytest.raises(ConfigError) as err:
        load_config(path)
    assert err.value.key == key
    assert str(path) in str(err.value)
    assert allowed in str(err.value)




@pytest.mark.parametrize("changes,key,allowed", BAD[:6], ids=[b[1] for b in BAD[:6]])
def test_bad_config_on_the_command_line(tmp_path, changes, key, allowed, capsys):
    # the command line's own layer, in this process (one real subprocess run below)
    path = _write(tmp_path, changes)
    out = tmp_path / "out"
    assert main(["solve", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"key '{key}'" in err and str(path) in err
    assert not out.exists()


@pytest.mark.parametrize("override,key", [
    ("apex.height=1.5", "apex.height"),
    ("mu=0.5", "mu"),
    ("stiffness.guess=abc", "stiffness.guess"),
    ("solver.nonsense=1", "solver.nonsense"),
    ("noequals", "noequals"),
], ids=["height", "mu", "type", "unknown", "syntax"])
def test_set_overrides_are_validated_like_the_file(tmp_path, override, key, capsys):
    out = tmp_path / "out"
    code = main(["solve", str(TABLE1["slip"] if key != "mu" else TABLE1["slipcop_mu0"]),
                 "--set", override, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert f"key '{key}'" in err
    assert not out.exists()


def test_set_override_changes_the_config():
    cfg = load_config(TABLE1["slip"], ["apex.height=0.99", "transcription.intervals=[4, 5, 6]"])
    assert cfg.apex.height == 0.99
    assert cfg.intervals == (4, 5, 6)


def test_docs_list_every_key():
    doc = (ROOT / "docs" / "config.md").read_text()
    assert config_reference() in doc, \
        "docs/config.md is stale: paste slipcop_ocp.config.config_reference() into it"


# -- issue 11: numbers as users write them, and only finite ones ---------------------------

@pytest.mark.parametrize("text,key,value", [
    ("solver:\n  tol: 1e-10\n", ("solver", "tol"), 1e-10),
    ("solver:\n  tol: 1E-8\n", ("solver", "tol"), 1e-8),
    ("stiffness:\n  upper: 1E+2\n", ("stiffness", "upper"), 100.0),
    ("stiffness:\n  upper: 1e2\n", ("stiffness", "upper"), 100.0),
    ("apex:\n  speed: 3.35e-1\n", ("apex", "speed"), 0.335),
    ("mu: 1.0\n", ("mu",), 1),
], ids=["1e-10", "1E-8", "1E+2", "1e2", "3.35e-1", "mu-1.0"])
def test_scientific_notation_and_integral_floats_in_a_file(tmp_path, text, key, value):
    path = tmp_path / "c.yaml"
    path.write_text("model: slip_cop\nmu: 1\n" + text if key != ("mu",) else
                    "model: slip_cop\n" + text)
    cfg = load_config(path)
    got = cfg
    for part in key:
        got = getattr(got, part)
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("override,key,value", [
    ("solver.tol=1e-8", "tol", 1e-8),
    ("verification.periodicity_tolerance=2E-7", "periodicity_tolerance", 2e-7),
    ("shooting.tol=+1e-12", "tol", 1e-12),
], ids=["solver.tol", "verification", "signed"])
def test_scientific_notation_in_set(override, key, value):
    cfg = load_config(TABLE1["slip"], [override])
    section = getattr(cfg, override.split(".")[0])
    assert getattr(section, key) == value


def test_scientific_notation_in_a_sweep_entry_set(tmp_path):
    raw = yaml.safe_load(Path(TABLE1["slipcop_mu1"]).read_text())
    raw["sweep"] = {"models": [{"model": "slip_cop", "mu": 1.0, "branch": "b",
                                "set": {"solver.tol": "1e-9"}}]}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(raw).replace("'1e-9'", "1e-9"))
    cfg = load_config(path)
    assert cfg.sweep.models[0]["mu"] == 1 and type(cfg.sweep.models[0]["mu"]) is int
    from slipcop_ocp.sweep import entry_config
    assert entry_config(cfg, 0).solver.tol == 1e-9


@pytest.mark.parametrize("override", [
    "apex.speed=.inf", "apex.height=.nan", "physical.gravity_mps2=.inf",
    "physical.leg_length_m=.inf", "stiffness.upper=.inf", "stiffness.guess=.nan",
    "solver.tol=.nan", "cop.apex_speed_fraction=.nan", "touchdown_angle_deg=-.inf",
    "walking_domain.touchdown_angle_coeffs=[0, 0, .inf, 1]", "sweep.walking_speed_max_mps=.inf",
])
def test_non_finite_numbers_are_refused(override):
    key = override.split("=")[0]
    with pytest.raises(ConfigError) as err:
        load_config(TABLE1["slipcop_mu1"], [override, "stiffness.guess=null"]
                    if "guess" not in override else [override])
    assert err.value.key == key
    assert "finite" in str(err.value) or "(0, 90)" in str(err.value)


def test_infinite_stiffness_bound_with_a_scan_is_bad_input_on_the_command_line(tmp_path):
    # used to hang for 10 minutes: the scan simulated k = inf
    out = tmp_path / "o"
    r = run_cli("solve", TABLE1["slipcop_mu1"], "--set", "stiffness.guess=null", "--set",
                "stiffness.upper=.inf", "--out", out, cwd=tmp_path, timeout=60)
    assert r.returncode == 2 and "key 'stiffness.upper'" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists()


@pytest.mark.parametrize("override,key", [
    ("solver.max_iter=1e9", "solver.max_iter"),
    ("shooting.max_iter=1000000000", "shooting.max_iter"),
    ("transcription.intervals=[2, 1000000, 2]", "transcription.intervals"),
    ("transcription.intervals=5000", "transcription.intervals"),
    ("sweep.walking_speed_points=100000000", "sweep.walking_speed_points"),
    ("sweep.heights=100000000", "sweep.heights"),
], ids=["ipopt-iterations", "newton-iterations", "intervals-list", "intervals", "speeds",
        "heights"])
def test_sizes_that_would_run_without_end_are_refused(override, key):
    with pytest.raises(ConfigError) as err:
        load_config(TABLE1["slip"], [override])
    assert err.value.key == key and "1000" in str(err.value)


def test_binary_config_file_is_a_clear_error(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(ConfigError, match="not a text file"):
        load_config(path)
