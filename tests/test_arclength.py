"""The generic continuation engine (slipcop_ocp.arclength) against analytic branches.

Every expected value here comes from the mathematics of the test problem, not from the
engine: fold locations from ``dlam/du = 0`` in closed form, multipliers of a known linear
map, a margin crossing of an explicit curve, Lambert-W solutions, and the exact solution of
Bratu's boundary-value problem.

Tolerances. Newton stops at a residual of ``tol = 1e-10`` (``1e-8`` for the finite-difference
problem, whose residual cannot go below ``eps * |A| * |u| ~ 1e-11``), so points are exact to
about ``tol`` divided by the smallest singular value of the bordered Jacobian, ~``1e-10``
here. The engine is asked to locate special points to ``lam_tol = 1e-10``; the tests ask
for ``1e-8`` in lam (the issue's requirement), leaving two orders for conditioning.
"""

import csv
import math
import time

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import minimize_scalar
from scipy.special import lambertw

from slipcop_ocp.arclength import (
    StepControl,
    SwitchFailed,
    continuation,
    continuation_both,
    switch,
)
from slipcop_ocp.arclength.corrector import Corrector
from slipcop_ocp.arclength.linalg import BorderedPattern, smallest_singular_value

LAM_TOL = 1e-8


# --- problems ------------------------------------------------------------------------------

class Circle:
    """``u^2 + lam^2 - 1 = 0``: folds at ``lam = +-1`` (``u = 0``)."""

    def residual(self, u, lam):
        return np.array([u[0] ** 2 + lam**2 - 1.0])

    def jacobian(self, u, lam):
        return np.array([[2.0 * u[0]]]), np.array([2.0 * lam])


class ScalarBratu:
    """``lam e^u - u = 0``: ``lam = u e^-u``, one fold at ``u = 1``, ``lam = 1/e``.

    Its branches are ``u = -W_0(-lam)`` (lower) and ``u = -W_{-1}(-lam)`` (upper).
    """

    def residual(self, u, lam):
        return np.array([lam * np.exp(u[0]) - u[0]])

    def jacobian(self, u, lam):
        return np.array([[lam * np.exp(u[0]) - 1.0]]), np.array([np.exp(u[0])])


class CoupledBratu:
    """``lam e^{u1} - u2 = 0``, ``u1 - u2 = 0``: the same fold (``u = (1, 1)``, ``lam = 1/e``)
    in two unknowns; ``det Ju = 1 - lam e^{u1}`` vanishes there."""

    def residual(self, u, lam):
        return np.array([lam * np.exp(u[0]) - u[1], u[0] - u[1]])

    def jacobian(self, u, lam):
        Ju = sp.csc_matrix(np.array([[lam * np.exp(u[0]), -1.0], [1.0, -1.0]]))
        return Ju, np.array([np.exp(u[0]), 0.0])


def rotation(angle):
    return np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])


class LinearMap:
    """``u^3 + u - lam = 0`` (no fold) with the multipliers of a known linear map

    ``M(lam) = diag(1, e^{lam-0.5}, -e^{lam-0.9}, e^{lam-0.7} R(1 rad))``: the ``1`` is
    trivial; a real multiplier leaves through +1 at 0.5, a complex pair at 0.7 and a real
    one through -1 at 0.9.
    """

    trivial_multipliers = (1.0,)
    crossings = [("+1", 0.5), ("complex", 0.7), ("-1", 0.9)]

    def residual(self, u, lam):
        return np.array([u[0] ** 3 + u[0] - lam])

    def jacobian(self, u, lam):
        return np.array([[3.0 * u[0] ** 2 + 1.0]]), np.array([-1.0])

    def monitor(self, u, lam, Ju):
        M = np.zeros((5, 5))
        M[0, 0], M[1, 1], M[2, 2] = 1.0, math.exp(lam - 0.5), -math.exp(lam - 0.9)
        M[3:, 3:] = math.exp(lam - 0.7) * rotation(1.0)
        return np.linalg.eigvals(M)

    @staticmethod
    def unstable_count(lam):
        return int(lam > 0.5) + 2 * int(lam > 0.7) + int(lam > 0.9)


