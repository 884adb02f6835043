"""The speed range of each model from its region boundary (issue 19, item 4).

The region is read off a curve of folds (:mod:`slipcop_ocp.speed_range`); checked here:

- the reading itself against an analytic region (a parabola-shaped curve of folds with
  the gaits on its low-speed side: the heights with gaits at each speed are known in
  closed form), and that the verdict fails when the curve is shifted in speed;
- the SLIP boundary at apex height 1 (the region's highest speed away from the band next
  to sin(theta0)) against an independent integration (``asymmetric_step.periodicity``,
  scipy only, theta0 from Table 2's polynomial written out here): two symmetric gaits
  just below the boundary speed, none just above;
- (slow) the whole SLIP study: a point of the band next to sin(theta0) at a fast speed
  has two symmetric gaits by the same integration, and a point between the band and the
  upper part of the region none; all three models' curves verified.
"""

import json
import math

import numpy as np
import pytest
from asymmetric_step import _rhs, _terminal, periodicity
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from slipcop_ocp import load_config
from slipcop_ocp.claims import PAPER_SPEED_RANGE, speed_range_claims
from slipcop_ocp.config import ConfigError
from slipcop_ocp.report import read_speed_range
from slipcop_ocp.speed_range import (
    column,
    gait_side,
    speed_range,
    study,
    summarize,
    write_results,
)

CONFIG = "configs/paper_sweep.yaml"
SCALE = math.sqrt(9.81)  # sqrt(g L0) of configs/paper_sweep.yaml (L0 = 1 m)
# the speed offset of the independent check: the symmetric residual's minimum moves by
# about dv in k (tests/test_boundary.py), far above the integration error (rtol 1e-12)
DV = 1e-4
HEIGHT_TOL = 1e-7  # |y - y0| at a root of x - f_l: a symmetric gait, not a 2-periodic one


def table2_theta0_deg(v):
    """Table 2: theta0 = 0.36 v^3 + 0.25 v^2 - 0.84 v + 1.57 (rad), in degrees."""
    return math.degrees(0.36 * v ** 3 + 0.25 * v ** 2 - 0.84 * v + 1.57)


def symmetric_gaits(v, y, k_mid, widths=(0.7, 1.4, 2.8)):
    """The symmetric gaits near ``k_mid`` at apex speed ``v``, height ``y`` (theta0 of
    Table 2 at ``v``) by the independent integration: roots of ``r = x - f_l`` bracketed
    on both sides of ``k_mid`` (``r`` of one sign there and of the other at ``k_mid -+ w``:
    the intermediate value theorem), each a gait only if the apex height also returns
    (``|y - y0| < HEIGHT_TOL``: a jump of ``r`` where the apex event changes is no root).
    Returns ``(stiffnesses, the least of sign(r(k_mid)) r over k_mid -+ 1.5)``: positive
    where ``r`` keeps its sign there (no gait near ``k_mid``)."""
    theta = table2_theta0_deg(v)

    def f(k):
        return periodicity(k, 0.0, v, y, theta)[0]

    sign = math.copysign(1.0, f(k_mid))
    for w in widths:
        if sign * f(k_mid - w) < 0 and sign * f(k_mid + w) < 0:
            roots = [brentq(f, k_mid - w, k_mid, xtol=1e-12),
                     brentq(f, k_mid, k_mid + w, xtol=1e-12)]
            return [k for k in roots if abs(periodicity(k, 0.0, v, y, theta)[1])
                    < HEIGHT_TOL], -1.0
    m = minimize_scalar(lambda k: sign * f(k), bounds=(k_mid - 1.5, k_mid + 1.5),
                        method="bounded", options={"xatol": 1e-3})
    return [], m.fun


# -- the reading of a region, against an analytic one ------------------------------

def parabola(shift=0.0, n=81):
    """A curve of folds ``v = 0.40 + shift + 4 (y - 0.97)^2`` (apex units) over heights
    0.94-1, traced downwards in height from y = 1, the seed (status start) at y = 0.98:
    the gaits at lower speeds, as after a branch traced up in speed to its fold."""
    ys = np.linspace(1.0, 0.94, n)
    curve = [{"speed": 0.40 + shift + 4 * (y - 0.97) ** 2, "height": float(y), "k": 30.0,
              "verified": True, "status": "converged", "special": "", "margin": "",
              "in_domain": bool(y >= 0.95)} for y in ys]
    for r in curve:
        r["speed_mps"] = r["speed"] * SCALE
    curve[int(np.argmin(np.abs(ys - 0.98)))]["status"] = "start"
    curve[0]["special"] = "end"
    return curve


def low_edge(v):
    return 0.95  # a flat lower edge of the domain


