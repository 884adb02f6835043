"""Curves of period doublings in two parameters (issue 19): ``boundary --kind
period_doubling``.

The SLIP symmetric branch of Table 1 (theta0 = 76.33 deg, apex height 0.986) has two
period doublings in apex speed, at 0.316407044 and 0.308325395 (the one-parameter
engine, ``tests/test_continue.py``). The curve of period doublings in (apex speed, apex
height) must pass through the first, and every point of it must be one: the twisted map
matrix of the full step singular there (the collocated step map has a multiplier -1),
the full step's own Jacobian regular (not a fold or branch point), and an independent
integration (``asymmetric_step``: scipy only, central differences of its apex map as in
``tests/test_special_points.py``) finding a multiplier -1 at the curve point and a real
multiplier on either side of -1 at speeds ``DV`` below and above it (the crossing).
"""

import casadi as ca
import numpy as np
import pytest
import scipy.sparse as sp
from asymmetric_step import apex_map_multipliers, periodic_gait
from conftest import csv_rows, run_cli
from test_boundary import CURVE_ROW, SINGULAR, THETA_DEG, assert_extended_jacobian_is_the_derivative

from slipcop_ocp.arclength.linalg import det_sign, factorize
from slipcop_ocp.branches import GaitBranchProblem, trace
from slipcop_ocp.cli import main
from slipcop_ocp.codim2.boundary import boundary
from slipcop_ocp.codim2.twisted import twisted_map_matrix
from slipcop_ocp.config import load_config
from slipcop_ocp.schema import typed_row, validate
from slipcop_ocp.solver import GaitSolver

SLIP = "configs/table1_slip.yaml"
PD_SPEED, PD_HEIGHT = 0.316407044, 0.986  # the first period doubling (to 9 digits)
# The engine's -1 is that of the half step's gait completed to a full step by the map
# rows alone (its closure not imposed, a residual of the discretisation's size); the
# curve's is that of the full step's own periodic collocation. Measured: 9e-11 in speed
# at height 0.986; the engine locates to LAM_TOL = 1e-9, PD_SPEED is rounded to 5e-10.
PD_AGREEMENT = 1e-8
# the full step's Jacobian relative to its largest singular value along this curve:
# ~1e-4 (measured 1.0e-4 .. 1.1e-4); singular (a fold, a branch point) is below 1e-12
REGULAR = 1e-6
# the scipy multiplier nearest -1 at a curve point: central differences with step
# FD_STEP of an integration to rtol 1e-12: noise ~rtol / h <= 1e-6, truncation C h^2 with
# C ~ 1e3 at height 0.986 but up to ~2e6 next to the early-apex bound where the curve
# stops (measured |mu + 1| there: 1.7e-4 with h = 1e-5, 1.9e-6 with h = 1e-6; at 0.986
# 9e-8 and below 1e-8): the collocation's -1 is the integration's to below FD_TOL
FD_STEP, FD_TOL = 1e-6, 1e-5
# speed offset of the crossing check: the multiplier moves by ~16 per unit speed here
# (measured -0.979 and -1.031 at -+1e-3), far beyond FD_TOL; at 3e-3 above it meets the
# next real multiplier (-1.5) and leaves the real axis
DV = 1e-3


def nearest_minus_one(mu):
    return mu[int(np.argmin(np.abs(mu + 1.0)))]


def assert_period_doubling_confirmed(speed, height, k):
    """The independent integration: a multiplier -1 at ``(k, speed, height)``, and the
    symmetric gaits at ``speed -+ DV`` (found by fsolve from ``k``) with a real multiplier
    on either side of -1."""
    mu = apex_map_multipliers(k, speed, height, FD_STEP)
    assert abs(nearest_minus_one(mu) + 1.0) < FD_TOL, mu
    sides = []
    for v in (speed - DV, speed + DV):
        k_v, a_v = periodic_gait(k, 0.0, v, height, THETA_DEG)
        assert abs(a_v) < 1e-9  # the symmetric gait (apex above the stance foot)
        mu = nearest_minus_one(apex_map_multipliers(k_v, v, height, FD_STEP))
        assert abs(mu.imag) < FD_TOL, mu
        sides.append(mu.real + 1.0)
    assert sides[0] * sides[1] < 0 and min(map(abs, sides)) > 100 * FD_TOL, sides


