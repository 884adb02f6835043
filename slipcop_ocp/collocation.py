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

:class:`PhaseCollocation` applies a scheme to consecutive contact phases: each phase on
normalised time ``tau in [0, 1]`` with ``dx/dtau = T f(x)``, ``n`` equal intervals, one
Lagrange polynomial of degree ``d`` per interval; it is written for numeric and CasADi
arguments alike (the transcription passes SX symbols).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre as npleg

from .model import stance_dynamics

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


class PhaseCollocation:
    """Collocation of consecutive contact phases (the segments of a cycle).

    ``structure`` gives the scheme, the degree, the model (``cop_moves``) and the COP mode
    (``mu_value``, one or per leg); ``phases`` the :class:`~slipcop_ocp.model.Phase` of
    each segment and ``intervals`` their numbers of intervals.
    """

    def __init__(self, structure, phases, intervals):
        self.structure = structure
        self.phases = tuple(phases)
        self.intervals = tuple(intervals)
        self.scheme = collocation_scheme(structure.degree, structure.scheme)
        # Radau's last point is the interval end: no separate end states, no continuity rows
        self.end_is_collocated = bool(abs(self.scheme.points[-1] - 1.0) < 1e-14)

    def add_blocks(self, layout):
        d = self.structure.degree
        for phase, n in zip(self.phases, self.intervals):
            layout.add(f"{phase.name}.colloc", (n, d, phase.n_states))
            if not self.end_is_collocated:
                layout.add(f"{phase.name}.ends", (n, phase.n_states))

    def state_index(self, layout, name_of) -> np.ndarray:
        """Indices in the vector of one state per stance leg at every node of every
        phase: ``name_of(leg)`` names it (e.g. ``fd_<leg>``, the COP speed)."""
        out = []
        for phase in self.phases:
            for leg in phase.stance:
                m = phase.index(name_of(leg))
                for block in (f"{phase.name}.colloc", f"{phase.name}.ends"):
                    if block in layout.blocks:
                        out.append(layout.indices(block)[..., m].ravel())
        return np.concatenate(out)

    def phase(self, ip, v, start, duration, k, rows, path):
        """Collocation rows of phase ``ip`` from ``start``; returns its end state.

        ``path(rows, name, interval, j, state)`` adds the path constraints at one
        collocation point.
        """
        s, sch = self.structure, self.scheme
        phase, n = self.phases[ip], self.intervals[ip]
        colloc = v[f"{phase.name}.colloc"]
        h = duration / n
        x_begin = list(start)
        for i in range(n):
            points = [x_begin] + [list(colloc[i, j]) for j in range(s.degree)]
            for j in range(1, s.degree + 1):
                xj = points[j]
                rate = stance_dynamics(phase, xj, k, s.mu_value, s.cop_moves)
                for m in range(phase.n_states):
                    slope = sum(sch.C[r, j - 1] * points[r][m] for r in range(s.degree + 1))
                    rows.equal(h * rate[m] - slope, f"{phase.name}[{i}].colloc{j}.{m}")
                path(rows, phase, i, j, xj)
            if self.end_is_collocated:
                x_begin = points[-1]
                continue
            ends = v[f"{phase.name}.ends"]
            for m in range(phase.n_states):
                end = sum(sch.D[r] * points[r][m] for r in range(s.degree + 1))
                rows.equal(ends[i, m] - end, f"{phase.name}[{i}].continuity.{m}")
            x_begin = list(ends[i])
        return x_begin

    def trajectory(self, vals: dict, starts) -> list:
        """Per phase ``(tau, states)`` at all nodes in time order, from ``tau = 0`` to 1."""
        out = []
        pts = self.scheme.points
        d = self.structure.degree
        for phase, n, x0 in zip(self.phases, self.intervals, starts):
            colloc = vals[f"{phase.name}.colloc"]
            ends = vals[f"{phase.name}.ends"] if not self.end_is_collocated else colloc[:, -1]
            taus, states = [0.0], [np.asarray(x0, float)]
            for i in range(n):
                for j in range(d):
                    if pts[j + 1] < 1.0:
                        taus.append((i + pts[j + 1]) / n)
                        states.append(colloc[i, j])
                taus.append((i + 1) / n)
                states.append(ends[i])
            out.append((np.array(taus), np.array(states)))
        return out

    def evaluate(self, vals: dict, starts, ip: int, tau) -> np.ndarray:
        """States of phase ``ip`` at normalised times ``tau`` from its polynomials."""
        phase, n = self.phases[ip], self.intervals[ip]
        colloc = vals[f"{phase.name}.colloc"]
        ends = vals.get(f"{phase.name}.ends")
        tau = np.clip(np.atleast_1d(np.asarray(tau, float)), 0.0, 1.0)
        i = np.minimum((tau * n).astype(int), n - 1)
        basis = self.scheme.basis(tau * n - i)  # (len(tau), d + 1)
        begins = np.vstack([np.asarray(starts[ip], float)[None, :],
                            colloc[:-1, -1] if ends is None else ends[:-1]])
        nodes = np.concatenate([begins[:, None, :], colloc], axis=1)  # (n, d + 1, n_x)
        return np.einsum("kr,krm->km", basis, nodes[i])

    def sample_into(self, vals: dict, sample_phase):
        """Fill the state blocks from ``sample_phase(ip, tau) -> states (len(tau), n_x)``."""
        pts = self.scheme.points
        d = self.structure.degree
        for ip, (phase, n) in enumerate(zip(self.phases, self.intervals)):
            tau = (np.arange(n)[:, None] + pts[None, 1:]) / n
            vals[f"{phase.name}.colloc"] = sample_phase(ip, tau.ravel()).reshape(n, d, -1)
            if not self.end_is_collocated:
                vals[f"{phase.name}.ends"] = sample_phase(ip, np.arange(1, n + 1) / n)
        return vals