class Sinh:
    """``u - sinh(lam) = 0`` with margins ``2 - u`` (crosses at ``lam = asinh 2``) and
    ``10 - u`` (not reached before the first)."""

    def residual(self, u, lam):
        return np.array([u[0] - math.sinh(lam)])

    def jacobian(self, u, lam):
        return np.array([[1.0]]), np.array([-math.cosh(lam)])

    def admissible(self, u, lam):
        return [("u_max", 2.0 - u[0]), ("u_far", 10.0 - u[0])]


class NaNBeyond:
    """``u - lam = 0``, but the residual and Jacobian are NaN for ``lam > 0.5``."""

    def residual(self, u, lam):
        return np.array([np.nan if lam > 0.5 else u[0] - lam])

    def jacobian(self, u, lam):
        bad = lam > 0.5
        return np.array([[np.nan if bad else 1.0]]), np.array([np.nan if bad else -1.0])


class BadJacobianBand:
    """``u - sin(lam) = 0`` whose Jacobian is 1000 times too large for ``0.30 < lam < 0.40``,
    so Newton stalls there; its ``fallback`` hook solves exactly (``u = sin(lam)``)."""

    def __init__(self):
        self.fallback_calls = 0

    def residual(self, u, lam):
        return np.array([u[0] - math.sin(lam)])

    def jacobian(self, u, lam):
        scale = 1e3 if 0.30 < lam < 0.40 else 1.0
        return np.array([[scale]]), np.array([-scale * math.cos(lam)])

    def fallback(self, u_pred, lam):
        self.fallback_calls += 1
        return np.array([math.sin(lam)])


class Transcritical:
    """``u (u - lam) = 0``: the branches ``u = 0`` and ``u = lam`` cross at ``(0, 0)``."""

    def residual(self, u, lam):
        return np.array([u[0] * (u[0] - lam)])

    def jacobian(self, u, lam):
        return np.array([[2.0 * u[0] - lam]]), np.array([-u[0]])


class BratuBVP:
    """``u'' + lam e^u = 0``, ``u(0) = u(1) = 0``, central differences on N interior nodes."""

    def __init__(self, N):
        self.h = 1.0 / (N + 1)
        ones = np.ones(N)
        self.A = sp.diags([ones[1:], -2 * ones, ones[1:]], [-1, 0, 1], format="csc") / self.h**2

    def residual(self, u, lam):
        return self.A @ u + lam * np.exp(u)

    def jacobian(self, u, lam):
        return (self.A + sp.diags(lam * np.exp(u))).tocsc(), np.exp(u)


def bratu_fold():
    """The exact fold of Bratu's problem: ``u = -2 ln(cosh((x - 1/2) th/2) / cosh(th/4))`` with
    ``lam = th^2 / (2 cosh^2(th/4))``, maximal at the fold; returns ``(lam*, u*(1/2))``."""
    res = minimize_scalar(lambda th: -th**2 / (2 * math.cosh(th / 4) ** 2), bounds=(1, 10),
                          method="bounded", options={"xatol": 1e-12})
    return -res.fun, 2 * math.log(math.cosh(res.x / 4))


# --- folds ---------------------------------------------------------------------------------

def test_circle_turns_at_both_folds():
    branch = continuation(Circle(), np.array([1.0]), 0.0, lam_range=(-2, 2), ds=0.1,
                          ds_max=0.2, max_points=80)
    folds = branch.specials("fold")
    assert branch.stop_reason == "max_points"
    assert len(folds) >= 2, "one lap of the circle passes both folds"
    assert abs(folds[0].lam - 1.0) <= LAM_TOL and abs(folds[1].lam + 1.0) <= LAM_TOL
    for fold in folds:
        assert abs(fold.u[0]) <= 1e-6  # u = 0 at the fold; |u| = |t_lam| there
    # the branch turned at lam = 1 and went on: u < 0 after the first fold
    after = branch.points[branch.points.index(folds[0]) + 1:]
    assert after and all(p.u[0] < 1e-6 for p in after[:5])
    # every point on the circle
    assert max(abs(p.u[0] ** 2 + p.lam**2 - 1) for p in branch.points) <= 1e-10


@pytest.mark.parametrize("predictor", ["tangent", "secant"])
@pytest.mark.parametrize("problem, u0", [(ScalarBratu(), [0.0]), (CoupledBratu(), [0.0, 0.0])],
                         ids=["scalar", "coupled"])
