"""Newton's method on a square sparse system, with its LU factorisation kept between calls.

The equations ``G(u; args) = 0`` come as a CasADi function returning ``G`` and the sparse
Jacobian ``dG/du``. Evaluation writes straight into numpy buffers (a CasADi call through
the generic Python interface converts every output and costs several times the
evaluation itself). The sparse LU (SuperLU, :func:`scipy.sparse.linalg.splu`) costs most of
a Newton step, so it is kept: a correction starts with the factorisation of the previous
one (a chord step), and refactorises only when a step reduces the residual by less than
:data:`REFACTOR_RATIO`. Along a branch of gaits the Jacobian changes slowly, so most
corrections need no new factorisation.

Convergence: ``max |G| <= tol``. Failure: a non-finite residual, a freshly factorised
step that does not reduce the residual even when halved :data:`BACKTRACKS` times, a
singular Jacobian, or ``max_iter`` steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sparse
from scipy.sparse.linalg import splu

REFACTOR_RATIO = 0.2  # a chord step must shrink the residual 5x, else refactorise
BACKTRACKS = 4  # halvings of a freshly factorised step that does not reduce the residual
# A kept factorisation is used only from starts within this relative distance (per
# component, relative to 1 + |u|) of where it was made: a chord iteration with the
# Jacobian of another gait can converge to another root (measured: from the k = 17.8 gait's
# factorisation a start on the k = 19.1 branch ended on the k = 17.3 one).
CHORD_RADIUS = 0.02
# the square gait systems are well scaled (k ~ 10-60, states ~ 1): Newton reaches ~1e-14
# in a few steps from a good start; these are the package's one tolerance and iteration
# limit of a Newton correction at fixed conditions, and its status name on success
NEWTON_TOLERANCE = 1e-12
NEWTON_MAX_ITER = 20
NEWTON_SUCCESS = "Newton_Converged"


@dataclass
class NewtonResult:
    u: np.ndarray
    converged: bool
    iterations: int
    residual: float  # max |G| at u
    factorizations: int
    status: str


class DenseOutputs:
    """A CasADi function evaluated into numpy buffers, every output dense.

    The generic Python call converts each output to a DM and then to numpy, which costs
    more than the evaluation for outputs of a few thousand entries.
    """

    def __init__(self, function: ca.Function):
        ins = [ca.SX.sym(f"i{i}", function.sparsity_in(i)) for i in range(function.n_in())]
        outs = function.call(ins)  # always a list, also for one output
        outs = [ca.densify(o) for o in outs]
        self.function = ca.Function(function.name() + "_dense", ins, outs)
        f = self.function
        self._args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        # CasADi stores dense outputs column-major
        self._res = [np.zeros((f.size2_out(i), f.size1_out(i))) for i in range(f.n_out())]
        self._buffer, self._eval = f.buffer()
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, memoryview(r.reshape(-1)))

    def __call__(self, *args) -> list:
        for buf, a in zip(self._args, args):
            buf[:] = np.ravel(a)
        self._eval()
        return [r.T.copy() for r in self._res]


class SparseSystem:
    """``(u, *args) -> (G, dG/du)`` of a CasADi function, evaluated into numpy buffers.

    Parameters
    ----------
    function : casadi.Function
        Inputs ``u`` then any further inputs; outputs ``G`` (dense column) and ``dG/du``
        (sparse, square), then any further dense outputs (:meth:`evaluate_all`).
    """

    def __init__(self, function: ca.Function):
        self.function = function
        self.n = function.size1_in(0)
        sp = function.sparsity_out(1)
        if sp.size1() != self.n or sp.size2() != self.n:
            raise ValueError("the Jacobian must be square in the first input")
        colind, row = sp.get_ccs()
        self._indptr, self._indices = np.array(colind), np.array(row)
        self._args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._G = np.zeros(self.n)
        self._J = np.zeros(sp.nnz())
        self._extra = [np.zeros(function.nnz_out(i)) for i in range(2, function.n_out())]
        self._buffer, self._eval = function.buffer()
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate([self._G, self._J] + self._extra):
            self._buffer.set_res(i, memoryview(r))
        self.lu = None
        self._lu_at = None

    def evaluate(self, u, *args) -> np.ndarray:
        """``G(u, *args)`` (a copy); the Jacobian's nonzeros stay in the buffer."""
        self._args[0][:] = u
        for buf, a in zip(self._args[1:], args):
            buf[:] = a
        self._eval()
        return self._G.copy()

    def evaluate_all(self, u, *args) -> tuple:
        """``(G, nonzeros of dG/du in its csc pattern, *further outputs)``, all copies."""
        G = self.evaluate(u, *args)
        return (G, self._J.copy(), *(r.copy() for r in self._extra))

    @property
    def pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """``(indptr, indices)`` of the Jacobian's csc pattern."""
        return self._indptr, self._indices

    def jacobian(self) -> sparse.csc_matrix:
        """The Jacobian at the last :meth:`evaluate` point."""
        return sparse.csc_matrix((self._J.copy(), self._indices, self._indptr),
                                 shape=(self.n, self.n))

    def factorize(self):
        self.lu = splu(self.jacobian())
        self._lu_at = self._args[0].copy()
        return self.lu

    def newton(self, u0, *args, tol: float, max_iter: int = 12) -> NewtonResult:
        """Solve ``G(u, *args) = 0`` from ``u0`` (see the module docstring)."""
        u = np.array(u0, float)
        G = self.evaluate(u, *args)
        norm = float(np.max(np.abs(G)))
        fresh, factorizations = False, 0
        if self.lu is not None and np.max(np.abs(u - self._lu_at) / (1 + np.abs(u))) > \
                CHORD_RADIUS:
            self.lu = None
        for it in range(max_iter + 1):
            if not np.isfinite(norm):
                return NewtonResult(u, False, it, norm, factorizations, "not_finite")
            if norm <= tol:
                return NewtonResult(u, True, it, norm, factorizations, "converged")
            if it == max_iter:
                break
            if self.lu is None:
                fresh = True
            if fresh:
                try:
                    self.factorize()
                except RuntimeError:  # SuperLU: "Factor is exactly singular"
                    return NewtonResult(u, False, it, norm, factorizations, "singular")
                factorizations += 1
            du = self.lu.solve(-G)
            for _ in range(BACKTRACKS + 1 if fresh else 1):
                u_new = u + du
                G_new = self.evaluate(u_new, *args)
                norm_new = float(np.max(np.abs(G_new)))
                if np.isfinite(norm_new) and norm_new < norm:
                    break
                du = du / 2  # a full Newton step that overshoots: damp it
            if not np.isfinite(norm_new) or norm_new >= norm:
                if fresh:
                    return NewtonResult(u, False, it + 1, norm, factorizations, "diverging")
                self.evaluate(u, *args)  # restore the Jacobian at u, then refactorise
                fresh = True
                continue
            # a slow chord step: refactorise at u_new (its Jacobian is in the buffer)
            fresh = norm_new > REFACTOR_RATIO * norm
            u, G, norm = u_new, G_new, norm_new
        return NewtonResult(u, False, max_iter, norm, factorizations, "max_iterations")


__all__ = ["DenseOutputs", "NEWTON_MAX_ITER", "NEWTON_SUCCESS", "NEWTON_TOLERANCE",
           "NewtonResult", "SparseSystem"]
