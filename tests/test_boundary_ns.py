"""Curves of Neimark-Sacker points in two parameters (issue 19): ``boundary --kind
neimark_sacker``.

The SLIP symmetric branch of Table 1 (theta0 = 76.33 deg, apex height 0.986) has a
Neimark-Sacker point in apex speed at 0.368736883 (the one-parameter engine,
``tests/test_continue.py``), on the high-stiffness gaits (k = 44.2) past the fold: its
pair of step-map multipliers leaves the unit circle there (the SLIP map is not
area-preserving: the pair's modulus is 0.92 on the low-stiffness gaits at that speed,
measured with the scipy map below). The curve in (apex speed, apex height) must pass
through it, and every point of it must be one: the doubled twisted map matrix ``T2(kappa)``
of the full step with a two-dimensional near-kernel, ``|kappa| < 1``, and an independent
integration (``asymmetric_step``: scipy only, central differences of its apex map)
finding a complex pair of modulus 1 with real part ``kappa`` at the curve point and
moduli on either side of 1 at speeds ``DV`` below and above it (the crossing).
"""

import numpy as np
import pytest
from asymmetric_step import apex_map_multipliers, periodic_gait
from conftest import csv_rows, run_cli
from test_boundary import SINGULAR, THETA_DEG, assert_extended_jacobian_is_the_derivative
from test_boundary_pd import (
    REGULAR,
    map_determinants,
    narrow_full_step_curve,
    regular_full_step,
    speed_at,
)

from slipcop_ocp.codim2.boundary import boundary
from slipcop_ocp.codim2.neimark_sacker import KAPPA_MAX, neimark_sacker_matrix
from slipcop_ocp.config import load_config

SLIP = "configs/table1_slip.yaml"
NS_SPEED, NS_HEIGHT = 0.368736883, 0.986  # the Neimark-Sacker point (to 9 digits)
# The curve's rows lie 4e-5 .. 1.5e-4 apart in height on a nearly straight curve; the
# cubic through the four nearest corrected rows reproduces the engine's point (the seed)
# to 1.2e-11 (measured); the engine locates to LAM_TOL = 1e-9 and NS_SPEED is rounded to
# 5e-10. Unlike a period doubling, the seed needs no correction (the full step's own
# pair is the half step's to rounding: g = 4e-13 at the seed, measured).
NS_AGREEMENT = 1e-8
# the judged pair's modulus at a curve point: the collocated map's, 1 to 1e-10 measured
JUDGED_TOL = 1e-8
# the scipy pair at a curve point: central differences with step FD_STEP of an
# integration to rtol 1e-12: noise ~rtol / h = 1e-6 at most, truncation C h^2 (measured
# |mu| - 1 = 8e-10, Re mu - kappa = 3e-9 with h = 1e-6; 4e-8 and 3e-7 with h = 1e-5)
FD_STEP, FD_TOL = 1e-6, 1e-6
# speed offset of the crossing check: the modulus moves by ~15 per unit speed here
# (measured +0.0043 and -0.0049 at -+3e-4 at height 0.9865), far beyond FD_TOL; 1e-3
# above the curve is past the fold at the low end of the range (no gait there)
DV = 3e-4


def complex_pair(mu):
    """The complex pair of three multipliers (the energy's +1 the third)."""
    pair = mu[np.abs(mu.imag) > 1e-9]
    assert pair.size == 2, mu
    return pair[0]


def assert_neimark_sacker_confirmed(speed, height, k, kappa):
    """The independent integration: a complex pair of modulus 1 and real part ``kappa``
    at ``(k, speed, height)``, and the symmetric gaits at ``speed -+ DV`` (found by fsolve
    from ``k``) with the pair's modulus on either side of 1."""
    mu = complex_pair(apex_map_multipliers(k, speed, height, FD_STEP))
    assert abs(abs(mu) - 1.0) < FD_TOL and abs(mu.real - kappa) < FD_TOL, (mu, kappa)
    sides = []
    for v in (speed - DV, speed + DV):
        k_v, a_v = periodic_gait(k, 0.0, v, height, THETA_DEG)
        assert abs(a_v) < 1e-9  # the symmetric gait (apex above the stance foot)
        sides.append(abs(complex_pair(apex_map_multipliers(k_v, v, height, FD_STEP))) - 1)
    assert sides[0] * sides[1] < 0 and min(map(abs, sides)) > 100 * FD_TOL, sides


def assert_rows_are_neimark_sacker_points(rows):
    """Every row: the gait verified, ``T2`` with a two-dimensional near-kernel (its second
    smallest singular value relative to the largest, ``sigma_min_relative``, below
    SINGULAR), the full step's ``Ju`` regular, ``|kappa| < 1`` and the judged gait's pair
    on the unit circle with real part ``kappa``."""
    for r in rows:
        assert r["gait_status"] == "converged", r
        assert float(r["sigma_min_relative"]) < SINGULAR, r
        assert float(r["base_sigma_min_relative"]) > REGULAR, r
        kappa = float(r["kappa"])
        assert abs(kappa) < 1.0, r
        mu = complex_pair(np.array([complex(m) for m in r["multipliers"].split()]))
        assert abs(abs(mu) - 1.0) < JUDGED_TOL and abs(mu.real - kappa) < JUDGED_TOL, r


@pytest.fixture(scope="module")
def narrow_curve(tmp_path_factory):
    """The curve through the Neimark-Sacker point at height 0.986 over [0.9855, 0.9865]."""
    return narrow_full_step_curve(tmp_path_factory, "neimark_sacker")