def test_bratu_fold_at_one_over_e(problem, u0, predictor):
    branch = continuation(problem, np.array(u0), 0.1, lam_range=(0.05, 1.0), ds=0.05,
                          ds_max=0.3, predictor=predictor)
    (fold,) = branch.specials("fold")
    assert abs(fold.lam - 1 / math.e) <= LAM_TOL
    # u - 1 ~ sqrt(2 |dlam| / |lam''|) at a quadratic fold; lam'' = -1/e at u = 1
    assert np.max(np.abs(fold.u - 1.0)) <= 1e-6
    assert abs(fold.tangent[-1]) <= 1e-8
    Ju, _ = problem.jacobian(fold.u, fold.lam)
    assert smallest_singular_value(sp.csc_matrix(Ju)) <= 1e-8  # independent of fold.data
    assert fold.data["sigma_min"] <= 1e-8
    # the branch came back on the upper side (u > 1) and left the range at its low end
    assert branch.stop_reason == "range"
    assert branch.points[-1].special == "end" and branch.points[-1].lam == 0.05
    assert branch.points[-1].u[0] > 1


# --- stability, bounds, failures, branch points --------------------------------------------

def test_multiplier_crossings_of_a_known_linear_map():
    problem = LinearMap()
    branch = continuation(problem, np.array([0.0]), 0.0, lam_range=(0.0, 1.2), ds=0.05,
                          ds_max=0.1)
    rows = [p for p in branch.points if p.special in ("branch_point", "period_doubling",
                                                        "neimark_sacker")]
    assert [(p.special, p.data["kind"]) for p in rows] == [
        ("branch_point", "+1"), ("neimark_sacker", "complex"), ("period_doubling", "-1")]
    assert [(p.data["kind"]) for p in rows] == [kind for kind, _ in problem.crossings]
    for p, (_, lam) in zip(rows, problem.crossings):
        assert abs(p.lam - lam) <= LAM_TOL
        i = branch.points.index(p)
        before, after = branch.points[i - 1].lam, branch.points[i + 1].lam
        assert problem.unstable_count(before) != problem.unstable_count(after)
    assert branch.specials("fold") == []
    assert branch.points[0].data["stable"] and not branch.points[-1].data["stable"]


def test_bound_margin_stops_the_branch_at_asinh_2():
    branch = continuation(Sinh(), np.array([0.0]), 0.0, lam_range=(0.0, 3.0), ds=0.1,
                          ds_max=0.2)
    assert branch.stop_reason == "bound"
    last = branch.points[-1]
    assert last.special == "bound" and last.data["margin"] == "u_max"
    assert abs(last.lam - math.asinh(2.0)) <= LAM_TOL
    assert max(p.lam for p in branch.points) <= math.asinh(2.0) + LAM_TOL


class CircleWithEvents(Circle):
    """The circle with two test functions of its own: ``u`` (zero at the folds
    ``lam = +-1``, where the fold merges into it) and ``u - 1/2`` (zero at
    ``lam = +-sqrt(3)/2``, no fold)."""

    def events(self, u, lam):
        return [("cusp", "quadratic", u[0]), ("mark", "half", u[0] - 0.5)]


def test_a_problems_own_test_functions_are_located_and_the_branch_goes_on():
    branch = continuation(CircleWithEvents(), np.array([0.8]), 0.6, lam_range=(-2.0, 2.0),
                          ds=0.05, ds_max=0.1, max_points=200, lam_tol=1e-10)
    marks = branch.specials("mark")
    # from (0.8, 0.6) up: through u = 1/2 at lam = sqrt(3)/2, then the fold at lam = 1
    assert len(marks) >= 1 and marks[0].data["kind"] == "half"
    assert abs(marks[0].lam - math.sqrt(3) / 2) <= LAM_TOL and marks[0].data["located"]
    cusps = branch.specials("cusp")
    assert cusps and abs(cusps[0].lam - 1.0) <= LAM_TOL and cusps[0].data["turns"]
    # the fold where u = 0 is that point, not a second row
    assert all(abs(p.lam - 1.0) > 1e-6 for p in branch.specials("fold"))
    assert len(branch.points) > 3 + len(marks) + len(cusps)  # it went on past them


