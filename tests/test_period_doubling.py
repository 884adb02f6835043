"""Symmetry breaking of equal legs (issue 13, part 5): the period-2 stride branch at a
period doubling of the SLIP speed branch through the Table 1 gait, by
``slipcop-ocp continue --switch``.

Independent checks: the step's -1 crossing (the step map's Floquet multipliers by the
implicit-function theorem) and the stride system's branch point (the sign of its bordered
determinant) are two computations of one point and must agree; the period-2 strides are
re-simulated (CVODES) and have equal legs but unequal steps; the two halves of the
pitchfork are mirror images (the exchange of the legs: apex offsets of opposite sign, the
same stiffness); the shooting baseline started from a period-2 stride converges to it.
"""

from __future__ import annotations

import pytest
from conftest import TABLE1, assert_stride_shooting_returns, csv_rows

from slipcop_ocp import load_config
from slipcop_ocp.cli import main

METHODS_TOL = 1e-8
# the two detections of the period doubling: each located to LAM_TOL = 1e-9 in the speed
# on its own branch, whose collocations differ (intervals [n1, n2, n3 + n1, n2, n3] of the
# stride against twice [n1, n2, n3]) by the discretisation error, ~1e-9 here
SAME_POINT_TOL = 1e-7


# ~20 s (the switch now also follows the asymmetric branch at the +1 point): slow; the
# default run switches at a period doubling in tests/test_atlas.py (the two detections
# agree, mirror halves) and runs continue --switch in tests/test_branch_switch.py
@pytest.mark.slow
def test_continue_switches_onto_the_period_two_branch(tmp_path):
    out = tmp_path / "speed"
    rc = main(["continue", str(TABLE1["slip"]), "--parameter", "apex.speed", "--range", "0.312",
               "0.38", "--direction", "up", "--switch", "--out", str(out), "--no-progress"])
    assert rc == 0
    steps = csv_rows(out / "branch.csv")
    (pd_index,) = [i for i, r in enumerate(steps)
                   if r["special"] == "period_doubling" and r["kind"] == "-1"]
    lam_pd = float(steps[pd_index]["parameter_value"])
    rows = csv_rows(out / f"period2-{pd_index:04d}" / "branch.csv")
    (head,) = [r for r in rows if r["status"] == "switch"]
    assert abs(float(head["parameter_value"]) - lam_pd) < SAME_POINT_TOL
    assert abs(float(head["stiffness"]) - float(steps[pd_index]["stiffness"])) < 1e-5
    others = [r for r in rows if r is not head]
    assert len(others) >= 4
    for r in others:
        assert r["gait_status"] == "converged", r["note"]
        assert float(r["stiffness_left"]) == pytest.approx(float(r["stiffness"]), rel=1e-12)
    ends = [r for r in others if r["special"] == "end"]
    assert len(ends) == 2  # both halves reach the range's lower end
    a, b = ends
    assert float(a["parameter_value"]) == float(b["parameter_value"]) == 0.312
    assert abs(float(a["apex_offset"]) + float(b["apex_offset"])) < 1e-8
    assert abs(float(a["stiffness"]) - float(b["stiffness"])) < 1e-8
    assert abs(float(a["apex_offset"])) > 1e-3 and float(a["si_step_length_m"]) > 1e-3
    # the shooting baseline from one period-2 stride converges to it
    cfg = load_config(TABLE1["slip"], [f"apex.speed={float(a['parameter_value'])!r}"])
    x0 = [float(a["stiffness"]), float(a["apex_offset"])]
    assert_stride_shooting_returns(cfg, x0, METHODS_TOL)


def test_a_row_that_is_no_period_doubling_is_refused():
    from slipcop_ocp.branches import trace
    from slipcop_ocp.period_doubling import NotOffered, period_two_branch

    cfg = load_config(TABLE1["slipcop_mu1"])
    res = trace(cfg, "apex.speed", 0.33, 0.34, max_points=3)
    with pytest.raises(NotOffered, match="not a period doubling"):
        period_two_branch(res, 1)


@pytest.mark.slow
def test_the_second_period_two_branch_stops_where_its_strides_stop_walking(slip_speed_branch):
    """The period-2 branch of the second period doubling (apex speed 0.3083, inside an
    unstable stretch) comes back from its fold towards strides whose last single stance
    passes an apex before its end: the ``early_apex`` margin (the collocation polynomial's
    vertical speed) ends it there, and every row before is a walking stride by the
    event-driven re-simulation (an independent integration with its own apex event)."""
    from slipcop_ocp.period_doubling import period_doublings, period_two_branch

    pds = period_doublings(slip_speed_branch)
    assert len(pds) == 2
    p2 = period_two_branch(slip_speed_branch, pds[1])
    (bound,) = p2.specials("bound")
    assert bound["margin"] == "early_apex"
    assert bound in (p2.rows[0], p2.rows[-1])  # an end of the branch
    for row, gait in zip(p2.rows, p2.gaits):
        assert gait.converged, (row["parameter_value"], gait.failure)
