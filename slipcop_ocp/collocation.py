"""Collocation points, differentiation and continuity coefficients (numpy only).

On the unit interval ``tau in [0, 1]`` a state is represented by the Lagrange
polynomial through ``tau_0 = 0`` and the ``d`` collocation points
``tau_1 .. tau_d``. :func:`collocation_scheme` returns

- ``points``: ``[0, tau_1, ..., tau_d]``;
- ``C``: ``C[r, j]`` is the derivative of the basis polynomial ``r`` at ``tau_j``
  (``j = 1..d``), so ``x'(tau_j) = sum_r C[r, j] x_r``;
- ``D``: ``D[r]`` is the basis polynomial ``r`` at ``tau = 1``, so the interval's end
  state is ``sum_r D[r] x_r``;
- ``B``: quadrature weights on ``tau_1 .. tau_d``, exact for polynomials of degree
  ``2d - 1`` (Legendre) or ``2d - 2`` (Radau).

Legendre points are the Gauss-Legendre roots (order ``2d``); Radau points are the
Radau IIA points (order ``2d - 1``, the last one at ``tau = 1``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre as npleg
from numpy.polynomial import polynomial as nppoly

SCHEMES = ("legendre", "radau")


def collocation_points(degree: int, scheme: str) -> np.ndarray:
    """The ``degree`` collocation points in (0, 1] of a scheme, ascending."""
    if degree < 1:
        raise ValueError("degree must be at least 1")
    if scheme == "legendre":
        roots = npleg.leggauss(degree)[0]
    elif scheme == "radau":
        # Radau IIA: roots of P_d(s) - P_{d-1}(s) on s in [-1, 1] (includes s = 1).
        coef = np.zeros(degree + 1)
        coef[degree] = 1.0
        coef[degree - 1] = -1.0
        roots = npleg.legroots(coef)
    else:
        raise ValueError(f"unknown scheme {scheme!r}; allowed: {SCHEMES}")
    return np.sort((np.real(roots) + 1.0) / 2.0)


@dataclass(frozen=True)
class CollocationScheme:
    scheme: str
    degree: int
    points: np.ndarray  # (d + 1,), points[0] = 0
    C: np.ndarray  # (d + 1, d)
    D: np.ndarray  # (d + 1,)
    B: np.ndarray  # (d,)
    coefficients: np.ndarray  # (d + 1, d + 1): power-series coefficients of each basis

    def basis(self, tau) -> np.ndarray:
        """Values ``l_r(tau)`` of the Lagrange basis, shape ``(len(tau), d + 1)``."""
        tau = np.atleast_1d(np.asarray(tau, float))
        powers = tau[:, None] ** np.arange(self.degree + 1)[None, :]
        return powers @ self.coefficients.T


def _basis_coefficients(points):
    coeffs = []
    for r in range(len(points)):
        c = np.array([1.0])
        for s, ts in enumerate(points):
            if s != r:
                c = nppoly.polymul(c, np.array([-ts, 1.0]) / (points[r] - ts))
        coeffs.append(c)
    return coeffs


def collocation_scheme(degree: int, scheme: str) -> CollocationScheme:
    """Build the coefficients of a collocation scheme (see the module docstring)."""
    tau = np.concatenate([[0.0], collocation_points(degree, scheme)])
    coeffs = _basis_coefficients(tau)
    C = np.array([[nppoly.polyval(tj, nppoly.polyder(c)) for tj in tau[1:]] for c in coeffs])
    D = np.array([nppoly.polyval(1.0, c) for c in coeffs])
    # Quadrature on the collocation points alone (interpolatory, Gauss/Radau weights).
    B = np.array([nppoly.polyval(1.0, nppoly.polyint(c)) for c in _basis_coefficients(tau[1:])])
    coefficients = np.array([np.pad(c, (0, degree + 1 - len(c))) for c in coeffs])
    return CollocationScheme(scheme, degree, tau, C, D, B, coefficients)
