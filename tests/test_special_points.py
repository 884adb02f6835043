"""Special points by kind, whatever the stability (issue 18).

Two independent sources: an analytic map whose multipliers are known functions of lam
(crossings of every kind, two in one step, one inside an unstable stretch, a crossing
next to a collision of a pair with the real axis), and, on the SLIP apex-speed branch
through Table 1, central finite differences of an independent scipy integration of the
step (``tests/asymmetric_step.py``: DOP853, its own events; no module of the package).
"""

import math

import asymmetric_step
import numpy as np
import pytest

from slipcop_ocp.arclength import continuation
from slipcop_ocp.arclength import special as sp

LAM_TOL = 1e-10
# central-difference step of the scipy map: truncation ~H^2, integration noise ~1e-12 / H
H = 1e-5
# the multipliers of the scipy map at a located point: the row's k and lam carry the
# collocation error (~1e-8) and the differences ~1e-6; 1e-4 is far below the distance of
# the next multiplier (> 0.2 at every point checked)
FD_TOL = 1e-4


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


# --- the SLIP apex-speed branch through Table 1 ------------------------------------------

def scipy_multipliers(k: float, speed: float, height: float = asymmetric_step.APEX_HEIGHT):
    """Eigenvalues of the central-difference Jacobian of the scipy apex map of the
    symmetric SLIP step (apex over the stance foot) at ``(k, speed, height)``."""
    def next_apex(z):
        end, f_l, _, _ = asymmetric_step.step(k, z[0], z[1], z[2])
        return np.array([end[0] - f_l, end[1], end[2]])

    z0 = np.array([0.0, speed, height])
    M = np.column_stack([(next_apex(z0 + H * e) - next_apex(z0 - H * e)) / (2 * H)
                         for e in np.eye(3)])
    return np.linalg.eigvals(M)


def _nearest(mu, value):
    return mu[int(np.argmin(np.abs(mu - value)))]


def _rows(branch, special):
    return [(i, r) for i, r in enumerate(branch.rows) if r["special"] == special]


def test_both_period_doublings_of_the_slip_branch_are_found(slip_speed_branch):
    branch = slip_speed_branch
    doublings = _rows(branch, "period_doubling")
    # the second lies inside an unstable stretch (another multiplier is below -1 there)
    assert len(doublings) == 2, [r["parameter_value"] for _, r in doublings]
    for i, row in doublings:
        assert row["kind"] == "-1" and row["status"] == "located"
        lam, k = row["parameter_value"], row["stiffness"]
        assert 0.30 < lam < 0.32
        # located: the package's multiplier is -1 to the location tolerance's effect
        mu = np.asarray(branch.branch.points[i].data["multipliers"])
        assert abs(_nearest(mu, -1.0) + 1.0) < 1e-6
        # independent: the scipy map has a multiplier -1 there...
        assert abs(_nearest(scipy_multipliers(k, lam), -1.0) + 1.0) < FD_TOL
        # ...and one real multiplier passes -1 between the neighbouring rows
        below = [sum(1 for m in scipy_multipliers(branch.rows[j]["stiffness"],
                                                  branch.rows[j]["parameter_value"])
                     if abs(m.imag) < 1e-9 and m.real < -1) for j in (i - 1, i + 1)]
        assert abs(below[0] - below[1]) == 1, below
        assert not branch.rows[i - 1]["stable"] and not branch.rows[i + 1]["stable"]


def test_the_plus_one_point_is_a_branch_point_not_a_fold(slip_speed_branch):
    branch = slip_speed_branch
    (i, row), = [(i, r) for i, r in _rows(branch, "branch_point") if r["kind"] == "+1"]
    lam, k = row["parameter_value"], row["stiffness"]
    assert lam == pytest.approx(0.362939, abs=1e-6)
    # the branch goes on through it (a fold has tangent_lam 0 and is its own row)
    assert abs(row["tangent_lam"]) > 1e-2
    (fold,) = branch.specials("fold")
    assert abs(fold["parameter_value"] - lam) > 1e-3
    # independent: the scipy map has a second multiplier 1 (besides the energy's) there,
    # real, and one real multiplier above 1 on one side only
    mu = scipy_multipliers(k, lam)
    near_one = sorted(mu, key=lambda m: abs(m - 1.0))[:2]
    assert all(abs(m - 1.0) < 10 * FD_TOL for m in near_one), mu
    above = [sum(1 for m in scipy_multipliers(branch.rows[j]["stiffness"],
                                              branch.rows[j]["parameter_value"])
                 if abs(m.imag) < 1e-9 and m.real > 1 + 1e-3) for j in (i - 1, i + 1)]
    assert sorted(above) == [0, 1], above


def test_specials_have_a_kind_and_no_duplicates(slip_speed_branch):
    specials = [r for r in slip_speed_branch.rows if r["special"]]
    assert {r["special"] for r in specials} == {"branch_point", "fold", "neimark_sacker",
                                                "period_doubling", "end"}
    assert all(r["kind"] for r in specials)
    keys = [(r["special"], round(r["parameter_value"], 8)) for r in specials]
    assert len(keys) == len(set(keys))
    (ns,) = slip_speed_branch.specials("neimark_sacker")
    assert ns["kind"] == "complex"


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
    mu = scipy_multipliers(row["stiffness"], res.config.apex.speed, row["parameter_value"])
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
