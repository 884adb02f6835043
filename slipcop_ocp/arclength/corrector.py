"""Newton correctors: pseudo-arclength (through folds) and natural-parameter (at fixed lam).

Both are one Newton iteration on the bordered system ``[G(u, lam); c . x - target] = 0``:
the pseudo-arclength condition ``d . (x - x0) = ds`` (``c = d``), or ``lam = value``
(``c = e_lam``). A :class:`Corrector` serves one branch: every iterate costs one
evaluation of ``G``, ``Ju`` and ``G_lam`` together (the problem's ``linearize`` hook, into
preallocated buffers; else ``residual`` and, only when a factorisation needs it,
``jacobian``), and the sparse LU of the bordered matrix is kept across iterates, steps and
the tangent (:meth:`Corrector.state`): a correction starts with the kept factorisation (a
chord step) when it was made within :data:`CHORD_RADIUS` of the start, and refactorises
when a step shrinks the residual by less than :data:`REFACTOR_RATIO`.

A correction stops with ``status == "converged"`` when the residual's max-norm is at most
``tol``, after one last step with the factors at hand (a solve, no evaluation: the
accuracy of one more iteration without its cost; ``residual_norm`` and the linearisation
are those before it, off by that step, at most about tol times |J^-1|). Nothing is
loosened when it fails; the status says why: ``"max_iter"``, ``"nonfinite"`` (residual or
Jacobian not finite, e.g. outside the problem's domain) or ``"singular"`` (the linear
system could not be solved).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .linalg import SingularMatrix, factorize, solve
from .protocol import Linearization, Problem, linearizer

REFACTOR_RATIO = 0.2  # a chord step must shrink the residual 5x, else refactorise
# A kept factorisation is used only from starts within this relative distance (per
# component, relative to 1 + |x|) of where it was made: a chord iteration with the
# Jacobian of a distant point converges slowly or to another root
CHORD_RADIUS = 0.02
CHORD_STEPS = 2  # chord steps allowed per fresh factorisation within max_iter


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
    factorizations : int
        Sparse LU factorisations made.
    linearization : Linearization or None
        ``G``, ``Ju`` and ``G_lam`` at the last iterate.
    time_s : float
        Wall time of the solve.
    tested_iterations : int
        The iterations a step-size test (last step ``<= step_tol (1 + |x|)``) would have
        needed: ``iterations``, plus one if the last step was not yet below it (or no
        step was taken). Known without that iteration; the step-length control reads it
        (:class:`~.stepsize.StepControl`, whose thresholds count that way).
    """

    u: np.ndarray
    lam: float
    iterations: int
    status: str
    residual_norm: float
    factorizations: int = 0
    linearization: Linearization | None = None
    time_s: float = 0.0
    tested_iterations: int = 0

    @property
    def converged(self) -> bool:
        return self.status == "converged"


