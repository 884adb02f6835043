"""Special points by kind, whatever the stability (issue 18).

Two independent sources: an analytic map whose multipliers are known functions of lam
(crossings of every kind, two in one step, one inside an unstable stretch, a crossing
next to a collision of a pair with the real axis), and central finite differences of an
independent scipy integration of the step (``tests/asymmetric_step.py``: DOP853, its own
events; no module of the package). The special points of the SLIP apex-speed branch
through Table 1 are checked the same way in tests/test_continue.py (with that branch's
other tests: one trace per test worker).
"""

import math

import numpy as np
import pytest
from asymmetric_step import apex_map_multipliers

from slipcop_ocp.arclength import continuation
from slipcop_ocp.arclength import special as sp

LAM_TOL = 1e-10


class KnownMap:
    """``u^3 + u - lam = 0`` (no fold) with the multipliers of a block-diagonal map:

    - ``1`` (trivial);
    - ``-(1.02 - 2 (lam - 0.15)^2)``: out through -1 at 0.05, back in at 0.25;
    - ``e^{lam - 0.3}``: out through +1 at 0.3;
    - ``-1.2 +- sqrt(lam - 0.5)``: a pair outside the circle that meets the real axis at
      0.5, the larger of the two then in through -1 at 0.54 (in the step of the collision);
    - ``e^{lam - 0.7} R(1 rad)``: a pair out at 0.7;
    - ``-e^{lam - 0.8}``, ``-e^{3 (lam - 0.81)}``: out through -1 at 0.8 and 0.81, most
      likely in one step.
    """

    trivial_multipliers = (1.0,)
    expected = [("period_doubling", "-1", 0.05), ("period_doubling", "-1", 0.25),
                ("branch_point", "+1", 0.3), ("period_doubling", "-1", 0.54),
                ("neimark_sacker", "complex", 0.7), ("period_doubling", "-1", 0.8),
                ("period_doubling", "-1", 0.81)]

    def residual(self, u, lam):
        return np.array([u[0] ** 3 + u[0] - lam])

    def jacobian(self, u, lam):
        return np.array([[3.0 * u[0] ** 2 + 1.0]]), np.array([-1.0])

    def monitor(self, u, lam, Ju):
        r = math.sqrt(abs(lam - 0.5))
        pair = [-1.2 + r, -1.2 - r] if lam >= 0.5 else [-1.2 + 1j * r, -1.2 - 1j * r]
        rot = math.exp(lam - 0.7) * np.exp(1j * np.array([1.0, -1.0]))
        return np.array([1.0, -(1.02 - 2 * (lam - 0.15) ** 2), math.exp(lam - 0.3), *pair,
                         *rot, -math.exp(lam - 0.8), -math.exp(3 * (lam - 0.81))], complex)


def test_every_crossing_of_a_known_map_is_found_and_located():
    branch = continuation(KnownMap(), np.array([0.0]), 0.0, lam_range=(0.0, 1.0), ds=0.05,
                          ds_max=0.1, lam_tol=LAM_TOL)
    found = [(p.special, p.data["kind"], p.lam) for p in branch.points
             if p.special not in (None, "end")]
    assert [(s, k) for s, k, _ in found] == [(s, k) for s, k, _ in KnownMap.expected]
    for (_, _, lam), (_, _, exact) in zip(found, KnownMap.expected):
        assert abs(lam - exact) <= 10 * LAM_TOL, (lam, exact)
    # the stable/unstable flag is a property of the rows: unstable from 0.05 on
    assert [p.data["stable"] for p in branch.points[:1]] == [False]


def test_counts_refine_what_one_event_cannot_explain():
    a, b = sp.Counts(minus=1), sp.Counts(pairs=1)  # a -1 crossing and a collision
    assert sp.elementary(a, b) is None
    assert sp.decompose(a, b) == ["-1"]  # out through -1, then the collision
    assert sp.decompose(sp.Counts(pairs=1), sp.Counts(plus=1)) == ["+1"]
    assert sp.elementary(sp.Counts(), sp.Counts(minus=2)) is None  # two -1 crossings
    assert sp.decompose(sp.Counts(), sp.Counts(minus=2)) == ["-1", "-1"]
    assert sp.elementary(sp.Counts(minus=2), sp.Counts(pairs=1)) == []  # a collision
    assert sp.elementary(sp.Counts(), sp.Counts(pairs=1)) == ["complex"]


def test_the_apex_height_plus_one_point_is_real():
    """The +1 point of the apex-height branch (y 0.982749) was labelled complex: the
    computed pair at the double multiplier 1 splits by ~1e-5 i."""
    from conftest import TABLE1

    from slipcop_ocp import load_config
    from slipcop_ocp.branches import trace

    res = trace(load_config(TABLE1["slip"]), "apex.height", 0.980, 0.987, direction="down",
                max_points=40)
    (row,) = [r for r in res.rows if r["special"] == "branch_point"]
    assert row["kind"] == "+1"
    assert row["parameter_value"] == pytest.approx(0.982749, abs=1e-6)
    mu = apex_map_multipliers(row["stiffness"], res.config.apex.speed, row["parameter_value"])
    assert np.all(np.abs(mu.imag) < 1e-3), mu  # real, to the differences' accuracy


@pytest.mark.slow  # the paper sweep's lines, ~3 min
def test_the_paper_sweeps_special_points_are_unique_and_have_a_kind(tmp_path):
    """Issue 18: the shipped paper sweep's specials.csv had two identical rows and one
    without a kind (a leaked scipy message as its note)."""
    from conftest import CONFIGS, csv_rows, run_cli

    out = tmp_path / "paper"
    proc = run_cli("sweep", CONFIGS / "paper_sweep.yaml", "--set", "sweep.families=false",
                   "--out", out, timeout=1200)
    assert proc.returncode == 0, proc.stderr
    rows = csv_rows(out / "specials.csv")
    assert rows
    assert all(r["kind"] for r in rows)
    assert not any("different signs" in r["note"] for r in rows)
    keys = [(r["line"], r["branch_side"], r["special"], r["kind"],
             round(float(r["parameter_value"]), 9), round(float(r["stiffness"]), 6))
            for r in rows]
    assert len(keys) == len(set(keys))
