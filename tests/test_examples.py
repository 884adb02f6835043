"""The shipped examples run as a user runs them (small inputs where they take options)."""

import csv
import json
import subprocess
import sys

import pytest
import yaml
from conftest import CONFIGS, ROOT

from slipcop_ocp.config import apply_overrides

EXAMPLES = ROOT / "examples"


def test_solve_one_gait_example(tmp_path):
    fig = tmp_path / "gait.png"
    r = subprocess.run([sys.executable, EXAMPLES / "solve_one_gait.py", "--out", fig],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("converged: k = 11.61")
    assert fig.stat().st_size > 10_000


@pytest.mark.slow  # a sweep and its report (30 s); tests/test_report.py runs the report
def test_reproduce_paper_example_on_a_small_sweep(tmp_path):
    # the quick sweep cut to two speeds, one height and a two-point height line (12
    # gaits): the example's two commands end to end, with the report's checks
    from test_report import SMALL_SWEEP, check_report

    raw = yaml.safe_load((CONFIGS / "quick_sweep.yaml").read_text())
    raw = apply_overrides(raw, SMALL_SWEEP[1::2], "quick_sweep.yaml")
    config = tmp_path / "small_sweep.yaml"
    config.write_text(yaml.safe_dump(raw))
    out = tmp_path / "small"
    r = subprocess.run([sys.executable, EXAMPLES / "reproduce_paper.py", "--config", config,
                        "--out", out, "--jobs", "2"], cwd=tmp_path, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert "partial sweep" not in r.stderr
    with open(out / "sweep.csv", newline="") as fh:  # one row or more per grid point
        assert len({(r["line"], r["point"]) for r in csv.DictReader(fh)}) == 3 * (2 + 2)
    check_report(out, out / "report")
    # the speed ranges judged on the region boundary the example wrote into the run
    assert (out / "speed_range.json").is_file() and (out / "speed_range.png").is_file()
    claims = json.loads((out / "report" / "summary.json").read_text())["claims"]
    (slip,) = [c for c in claims if c["id"] == "speeds_slip"]
    assert slip["extra"]["source"] == "region boundary", slip