class Corrector:
    """Newton on the bordered system of one problem, with its LU kept between solves.

    Parameters
    ----------
    problem : Problem
    tol : float
        Convergence: ``max |G| <= tol`` (and the bordering row met to ``tol``).
    max_iter : int
        Newton steps with a fresh factorisation; chord steps with a kept one are allowed
        :data:`CHORD_STEPS` times as many in total.
    step_tol : float
        Relative step size of :attr:`CorrectorResult.tested_iterations` (no test of
        convergence: a converged residual is converged).
    """

    def __init__(self, problem: Problem, *, tol: float = 1e-10, max_iter: int = 10,
                 step_tol: float = 1e-10):
        self.problem, self.tol, self.max_iter = problem, tol, max_iter
        self.step_tol = step_tol
        self.linearize = linearizer(problem)
        self.lu = None
        self._lu_at = self._lu_row = None

    # -- the kept factorisation -----------------------------------------------------
    def factor(self, lin: Linearization, row: np.ndarray):
        """Factorise the bordered matrix at ``lin`` with ``row`` and keep it."""
        self.lu = None
        lu = factorize(lin.bordered(row))
        self.lu, self._lu_at, self._lu_row = lu, lin.x, np.array(row, dtype=float)
        return lu

    def _near(self, x: np.ndarray) -> bool:
        return self.lu is not None and self._lu_at.size == x.size and \
            float(np.max(np.abs(x - self._lu_at) / (1.0 + np.abs(x)))) <= CHORD_RADIUS

    # -- a correction ---------------------------------------------------------------
    def solve(self, x: np.ndarray, row: np.ndarray, target: float,
              chord: bool = True) -> CorrectorResult:
        """Solve ``G(x) = 0``, ``row . x = target`` from ``x`` (see the module doc).

        ``chord=False``: Newton's method proper, a fresh factorisation at every iterate
        (its iteration count is then a measure of the step, which the step-length
        control reads)."""
        t0 = time.perf_counter()
        x = np.array(x, dtype=float)
        n = x.size - 1
        lin = self.linearize(x[:n], float(x[n]))
        F = np.append(lin.G, row @ x - target)
        fresh = not (chord and self._near(x))
        steps = factorizations = 0
        last_step = np.inf
        limit = (CHORD_STEPS + 1) * self.max_iter

        def result(status):
            small = last_step <= self.step_tol * (1.0 + float(np.max(np.abs(x))))
            return CorrectorResult(x[:n].copy(), float(x[n]), steps, status, norm,
                                   factorizations, lin, time.perf_counter() - t0,
                                   steps + (0 if small else 1))

        while True:
            norm = float(np.max(np.abs(F)))
            if not np.isfinite(norm):
                return result("nonfinite")
            if norm <= self.tol:
                if self.lu is not None and norm > 0 and np.array_equal(self._lu_row, row):
                    # one more step with the factors at hand (of this system's bordering
                    # row), without the evaluation that would only confirm it: the point
                    # gains the accuracy a step-size test would have bought with a whole
                    # iteration
                    dx = self.lu.solve(-F)
                    if np.all(np.isfinite(dx)):
                        x = x + dx
                return result("converged")
            if factorizations >= self.max_iter and fresh or steps >= limit:
                return result("max_iter")
            if fresh:
                if not lin.finite():
                    return result("nonfinite")
                try:
                    self.factor(lin, row)
                except SingularMatrix:
                    return result("singular")
                factorizations += 1
            try:
                dx = solve(self.lu, -F)
            except SingularMatrix:
                if fresh:
                    return result("singular")
                fresh = True
                continue
            steps += 1
            x_new = x + dx
            lin_new = self.linearize(x_new[:n], float(x_new[n]))
            F_new = np.append(lin_new.G, row @ x_new - target)
            norm_new = float(np.max(np.abs(F_new)))
            if not fresh and not norm_new < norm:  # a chord step that does not help
                fresh = True  # (also a non-finite one): refactorise at x, drop the step
                continue
            # a freshly factorised step is Newton's, taken as it is; a slow step of
            # either kind is followed by a fresh factorisation at the new point
            fresh = not (chord and norm_new <= REFACTOR_RATIO * norm)
            x, lin, F = x_new, lin_new, F_new
            last_step = float(np.max(np.abs(dx)))

    def arclength(self, x0: np.ndarray, d: np.ndarray, ds: float,
                  chord: bool = True) -> CorrectorResult:
        """Solve ``G(u, lam) = 0``, ``d . (x - x0) = ds`` from the prediction ``x0 + ds d``."""
        return self.solve(x0 + ds * d, d, float(d @ x0) + ds, chord)

    def fixed(self, u0: np.ndarray, lam: float) -> CorrectorResult:
        """Solve ``G(u, lam) = 0`` for ``u`` at fixed ``lam`` from ``u0``."""
        u0 = np.asarray(u0, dtype=float)
        e = np.zeros(u0.size + 1)
        e[-1] = 1.0
        return self.solve(np.append(u0, lam), e, float(lam))


def newton_arclength(problem: Problem, x0: np.ndarray, d: np.ndarray, ds: float, *,
                     tol: float = 1e-10, max_iter: int = 10,
                     step_tol: float = 1e-10) -> CorrectorResult:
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
    tol, max_iter, step_tol : convergence test, iteration limit, the step size of
        ``tested_iterations`` (see :class:`Corrector`).
    """
    return Corrector(problem, tol=tol, max_iter=max_iter, step_tol=step_tol).arclength(
        np.asarray(x0, dtype=float), np.asarray(d, dtype=float), ds)


def newton_fixed(problem: Problem, u0: np.ndarray, lam: float, *, tol: float = 1e-10,
                 max_iter: int = 10, step_tol: float = 1e-10) -> CorrectorResult:
    """Solve ``G(u, lam) = 0`` for ``u`` at fixed ``lam`` (natural parameter) from ``u0``."""
    return Corrector(problem, tol=tol, max_iter=max_iter, step_tol=step_tol).fixed(u0, lam)
