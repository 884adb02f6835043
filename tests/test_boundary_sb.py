"""Curves of +1 symmetry-breaking branch points in two parameters (issue 19):
``boundary --kind branch_point``.

The SLIP symmetric branch of Table 1 (theta0 = 76.33 deg, apex height 0.986) has a +1
branch point in apex speed at 0.362938836 where the asymmetric period-1 branch (apex
offset free) leaves transcritically (``tests/test_symmetry_breaking.py``). The curve of
such points in (apex speed, apex height) is followed on the held full step (apex offset
0, its ``y`` closure row dropped; :mod:`slipcop_ocp.codim2.held_step`) with the full
step's own Jacobian as the test matrix. It must pass through that point, and every point
of it must be one: the full step's Jacobian singular there, the held system regular, and
an independent integration (``asymmetric_step``: scipy only) finding a second multiplier
+1 of the apex map (besides the energy's) and the asymmetric gaits (``a != 0``, by
``fsolve`` on ``asymmetric_step.periodicity``) crossing the symmetric ones at the curve's
speed: those with ``a > 0`` on one side, ``a < 0`` on the other.
"""

import numpy as np
import pytest
from asymmetric_step import apex_map_multipliers, periodicity
from conftest import csv_rows, run_cli
from scipy.optimize import fsolve
from test_boundary import SINGULAR, THETA_DEG, assert_extended_jacobian_is_the_derivative
from test_boundary_pd import assert_moved_with_the_cop, narrow_full_step_curve, speed_at

from slipcop_ocp.cli import main
from slipcop_ocp.codim2.boundary import BoundaryFailed, boundary
from slipcop_ocp.codim2.held_step import HeldStepBranchProblem
from slipcop_ocp.config import load_config
from slipcop_ocp.solver import GaitSolver

SLIP = "configs/table1_slip.yaml"
SB_SPEED, SB_HEIGHT = 0.362938836, 0.986  # the +1 symmetry breaking (to 9 digits)
# The half step's +1 (its multiplier, located by Brent to 1e-9) and the full step's
# singular Jacobian on the held step are two computations on one mesh (the half step and
# its mirror image); measured 7e-11 apart at 0.986. SB_SPEED is rounded to 5e-10.
SB_AGREEMENT = 1e-8
# the held system's Jacobian relative to its largest singular value along this curve:
# measured 1.3e-5 .. 1.6e-4 over heights 0.975 .. 0.995 (the least near 0.982, where the
# third multiplier nears +1 too); singular (a fold of the symmetric branch) is at the
# rounding level, the full step's Ju on the curve below 1.4e-16
REGULAR = 1e-6
# the scipy apex map's multipliers by central differences (step FD_STEP, rtol 1e-12
# integration): the second +1 measured 2.9e-7 from 1 at height 0.986 with h = 1e-5 and
# 1e-6 alike (not noise: the rounding of the curve's stiffness in the check); the third
# multiplier is a distinct one (0.75 at 0.986, 0.989 at 0.982, 2.39 at 0.975)
FD_STEP, FD_TOL = 1e-6, 1e-5
# the asymmetric gaits of the integration at a fixed apex offset +-DA, +-2 DA: their
# speeds s(a) = s* + c1 a + c2 a^2 + ..., so the midpoint of s(DA) and s(-DA) is s* +
# c2 DA^2 (measured c2 = 0.667 at 0.986: 6.7e-7, 2.7e-6 at 2 DA) and the Richardson
# extrapolation (4 m(DA) - m(2 DA)) / 3 is s* to O(DA^4): measured 5e-11 from the curve
DA = 1e-3
# the slope of the asymmetric branch (the curve's, from the bifurcation equation) against
# the central difference (s(DA) - s(-DA)) / (2 DA) of the integration: O(DA^2) relative
# (measured 2.5e-5 at 0.9855, 6e-6 at 0.995, 2.2e-4 at 0.975)
SLOPE_TOL = 1e-3


def asymmetric_gait(a, height, guess):
    """``(k, apex speed)`` of the period-1 gait with apex offset ``a`` (fixed, != 0) at
    ``height`` by the independent integration: ``fsolve`` on ``x - f = a``, ``y = y0`` in
    ``(k, speed)`` from ``guess``; its ``xd`` must close by itself (energy). Judged by its
    residual (``fsolve`` may report slow progress at the integration's noise floor)."""
    f = lambda v: periodicity(v[0], a, v[1], height, THETA_DEG)[:2]  # noqa: E731
    sol, *_ = fsolve(f, guess, xtol=1e-13, full_output=True)
    residual = np.abs(periodicity(sol[0], a, sol[1], height, THETA_DEG)).max()
    assert residual < 1e-10, (a, residual)
    return sol


