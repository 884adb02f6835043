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

import numpy as np
import pytest
from asymmetric_step import periodic_gait, periodicity
from conftest import TABLE1

from slipcop_ocp import load_config
from slipcop_ocp.branches import trace
from slipcop_ocp.symmetry_breaking import NotOffered, asymmetric_branch, symmetry_breakings

HEIGHT, THETA0_DEG = 0.986, 76.33  # the Table 1 SLIP config's
# the two detections, each located to LAM_TOL = 1e-9 in the parameter on its own system
# (the half step's multiplier by Brent, the full step's determinant by bisection along
# the half step's gaits completed); both collocations share the mesh of the half step and
# its mirror image (measured: 2.4e-10 in the speed, 1.3e-9 deg in the angle)
SAME_POINT_TOL = 1e-8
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


def assert_switched(steps, index, asym) -> list:
    """The switch at row ``index`` of the half-step branch ``steps``: its branch point
    where the +1 point is, both halves verified gaits (but a ``bound`` row, where a half
    leaves the walking domain), one with a > 0 and one with a < 0. Returns the halves'
    rows."""
    lam_plus_one = float(steps.rows[index]["parameter_value"])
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
            if r["special"] == "bound":  # on the edge of the walking domain: the end
                continue
            assert r["gait_status"] == "converged", r["note"]
            assert g.converged and g.verification["passed"] and g.period == "step"
        offsets.append([r["apex_offset"] for r in half])
    # one half has a > 0, the other a < 0, and both leave a = 0 (the symmetric gaits)
    (low, high) = sorted(offsets, key=min)
    assert max(low) < 0 < min(high)
    assert min(low) < -1e-3 and max(high) > 1e-3
    return halves


def assert_reference(row, parameter):
    """The gait of a switched row is a gait of the independent integration (fsolve from
    it rounded), and its mirror image (the same k, the offset reversed) is not."""
    conditions = {"apex.speed": 0.335, "apex.height": HEIGHT,
                  "touchdown_angle_deg": THETA0_DEG, **row.get("conditions", {}),
                  parameter: row["parameter_value"]}
    at = (conditions["apex.speed"], conditions["apex.height"],
          conditions["touchdown_angle_deg"])
    k, a = periodic_gait(round(row["stiffness"], 1), round(row["apex_offset"], 3), *at)
    assert abs(a) > 1e-3
    assert row["stiffness"] == pytest.approx(k, abs=REFERENCE_TOL)
    assert row["apex_offset"] == pytest.approx(a, abs=REFERENCE_TOL)
    assert max(abs(periodicity(k, -a, *at))) > NO_GAIT


def test_the_switch_returns_verified_asymmetric_gaits_on_both_halves(speed_switch):
    steps, index, asym = speed_switch
    assert float(steps.rows[index]["parameter_value"]) == pytest.approx(0.362939, abs=1e-6)
    assert_switched(steps, index, asym)
    # the ends of both halves are the range's ends (the asymmetric gaits exist on both
    # sides of the +1 point: one half below its speed, the other above)
    ends = sorted(r["parameter_value"] for r in asym.rows if r["special"] == "end")
    assert ends == [0.3625, 0.3635]


def test_one_gait_of_each_half_is_a_gait_of_an_independent_integration(speed_switch):
    _, _, asym = speed_switch
    for row in (r for r in asym.rows if r["special"] == "end"):
        assert_reference(row, "apex.speed")


def test_a_row_that_is_no_plus_one_point_is_refused(speed_switch):
    steps, index, asym = speed_switch
    with pytest.raises(NotOffered, match="not a \\+1 branch point"):
        asymmetric_branch(steps, index - 1)  # a regular row
    with pytest.raises(NotOffered, match="not a \\+1 branch point"):
        asymmetric_branch(steps, 0)  # the range's end
    # the switched branch is a full step: no half step to switch from
    with pytest.raises(NotOffered, match="symmetric half step"):
        asymmetric_branch(asym, 0)


# -- the fuller study (slow) ----------------------------------------------------------

def _switched(config, sets, parameter, lo, hi):
    cfg = load_config(TABLE1[config], sets)
    steps = trace(cfg, parameter, lo, hi, direction="both", max_points=100)
    (index,) = symmetry_breakings(steps)
    return steps, index, asymmetric_branch(steps, index)


@pytest.mark.slow
@pytest.mark.parametrize("parameter, sets, lo, hi", [
    ("touchdown_angle_deg", ["apex.speed=0.365", "touchdown_angle_deg=77.35"], 77.0, 77.7),
    ("apex.height", ["apex.speed=0.3635", "apex.height=0.99", "stiffness.guess=36.2"],
     0.988, 0.992),
])
def test_the_switch_in_the_angle_and_the_height(parameter, sets, lo, hi):
    """Branches in the touchdown angle and the apex height through the surface of +1
    points (near apex speed 0.363): the same switch, checked the same way."""
    steps, index, asym = _switched("slip", sets, parameter, lo, hi)
    fixed = dict(s.split("=") for s in sets if not s.startswith(("stiffness", parameter)))
    for half in assert_switched(steps, index, asym):
        row = dict(half[0] if half[0]["special"] == "end" else half[-1])
        row["conditions"] = {key: float(value) for key, value in fixed.items()}
        assert_reference(row, parameter)


