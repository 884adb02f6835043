"""Collocation coefficients against exact values and polynomial identities."""

import math

import numpy as np
import pytest

from slipcop_ocp.collocation import collocation_points, collocation_scheme

SCHEMES = [(s, d) for s in ("legendre", "radau") for d in (1, 2, 3, 4, 5)]


def test_known_points():
    # Gauss-Legendre, 2 points on [0, 1]: 1/2 -+ sqrt(3)/6
    np.testing.assert_allclose(collocation_points(2, "legendre"),
                               [0.5 - math.sqrt(3) / 6, 0.5 + math.sqrt(3) / 6], atol=1e-15)
    # Radau IIA, 3 points: (4 -+ sqrt(6))/10, 1
    np.testing.assert_allclose(collocation_points(3, "radau"),
                               [(4 - math.sqrt(6)) / 10, (4 + math.sqrt(6)) / 10, 1.0],
                               atol=1e-15)
    np.testing.assert_allclose(collocation_points(1, "radau"), [1.0])
    np.testing.assert_allclose(collocation_points(1, "legendre"), [0.5])


@pytest.mark.parametrize("scheme,degree", SCHEMES, ids=[f"{s}{d}" for s, d in SCHEMES])
def test_polynomials_are_reproduced(scheme, degree):
    sch = collocation_scheme(degree, scheme)
    tau = sch.points
    for power in range(degree + 1):  # the basis spans polynomials of degree <= d
        values = tau**power
        slope = values @ sch.C
        exact = power * tau[1:] ** (power - 1) if power else np.zeros(degree)
        np.testing.assert_allclose(slope, exact, atol=1e-11)
        assert values @ sch.D == pytest.approx(1.0, abs=1e-12)
    # quadrature order: Legendre exact to degree 2d-1, Radau to 2d-2
    exact_to = 2 * degree - 1 if scheme == "legendre" else 2 * degree - 2
    for power in range(exact_to + 1):
        assert sch.B @ tau[1:] ** power == pytest.approx(1 / (power + 1), abs=1e-13)
    np.testing.assert_allclose(sch.basis(tau), np.eye(degree + 1), atol=1e-12)


def test_bad_scheme():
    with pytest.raises(ValueError, match="allowed"):
        collocation_points(3, "chebyshev")