def test_nan_residual_is_failed_not_fold():
    ds_min = 1e-4
    branch = continuation(NaNBeyond(), np.array([0.0]), 0.0, lam_range=(0.0, 1.0), ds=0.05,
                          ds_min=ds_min, ds_max=0.1)
    assert branch.stop_reason == "failed"
    last = branch.points[-1]
    assert last.special == "failed" and last.status == "failed"
    assert "failed" in last.data["note"] and "fold" not in last.data["note"]
    assert branch.specials("fold") == []
    # the last converged point is within one smallest step of the edge of the domain
    assert 0.5 - ds_min <= last.lam <= 0.5


def test_fallback_carries_the_branch_through_a_hard_band():
    problem = BadJacobianBand()
    branch = continuation(problem, np.array([0.0]), 0.0, lam_range=(0.0, 0.5), ds=0.05,
                          ds_min=5e-3, ds_max=0.05)
    assert branch.stop_reason == "range" and branch.points[-1].lam == 0.5
    used = [p for p in branch.points if p.status == "fallback"]
    assert used and problem.fallback_calls == len(used)
    assert all(0.30 - 0.05 < p.lam < 0.40 + 0.05 for p in used)
    assert max(abs(p.u[0] - math.sin(p.lam)) for p in branch.points) <= 1e-10
    assert branch.specials("failed") == []


def test_start_outside_the_range_is_refused():
    with pytest.raises(ValueError, match="outside lam_range"):
        continuation(Circle(), np.array([1.0]), 0.0, lam_range=(0.5, 1.0))


def test_transcritical_branch_point_at_origin():
    branch = continuation(Transcritical(), np.array([0.0]), -1.0, lam_range=(-1.0, 1.0),
                          ds=0.1, ds_max=0.2)
    (bp,) = branch.specials("branch_point")
    assert abs(bp.lam) <= LAM_TOL and abs(bp.u[0]) <= LAM_TOL
    assert branch.specials("fold") == []


class RotatedPitchfork:
    """A pitchfork in rotated coordinates ``u = R v``: ``g(v) = (v0 (lam - v0^2),
    v1 - lam / 2)``, ``G(u) = R g(R^T u)``. The followed branch is ``v0 = 0``; the other,
    ``lam = v0^2``, leaves it at ``lam = 0`` along ``R e0``, not along a coordinate axis."""

    angle = 0.6

    def __init__(self):
        c, s = math.cos(self.angle), math.sin(self.angle)
        self.R = np.array([[c, -s], [s, c]])

    def v(self, u):
        return self.R.T @ np.asarray(u, float)

    def residual(self, u, lam):
        v = self.v(u)
        return self.R @ np.array([v[0] * (lam - v[0] ** 2), v[1] - 0.5 * lam])

    def jacobian(self, u, lam):
        v = self.v(u)
        Jv = np.array([[lam - 3 * v[0] ** 2, 0.0], [0.0, 1.0]])
        return self.R @ Jv @ self.R.T, self.R @ np.array([v[0], -0.5])


def _followed_to_branch_point(problem, u0, lam0):
    branch = continuation(problem, u0, lam0, lam_range=(-1.0, 1.0), ds=0.1, ds_max=0.2)
    (bp,) = branch.specials("branch_point")
    return branch, next(i for i, p in enumerate(branch.points) if p is bp)


def test_switch_at_a_transcritical_crossing_follows_the_other_branch():
    problem = Transcritical()
    branch, i = _followed_to_branch_point(problem, np.array([0.0]), -1.0)
    for side in (+1, -1):
        new = switch(problem, branch, i, lam_range=(-1.0, 1.0), ds=0.05, ds_max=0.2, side=side)
        assert new.points[0].status == "switch"
        points = new.points[1:]
        assert len(points) > 5
        # every point is on u = lam (the other branch), none on u = 0
        assert max(abs(p.u[0] - p.lam) for p in points) <= 1e-10
        assert min(abs(p.u[0]) for p in points) > 1e-3
        assert new.points[-1].special == "end"
        assert abs(abs(new.points[-1].lam) - 1.0) <= 1e-12