def test_the_region_of_a_curve_of_folds_is_the_analytic_one():
    curve = parabola()
    points = [(r["speed"], r["height"]) for r in curve]
    side = gait_side(points, next(i for i, r in enumerate(curve) if r["status"] == "start"))
    # left of the curve's nose (v < 0.40): every height; right of it: the heights outside
    # |y - 0.97| < sqrt((v - 0.40) / 4), clipped to the domain [0.95, 1]
    assert column(points, side, 0.30, 0.95) == [(0.95, 1.0)]
    half = math.sqrt(0.001 / 4)
    (lower, upper) = column(points, side, 0.401, 0.95)
    assert lower[0] == 0.95 and abs(lower[1] - (0.97 - half)) < 1e-4
    assert abs(upper[0] - (0.97 + half)) < 1e-4 and upper[1] == 1.0
    # past v = 0.4016 the lower branch runs below the domain: only the top is left
    (upper,) = column(points, side, 0.403, 0.95)
    assert abs(upper[0] - (0.97 + math.sqrt(0.003 / 4))) < 1e-4 and upper[1] == 1.0
    # past both ends of the curve (v > 0.4036, where it leaves its height range): unknown
    assert column(points, side, 0.60, 0.95) is None


def test_the_verdict_fails_on_a_curve_shifted_in_speed():
    # the analytic region's highest speed: the curve at y = 1, v = 0.40 + 4 * 0.03^2 =
    # 0.4036 (1.264 m/s, slow); the paper's SLIP: very slow to slow
    low, high, top, classes, covered, agrees, _ = summarize(parabola(), low_edge, SCALE,
                                                            PAPER_SPEED_RANGE["SLIP"])
    assert covered == ["very slow", "slow"] and agrees
    assert high == {"speed_mps": 0.4036 * SCALE, "height": 1.0, "where": "the y = 1 edge"}
    assert abs(top - 0.4036 * SCALE) < 1e-12 and low["speed_mps"] == 0.70
    assert classes["very slow"]["share"] == 1.0 and 0 < classes["slow"]["share"] < 1
    assert all(c["inconsistent"] == 0 for c in classes.values())
    # the same curve 0.08 (0.25 m/s) faster: the region reaches the normal class
    *_, covered, agrees, _ = summarize(parabola(shift=0.08), low_edge, SCALE,
                                       PAPER_SPEED_RANGE["SLIP"])
    assert covered[-1] == "normal" and not agrees


def test_the_report_judges_the_speed_range_on_the_region_with_the_grid_beside(tmp_path):
    r = dict(zip(("lowest", "highest", "at_height_one_mps", "classes", "covered", "agrees"),
                 summarize(parabola(shift=0.1), low_edge, SCALE, PAPER_SPEED_RANGE["SLIP"])))
    grid_row = {"label": "SLIP", "curve": "SLIP [low_stiffness]", "family": "SLIP",
                "status": "converged", "apex_speed_mps": 1.0, "walking_speed_mps": 1.0,
                "direction": "speed"}
    (claim,) = [c for c in speed_range_claims([grid_row], {"SLIP": r})
                if c.id == "speeds_slip"]
    assert claim.agrees is False and claim.extra["source"] == "region boundary"
    assert "the sweep's grid of three heights: very slow to very slow (1.00-1.00" \
        in claim.ours and claim.extra["grid"]["extra"]["max_mps"] == 1.0
    # a sweep folder's speed_range.json is read; a damaged one is refused by name
    (tmp_path / "speed_range.json").write_text(json.dumps({"models": {"SLIP": r}}))
    assert read_speed_range(tmp_path)["SLIP"]["covered"] == r["covered"]
    (tmp_path / "speed_range.json").write_text(json.dumps({"models": {"SLIP": {}}}))
    with pytest.raises(ConfigError, match="speed_range.json"):
        read_speed_range(tmp_path)
    assert read_speed_range(tmp_path / "missing") is None


def test_a_model_without_a_curve_is_reported_with_its_reason(tmp_path):
    # an objective COP rule leaves the apex COP speed free: no square system, no curve
    config = load_config(CONFIG, ["cop.selection=min_stiffness",
                                  'sweep.models=[{"model": "slip_cop", "mu": 0}]'])
    (r,) = study(config)
    assert r.label == "SLIP_COP, mu = 0" and "cop.selection" in r.failure and not r.agrees
    write_results([r], config, tmp_path / "speed_range.json", tmp_path / "f.png")
    assert not (tmp_path / "f.png").exists()  # nothing to draw
    # the report then judges that model's speed range on the grid alone
    region = read_speed_range(tmp_path)["SLIP_COP, mu = 0"]
    assert speed_range_claims([], {"SLIP_COP, mu = 0": region}) == []


# -- the SLIP boundary at apex height 1, against an independent integration ---------

