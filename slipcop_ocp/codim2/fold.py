"""The minimally extended fold system: a curve of folds as a branch of the arclength engine.

A fold of the branch of ``G(u, lam1) = 0`` (the square collocation system of any cycle,
:class:`~slipcop_ocp.branches.problem.BranchProblem`, ``u`` its scaled free variables)
is a point where ``Ju = dG/du`` is singular while ``[Ju, G_lam1]`` keeps full rank. With
a second parameter ``lam2`` the folds form a curve, the solutions ``x = (u, lam1)`` of
(Govaerts 2000, the limit-point continuation of AUTO and MatCont)

    G(u, lam1, lam2) = 0,    g(u, lam1, lam2) = 0,

where ``g`` is the last component of the solution of the bordered system

    [[Ju, b], [c^T, 0]] [v; g] = [0; 1]

(``b``, ``c`` approximate left and right null vectors of ``Ju``, so the bordered matrix
is regular near the fold; ``g = 0`` exactly where ``Ju`` is singular, whatever ``b`` and
``c``). With ``w`` from the transposed system ``[[Ju, b], [c^T, 0]]^T [w; h] = [0; 1]``,
every derivative of ``g`` is ``g_z = -w^T (Ju)_z v``. The second derivatives come from
CasADi's AD of the transcription's own square function: ``z -> w^T Ju(z) v`` is built
once per structure (:func:`fold_functions`) and differentiated in ``u``, in the fixed
scalars ``c`` and in the parameter vector ``p``; its derivatives in ``lam1`` and ``lam2``
follow by the chain rule through the parameter pair
(:class:`~slipcop_ocp.codim2.pair.ParameterPair`). No finite differences.

:class:`FoldCurveProblem` offers this system to :func:`slipcop_ocp.arclength.continuation`
with ``x`` as its unknowns and ``lam2`` as its parameter, through the ``linearize`` hook
(one evaluation of ``G``, ``Ju``, ``G_lam1``, ``G_lam2``, one LU of the bordered matrix,
one evaluation of the second derivatives). The engine then finds folds of the fold curve
in ``lam2`` (where it turns back in ``lam2``), its bounds (the base problem's
admissibility margins) and the range's end. ``b`` and ``c`` are renewed at every accepted point
(:meth:`FoldCurveProblem.update`, the engine's ``progress`` callback) from that point's
``w`` and ``v``, so the bordered matrix stays well conditioned along the curve.
"""

from __future__ import annotations

import weakref

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..arclength.linalg import (
    BorderedPattern,
    factorize,
    largest_singular_value,
    null_vectors,
    smallest_singular_value,
    solve,
)
from ..branches.problem import BranchProblem
from ..newton import DenseOutputs, SparseSystem
from .codim2_points import fold_events
from .pair import ParameterPair

_FOLD_FUNCTIONS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
#: slices (base problems at one lam2) kept per curve: a location or landing revisits a few
SLICES_KEPT = 8


def fold_functions(solver) -> tuple[SparseSystem, DenseOutputs]:
    """The two compiled functions of the fold system of a solver's square system.

    ``system``: ``(U, c, p, dc1, dp1, dc2, dp2) -> (G, dG/dU, G_lam1, G_lam2)`` with
    ``G_lam_i = dG/dc dc_i + dG/dp dp_i`` (into buffers, :class:`SparseSystem`);
    ``second``: ``(U, c, p, dc1, dp1, dc2, dp2, w, V) -> (d h/dU, d h/dlam1, d h/dlam2)``
    of ``h = w^T (dG/dU) V``, by AD. ``U`` are the unscaled free variables. Built once per
    solver (every curve of a structure shares them).
    """
    if solver not in _FOLD_FUNCTIONS:
        sq = solver.transcription.square  # raises if the structure is not square
        n, m, q = sq.size1_in(0), sq.size1_in(1), sq.size1_in(2)
        u, c, p = ca.SX.sym("u", n), ca.SX.sym("c", m), ca.SX.sym("p", q)
        dc1, dp1 = ca.SX.sym("dc1", m), ca.SX.sym("dp1", q)
        dc2, dp2 = ca.SX.sym("dc2", m), ca.SX.sym("dp2", q)
        G, J, Jc, Jp = sq(u, c, p)
        G1 = ca.mtimes(Jc, dc1) + ca.mtimes(Jp, dp1)
        G2 = ca.mtimes(Jc, dc2) + ca.mtimes(Jp, dp2)
        inputs = [u, c, p, dc1, dp1, dc2, dp2]
        system = SparseSystem(ca.Function("fold_system", inputs,
                                          [G, J, ca.densify(G1), ca.densify(G2)]))
        w, v = ca.SX.sym("w", n), ca.SX.sym("v", n)
        h = ca.dot(w, ca.mtimes(J, v))
        h_c, h_p = ca.gradient(h, c), ca.gradient(h, p)
        second = DenseOutputs(ca.Function(
            "fold_second", inputs + [w, v],
            [ca.gradient(h, u), ca.dot(h_c, dc1) + ca.dot(h_p, dp1),
             ca.dot(h_c, dc2) + ca.dot(h_p, dp2)]))
        _FOLD_FUNCTIONS[solver] = (system, second)
    return _FOLD_FUNCTIONS[solver]


