"""The shipped examples run as a user runs them (small inputs where they take options)."""

import subprocess
import sys

from conftest import CONFIGS, ROOT

EXAMPLES = ROOT / "examples"


def test_solve_one_gait_example(tmp_path):
    fig = tmp_path / "gait.png"
    r = subprocess.run([sys.executable, EXAMPLES / "solve_one_gait.py", "--out", fig],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("converged: k = 11.61")
    assert fig.stat().st_size > 10_000


def test_reproduce_paper_example_on_the_quick_sweep(tmp_path):
    out = tmp_path / "quick"
    r = subprocess.run([sys.executable, EXAMPLES / "reproduce_paper.py", "--config",
                        CONFIGS / "quick_sweep.yaml", "--out", out], cwd=tmp_path,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (out / "sweep.csv").exists()
    report = (out / "report" / "report.md").read_text()
    assert "Fig. 6" in report and (out / "report" / "fig6_errors.png").exists()
