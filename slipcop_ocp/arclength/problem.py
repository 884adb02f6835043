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
``fallback(u_pred, lam) -> ndarray | None``
    A slower corrector at fixed ``lam`` (e.g. IPOPT), tried when Newton fails at the
    smallest step. Its answer is polished by Newton before it is accepted.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp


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