class FoldCurveProblem:
    """The curve of folds of ``base``'s branch in a second key (the module docstring).

    Parameters
    ----------
    base : BranchProblem
        The branch problem whose folds are followed (its parameter is ``lam1``).
    second : str
        The second key ``lam2`` (one of the keys ``base`` offers).
    u, lam1 : the fold (approximately) at the base config's value of ``second``; it
        gives the first bordering vectors ``b``, ``c`` (the null vectors of ``Ju``).

    Attributes
    ----------
    n : int
        Unknowns ``x = (u, lam1)``: ``base.n + 1``.
    pair : ParameterPair
    """

    def __init__(self, base: BranchProblem, second: str, u, lam1: float):
        self.base = base
        self.pair = self.pair_of(base, second)
        self.parameter = second
        self.system, self.second_derivatives = fold_functions(base.solver)
        indptr, indices = base.jacobian_pattern
        self.m = base.n
        self.n = self.m + 1
        self._ju = BorderedPattern(self.m, indptr, indices)
        self.jacobian_pattern = (self._ju.indptr, self._ju.indices)
        self._entry_scale = np.repeat(base.scale, np.diff(indptr))
        self.trivial_multipliers = base.trivial_multipliers
        self._slices: dict[float, BranchProblem] = {}
        self.evaluations = 0
        _, J, _ = base.linearize(np.asarray(u, float), lam1)
        right, left = null_vectors(self._matrix(J))
        self._borders = (left, right)
        self._last = None  # (v, w) of the last linearisation
        self.reset()

    @staticmethod
    def pair_of(base: BranchProblem, second: str) -> ParameterPair:
        """The parameter pair of a curve of ``base``'s folds in ``second`` (raises
        :class:`~slipcop_ocp.config.ConfigError` for a key ``base`` does not offer)."""
        return ParameterPair(base.config, base.parameter, second, base.allowed)

    def reset(self) -> None:
        """``b``, ``c`` back to the null vectors at the first fold (a new direction)."""
        self.b, self.c = (v.copy() for v in self._borders)

    def value(self) -> float:
        """``lam2`` of the base config."""
        return self.pair.value()

    # -- the pieces ------------------------------------------------------------------
    def _matrix(self, ju_data) -> sp.csc_matrix:
        indptr, indices = self.base.jacobian_pattern
        return sp.csc_matrix((ju_data, indices, indptr), shape=(self.m, self.m))

    def _vectors(self, lam1, lam2):
        """``(c, p, dc1, dp1, dc2, dp2)`` at ``(lam1, lam2)``."""
        first, second = self.pair.values(lam1, lam2)
        base = self.base
        p, dp1 = base.parameter_vector(first)
        _, dp2 = base.parameter_vector(second)
        c, dc1 = base.fixed_vector(first)
        _, dc2 = base.fixed_vector(second)
        return c, p, dc1, dp1, dc2, dp2

    def bordered(self, ju_data) -> tuple[np.ndarray, np.ndarray, float]:
        """``(v, w, g)`` of the bordered system and its transpose at ``Ju``'s values."""
        lu = factorize(self._ju.matrix(ju_data, self.b, np.append(self.c, 0.0)))
        e = np.zeros(self.n)
        e[-1] = 1.0
        vg = solve(lu, e)
        wh = lu.solve(e, trans="T")
        return vg[:-1], wh[:-1], float(vg[-1])

    def slice(self, lam2: float) -> BranchProblem:
        """The base problem (parameter ``lam1``) at ``lam2``: its margins and judge."""
        lam2 = float(lam2)
        if lam2 not in self._slices:
            if len(self._slices) >= SLICES_KEPT:
                self._slices.pop(next(iter(self._slices)))
            base = self.base
            self._slices[lam2] = type(base)(self.pair.with_second(lam2), base.parameter,
                                            base.solver)
        return self._slices[lam2]

    # -- the protocol ----------------------------------------------------------------
    def linearize(self, x, lam2):
        """``(F, nonzeros of F_x in jacobian_pattern, F_lam2)`` of ``F = (G, g)``."""
        self.evaluations += 1
        x = np.asarray(x, float)
        u, lam1 = x[:-1], float(x[-1])
        scale = self.base.scale
        U = u * scale
        args = self._vectors(lam1, lam2)
        G, J, G1, G2 = self.system.evaluate_all(U, *args)
        ju = J * self._entry_scale
        v, w, g = self.bordered(ju)
        self._last = (v, w)
        h_u, h_1, h_2 = (np.ravel(a) for a in self.second_derivatives(U, *args, w, scale * v))
        g_x = np.append(-scale * h_u, -float(h_1[0]))
        data = self._ju.matrix(ju, G1, g_x).data.copy()
        return np.append(G, g), data, np.append(G2, -float(h_2[0]))

    def residual(self, x, lam2) -> np.ndarray:
        return self.linearize(x, lam2)[0]

    def jacobian(self, x, lam2):
        _, data, F_lam = self.linearize(x, lam2)
        indptr, indices = self.jacobian_pattern
        return sp.csc_matrix((data, indices, indptr), shape=(self.n, self.n)), F_lam

    def admissible(self, x, lam2) -> list[tuple[str, float]]:
        """The base problem's margins at the fold (bounds, inequality rows)."""
        return self.slice(lam2).admissible(np.asarray(x[:-1], float), float(x[-1]))

    def events(self, x, lam2) -> list[tuple[str, str, float]]:
        """The curve's codimension-2 tests (cusp, fold meeting a branch point):
        :func:`~slipcop_ocp.codim2.codim2_points.fold_events`."""
        return fold_events(self, x, lam2)

    # -- along the curve -------------------------------------------------------------
    def update(self, x=None, lam2=None) -> None:
        """Renew ``b``, ``c`` at an accepted point from ``w``, ``v`` of the last
        linearisation (the corrector's last iterate there: any vectors near the null
        vectors keep the bordered matrix regular, and ``g = 0`` does not depend on them),
        oriented like the old ones, so that ``g`` keeps its sign on either side of the
        curve; ``x``, ``lam2`` (the point) only if nothing was linearised yet."""
        if self._last is None:
            self.linearize(x, lam2)
        v, w = self._last
        self.c = v / np.linalg.norm(v) * np.sign(v @ self.c or 1.0)
        self.b = w / np.linalg.norm(w) * np.sign(w @ self.b or 1.0)

    def fold_data(self, x, lam2) -> dict:
        """What makes the point a fold: ``g``, the smallest and largest singular values of
        ``Ju``, and the ``lam1`` component of the base branch's unit tangent there (``0``
        at a fold: ``[Ju, G_lam1] t = 0`` has ``t = (v, 0)``)."""
        x = np.asarray(x, float)
        G, J, G_lam1 = self.slice(lam2).linearize(x[:-1], float(x[-1]))
        Ju = self._matrix(J)
        v, _, g = self.bordered(J)
        # the base tangent: [[Ju, G_lam1], [t_ref^T]] t = e, with t_ref = (v, 0) (regular
        # at a fold, where t is v itself)
        e = np.zeros(self.n)
        e[-1] = 1.0
        t = solve(factorize(self._ju.matrix(J, G_lam1, np.append(v, 0.0))), e)
        return {"g": g, "sigma_min": smallest_singular_value(Ju),
                "sigma_max": largest_singular_value(Ju),
                "tangent_lam1": float(t[-1] / np.linalg.norm(t)),
                "residual_norm": float(np.max(np.abs(G)))}


__all__ = ["FoldCurveProblem", "fold_functions"]
