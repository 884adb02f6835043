"""Collocation coefficients against exact values and polynomial identities, degrees 1-9.

Tolerances scale with the size of the numbers involved: a sum of ``n`` products
``sum_r a_r b_r`` computed in floating point is off by at most ~``n eps sum_r |a_r b_r|``;
the checks allow 16 times that (for the rounding of the coefficients themselves). The
coefficients grow with the degree (max |C| ~ 64 at degree 9), so a fixed absolute
tolerance would be either too loose at degree 1 or fail at 9.
"""

import math

import numpy as np
import pytest

from slipcop_ocp.collocation import collocation_points, collocation_scheme

DEGREES = range(1, 10)  # the config allows transcription.degree in [1, 9]
SCHEMES = [(s, d) for s in ("legendre", "radau") for d in DEGREES]
IDS = [f"{s}{d}" for s, d in SCHEMES]
EPS = np.finfo(float).eps


def _close(got, exact, scale, terms=1):
    """``|got - exact| <= 16 max(terms, 4) eps scale`` elementwise, ``scale`` the sum of
    |terms| (at least 1: a result near 0 is judged on the scale of its inputs)."""
    got, exact, scale = map(np.atleast_1d, (got, exact, scale))
    bound = 16 * max(terms, 4) * EPS * np.maximum(scale, 1.0)
    assert np.all(np.abs(got - exact) <= bound), (got, exact, np.abs(got - exact) / bound)


def _product_basis(points, x):
    """Lagrange basis through ``points`` at ``x`` by its product formula (independent of
    the package's barycentric evaluation)."""
    out = np.ones((len(x), len(points)))
    for r, pr in enumerate(points):
        for s, ps in enumerate(points):
            if s != r:
                out[:, r] *= (x - ps) / (pr - ps)
    return out


def test_known_points_and_weights():
    # Gauss-Legendre, 2 points on [0, 1]: 1/2 -+ sqrt(3)/6, weights 1/2 each
    np.testing.assert_allclose(collocation_points(2, "legendre"),
                               [0.5 - math.sqrt(3) / 6, 0.5 + math.sqrt(3) / 6], atol=1e-15)
    np.testing.assert_allclose(collocation_scheme(2, "legendre").B, [0.5, 0.5], atol=1e-15)
    # Radau IIA, 3 points: (4 -+ sqrt(6))/10, 1; weights (16 -+ sqrt(6))/36, 1/9
    np.testing.assert_allclose(collocation_points(3, "radau"),
                               [(4 - math.sqrt(6)) / 10, (4 + math.sqrt(6)) / 10, 1.0],
                               atol=1e-15)
    np.testing.assert_allclose(collocation_scheme(3, "radau").B,
                               [(16 - math.sqrt(6)) / 36, (16 + math.sqrt(6)) / 36, 1 / 9],
                               atol=1e-15)
    # Radau IIA, 2 points: 1/3, 1; weights 3/4, 1/4
    np.testing.assert_allclose(collocation_scheme(2, "radau").B, [0.75, 0.25], atol=1e-15)
    np.testing.assert_allclose(collocation_points(1, "radau"), [1.0])
    np.testing.assert_allclose(collocation_points(1, "legendre"), [0.5])


@pytest.mark.parametrize("scheme,degree", SCHEMES, ids=IDS)
def test_derivatives_of_polynomials_are_exact(scheme, degree):
    sch = collocation_scheme(degree, scheme)
    tau = sch.points
    for power in range(degree + 1):  # the basis spans polynomials of degree <= d
        values = tau**power
        slope = values @ sch.C
        exact = power * tau[1:] ** (power - 1) if power else np.zeros(degree)
        _close(slope, exact, np.abs(values) @ np.abs(sch.C), degree + 1)