def test_switch_at_a_pitchfork_in_rotated_coordinates():
    problem = RotatedPitchfork()
    branch, i = _followed_to_branch_point(problem, problem.R @ np.array([0.0, -0.5]), -1.0)
    assert abs(branch.points[i].lam) <= LAM_TOL
    halves = []
    for side in (+1, -1):
        new = switch(problem, branch, i, lam_range=(-1.0, 1.0), ds=0.05, ds_max=0.2, side=side)
        v = np.array([problem.v(p.u) for p in new.points[1:]])
        lam = np.array([p.lam for p in new.points[1:]])
        # the analytic branch lam = v0^2, v1 = lam / 2, out to the end of the range
        assert np.max(np.abs(lam - v[:, 0] ** 2)) <= 1e-10
        assert np.max(np.abs(v[:, 1] - 0.5 * lam)) <= 1e-10
        assert abs(lam[-1] - 1.0) <= 1e-12
        halves.append(np.sign(v[1:, 0]))
    # the two sides are the two halves v0 > 0 and v0 < 0
    assert set(np.unique(halves[0])) == {1.0} and set(np.unique(halves[1])) == {-1.0} or \
        set(np.unique(halves[0])) == {-1.0} and set(np.unique(halves[1])) == {1.0}


class BlindTranscritical(Transcritical):
    """The transcritical crossing with no solution reported (a non-finite residual) for
    ``|lam| < HOLE``: the location of its branch point cannot get closer than that."""

    HOLE = 1e-4

    def residual(self, u, lam):
        return np.full(1, np.nan) if abs(lam) < self.HOLE else super().residual(u, lam)


def test_a_branch_point_is_bracketed_as_tightly_as_the_corrector_allows():
    problem = BlindTranscritical()
    branch = continuation(problem, np.array([0.0]), -1.0, lam_range=(-1.0, 1.0), ds=0.1,
                          ds_max=0.2)
    (bp,) = branch.specials("branch_point")
    assert bp.data["located"] is False
    # the bracket closes in on the hole around the true branch point at lam = 0
    assert bp.data["lam_bracket"] < 4 * problem.HOLE
    assert problem.HOLE <= abs(bp.lam) < 4 * problem.HOLE
    assert "bracketed to" in bp.data["note"]


def test_switch_refuses_a_regular_point():
    problem = RotatedPitchfork()
    branch = continuation(problem, problem.R @ np.array([0.0, -0.5]), -1.0,
                          lam_range=(-1.0, -0.5), ds=0.1)
    with pytest.raises(SwitchFailed, match="not a branch point"):
        switch(problem, branch, 1, lam_range=(-1.0, 1.0))


# --- targets, both directions, rows --------------------------------------------------------

def test_targets_are_landed_on_both_sides_of_the_fold():
    targets = [0.05, 0.1, 0.2, 0.3, 0.35]
    problem = ScalarBratu()
    branch = continuation(problem, np.array([0.0]), 0.02, lam_range=(0.02, 1.0), ds=0.05,
                          ds_max=0.3, targets=targets)
    landed = branch.targets
    assert sorted(p.target for p in landed) == sorted(targets * 2)
    i_fold = branch.points.index(branch.specials("fold")[0])
    for p in landed:
        assert abs(p.lam - p.target) <= 1e-12
        assert abs(problem.residual(p.u, p.lam)[0]) <= 1e-10
        lower = branch.points.index(p) < i_fold
        exact = -lambertw(-p.lam, 0 if lower else -1).real
        assert abs(p.u[0] - exact) <= 1e-9


def test_both_directions_join_in_order_of_traversal():
    branch = continuation_both(Sinh(), np.array([0.0]), 0.0, lam_range=(-1.0, 1.0), ds=0.1,
                               ds_max=0.2)
    lam = branch.lam
    assert branch.stop_reasons == ["range", "range"]
    assert lam[0] == -1.0 and lam[-1] == 1.0 and np.all(np.diff(lam) > 0)
    assert np.sum(lam == 0.0) == 1, "the start point appears once"
    assert all(p.tangent[-1] > 0 for p in branch.points)


