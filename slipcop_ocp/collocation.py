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
        roots = np.sort(np.real(npleg.legroots(coef)))
        roots[-1] = 1.0  # s = 1 exactly, not a root-finder's 1 - 1e-16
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

    def basis(self, tau) -> np.ndarray:
        """Values ``l_r(tau)`` of the Lagrange basis, shape ``(len(tau), d + 1)``."""
        return _barycentric_basis(self.points, np.atleast_1d(np.asarray(tau, float)))


# The coefficients come from the barycentric form of the Lagrange basis (Berrut &
# Trefethen, SIAM Review 46, 2004), which is accurate to a few ulps of the coefficients'
# size at every degree; products of monomials lose ~1e-11 by degree 9.

def _barycentric_weights(points) -> np.ndarray:
    diff = points[:, None] - points[None, :]
    np.fill_diagonal(diff, 1.0)
    return 1.0 / np.prod(diff, axis=1)


def _barycentric_basis(points, tau) -> np.ndarray:
    w = _barycentric_weights(points)
    diff = tau[:, None] - points[None, :]
    exact = diff == 0.0
    diff[exact] = 1.0
    terms = w / diff
    hit = exact.any(axis=1)
    values = exact.astype(float)  # at a node: the unit vector
    values[~hit] = terms[~hit] / terms[~hit].sum(axis=1, keepdims=True)
    return values


def _differentiation_matrix(points) -> np.ndarray:
    """``M[i, r] = l_r'(points[i])``."""
    w = _barycentric_weights(points)
    diff = points[:, None] - points[None, :]
    np.fill_diagonal(diff, 1.0)
    M = (w[None, :] / w[:, None]) / diff
    np.fill_diagonal(M, 0.0)
    np.fill_diagonal(M, -M.sum(axis=1))
    return M


def _quadrature_weights(degree: int, scheme: str) -> np.ndarray:
    """Gauss-Legendre or Radau IIA weights on [0, 1] (closed forms on [-1, 1], halved)."""
    if scheme == "legendre":
        return npleg.leggauss(degree)[1] / 2.0
    if degree == 1:
        return np.array([1.0])
    # right Radau points s_i on [-1, 1] (the last is s = 1): w_i = (1 + s_i) /
    # (d^2 P_{d-1}(s_i)^2), and 2 / d^2 at s = 1
    s = 2.0 * collocation_points(degree, "radau") - 1.0
    p = npleg.legval(s[:-1], np.eye(degree)[degree - 1])
    w = np.append((1.0 + s[:-1]) / (degree**2 * p**2), 2.0 / degree**2)
    return w / 2.0


def collocation_scheme(degree: int, scheme: str) -> CollocationScheme:
    """Build the coefficients of a collocation scheme (see the module docstring)."""
    tau = np.concatenate([[0.0], collocation_points(degree, scheme)])
    C = _differentiation_matrix(tau)[1:].T.copy()
    D = _barycentric_basis(tau, np.array([1.0]))[0]
    B = _quadrature_weights(degree, scheme)
    return CollocationScheme(scheme, degree, tau, C, D, B)