@pytest.mark.slow
def test_slipcop_mu0_is_slip_in_the_frame_of_its_cops():
    """SLIP_COP mu = 0 with a fixed apex COP speed b: the COPs move at b throughout, and
    in their frame the model is SLIP at apex speed v - b (Galilean invariance, exact for
    the collocation too): its +1 point and its asymmetric gaits are SLIP's, shifted by b."""
    b = load_config(TABLE1["slipcop_mu0"]).cop.apex_speed
    slip = _switched("slip", ["apex.speed=0.363"], "apex.speed", 0.3625, 0.3635)
    cop = _switched("slipcop_mu0", [f"apex.speed={0.363 + b!r}"], "apex.speed", 0.3625 + b,
                    0.3635 + b)
    assert_switched(*cop)
    (s_steps, s_index, s_asym), (c_steps, c_index, c_asym) = slip, cop
    assert (c_steps.rows[c_index]["parameter_value"] - b
            == pytest.approx(s_steps.rows[s_index]["parameter_value"], abs=1e-8))
    s_ends = sorted((r for r in s_asym.rows if r["special"] == "end"),
                    key=lambda r: r["parameter_value"])
    c_ends = sorted((r for r in c_asym.rows if r["special"] == "end"),
                    key=lambda r: r["parameter_value"])
    assert len(s_ends) == len(c_ends) == 2
    for s_row, c_row in zip(s_ends, c_ends):
        assert c_row["parameter_value"] - b == pytest.approx(s_row["parameter_value"],
                                                             abs=1e-12)
        assert c_row["stiffness"] == pytest.approx(s_row["stiffness"], abs=1e-8)
        assert c_row["apex_offset"] == pytest.approx(s_row["apex_offset"], abs=1e-8)


@pytest.mark.slow
def test_slipcop_mu0_in_its_apex_cop_speed():
    """The same identity in the fourth parameter: at apex speed v the SLIP_COP mu = 0 gaits
    in the apex COP speed b are SLIP's at v - b, so the +1 point lies at b = v - (SLIP's +1
    speed); the switch there gives both halves."""
    v = 0.468
    slip = trace(load_config(TABLE1["slip"], ["apex.speed=0.363"]), "apex.speed", 0.3625,
                 0.3635, direction="both", max_points=20)
    (s_index,) = symmetry_breakings(slip)
    cop = _switched("slipcop_mu0", [f"apex.speed={v}", "cop.apex_speed=0.105"],
                    "cop.apex_speed", 0.1, 0.11)
    assert_switched(*cop)
    steps, index, _ = cop
    assert steps.rows[index]["parameter_value"] == pytest.approx(
        v - slip.rows[s_index]["parameter_value"], abs=1e-8)


@pytest.mark.slow
def test_the_table1_speed_branch_has_one_symmetry_breaking_and_refuses_the_others():
    """The speed branch through Table 1 over [0.30, 0.40]: one +1 branch point (its fold,
    Neimark-Sacker point and period doubling are no symmetry breaking and are refused);
    the half of the asymmetric branch above 0.3629 is the one tests/test_cycle.py checks
    at 0.366 (it reaches past it), each of its gaits re-simulated."""
    steps = trace(load_config(TABLE1["slip"]), "apex.speed", 0.30, 0.40, direction="both")
    (index,) = symmetry_breakings(steps)
    for i, r in enumerate(steps.rows):
        if r["special"] in ("fold", "period_doubling", "neimark_sacker"):
            with pytest.raises(NotOffered, match="not a \\+1 branch point"):
                asymmetric_branch(steps, i)
    assert {"fold", "period_doubling"} <= {r["special"] for r in steps.rows}
    asym = asymmetric_branch(steps, index)
    halves = assert_switched(steps, index, asym)
    upper = max(halves, key=lambda h: max(r["parameter_value"] for r in h))
    assert max(r["parameter_value"] for r in upper) > 0.366
    assert all(r["apex_offset"] < 0 for r in upper)


@pytest.mark.slow
def test_a_plus_one_point_whose_mode_is_symmetric_has_no_asymmetric_branch():
    """On the touchdown-angle branch through Table 1 a multiplier passes +1 at 77.416 deg
    with a symmetric mode (at the crossing it meets the trivial multiplier of the energy):
    the full step is regular there, no asymmetric branch crosses, and the switch says so
    (ok False). The independent integration agrees: the Jacobian of its periodicity in
    (k, a) keeps its sign and size across the point."""
    steps = trace(load_config(TABLE1["slip"], ["touchdown_angle_deg=77.4"]),
                  "touchdown_angle_deg", 77.0, 78.0, direction="both")
    (index,) = symmetry_breakings(steps)
    asym = asymmetric_branch(steps, index)
    assert not asym.ok
    assert any("no branch point on the full-step branch" in n for n in asym.notes)
    h = 1e-6
    dets = []
    for row in (steps.rows[index - 1], steps.rows[index + 1]):
        at = (0.335, HEIGHT, row["parameter_value"])
        k, a = periodic_gait(row["stiffness"], 0.0, *at)
        J = np.column_stack([(periodicity(k + h * e[0], a + h * e[1], *at)[:2]
                              - periodicity(k - h * e[0], a - h * e[1], *at)[:2]) / (2 * h)
                             for e in np.eye(2)])
        dets.append(np.linalg.det(J))
    assert dets[0] * dets[1] > 0 and min(map(abs, dets)) > 0.1 * max(map(abs, dets))


@pytest.mark.slow
def test_shooting_branches_and_slipcop_mu1_are_refused():
    shot = trace(load_config(TABLE1["slip"]), "apex.speed", 0.33, 0.34, max_points=3,
                 method="shooting")
    with pytest.raises(NotOffered, match="traced by collocation"):
        asymmetric_branch(shot, 1)
    mu1 = trace(load_config(TABLE1["slipcop_mu1"]), "apex.speed", 0.33, 0.34, max_points=3)
    with pytest.raises(NotOffered, match="mu = 1"):
        asymmetric_branch(mu1, 1)
