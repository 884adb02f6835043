"""The protocol a problem offers the continuation engine: a square system ``G(u, lam) = 0``.

The engine knows nothing else about the problem. ``u`` has ``n`` entries, ``lam`` is the
scalar continuation parameter, and the branch is the curve ``G(u, lam) = 0`` in
``(u, lam)``, a space of dimension ``n + 1``; points of it are written ``x = (u, lam)``.

Required methods: :meth:`Problem.residual` and :meth:`Problem.jacobian`. Optional hooks,
found with ``getattr`` (a problem without them simply has no such special points):

``admissible(u, lam) -> list[tuple[str, float]]``
    Named margins, ``>= 0`` inside the admissible set (inequalities, bounds). A margin
    crossing zero is a ``bound`` special point and ends the branch.
``monitor(u, lam, Ju) -> ndarray``
    Multipliers (complex), e.g. Floquet multipliers; all of modulus ``< 1`` means stable.
    The attribute ``trivial_multipliers`` (a sequence of complex numbers, default empty)
    names the multipliers that are always there (e.g. ``1`` for an autonomous orbit):
    for each of them the nearest computed multiplier is excluded.
``events(u, lam) -> list[tuple[str, str, float]]``
    Named test functions of the problem's own special points, ``(special, kind, value)``:
    where a value changes sign between two points of the branch, a point ``special`` of
    that ``kind`` is located there (as a fold is), and the branch goes on (e.g. the cusps
    of a curve of folds, :mod:`slipcop_ocp.codim2.codim2_points`).
``fallback(u_pred, lam) -> ndarray | None``
    A slower corrector at fixed ``lam`` (e.g. IPOPT), tried when Newton fails at the
    smallest step. Its answer is polished by Newton before it is accepted.
``linearize(u, lam) -> (G, Ju_data, G_lam)`` with the attribute ``jacobian_pattern``
    The fast path of the corrector: ``G``, the nonzeros of ``Ju`` in the fixed csc
    pattern ``jacobian_pattern = (indptr, indices)`` and ``G_lam``, from one evaluation
    (e.g. a compiled function writing into buffers). Without it the corrector calls
    ``residual`` at every iterate and ``jacobian`` where it factorises.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp

from .linalg import BorderedPattern


@runtime_checkable
class Problem(Protocol):
    """A square system ``G(u, lam) = 0`` with its Jacobian."""

    def residual(self, u: np.ndarray, lam: float) -> np.ndarray:
        """``G(u, lam)``, shape ``(n,)``."""

    def jacobian(self, u: np.ndarray, lam: float) -> tuple[sp.spmatrix | np.ndarray, np.ndarray]:
        """``(dG/du, dG/dlam)``: a sparse (preferably csc) or dense ``(n, n)``, and ``(n,)``."""


def jacobian_csc(problem: Problem, u: np.ndarray, lam: float) -> tuple[sp.csc_matrix, np.ndarray]:
    """The problem's Jacobian as ``(csc matrix, 1-D array)``, whatever type it returned."""
    Ju, G_lam = problem.jacobian(u, lam)
    return sp.csc_matrix(Ju), np.asarray(G_lam, dtype=float).ravel()


def trivial_multipliers(problem: Problem) -> tuple[complex, ...]:
    """The multipliers the problem always has (``problem.trivial_multipliers``), else ``()``."""
    return tuple(getattr(problem, "trivial_multipliers", ()))


class Linearization:
    """``G``, ``Ju`` and ``G_lam`` at one point ``x = (u, lam)``.

    ``G`` is evaluated at once; the Jacobian comes with it on the fast path (the
    problem's ``linearize``), else from ``problem.jacobian`` on first use (a chord step
    needs only ``G``).
    """

    def __init__(self, u, lam, G, jacobian):
        self.u, self.lam = u, float(lam)
        self.G = G
        self._jacobian = jacobian  # () -> (Ju data, G_lam, pattern)
        self._jac = None

    @property
    def x(self) -> np.ndarray:
        return np.append(self.u, self.lam)

    def _parts(self):
        if self._jac is None:
            self._jac = self._jacobian()
        return self._jac

    @property
    def G_lam(self) -> np.ndarray:
        return self._parts()[1]

    @property
    def Ju(self) -> sp.csc_matrix:
        data, _, pattern = self._parts()
        n = pattern.n
        return sp.csc_matrix((data, pattern.ju_indices, pattern.ju_indptr), shape=(n, n))

    def finite(self) -> bool:
        data, G_lam, _ = self._parts()
        return bool(np.all(np.isfinite(data)) and np.all(np.isfinite(G_lam)))

    def bordered(self, row: np.ndarray) -> sp.csc_matrix:
        """``[[Ju, G_lam], [row^T]]`` (one matrix object per pattern, overwritten)."""
        data, G_lam, pattern = self._parts()
        return pattern.matrix(data, G_lam, np.asarray(row, dtype=float))


def linearizer(problem: Problem):
    """``(u, lam) -> Linearization`` for ``problem``: its ``linearize`` hook if it has one,
    else ``residual`` and ``jacobian`` (the bordered pattern rebuilt when ``Ju``'s
    sparsity changes)."""
    fast = getattr(problem, "linearize", None)
    if fast is not None:
        indptr, indices = problem.jacobian_pattern
        pattern = BorderedPattern(len(indptr) - 1, indptr, indices)

        def at(u, lam):
            u = np.array(u, dtype=float)
            G, data, G_lam = fast(u, lam)
            return Linearization(u, lam, G, lambda: (data, G_lam, pattern))

        return at
    patterns: list[BorderedPattern] = []

    def pattern_of(Ju: sp.csc_matrix) -> BorderedPattern:
        if not patterns or not patterns[0].same(Ju.indptr, Ju.indices):
            patterns[:] = [BorderedPattern(Ju.shape[0], Ju.indptr.copy(), Ju.indices.copy())]
        return patterns[0]

    def at(u, lam):
        u = np.array(u, dtype=float)
        G = np.asarray(problem.residual(u, lam), dtype=float).ravel()

        def jacobian():
            Ju, G_lam = jacobian_csc(problem, u, lam)
            Ju.sort_indices()
            return Ju.data, G_lam, pattern_of(Ju)

        return Linearization(u, lam, G, jacobian)

    return at
