"""Newton correctors: pseudo-arclength (through folds) and natural-parameter (at fixed lam).

Both stop with ``status == "converged"`` only when the residual's max-norm is at most
``tol`` **and** the last Newton step's max-norm is at most ``step_tol * (1 + |x|_inf)``.
Nothing is loosened when they fail; the status says why: ``"max_iter"``, ``"nonfinite"``
(residual or Jacobian not finite, e.g. outside the problem's domain) or ``"singular"``
(the linear system could not be solved).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .linalg import SingularMatrix, bordered, factorize, solve
from .problem import Problem, jacobian_csc


@dataclass
class CorrectorResult:
    """Outcome of one Newton solve.

    Attributes
    ----------
    u, lam : the last iterate (the solution if converged).
    iterations : int
        Number of Newton steps (linear solves) taken.
    status : str
        ``"converged"``, ``"max_iter"``, ``"nonfinite"`` or ``"singular"``.
    residual_norm : float
        ``max |G|`` at the last iterate.
    """

    u: np.ndarray
    lam: float
    iterations: int
    status: str
    residual_norm: float

    @property
    def converged(self) -> bool:
        return self.status == "converged"


def _newton(F, J, x, *, tol, step_tol, max_iter, unpack) -> CorrectorResult:
    """Newton on ``F(x) = 0`` with ``J(x)`` sparse; ``unpack(x) -> (u, lam)``."""
    step = np.inf
    for k in range(max_iter + 1):
        r = F(x)
        r_norm = float(np.max(np.abs(r))) if r.size else 0.0
        if not np.isfinite(r_norm):
            return CorrectorResult(*unpack(x), k, "nonfinite", r_norm)
        if r_norm <= tol and step <= step_tol * (1.0 + np.max(np.abs(x))):
            return CorrectorResult(*unpack(x), k, "converged", r_norm)
        if k == max_iter:
            break
        try:
            A = J(x)
            if not np.all(np.isfinite(A.data)):
                return CorrectorResult(*unpack(x), k, "nonfinite", r_norm)
            dx = solve(factorize(A), -r)
        except SingularMatrix:
            return CorrectorResult(*unpack(x), k, "singular", r_norm)
        x = x + dx
        step = float(np.max(np.abs(dx)))
    return CorrectorResult(*unpack(x), max_iter, "max_iter", r_norm)


def newton_arclength(problem: Problem, x0: np.ndarray, d: np.ndarray, ds: float, *,
                     tol: float = 1e-10, step_tol: float = 1e-10,
                     max_iter: int = 10) -> CorrectorResult:
    """Solve ``G(u, lam) = 0``, ``d . (x - x0) = ds`` from the prediction ``x0 + ds d``.

    Parameters
    ----------
    problem : Problem
    x0 : ndarray, shape (n+1,)
        The last point ``(u, lam)`` of the branch.
    d : ndarray, shape (n+1,)
        Unit predictor direction (tangent or secant); the correction stays on the
        hyperplane orthogonal to it at distance ``ds`` from ``x0``.
    ds : float
        Step length along ``d``.
    tol, step_tol, max_iter : convergence test and iteration limit (see module doc).
    """
    n = x0.size - 1

    def F(x):
        return np.append(problem.residual(x[:n], x[n]), d @ (x - x0) - ds)

    def J(x):
        Ju, G_lam = jacobian_csc(problem, x[:n], x[n])
        return bordered(Ju, G_lam, d)

    return _newton(F, J, x0 + ds * d, tol=tol, step_tol=step_tol, max_iter=max_iter,
                   unpack=lambda x: (x[:n].copy(), float(x[n])))


def newton_fixed(problem: Problem, u0: np.ndarray, lam: float, *, tol: float = 1e-10,
                 step_tol: float = 1e-10, max_iter: int = 10) -> CorrectorResult:
    """Solve ``G(u, lam) = 0`` for ``u`` at fixed ``lam`` (natural parameter) from ``u0``."""
    return _newton(lambda u: np.asarray(problem.residual(u, lam), dtype=float),
                   lambda u: jacobian_csc(problem, u, lam)[0], np.asarray(u0, dtype=float),
                   tol=tol, step_tol=step_tol, max_iter=max_iter,
                   unpack=lambda u: (u.copy(), float(lam)))
