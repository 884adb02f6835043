"""The shipped examples run as a user runs them (small inputs where they take options)."""

import subprocess
import sys

import yaml
from conftest import CONFIGS, ROOT

EXAMPLES = ROOT / "examples"


def test_solve_one_gait_example(tmp_path):
    fig = tmp_path / "gait.png"
    r = subprocess.run([sys.executable, EXAMPLES / "solve_one_gait.py", "--out", fig],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("converged: k = 11.61")
    assert fig.stat().st_size > 10_000


def test_reproduce_paper_example_on_a_small_sweep(tmp_path):
    # the quick sweep cut to one model, two speeds and one height (two gaits): the example's
    # two commands run end to end; the sweep and the report are tested in their own files
    raw = yaml.safe_load((CONFIGS / "quick_sweep.yaml").read_text())
    raw["sweep"].update(models=[raw["sweep"]["models"][1]], walking_speed_points=2,
                        walking_speed_max_mps=1.05, heights=[0.5], height_lines=[])
    config = tmp_path / "small_sweep.yaml"
    config.write_text(yaml.safe_dump(raw))
    out = tmp_path / "small"
    r = subprocess.run([sys.executable, EXAMPLES / "reproduce_paper.py", "--config", config,
                        "--out", out, "--jobs", "1"], cwd=tmp_path, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert len((out / "sweep.csv").read_text().splitlines()) == 1 + 2
    report = (out / "report" / "report.md").read_text()
    assert "Fig. 6" in report and (out / "report" / "fig6_errors.png").exists()
