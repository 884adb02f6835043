"""Symmetry breaking at +1 (issue 18, item 3): the asymmetric period-1 branch leaving the
SLIP speed branch through Table 1 at apex speed 0.362939, by
:func:`slipcop_ocp.symmetry_breaking.asymmetric_branch`.

Independent checks: the half step's +1 crossing (a multiplier of its step map) and the
full step's branch point (the sign of its bordered determinant, on a system with the apex
offset free) are two computations of one point and must agree; every switched gait is
re-simulated by the judge (event-driven CVODES); one gait of each half is found again by
scipy (tests/asymmetric_step.py: ``solve_ivp`` with its own events and ``fsolve``), and
the mirror image of a gait (the same stiffness, the opposite offset) is shown by that
integration to be no gait: the two halves are not images of each other.
"""

from __future__ import annotations

import pytest
from asymmetric_step import periodic_gait, periodicity
from conftest import TABLE1

from slipcop_ocp import load_config
from slipcop_ocp.branches import trace
from slipcop_ocp.symmetry_breaking import NotOffered, asymmetric_branch, symmetry_breakings

HEIGHT, THETA0_DEG = 0.986, 76.33  # the Table 1 SLIP config's
# the two detections, each located to LAM_TOL = 1e-9 in the speed on its own system; their
# collocations differ (the full step's intervals against the half step's, completed) by
# the discretisation error, and the engine locates the full step's determinant change
# on a corrector path that may land on the crossing branch next to it (measured: 1.4e-8)
SAME_POINT_TOL = 1e-6
# the reference integrates at rtol 1e-12; the collocation's discretisation error in k and
# a at the default transcription is below 1e-9 (tests/test_cycle.py measures ~1e-11)
REFERENCE_TOL = 1e-6
# a gait of the reference closes its apex to rtol; an apex error this large is no gait
NO_GAIT = 1e-4


@pytest.fixture(scope="module")
def speed_switch():
    """The half-step speed branch over [0.3625, 0.3635] (through the +1 point) and the
    asymmetric branch switched onto there."""
    cfg = load_config(TABLE1["slip"], ["apex.speed=0.363"])
    steps = trace(cfg, "apex.speed", 0.3625, 0.3635, direction="both", max_points=20)
    (index,) = symmetry_breakings(steps)
    return steps, index, asymmetric_branch(steps, index)


def test_the_switch_returns_verified_asymmetric_gaits_on_both_halves(speed_switch):
    steps, index, asym = speed_switch
    lam_plus_one = float(steps.rows[index]["parameter_value"])
    assert lam_plus_one == pytest.approx(0.362939, abs=1e-6)  # issue 18's value
    assert asym.ok, asym.notes
    (head,) = [i for i, r in enumerate(asym.rows) if r["status"] == "switch"]
    assert abs(asym.rows[head]["parameter_value"] - lam_plus_one) < SAME_POINT_TOL
    assert asym.rows[head]["stiffness"] == pytest.approx(steps.rows[index]["stiffness"],
                                                         abs=1e-4)
    halves = asym.rows[:head], asym.rows[head + 1:]
    offsets = []
    for half, gaits in zip(halves, (asym.gaits[:head], asym.gaits[head + 1:])):
        assert len(half) >= 3
        for r, g in zip(half, gaits):
            assert r["gait_status"] == "converged", r["note"]
            assert g.converged and g.verification["passed"] and g.period == "step"
        offsets.append([r["apex_offset"] for r in half])
    # one half has a > 0, the other a < 0, and both leave a = 0 (the symmetric gaits)
    (low, high) = sorted(offsets, key=min)
    assert max(low) < 0 < min(high)
    assert min(low) < -1e-3 and max(high) > 1e-3
    # the ends of both halves are the range's ends (the asymmetric gaits exist on both
    # sides of the +1 point: one side below its speed, the other above)
    ends = sorted(r["parameter_value"] for r in asym.rows if r["special"] == "end")
    assert ends == [0.3625, 0.3635]


def test_one_gait_of_each_half_is_a_gait_of_an_independent_integration(speed_switch):
    _, _, asym = speed_switch
    for r in (r for r in asym.rows if r["special"] == "end"):
        xd0 = r["parameter_value"]
        # fsolve from the package's gait rounded to three digits
        k, a = periodic_gait(round(r["stiffness"], 1), round(r["apex_offset"], 3), xd0,
                             HEIGHT, THETA0_DEG)
        assert abs(a) > 1e-3
        assert r["stiffness"] == pytest.approx(k, abs=REFERENCE_TOL)
        assert r["apex_offset"] == pytest.approx(a, abs=REFERENCE_TOL)
        # its mirror image (the same k, the offset reversed) is not a gait
        assert max(abs(periodicity(k, -a, xd0, HEIGHT, THETA0_DEG))) > NO_GAIT


def test_a_row_that_is_no_plus_one_point_is_refused(speed_switch):
    steps, index, asym = speed_switch
    with pytest.raises(NotOffered, match="not a \\+1 branch point"):
        asymmetric_branch(steps, index - 1)  # a regular row
    with pytest.raises(NotOffered, match="not a \\+1 branch point"):
        asymmetric_branch(steps, 0)  # the range's end
    # the switched branch is a full step: no half step to switch from
    with pytest.raises(NotOffered, match="symmetric half step"):
        asymmetric_branch(asym, 0)
