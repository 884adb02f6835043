import contextlib
import csv
import dataclasses
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
from slipcop_ocp.cli import main  # noqa: E402  (after the backend is chosen)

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
def table1_solvers():
    """One collocation solver per Table 1 config (built once; other configs of the same
    structure can be solved with them)."""
    from slipcop_ocp import GaitSolver, load_config

    return {name: GaitSolver(load_config(path)) for name, path in TABLE1.items()}


@pytest.fixture(scope="session")
def slip_speed_branch():
    """The SLIP apex-speed branch through Table 1 (height 0.986, theta0 = 76.33 deg), up
    from 0.335 round its fold and back down to 0.30: the issue 18 line, with its +1 point,
    fold, Neimark-Sacker point and two period doublings."""
    from slipcop_ocp import load_config
    from slipcop_ocp.branches import trace

    return trace(load_config(TABLE1["slip"]), "apex.speed", 0.30, 0.40, direction="up",
                 max_points=200, targets=[0.335])


@pytest.fixture(scope="session")
def table1_gaits(table1_solvers):
    """The three Table 1 configs, each solved once from its default guess."""
    from slipcop_ocp import load_config

    return {name: table1_solvers[name].solve(load_config(path))
            for name, path in TABLE1.items()}


def run_cli(*args, cwd=None, timeout=600):
    """Run ``slipcop-ocp`` (as ``python -m slipcop_ocp``) and capture its output."""
    return subprocess.run([sys.executable, "-m", "slipcop_ocp", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


def run_main(*args, cwd=None):
    """``slipcop-ocp ARGS`` in this process (:func:`slipcop_ocp.cli.main`, the code the
    command runs), for the refusals of bad input: the exit code (argparse's ``SystemExit``
    included) and what it printed, as :func:`run_cli` returns them, without the 1.5 s of a
    new interpreter and its imports. An exception that escapes ``main`` fails the test
    (where the command would print a traceback). The end-to-end tests of each command use
    :func:`run_cli`."""
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(a) for a in args])
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
    finally:
        os.chdir(old)
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())


def csv_rows(path) -> list:
    """The rows of a CSV file (``branch.csv``, ``sweep.csv``, ...) as dicts of strings."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def assert_stride_shooting_returns(cfg, x0, tol):
    """The shooting baseline (the stride cycle, its own integrator and Newton) started from
    the stride unknowns ``x0`` (``k_r, a[, b_l, b_r]``) converges to them within ``tol``
    in ``k_r`` and the apex offset: ``x0`` is a stride of the equations."""
    from slipcop_ocp.cycle import steps
    from slipcop_ocp.shooting import ShootingSolver

    # near equal legs with mu = 1 the stride system is ill-conditioned (the shooting's
    # exact Jacobian has condition numbers of a few 1e3 there), so the default integration
    # error (rtol 1e-10) moves k by up to ~7e-8; at rtol 1e-12 by < 1e-9
    cfg = dataclasses.replace(cfg, shooting=dataclasses.replace(cfg.shooting, rtol=1e-12,
                                                                atol=1e-14))
    sh = ShootingSolver(cfg, cycle=steps(2)).solve(cfg, x0=x0)
    assert sh.converged, sh.failure
    assert abs(sh.stiffness - x0[0]) < tol
    assert abs(sh.legs["apex_offset"] - x0[1]) < tol


@pytest.fixture(scope="session")
def cop_frame_gaits(table1_gaits, table1_solvers):
    """Table 1's SLIP_COP gaits seen from frames moving forward (docs/formulation.md, "The
    moving frame"), solved by the Table 1 solvers of the partner's structure:
    ``slip_0230`` (mu = 0 from its COP: SLIP at apex speed 0.230, theta0 76.33 deg),
    ``slip_0230_table2`` (the same with Table 2's theta0 at 0.230), ``mu1_at_rest``
    (mu = 1 at (0.248, 0)) and ``mu1_faster`` (at (0.435, 0.187))."""
    from slipcop_ocp import invariance
    from slipcop_ocp.config import from_dict, to_dict

    mu0, mu1 = table1_gaits["slipcop_mu0"], table1_gaits["slipcop_mu1"]
    slip = invariance.shifted_config(from_dict(mu0.config), mu0.cop_speed_apex, "slip")
    raw = to_dict(slip)
    raw["touchdown_angle_deg"] = "table2"
    at_rest = invariance.shifted_config(from_dict(mu1.config), mu1.cop_speed_apex)
    faster = invariance.shifted_config(from_dict(mu1.config), -0.1)
    slip_solver, mu1_solver = table1_solvers["slip"], table1_solvers["slipcop_mu1"]
    return {"slip_0230": slip_solver.solve(slip),
            "slip_0230_table2": slip_solver.solve(from_dict(raw)),
            "mu1_at_rest": mu1_solver.solve(at_rest), "mu1_faster": mu1_solver.solve(faster)}
