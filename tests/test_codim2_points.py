"""Codimension-2 tests on a curve of folds (slipcop_ocp.codim2.codim2_points).

A cusp is where the fold's quadratic coefficient ``a = w^T G_uu[v, v]`` vanishes, a fold
meeting a branch point where ``b = w^T G_lam1`` does. Their signs locate those points
(the engine's ``events``, tested on an analytic problem in tests/test_arclength.py); here
their values are checked against the one-parameter branch itself, which needs no second
derivative: near a fold the branch is ``lam1 = lam_f + kappa sigma^2 / 2 + O(sigma^3)``
with ``sigma = v^T (u - u_f)`` and, from differentiating ``G(u(sigma), lam1(sigma)) = 0``
twice, ``kappa = -a / b``. The two gaits at ``lam_f - delta`` (Newton at fixed ``lam1``,
first derivatives only) have ``sigma_+ |sigma_-| = -2 delta / kappa (1 + O(sigma^2))``.
"""

import numpy as np
import pytest

from slipcop_ocp.arclength.corrector import Corrector
from slipcop_ocp.codim2 import FoldCurveProblem
from slipcop_ocp.codim2.boundary import branch_problem, first_special
from slipcop_ocp.codim2.codim2_points import (
    CODIM2,
    KIND_CUSP,
    KIND_FOLD_BRANCH_POINT,
    fold_coefficients,
)
from slipcop_ocp.config import load_config

SLIP = "configs/table1_slip.yaml"
# the gaits' offsets from the fold: delta = 1e-7 in the speed puts them at |sigma| ~ 2e-3,
# so the O(sigma^2) term is ~1e-6 of kappa and the Newton tolerance (1e-12 in G) far less
# (measured agreement: 1.4e-7); 1e-5 leaves a factor 10 over the O(sigma^2) term
DELTA = 1e-7
KAPPA_AGREEMENT = 1e-5


@pytest.fixture(scope="module")
def fold_curve():
    """The SLIP Table 1 fold in apex speed at height 0.986, on its curve in the height."""
    cfg = load_config(SLIP)
    problem = branch_problem(cfg, "apex.speed")
    fold = first_special(problem, "up", (0.30, 0.45))
    curve = FoldCurveProblem(problem, "apex.height", fold.u, fold.lam)
    lam2 = curve.value()
    res = Corrector(curve, tol=1e-11).fixed(np.append(fold.u, fold.lam), lam2)
    assert res.converged, res.status
    return problem, curve, res.u, lam2


def test_the_quadratic_coefficient_is_the_branch_curvature_at_the_fold(fold_curve):
    problem, curve, x, lam2 = fold_curve
    u_f, lam_f = x[:-1], float(x[-1])
    c = fold_coefficients(curve, x, lam2)
    # both nonzero here: a generic fold, neither a cusp nor a branch point
    assert abs(c[KIND_CUSP]) > 1e-6 and abs(c[KIND_FOLD_BRANCH_POINT]) > 1e-4, c
    v, _, _ = curve.bordered(problem.linearize(u_f, lam_f)[1])
    v = v / np.linalg.norm(v)
    # kappa = -a / b in the unnormalised quantities
    G, J, G1 = problem.linearize(u_f, lam_f)
    ju_max = float(np.max(np.abs(J)))
    kappa = -(c[KIND_CUSP] * ju_max) / (c[KIND_FOLD_BRANCH_POINT] * np.linalg.norm(G1))
    # the two gaits just past the fold on the side where they exist
    side = np.sign(kappa)  # lam1 - lam_f has the sign of kappa on the branch
    assert side < 0  # the speed branch folds back: gaits below the fold speed
    newton = Corrector(problem, tol=1e-12, max_iter=20)
    sigmas = []
    for sign in (-1.0, 1.0):
        res = newton.fixed(u_f + sign * 3e-3 * v, lam_f + side * DELTA)
        assert res.converged, res.status
        sigmas.append(float(v @ (res.u - u_f)))
    assert sigmas[0] < 0 < sigmas[1], sigmas  # two distinct gaits, either side of the fold
    kappa_branch = 2.0 * side * DELTA / (sigmas[1] * abs(sigmas[0]))
    assert abs(kappa_branch - kappa) <= KAPPA_AGREEMENT * abs(kappa), (kappa_branch, kappa)


def test_every_curve_point_reports_both_coefficients_as_events(fold_curve):
    _, curve, x, lam2 = fold_curve
    events = curve.events(x, lam2)
    assert {(s, k) for s, k, _ in events} == set(CODIM2.items())
    c = fold_coefficients(curve, x, lam2)
    assert {k: value for _, k, value in events} == c