@pytest.mark.parametrize("scheme,degree", SCHEMES, ids=IDS)
def test_end_values_and_basis_are_exact(scheme, degree):
    sch = collocation_scheme(degree, scheme)
    tau = sch.points
    for power in range(degree + 1):  # p(1) = 1 for p = tau^power
        _close(tau**power @ sch.D, 1.0, np.abs(tau**power) @ np.abs(sch.D), degree + 1)
    # Lagrange basis: l_r(tau_s) = delta_rs, and the basis sums to 1 anywhere
    np.testing.assert_array_equal(sch.basis(tau), np.eye(degree + 1))
    grid = np.linspace(0, 1, 7)
    values = sch.basis(grid)
    _close(values.sum(axis=1), np.ones(len(grid)), np.abs(values).sum(axis=1), degree + 1)
    _close(values, _product_basis(tau, grid), 1.0, degree + 1)
    if scheme == "radau":  # the last point is tau = 1: the end state is the last node
        assert tau[-1] == 1.0
        np.testing.assert_array_equal(sch.D, np.eye(degree + 1)[-1])


@pytest.mark.parametrize("scheme,degree", SCHEMES, ids=IDS)
def test_quadrature_order(scheme, degree):
    sch = collocation_scheme(degree, scheme)
    nodes = sch.points[1:]
    # Legendre is exact to degree 2d - 1, Radau to 2d - 2, and no further
    exact_to = 2 * degree - 1 if scheme == "legendre" else 2 * degree - 2
    for power in range(exact_to + 1):
        _close(sch.B @ nodes**power, 1 / (power + 1), np.abs(sch.B) @ nodes**power, degree)
    beyond = sch.B @ nodes ** (exact_to + 1) - 1 / (exact_to + 2)
    assert abs(beyond) > 1e3 * EPS
    assert np.all(sch.B > 0)  # Gauss and Radau weights are positive
    # the weights are the integrals of the Lagrange basis through the collocation points,
    # integrated exactly by a Gauss rule of twice the degree
    s2, w2 = np.polynomial.legendre.leggauss(2 * degree)
    _close(sch.B, (w2 / 2) @ _product_basis(nodes, (s2 + 1) / 2), 1.0, 2 * degree)


@pytest.mark.parametrize("degree", DEGREES, ids=[f"legendre{d}" for d in DEGREES])
def test_legendre_points_and_weights_against_numpy_gauss(degree):
    # numpy.polynomial.legendre.leggauss on [-1, 1], mapped to [0, 1]: (s + 1)/2 and w/2
    s, w = np.polynomial.legendre.leggauss(degree)
    sch = collocation_scheme(degree, "legendre")
    _close(sch.points[1:], (s + 1) / 2, 1.0)
    _close(sch.B, w / 2, 1.0)
    _close(sch.points[1:] + sch.points[1:][::-1], 1.0, 1.0)  # symmetric about 1/2


def _product_derivatives(points, x_index):
    """``l_r'(points[j])`` for every ``r`` at the node ``j = x_index``, from the product
    formula: prod_{s != r, j} (t_j - t_s) / prod_{s != r} (t_r - t_s) for r != j, and
    sum_{s != j} 1 / (t_j - t_s) for r = j."""
    t, j = points, x_index
    out = np.empty(len(t))
    for r in range(len(t)):
        if r == j:
            out[r] = sum(1 / (t[j] - t[s]) for s in range(len(t)) if s != j)
            continue
        num = np.prod([t[j] - t[s] for s in range(len(t)) if s not in (r, j)])
        den = np.prod([t[r] - t[s] for s in range(len(t)) if s != r])
        out[r] = num / den
    return out


@pytest.mark.parametrize("scheme,degree", SCHEMES, ids=IDS)
def test_coefficients_against_the_product_formula(scheme, degree):
    # C and D from the package's barycentric formulas against the product formulas of
    # the Lagrange basis and its derivative at the nodes (each of d + 1 factors rounded)
    sch = collocation_scheme(degree, scheme)
    tau = sch.points
    for j in range(1, degree + 1):
        exact = _product_derivatives(tau, j)
        _close(sch.C[:, j - 1], exact, np.abs(exact), degree + 1)
    _close(sch.D, _product_basis(tau, np.array([1.0]))[0], 1.0, degree + 1)


def test_bad_scheme():
    with pytest.raises(ValueError, match="allowed"):
        collocation_points(3, "chebyshev")