def test_rows_for_a_csv_table(tmp_path):
    branch = continuation(ScalarBratu(), np.array([0.0]), 0.1, lam_range=(0.05, 1.0), ds=0.05,
                          ds_max=0.3, targets=[0.2])
    rows = branch.to_rows(lambda p: {"u": float(p.u[0])}, parameter="lam")
    path = tmp_path / "branch.csv"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    with path.open() as f:
        back = list(csv.DictReader(f))
    assert len(back) == len(branch)
    assert [r["special"] for r in back].count("fold") == 1
    assert [r["target"] for r in back].count("0.2") == 2
    assert all(r["parameter"] == "lam" and "u" in r for r in back)


def test_step_control_grows_and_shrinks_within_bounds():
    control = StepControl(ds_min=1e-3, ds_max=0.1)
    assert control.after_success(0.08, 2) == 0.1
    assert control.after_success(0.05, 8) == 0.025
    assert control.after_success(0.05, 4) == 0.05
    assert control.after_failure(1.5e-3) == 1e-3
    assert control.after_failure(1e-3) is None


# --- a sparse problem ----------------------------------------------------------------------

def bvp_fold(N):
    problem = BratuBVP(N)
    t0 = time.perf_counter()
    branch = continuation(problem, np.zeros(N), 0.0, lam_range=(0.0, 4.0), ds=0.1, ds_max=1.0,
                          tol=1e-8, max_points=30)
    elapsed = time.perf_counter() - t0
    (fold,) = branch.specials("fold")
    steps = [p for p in branch.points if p.status == "converged"]
    print(f"\nBratu N={N}: {len(branch)} points in {elapsed:.3f} s, "
          f"{1e3 * np.mean([p.data['time_s'] for p in steps]):.2f} ms per step, "
          f"{np.mean([p.iterations for p in steps]):.2f} Newton iterations per step, "
          f"fold at lam={fold.lam:.12f} (location {1e3 * fold.data['time_s']:.1f} ms)")
    return problem, fold


def test_sparse_bratu_bvp_fold_converges_like_h_squared():
    lam_star, u_star = bratu_fold()
    assert abs(lam_star - 3.513830719) <= 1e-9  # literature value
    p1, fold1 = bvp_fold(100)
    p2, fold2 = bvp_fold(200)
    # second-order differences: lam_h = lam* + c h^2 + O(h^4), with |c| of order
    # lam* |u''''| / (12 |u''|) ~ a few; 10 h^2 is a generous bound (N=200: 2.5e-4 abs)
    for problem, fold in ((p1, fold1), (p2, fold2)):
        assert abs(fold.lam - lam_star) <= 10 * problem.h**2
        assert abs(fold.u.max() - u_star) <= 10 * problem.h**2
        assert fold.data["sigma_min"] <= 1e-6 * 4 / problem.h**2  # relative to |A| = 4/h^2
    # Richardson: removing the h^2 term leaves O(h^4) ~ 1e-8; 1e-6 keeps a margin and
    # still needs both folds located far better than h^2
    h1, h2 = p1.h**2, p2.h**2
    richardson = (fold2.lam * h1 - fold1.lam * h2) / (h1 - h2)
    assert abs(richardson - lam_star) <= 1e-6


@pytest.mark.parametrize("seed", range(5), ids=[f"seed{i}" for i in range(5)])
def test_bordered_matrix_equals_scipy_bmat(seed):
    """The bordered matrix assembled from csc arrays equals scipy's block assembly, entry
    by entry and in its sparsity structure (zeros of the border left out)."""
    from slipcop_ocp.arclength.linalg import bordered

    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    Ju = sp.random(n, n, density=float(rng.uniform(0.02, 0.5)), format="csc",
                    random_state=seed)
    G_lam = rng.standard_normal(n) * (rng.random(n) < 0.7)
    row = rng.standard_normal(n + 1) * (rng.random(n + 1) < 0.7)
    ref = sp.bmat([[Ju, sp.csc_matrix(G_lam.reshape(n, 1))],
                    [sp.csc_matrix(row[:n].reshape(1, n)), np.atleast_2d(row[n])]],
                   format="csc")
    got = bordered(Ju, G_lam, row)
    got.sort_indices()
    ref.sort_indices()
    assert got.shape == ref.shape == (n + 1, n + 1)
    assert np.array_equal(got.indptr, ref.indptr) and np.array_equal(got.indices, ref.indices)
    assert np.array_equal(got.data, ref.data)


