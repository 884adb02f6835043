"""Gaits beyond Table 1: a stable walking gait, the stiffness scan for SLIP_COP, and the
Legendre transcription (solved once for the module).

Independent facts used:

- Geyer, Seyfarth & Blickhan (2006), Proc. R. Soc. B 273, "Compliant leg behaviour
  explains basic dynamics of walking and running": the SLIP walking gait at touchdown
  angle 69 deg with apex state y0 = 0.9708347, xd0 = 0.3502389 (units L0, sqrt(g L0)) on
  its lowest-stiffness branch is asymptotically stable (all non-trivial Floquet
  multipliers inside the unit circle).
- The independent shooting values of the Table 1 gaits (README): SLIP_COP mu = 0 with
  apex COP speed 0.105, k = 13.4358; mu = 1 with 0.087, k = 11.6116.
"""

import numpy as np
import pytest
import reference_step
from conftest import TABLE1

from slipcop_ocp import load_config, shoot, solve
from slipcop_ocp.config import from_dict

GEYER = {"model": "slip", "touchdown_angle_deg": 69.0,
         "apex": {"speed": 0.3502389, "height": 0.9708347},
         # The default scan (stiffness.guess null) lands on the next branch, k = 19.09
         # (multipliers of modulus 1.023: unstable); the lowest-stiffness gait, k = 17.84,
         # is what the guesses 6, 9, 12, 15 and 18 all converge to; so the guess is given.
         "stiffness": {"guess": 15.0}}


@pytest.mark.parametrize("method", [solve, shoot], ids=["collocation", "shooting"])
def test_geyer_walking_gait_is_stable(method):
    gait = method(from_dict(GEYER, source="Geyer et al. 2006"))
    assert gait.converged, gait.failure
    assert 15 < gait.stiffness < 20  # the low branch (relative stiffness k L0 / (m g))
    assert gait.stable is True
    moduli = sorted(abs(complex(re, im)) for re, im in gait.floquet_multipliers)
    # SLIP conserves energy: one trivial multiplier 1; the others strictly inside
    assert moduli[-1] == pytest.approx(1.0, abs=1e-6)
    assert all(m < 1 - 1e-3 for m in moduli[:-1])


def test_geyer_gait_is_the_same_by_both_methods():
    cfg = from_dict(GEYER, source="Geyer et al. 2006")
    a, b = solve(cfg), shoot(cfg)
    assert b.stiffness == pytest.approx(a.stiffness, abs=1e-6)
    np.testing.assert_allclose(b.phase_durations, a.phase_durations, atol=1e-6)


@pytest.mark.parametrize("name,k", [
    pytest.param("slipcop_mu0", 13.4358, id="mu0", marks=pytest.mark.slow),
    pytest.param("slipcop_mu1", 10.1153, id="mu1")])
def test_stiffness_scan_for_slip_cop(name, k):
    # stiffness.guess null: the bounds [5, 80] are scanned by simulation and the lowest
    # root taken; for mu = 0 the coexisting gaits are 13.44 and 55.81, for mu = 1 (the
    # plane (k, fd_l) scanned: cop.touchdown_speed_guess is null too) 10.1153 (fd_l 0.423),
    # 11.6116, 60.887 and 64.960 (issue 2's independent shooting code, tests/test_table1.py)
    cfg = load_config(TABLE1[name], ["stiffness.guess=null"])
    assert cfg.stiffness.guess is None
    gait = solve(cfg)
    assert gait.converged, gait.failure
    assert gait.stiffness == pytest.approx(k, abs=1e-3)
    assert gait.verification["periodicity_residual"] <= 1e-6
    lo, hi = gait.cop_bounds
    assert lo <= gait.cop_speed_touchdown <= hi
    # an independent integration of the step (the tests' implicit Radau re-implementation)
    error, _ = reference_step.resimulate(gait)
    assert np.max(np.abs(error)) < 1e-7


@pytest.fixture(scope="module")
def legendre_gait():
    """The Table 1 SLIP_COP mu = 1 gait by Gauss-Legendre collocation, solved once."""
    return solve(load_config(TABLE1["slipcop_mu1"], ["transcription.scheme=legendre"]))


def test_legendre_transcription_finds_the_table1_gait(legendre_gait):
    assert legendre_gait.converged, legendre_gait.failure
    assert legendre_gait.config["transcription"]["scheme"] == "legendre"
    assert legendre_gait.stiffness == pytest.approx(11.6116, abs=1e-3)
    assert legendre_gait.cop_speed_touchdown == pytest.approx(0.18818, abs=1e-4)


def test_legendre_and_radau_agree(legendre_gait, table1_gaits):
    radau = table1_gaits["slipcop_mu1"]
    # both transcriptions are of high order on the same intervals: their discretisation
    # errors (~1e-9 in k) are far below 1e-6
    assert legendre_gait.stiffness == pytest.approx(radau.stiffness, abs=1e-6)
    np.testing.assert_allclose(legendre_gait.phase_durations, radau.phase_durations,
                               atol=1e-6)
    assert legendre_gait.verification["max_state_error"] < 1e-5