def assert_symmetry_breaking_confirmed(speed, height, k, slope):
    """The independent integration at a curve point: two multipliers +1 (the energy's and
    the crossing), and the asymmetric gaits crossing the symmetric ones at ``speed``, on
    the sides the curve's ``asymmetric_slope`` says (``a > 0`` at ``speed + slope a``)."""
    near_one = np.sort(np.abs(apex_map_multipliers(k, speed, height, FD_STEP) - 1.0))
    assert near_one[1] < FD_TOL and near_one[2] > 100 * FD_TOL, near_one
    middles, point = [], np.array([k, speed])
    near = {}
    for da in (DA, 2 * DA):
        for a in (da, -da):  # from the curve point, at 2 DA along the secant through DA
            guess = point if abs(a) == DA else 2 * near[a / 2] - point
            near[a] = asymmetric_gait(a, height, guess)
        up, down = near[da][1], near[-da][1]
        assert (up - speed) * (down - speed) < 0, (up, down, speed)  # a changes sign
        assert np.sign(up - speed) == np.sign(slope), (up, speed, slope)
        middles.append((up + down) / 2)
        if da == DA:
            assert abs((up - down) / (2 * da) / slope - 1) < SLOPE_TOL, (up, down, slope)
    assert abs((4 * middles[0] - middles[1]) / 3 - speed) < SB_AGREEMENT, middles


def assert_rows_are_symmetry_breakings(rows):
    for r in rows:
        assert r["gait_status"] == "converged", r
        assert abs(float(r["apex_offset"])) < 1e-12, r  # a symmetric gait of the full step
        assert abs(float(r["g"])) < 1e-10, r
        assert float(r["sigma_min_relative"]) < SINGULAR, r  # the full step's Ju
        assert float(r["base_sigma_min_relative"]) > REGULAR, r  # the held system's


@pytest.fixture(scope="module")
def narrow_curve(tmp_path_factory):
    """The curve through the symmetry breaking at height 0.986 over [0.9855, 0.9865]."""
    return narrow_full_step_curve(tmp_path_factory, "branch_point")


@pytest.mark.slow  # 3-4 s; the command's own test is test_boundary.py's
def test_boundary_command_follows_a_curve_of_symmetry_breakings(narrow_curve):
    _, rows = narrow_curve
    assert_rows_are_symmetry_breakings(rows)
    assert abs(speed_at(rows, SB_HEIGHT) - SB_SPEED) < SB_AGREEMENT