@pytest.fixture(scope="module")
def slip_top():
    """The SLIP region from the curve over apex heights 0.985-1 only (the seed is at
    0.9856): its boundary speed at height 1."""
    return speed_range(load_config(CONFIG), 0, heights=(0.985, 1.0))


def test_slip_gaits_exist_just_below_the_boundary_speed_at_height_one(slip_top):
    top = next(r for r in slip_top.curve if r["height"] == 1.0)
    assert top["verified"] and slip_top.at_height_one_mps == top["speed_mps"]
    v, k = top["speed"], top["k"]
    below, _ = symmetric_gaits(v - DV, 1.0, k)
    assert len(below) == 2 and below[0] < k < below[1], below
    above, r_min = symmetric_gaits(v + DV, 1.0, k)
    assert above == [] and r_min > 0.1 * DV, (above, r_min)


# -- slow: the whole study ----------------------------------------------------------

@pytest.fixture(scope="module")
def whole_study():
    return {r.label: r for r in study(load_config(CONFIG))}


@pytest.mark.slow
def test_every_model_has_a_verified_curve_and_a_region(whole_study):
    assert set(whole_study) == set(PAPER_SPEED_RANGE)
    for label, r in whole_study.items():
        assert all(p["verified"] for p in r.curve), label
        assert r.covered[0] == "very slow" and r.lowest["speed_mps"] == 0.70, label
        # the one curve decides every speed of the paper's classes
        assert all(c["unknown"] == c["inconsistent"] == 0 for c in r.classes.values())
        assert r.agrees == (tuple(r.covered[::len(r.covered) - 1]) == r.paper), label


def above_the_foot(k, v, y0):
    """``(yd, y - y0)`` where the COM passes above the new stance foot after the step
    from the apex ``(0, v, y0, 0)`` (the phases of ``asymmetric_step.step``, theta0 of
    Table 2 at ``v``): both 0 for a symmetric gait. In the band next to sin(theta0) the
    COM height has further extrema in single stance, so the step is ended by the foot's
    position, not by the first ``yd = 0``. NaN where there is no such step."""
    th = math.radians(table2_theta0_deg(v))
    z, feet = [0.0, v, y0, 0.0], [0.0]
    ends = [_terminal(lambda t, z, *p: z[2] - math.sin(th), -1),
            _terminal(lambda t, z, *p: math.hypot(z[0], z[2]) - 1, 1),
            _terminal(lambda t, z, *p: z[0] - p[1][0], 1)]
    for i, end in enumerate(ends):
        sol = solve_ivp(_rhs, (0.0, 5.0), z, method="DOP853", rtol=1e-12, atol=1e-13,
                        events=end, args=(k, feet))
        if not len(sol.t_events[0]):
            return math.nan, math.nan  # no such step (the COM falls or turns back)
        z = sol.y_events[0][0]
        if i < 2:  # the left foot placed at touchdown; the right one leaves at lift-off
            feet = [0.0, z[0] + math.cos(th)] if i == 0 else feet[1:]
    return z[3], z[2] - y0


def band_gaits(v, y, ks):
    """The stiffnesses of symmetric gaits at ``(v, y)``: the sign changes of ``yd`` above
    the foot over the grid ``ks``, located by brentq, kept where the height returns."""
    r = [above_the_foot(k, v, y)[0] for k in ks]
    roots = [brentq(lambda k: above_the_foot(k, v, y)[0], a, b, xtol=1e-12)
             for a, b, ra, rb in zip(ks[:-1], ks[1:], r[:-1], r[1:]) if ra * rb < 0]
    return [k for k in roots if abs(above_the_foot(k, v, y)[1]) < HEIGHT_TOL]


@pytest.mark.slow
def test_the_band_next_to_sin_theta0_has_gaits_and_the_gap_above_it_none(whole_study):
    r = whole_study["SLIP"]
    lowest = lambda v: math.sin(math.radians(table2_theta0_deg(v)))  # noqa: E731
    *_, (speeds, cols) = summarize(r.curve, lowest, SCALE, r.paper)
    i = int(np.argmin(np.abs(speeds - 1.9)))  # very fast: only the band
    (band,) = cols[i]
    v = speeds[i] / SCALE
    assert band[0] == lowest(v) and band[1] - band[0] < 0.01
    # the curve's lower part near this speed: its fold stiffness; the two gaits of the
    # band lie either side of it
    near = min((p for p in r.curve if p["height"] < 0.96),
               key=lambda p: abs(p["speed"] - v))
    ks = np.linspace(near["k"] - 4, near["k"] + 4, 33)
    gaits = band_gaits(v, 0.5 * (band[0] + band[1]), ks)
    assert len(gaits) == 2 and gaits[0] < near["k"] < gaits[1], gaits
    # between the band and the region's upper part (no gaits of this family): none
    assert band_gaits(v, band[1] + 0.01, ks) == []
