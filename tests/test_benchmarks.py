"""Smoke test of the benchmark (issue 6): ``benchmarks/run.py --quick`` runs end to end
and the two methods it times agree. How fast they are is the benchmark's business,
never a test's (speed targets are measured by the benchmark, reported in its results).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import ROOT

# the quick benchmark takes ~20 s of the 2-core machine: a study, out of the default run
pytestmark = pytest.mark.slow

# The collocation (tol 1e-10, default transcription) and the shooting (Newton to
# 1e-11 on a DOP853 step map at rtol 1e-10) solve the same equations; the collocation's
# discretisation error in k is ~1e-9 (core brief: 2e-9 against independent shooting).
# 1e-6 is three orders above both errors and far below the spacing of coexisting gaits
# (|dk| >= 1.5 at Table 1), so it fails when either method lands on another gait.
AGREE = 1e-6
# The verification's own default periodicity tolerance (verification.periodicity_tolerance)
RESIDUAL = 1e-6


@pytest.fixture(scope="module")
def quick_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick",
                           "--out", str(out)], capture_output=True, text=True, timeout=300,
                          cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc, json.loads((out / "results.json").read_text()), (out / "results.md").read_text()


def test_quick_benchmark_writes_its_tables(quick_results):
    proc, results, md = quick_results
    assert results["mode"] == "quick"
    # the printed table is the Markdown written
    assert md.strip() in proc.stdout
    for section in ("## Targets", "## Engine", "## Single gait", "## Whole sweeps", "## Levers",
                    "## Profile"):
        assert section in md
    # every target has a verdict computed from a measurement
    assert results["targets"] and all(t["met"] in (True, False) for t in results["targets"])


@pytest.mark.parametrize("model", ["slip", "slip_cop_mu0", "slip_cop_mu1"],
                         ids=["slip", "mu0", "mu1"])
def test_methods_agree_on_table1_gaits(quick_results, model):
    g = quick_results[1]["single_gait"][model]
    assert g["both_converged"]
    d = g["difference"]
    assert d["stiffness"] < AGREE
    assert d["cop_speed_touchdown"] < AGREE
    assert d["phase_durations"] < AGREE
    for method in ("collocation", "shooting"):
        assert g[method]["cold"]["residual"]["max"] < RESIDUAL
        assert g[method]["warm"]["converged"] == g[method]["warm"]["runs"]


def test_methods_agree_on_the_quick_sweep(quick_results):
    agreement = quick_results[1]["sweep_agreement"]["quick_sweep.yaml"]
    assert agreement["common_converged"] > 0
    assert agreement["only_first"] == agreement["only_second"] == 0
    assert agreement["max_stiffness_difference"] < AGREE
