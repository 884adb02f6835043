import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
TESTS = Path(__file__).parent
ROOT = TESTS.parent
CONFIGS = ROOT / "configs"
sys.path.insert(0, str(TESTS))

TABLE1 = {
    "slip": CONFIGS / "table1_slip.yaml",
    "slipcop_mu0": CONFIGS / "table1_slipcop_mu0.yaml",
    "slipcop_mu1": CONFIGS / "table1_slipcop_mu1.yaml",
}


@pytest.fixture(scope="session")
def table1_gaits():
    """The three Table 1 configs, each solved once from its default guess."""
    from slipcop_ocp import load_config, solve

    return {name: solve(load_config(path)) for name, path in TABLE1.items()}


def run_cli(*args, cwd=None, timeout=600):
    """Run ``slipcop-ocp`` (as ``python -m slipcop_ocp``) and capture its output."""
    return subprocess.run([sys.executable, "-m", "slipcop_ocp", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


def csv_rows(path) -> list:
    """The rows of a CSV file (``branch.csv``, ``sweep.csv``, ...) as dicts of strings."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def assert_stride_shooting_returns(cfg, x0, tol):
    """The shooting baseline (stride shooting, its own integrator and Newton) started from
    the stride unknowns ``x0`` (``k_r, a[, b_l, b_r]``) converges to them within ``tol``
    in ``k_r`` and the apex offset: ``x0`` is a stride of the equations."""
    from slipcop_ocp.stride_shooting import StrideShootingSolver

    sh = StrideShootingSolver(cfg).solve(cfg, x0=x0)
    assert sh.converged, sh.failure
    assert abs(sh.stiffness - x0[0]) < tol
    assert abs(sh.legs["apex_offset"] - x0[1]) < tol