@pytest.mark.slow  # 3-4 s; the command's own test is test_boundary.py's
def test_boundary_command_follows_a_curve_of_neimark_sacker_points(narrow_curve):
    """The kind end to end through the command (~3 s: one seed, 11 points)."""
    _, rows = narrow_curve
    assert_rows_are_neimark_sacker_points(rows)
    assert abs(speed_at(rows, NS_HEIGHT) - NS_SPEED) < NS_AGREEMENT


@pytest.mark.slow
def test_a_curve_point_is_a_neimark_sacker_point_of_the_independent_integration(narrow_curve):
    _, rows = narrow_curve
    for r in (rows[0], rows[-1]):  # both ends, heights 0.9855 and 0.9865
        assert_neimark_sacker_confirmed(*(float(r[c]) for c in (
            "first_value", "second_value", "stiffness", "kappa")))


@pytest.mark.slow
def test_a_curve_from_a_continue_run_s_neimark_sacker_row(tmp_path):
    run = tmp_path / "run"
    # from the low-stiffness gait at 0.3685 up round the fold (0.3699) and back down
    # through the Neimark-Sacker point on the high-stiffness gaits
    proc = run_cli("continue", SLIP, "--set", "apex.speed=0.3685", "--parameter",
                   "apex.speed", "--range", "0.3685", "0.371", "--out", run, "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (row,) = [i for i, r in enumerate(csv_rows(run / "branch.csv"))
              if r["special"] == "neimark_sacker"]
    out = tmp_path / "curve"
    proc = run_cli("boundary", "--from", run, "--row", str(row), "--kind", "neimark_sacker",
                   "--parameters", "apex.height", "--range", "0.9858", "0.9862", "--out",
                   out, "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "is not the row's" not in proc.stdout  # the seed is the row's point
    rows = csv_rows(out / "curve.csv")
    assert_rows_are_neimark_sacker_points(rows)
    assert abs(speed_at(rows, NS_HEIGHT) - NS_SPEED) < NS_AGREEMENT


def test_the_neimark_sacker_system_s_jacobian_is_its_derivative():
    """The extended system of ``T2(kappa)`` at a regular full step (Table 1's gait at apex
    speed 0.335, kappa = 0.7): its Jacobian in ``(u, lam1, kappa)`` from CasADi's second
    derivatives against central differences; and ``det T2 = det(R_W)^2 det(M^2 - 2 kappa
    M + I)`` (the Schur complement)."""
    cfg, solver, start, base, u = regular_full_step()
    kappa = 0.7
    assert_extended_jacobian_is_the_derivative(base, u, cfg.apex.speed, "neimark_sacker",
                                               [kappa])
    (s_T, d_T), (_, d_R), M = map_determinants(
        cfg, solver, start, lambda tr, w, p: neimark_sacker_matrix(tr, w, p, kappa))
    s_M, d_M = np.linalg.slogdet(M @ M - 2 * kappa * M + np.eye(3))
    assert s_T == s_M and abs(d_T - 2 * d_R - d_M) < 1e-8, (d_T, d_R, d_M)


@pytest.fixture(scope="module")
def wide_curve():
    return boundary(load_config(SLIP), "apex.speed", "apex.height", 0.975, 0.995,
                    kind="neimark_sacker")


@pytest.mark.slow
def test_every_point_of_the_wide_curve_is_a_neimark_sacker_point(wide_curve):
    """Over apex heights 0.975-0.995 the curve reaches the upper end (kappa through 0 to
    -0.15 there: the angle past pi/2); towards low heights it stops at the resonance bound
    (kappa = 0.999 near apex height 0.9819: the pair meets the real axis at +1)."""
    rows = wide_curve.rows
    assert wide_curve.branch.stop_reasons == ["bound", "range"], wide_curve.notes
    assert rows[0]["special"] == "bound" and rows[0]["margin"] == "kappa"
    assert rows[0]["kappa"] == pytest.approx(KAPPA_MAX, abs=1e-9)
    assert rows[-1]["special"] == "end" and rows[-1]["second_value"] == 0.995
    assert min(r["kappa"] for r in rows) < 0 < max(r["kappa"] for r in rows)
    assert_rows_are_neimark_sacker_points([{k: str(v) for k, v in r.items()} for r in rows])
    # the independent integration at three heights along it (closer to the resonance the
    # gait DV above the curve lies past the fold: none there)
    for height in (0.9845, 0.9895, 0.9945):
        r = min(rows, key=lambda r: abs(r["second_value"] - height))
        assert_neimark_sacker_confirmed(r["first_value"], r["second_value"], r["stiffness"],
                                        r["kappa"])


@pytest.mark.slow
def test_a_full_step_config_follows_the_same_curve(narrow_curve):
    """From ``gait.cycle: step`` the seed is the full step's own Neimark-Sacker point (its
    branch traced with the apex offset free) rather than the half step's completed; the
    curve's corrected points are points of one system, so both curves land on the range
    ends at the same speed (to the corrector's tolerance; measured 1e-14)."""
    _, rows = narrow_curve
    step = boundary(load_config(SLIP, ["gait.cycle=step"]), "apex.speed", "apex.height",
                    0.9855, 0.9865, kind="neimark_sacker")
    assert step.branch.stop_reasons == ["range", "range"]
    for a, b in ((rows[0], step.rows[0]), (rows[-1], step.rows[-1])):
        assert float(a["second_value"]) == b["second_value"]
        assert abs(float(a["first_value"]) - b["first_value"]) < 1e-9, (a, b)
        assert abs(float(a["kappa"]) - b["kappa"]) < 1e-8