@pytest.mark.parametrize("seed", range(3), ids=[f"seed{i}" for i in range(3)])
def test_bordered_pattern_equals_scipy_bmat_values(seed):
    """The one-pattern bordered matrix (full last row and column, values written by
    position) has scipy's block assembly's values at every entry."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 60))
    Ju = sp.random(n, n, density=float(rng.uniform(0.05, 0.5)), format="csc",
                   random_state=seed)
    Ju.sort_indices()
    G_lam, row = rng.standard_normal(n), rng.standard_normal(n + 1)
    ref = sp.bmat([[Ju, sp.csc_matrix(G_lam.reshape(n, 1))],
                   [sp.csc_matrix(row[:n].reshape(1, n)), np.atleast_2d(row[n])]]).toarray()
    pattern = BorderedPattern(n, Ju.indptr, Ju.indices)
    assert np.array_equal(pattern.matrix(Ju.data, G_lam, row).toarray(), ref)
    # other values in the same pattern overwrite the first ones completely
    assert np.array_equal(pattern.matrix(2 * Ju.data, -G_lam, -row).toarray(),
                          np.block([[2 * Ju.toarray(), -G_lam[:, None]], [-row[None, :]]]))


def test_smallest_singular_value_of_a_matrix_with_known_spectrum():
    """``Q1 diag(s) Q2`` with orthogonal ``Q1, Q2`` has the singular values ``s``: the
    sparse inverse iteration returns the smallest, 1e-9 next to O(1) ones (a fold)."""
    rng = np.random.default_rng(3)
    n = 40
    q1, _ = np.linalg.qr(rng.standard_normal((n, n)))
    q2, _ = np.linalg.qr(rng.standard_normal((n, n)))
    s = np.linspace(1.0, 3.0, n)
    s[-1] = 1e-9
    J = sp.csc_matrix(q1 @ np.diag(s) @ q2)
    assert smallest_singular_value(J) == pytest.approx(1e-9, rel=1e-5)
    assert smallest_singular_value(sp.csc_matrix((3, 3))) == 0.0  # exactly singular


class CountedCircle(Circle):
    """The circle through the fast path: ``linearize`` and a fixed pattern, counted."""

    jacobian_pattern = (np.array([0, 1]), np.array([0]))

    def __init__(self):
        self.evaluations = self.jacobians = 0

    def linearize(self, u, lam):
        self.evaluations += 1
        return self.residual(u, lam), np.array([2.0 * u[0]]), np.array([2.0 * lam])

    def jacobian(self, u, lam):
        self.jacobians += 1
        return super().jacobian(u, lam)


def test_corrector_evaluates_once_per_iterate_and_keeps_its_factorisation():
    """One ``linearize`` per iterate and no ``jacobian`` call on the fast path; a second
    correction next to the first starts from the kept factorisation (no new one) and
    still reaches the circle to rounding."""
    problem = CountedCircle()
    corrector = Corrector(problem, tol=1e-12)
    t = np.array([-np.sqrt(0.5), np.sqrt(0.5)])  # the circle's tangent at 45 deg
    x0 = np.array([np.sqrt(0.5), np.sqrt(0.5)])
    first = corrector.arclength(x0, t, 0.01, chord=False)
    assert first.converged and problem.jacobians == 0
    assert problem.evaluations == first.iterations + 1
    assert first.factorizations == first.iterations  # Newton proper: one per step
    second = corrector.arclength(x0, t, 0.011)
    assert second.converged and second.factorizations == 0
    for res in (first, second):
        assert abs(res.u[0] ** 2 + res.lam**2 - 1.0) <= 1e-13


def test_tested_iterations_count_like_a_step_size_test():
    """A linear system is solved by one Newton step; a step-size test would have taken a
    second one to see a step below ``step_tol``: ``tested_iterations`` is 2, without it."""
    class Line:
        def residual(self, u, lam):
            return np.array([3.0 * u[0] - 2.0 * lam - 1.0])

        def jacobian(self, u, lam):
            return np.array([[3.0]]), np.array([-2.0])

    res = Corrector(Line(), tol=1e-12).fixed(np.array([5.0]), 0.5)
    assert res.converged and res.iterations == 1 and res.tested_iterations == 2
    assert res.u[0] == pytest.approx(2.0 / 3.0, abs=1e-15)