def assert_rows_are_period_doublings(rows):
    """Every row of the curve but one at a bound (where the curve stops: there the full
    step degenerates, see the wide curve's test)."""
    for r in rows:
        if r["special"] == "bound":
            continue
        assert r["gait_status"] == "converged", r
        assert float(r["sigma_min_relative"]) < SINGULAR, r  # the twisted matrix
        assert float(r["base_sigma_min_relative"]) > REGULAR, r  # the full step's Ju
        assert abs(complex(r["multiplier_nearest_minus_one"]) + 1.0) < 1e-6, r


def speed_at(rows, height):
    """The curve's speed at ``height`` by cubic interpolation through the four nearest
    corrected rows (the seed row, the engine's point itself, left out): the points lie
    ~6e-5 apart in height on a curve that is nearly straight there."""
    near = sorted((r for r in rows if r["status"] != "start"),
                  key=lambda r: abs(float(r["second_value"]) - height))[:4]
    y = np.array([float(r["second_value"]) for r in near])
    x = np.array([float(r["first_value"]) for r in near])
    return float(np.polyval(np.polyfit(y - height, x, 3), 0.0))


def narrow_full_step_curve(tmp_path_factory, kind):
    """``(out, rows)`` of ``boundary --kind KIND`` of the Table 1 line in (apex speed,
    apex height) over [0.9855, 0.9865] (the CLI), checked as every such curve: its
    figure written, its rows of the documented schema and of the full step, both range
    ends landed on."""
    out = tmp_path_factory.mktemp(f"boundary_{kind}") / "curve"
    proc = run_cli("boundary", SLIP, "--kind", kind, "--parameters", "apex.speed",
                   "apex.height", "--range", "0.9855", "0.9865", "--out", out,
                   "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"curve of {kind.replace('_', ' ')}s" in proc.stdout
    rows = csv_rows(out / "curve.csv")
    assert (out / "curve.png").stat().st_size > 10_000
    for r in rows:
        assert validate(typed_row(r, CURVE_ROW), CURVE_ROW) == [], r["index"]
        assert int(r["n_segments"]) == 3 and abs(float(r["apex_offset"])) < 1e-9  # full step
    heights = np.array([float(r["second_value"]) for r in rows])
    assert heights.min() == 0.9855 and heights.max() == 0.9865
    return out, rows


@pytest.fixture(scope="module")
def narrow_curve(tmp_path_factory):
    """The curve through the period doubling at height 0.986 over [0.9855, 0.9865]."""
    return narrow_full_step_curve(tmp_path_factory, "period_doubling")


def test_boundary_command_follows_a_curve_of_period_doublings(narrow_curve):
    _, rows = narrow_curve
    assert_rows_are_period_doublings(rows)
    assert abs(speed_at(rows, PD_HEIGHT) - PD_SPEED) < PD_AGREEMENT


def test_a_curve_point_is_a_period_doubling_of_the_independent_integration(narrow_curve):
    _, rows = narrow_curve
    r = max(rows, key=lambda r: float(r["second_value"]))  # the far end, height 0.9865
    assert_period_doubling_confirmed(float(r["first_value"]), float(r["second_value"]),
                                     float(r["stiffness"]))


def log_det(A) -> tuple[int, float]:
    """``(sign, log |det A|)`` of a sparse matrix by its LU factors."""
    lu = factorize(sp.csc_matrix(A))
    return det_sign(lu), float(np.sum(np.log(np.abs(lu.U.diagonal()))))


def regular_full_step():
    """``(config, solver, gait, branch problem in apex speed, u)`` of Table 1's gait as a
    full step at apex speed 0.335 (a regular gait: no multiplier -1 or pair on the
    circle)."""
    cfg = load_config(SLIP, ["gait.cycle=step"])
    solver = GaitSolver(cfg)
    start = solver.solve(cfg)
    assert start.converged
    base = GaitBranchProblem(cfg, "apex.speed", solver)
    return cfg, solver, start, base, base.adopt(start)


def map_determinants(cfg, solver, start, matrix):
    """``((sign, log |det|) of matrix(transcription, w, p), log |det R_W|, M)`` at the gait
    ``start``: ``matrix`` a test matrix's CasADi expression, ``R_W`` the map rows'
    Jacobian, ``M`` the collocated return map the judge reads its multipliers from (by
    the implicit-function theorem)."""
    tr, w, p = solver.transcription, start.warm_start["x"], solver.parameters(cfg)
    w_sym, p_sym = ca.SX.sym("w", w.size), ca.SX.sym("p", p.size)
    T = ca.Function("T", [w_sym, p_sym], [matrix(tr, w_sym, p_sym)])(w, p)
    n_s = len(tr.scalars)
    R_W = tr.map_functions[0](w[n_s:], w[:n_s], p)[1]
    return log_det(T.sparse()), log_det(R_W.sparse()), solver.return_map(cfg, w)


def test_the_period_doubling_system_s_jacobian_is_its_derivative():
    """The extended system of the twisted map matrix at a regular full step (Table 1's
    gait at apex speed 0.335): its Jacobian from CasADi's second derivatives against
    central differences; the twisted matrix regular there (no multiplier -1), and its
    determinant that of the map rows times det(M + I) (the Schur complement)."""
    cfg, solver, start, base, u = regular_full_step()
    curve = assert_extended_jacobian_is_the_derivative(base, u, cfg.apex.speed,
                                                       "period_doubling")
    data = curve.point_data(np.append(u, cfg.apex.speed), cfg.apex.height)
    assert data["sigma_min"] / data["sigma_max"] > 1e-6
    (s_T, d_T), (s_R, d_R), M = map_determinants(cfg, solver, start, twisted_map_matrix)
    s_M, d_M = np.linalg.slogdet(M + np.eye(3))
    assert s_T == s_R * s_M and abs(d_T - d_R - d_M) < 1e-8, (d_T, d_R, d_M)


@pytest.mark.parametrize("kind", ["period_doubling", "neimark_sacker"])
def test_a_full_step_curve_from_a_fold_row_is_refused(tmp_path, capsys, kind):
    (tmp_path / "branch.csv").write_text("index,parameter,parameter_value,special\n"
                                         "0,apex.speed,0.335,\n1,apex.speed,0.36,fold\n")
    out = tmp_path / "out"
    assert main(["boundary", "--from", str(tmp_path), "--row", "1", "--kind", kind,
                 "--parameters", "apex.height", "--range", "0.98", "0.99", "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert "key '--row'" in err and f"a {kind} row: (the branch has none)" in err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize("kind", ["period_doubling", "neimark_sacker"])
def test_a_full_step_curve_of_slip_cop_mu1_is_refused(tmp_path, capsys, kind):
    out = tmp_path / "out"
    assert main(["boundary", "configs/table1_slipcop_mu1.yaml", "--kind", kind,
                 "--parameters", "apex.speed", "apex.height", "--range", "0.98", "0.99",
                 "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "key '--kind'" in err and "mu = 1" in err and "Traceback" not in err
    assert not out.exists()


@pytest.fixture(scope="module")
def wide_curve():
    return boundary(load_config(SLIP), "apex.speed", "apex.height", 0.975, 0.995,
                    kind="period_doubling")


@pytest.mark.slow
def test_every_point_of_the_wide_curve_is_a_period_doubling(wide_curve):
    """Over apex heights 0.975-0.995 the curve reaches the upper end; towards low heights
    (and speeds) it stops where the early-apex margin closes (the COM's vertical speed
    touches 0 before the apex: the full step's apex event degenerates, its Jacobian and
    the map rows' become singular there, so the twisted matrix is singular for that
    reason too and the bound row's multiplier is only near -1)."""
    rows = wide_curve.rows
    assert wide_curve.branch.stop_reasons == ["bound", "range"], wide_curve.notes
    assert rows[0]["special"] == "bound" and rows[0]["margin"] == "early_apex"
    assert rows[-1]["special"] == "end" and rows[-1]["second_value"] == 0.995
    assert len(rows) > 10
    assert_rows_are_period_doublings(rows)


@pytest.mark.slow
@pytest.mark.parametrize("where", [0.0, 0.3, 0.6, 1.0], ids=lambda f: f"fraction-{f}")
def test_wide_curve_points_are_period_doublings_of_the_branch_and_of_the_integration(
        wide_curve, where):
    """At a point of the curve: the symmetric branch in apex speed at that fixed height
    (the one-parameter engine, its stability monitor) has a period doubling at the
    curve's speed (to PD_AGREEMENT), and the independent integration confirms it."""
    rows = [r for r in wide_curve.rows if r["special"] != "bound"]
    r = rows[round(where * (len(rows) - 1))]
    height, speed, k = r["second_value"], r["first_value"], r["stiffness"]
    cfg = load_config(SLIP, [f"apex.height={height!r}", f"apex.speed={speed + 0.004!r}",
                             f"stiffness.guess={k!r}"])
    branch = trace(cfg, "apex.speed", speed - 0.004, speed + 0.005, direction="down",
                   max_points=60)
    doublings = [p["parameter_value"] for p in branch.specials("period_doubling")]
    assert doublings, branch.notes
    assert min(abs(v - speed) for v in doublings) < PD_AGREEMENT, (doublings, speed)
    assert_period_doubling_confirmed(speed, height, k)


@pytest.mark.slow
def test_boundary_from_a_continue_runs_period_doubling_row(tmp_path):
    """``--from DIR --row N`` at the second period doubling (0.308325395): the curve
    starts at the run's row (its neighbour's gait as the start) and passes through it."""
    run = tmp_path / "branch"
    proc = run_cli("continue", SLIP, "--parameter", "apex.speed", "--range", "0.30", "0.40",
                   "--target", "0.335", "--out", run, "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    pds = [r for r in csv_rows(run / "branch.csv") if r["special"] == "period_doubling"]
    assert len(pds) == 2
    row = min(pds, key=lambda r: float(r["parameter_value"]))
    proc = run_cli("boundary", "--from", run, "--row", row["index"], "--kind",
                   "period_doubling", "--parameters", "apex.height", "--range", "0.9855",
                   "0.9865", "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "not the row's" not in proc.stdout
    rows = csv_rows(run / f"boundary-{int(row['index']):04d}" / "curve.csv")
    assert_rows_are_period_doublings(rows)
    assert abs(speed_at(rows, PD_HEIGHT) - float(row["parameter_value"])) < PD_AGREEMENT


@pytest.mark.slow
def test_the_slip_cop_mu0_curve_is_the_slip_curve_moved_with_the_cop(narrow_curve):
    """SLIP_COP with mu = 0 and both COP speeds at 0.105 (Table 1's) is SLIP seen from the
    frame moving with the COP (a Galilean change of frame: the leg forces depend on the
    COM's position relative to the COP only): its curve of period doublings is the SLIP
    curve moved by 0.105 in apex speed, the same stiffness at the same height. Compared
    at the range ends, where both curves land on the same heights."""
    cop = boundary(load_config("configs/table1_slipcop_mu0.yaml"), "apex.speed",
                   "apex.height", 0.9855, 0.9865, kind="period_doubling")
    assert_rows_are_period_doublings(cop.rows)
    assert_moved_with_the_cop(cop.rows, narrow_curve[1])


def assert_moved_with_the_cop(cop_rows, rows):
    """The SLIP_COP mu = 0 curve's ends (``cop_rows``, of a ``BoundaryResult``) are the
    SLIP curve's (``rows`` of its ``curve.csv``) moved by the COP speed 0.105 in apex
    speed, with the same stiffness (to the curves' location, far below PD_AGREEMENT)."""
    ends = {float(r["second_value"]): r for r in rows if r["special"] == "end"}
    assert len(ends) == 2
    for r in cop_rows:
        if r["special"] == "end":
            slip = ends[r["second_value"]]
            for speed in (r["cop_speed_apex"], r["cop_speed_touchdown"]):
                assert speed == pytest.approx(0.105, abs=1e-12)
            assert abs(r["first_value"] - float(slip["first_value"]) - 0.105) < PD_AGREEMENT
            assert abs(r["stiffness"] - float(slip["stiffness"])) < 1e-6


@pytest.mark.slow
def test_a_full_step_config_follows_its_own_period_doubling(narrow_curve):
    """From a full-step config (``gait.cycle: step``) the seed is the full step's own
    period doubling (its branch traced with the monitor: the same collocation as the
    curve's), so the curve from the half step passes through it to the location
    tolerance (1e-9, the engine's; measured 5e-12), closer than through the half step's
    (PD_AGREEMENT: the discretisation of the closure)."""
    step = boundary(load_config(SLIP, ["gait.cycle=step"]), "apex.speed", "apex.height",
                    0.9855, 0.9865, kind="period_doubling")
    assert_rows_are_period_doublings(step.rows)
    _, rows = narrow_curve
    assert abs(speed_at(rows, PD_HEIGHT) - step.seed["first_value"]) < 1e-9