def test_a_branch_point_curve_needs_the_symmetric_half_step(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["boundary", SLIP, "--set", "gait.cycle=step", "--kind", "branch_point",
                 "--parameters", "apex.speed", "apex.height", "--range", "0.98", "0.99",
                 "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "key '--kind'" in err and "symmetric_step" in err and "Traceback" not in err
    assert not out.exists()


def test_a_branch_point_curve_from_a_branch_point_not_of_kind_plus_one_is_refused(
        tmp_path, capsys):
    (tmp_path / "branch.csv").write_text(
        "index,parameter,parameter_value,special,kind\n0,apex.speed,0.335,,\n"
        "1,apex.speed,0.36,branch_point,\n")
    out = tmp_path / "out"
    assert main(["boundary", "--from", str(tmp_path), "--row", "1", "--kind", "branch_point",
                 "--parameters", "apex.height", "--range", "0.98", "0.99",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "key '--row'" in err and "a branch_point row of kind +1: (the branch has none)" \
        in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.slow
def test_a_curve_point_is_a_symmetry_breaking_of_the_independent_integration(narrow_curve):
    _, rows = narrow_curve
    for r in (rows[0], rows[-1]):  # the two ends, heights 0.9855 and 0.9865
        assert_symmetry_breaking_confirmed(*(float(r[name]) for name in (
            "first_value", "second_value", "stiffness", "asymmetric_slope")))


@pytest.mark.slow
def test_the_slip_cop_mu0_curve_is_the_slip_curve_moved_with_the_cop(narrow_curve):
    """SLIP_COP with mu = 0 and both COP speeds at 0.105 (Table 1's) is SLIP seen from the
    frame moving with the COP (a Galilean change of frame): its curve of symmetry
    breakings is the SLIP curve moved by 0.105 in apex speed, with the same stiffness and
    the same slope of the asymmetric branch (the apex offset is relative to the COP)."""
    cop = boundary(load_config("configs/table1_slipcop_mu0.yaml"), "apex.speed",
                   "apex.height", 0.9855, 0.9865, kind="branch_point")
    assert_rows_are_symmetry_breakings(cop.rows)
    assert_moved_with_the_cop(cop.rows, narrow_curve[1])
    slopes = {float(r["second_value"]): float(r["asymmetric_slope"]) for r in narrow_curve[1]}
    for r in cop.rows:
        if r["special"] == "end":
            assert abs(r["asymmetric_slope"] / slopes[r["second_value"]] - 1) < 1e-8, r


def test_the_symmetry_breaking_system_s_jacobian_is_its_derivative():
    """The extended system on the held full step at a regular symmetric gait (Table 1's,
    apex speed 0.335): its Jacobian from CasADi's second derivatives (through the
    embedding of the held variables) against central differences; the full step's Ju
    regular there (no symmetry breaking), the held system too."""
    cfg = load_config(SLIP, ["gait.cycle=step"])
    solver = GaitSolver(cfg)
    start = solver.solve(cfg)
    assert start.converged and abs(start.apex_offset) < 1e-12
    base = HeldStepBranchProblem(cfg, "apex.speed", solver)
    u = base.adopt(start)
    curve = assert_extended_jacobian_is_the_derivative(base, u, cfg.apex.speed,
                                                       "branch_point")
    data = curve.point_data(np.append(u, cfg.apex.speed), cfg.apex.height)
    assert data["sigma_min"] / data["sigma_max"] > 1e-6 and data[
        "base_sigma_min_relative"] > REGULAR and data["residual_norm"] < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("key, lo, hi", [("apex.height", 0.98, 0.99),
                                         ("touchdown_angle_deg", 76.0, 78.0)])
def test_a_plus_one_that_breaks_no_symmetry_is_refused(key, lo, hi):
    """The apex-height branch's +1 (0.982749, downwards) and the touchdown angle's
    (77.4157 deg, upwards) have a symmetric mode: the full step's Jacobian stays regular
    there (its determinant keeps its sign), no curve of symmetry breakings starts."""
    second = "apex.speed" if key != "apex.speed" else "apex.height"
    with pytest.raises(BoundaryFailed, match="breaks no symmetry"):
        boundary(load_config(SLIP), key, second, 0.3, 0.4, kind="branch_point",
                 direction="down" if key == "apex.height" else "up", search=(lo, hi))


@pytest.fixture(scope="module")
def wide_curve():
    return boundary(load_config(SLIP), "apex.speed", "apex.height", 0.975, 0.995,
                    kind="branch_point")


@pytest.mark.slow
def test_every_point_of_the_wide_curve_is_a_symmetry_breaking(wide_curve):
    rows = wide_curve.rows
    assert len(rows) > 10, wide_curve.notes
    assert_rows_are_symmetry_breakings(rows)
    for where in (0.0, 0.5, 1.0):
        r = rows[round(where * (len(rows) - 1))]
        assert_symmetry_breaking_confirmed(r["first_value"], r["second_value"],
                                           r["stiffness"], r["asymmetric_slope"])


@pytest.mark.slow
def test_boundary_from_a_continue_runs_plus_one_row(tmp_path):
    """``--from DIR --row N`` at the +1 row of a continue run over the symmetry breaking:
    the curve passes through the run's row."""
    run = tmp_path / "branch"
    proc = run_cli("continue", SLIP, "--parameter", "apex.speed", "--range", "0.355",
                   "0.3645", "--set", "apex.speed=0.36", "--out", run, "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (row,) = [r for r in csv_rows(run / "branch.csv")
              if r["special"] == "branch_point" and r["kind"] == "+1"]
    proc = run_cli("boundary", "--from", run, "--row", row["index"], "--kind",
                   "branch_point", "--parameters", "apex.height", "--range", "0.9855",
                   "0.9865", "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "not the row's" not in proc.stdout
    rows = csv_rows(run / f"boundary-{int(row['index']):04d}" / "curve.csv")
    assert_rows_are_symmetry_breakings(rows)
    assert abs(speed_at(rows, SB_HEIGHT) - float(row["parameter_value"])) < SB_AGREEMENT
