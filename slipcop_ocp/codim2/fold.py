"""The minimally extended system of a special point: its curve as a branch of the
arclength engine.

A fold of the branch of ``G(u, lam1) = 0`` (the square collocation system of any cycle,
:class:`~slipcop_ocp.branches.problem.BranchProblem`, ``u`` its scaled free variables)
is a point where ``Ju = dG/du`` is singular while ``[Ju, G_lam1]`` keeps full rank; a
period doubling one where the twisted map matrix ``T(u, lam1)`` of the same cycle is
singular (:mod:`~slipcop_ocp.codim2.twisted`: a multiplier -1 of its collocated return
map), a +1 symmetry breaking one where the full step's Jacobian is singular while the
symmetry-reduced (held) full step stays regular (:mod:`~slipcop_ocp.codim2.held_step`:
``G`` is then the held step's, ``T`` the full step's ``Ju`` at the embedded point). All
are "a test matrix ``T`` singular", the fold's ``T`` being ``Ju`` itself. With a
second parameter ``lam2`` such points form a curve, the solutions ``x = (u, lam1)`` of
(Govaerts 2000, the limit-point and period-doubling continuation of AUTO and MatCont)

    G(u, lam1, lam2) = 0,    g(u, lam1, lam2) = 0,

where ``g`` is the last component of the solution of the bordered system

    [[T, b], [c^T, 0]] [v; g] = [0; 1]

(``b``, ``c`` approximate left and right null vectors of ``T``, so the bordered matrix
is regular near the special point; ``g = 0`` exactly where ``T`` is singular, whatever
``b`` and ``c``). With ``w`` from the transposed system ``[[T, b], [c^T, 0]]^T [w; h] =
[0; 1]``, every derivative of ``g`` is ``g_z = -w^T T_z v``. The second derivatives come
from CasADi's AD of the transcription's own functions: ``z -> w^T T(z) v`` is built once
per structure and kind (:func:`curve_functions`) and differentiated in ``u``, in the
fixed scalars ``c`` and in the parameter vector ``p``; its derivatives in ``lam1`` and
``lam2`` follow by the chain rule through the parameter pair
(:class:`~slipcop_ocp.codim2.pair.ParameterPair`). No finite differences.

:class:`CurveProblem` offers this system to :func:`slipcop_ocp.arclength.continuation`
with ``x`` as its unknowns and ``lam2`` as its parameter, through the ``linearize`` hook
(one evaluation of ``G``, ``Ju``, ``G_lam1``, ``G_lam2`` [and ``T``], one LU of the
bordered matrix, one evaluation of the second derivatives). The engine then finds folds
of the curve in ``lam2`` (where it turns back in ``lam2``), its bounds (the base
problem's admissibility margins) and the range's end. ``b`` and ``c`` are renewed at every
accepted point (:meth:`CurveProblem.update`, the engine's ``progress`` callback) from
that point's ``w`` and ``v``, so the bordered matrix stays well conditioned along the
curve. :class:`FoldCurveProblem` is the curve of folds.

A Neimark-Sacker point's test matrix (:mod:`~slipcop_ocp.codim2.neimark_sacker`) has a
two-dimensional kernel and one more unknown, ``kappa``: the same system with ``k = 2``
bordering vectors each side (``B``, ``C``: the bordered system gives a 2x2 block ``g``)
and two of its entries as the equations (:data:`EQUATIONS`), ``x = (u, lam1, kappa)``
(:data:`BORDERING`); every derivative of an entry is ``g_ij,z = -w_i^T T_z v_j``, by AD
of the same ``h = w^T T V`` (also in ``kappa``).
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
from ..arclength.special import BRANCH_POINT
from ..branches.problem import BranchProblem
from ..newton import DenseOutputs, SparseSystem
from .codim2_points import fold_events
from .held_step import held_square, reduction
from .neimark_sacker import kappa_margin, kappa_of, neimark_sacker_matrix
from .pair import ParameterPair
from .twisted import twisted_map_matrix

FOLD, PERIOD_DOUBLING, NEIMARK_SACKER = "fold", "period_doubling", "neimark_sacker"
#: the special points a curve can follow: the test matrix's kind
TEST_MATRICES = (FOLD, PERIOD_DOUBLING, NEIMARK_SACKER, BRANCH_POINT)
#: {kind: (k, extra)}: the dimension of the test matrix's kernel at the special point (the
#: bordering vectors each side) and the unknowns besides (u, lam1) (a Neimark-Sacker
#: point's kappa)
BORDERING = {FOLD: (1, 0), PERIOD_DOUBLING: (1, 0), NEIMARK_SACKER: (2, 1),
             BRANCH_POINT: (1, 0)}
#: the entries (i, j) of the k x k block g that are the curve's equations: with a
#: two-dimensional kernel two of the four (Govaerts 2000), the diagonal ones
EQUATIONS = {1: ((0, 0),), 2: ((0, 0), (1, 1))}
#: {solver: {kind: (system, second, test pattern)}}
_CURVE_FUNCTIONS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
#: slices (base problems at one lam2) kept per curve: a location or landing revisits a few
SLICES_KEPT = 8


def curve_functions(solver, kind: str = FOLD) -> tuple[SparseSystem, DenseOutputs]:
    """The two compiled functions of the extended system of ``kind`` of a solver's square
    system.

    ``system``: ``(U, c, p, dc1, dp1, dc2, dp2[, e]) -> (G, dG/dU, G_lam1, G_lam2[, T])``
    with ``G_lam_i = dG/dc dc_i + dG/dp dp_i`` (into buffers, :class:`SparseSystem`), and
    for a period doubling the twisted map matrix ``T`` (:func:`~slipcop_ocp.codim2.
    twisted.twisted_map_matrix`; a fold's test matrix is ``dG/dU`` itself), for a
    Neimark-Sacker point ``T2(kappa)`` (:func:`~slipcop_ocp.codim2.neimark_sacker.
    neimark_sacker_matrix`, ``e = (kappa,)`` the extra unknowns); for a branch point
    ``G`` is the held full step's and ``T`` the full step's Jacobian at the embedded point
    (:func:`~slipcop_ocp.codim2.held_step.held_square`, ``U`` the held variables);
    ``second``: ``(U, c,
    p, dc1, dp1, dc2, dp2[, e], w, V) -> (d h/dU, d h/dlam1, d h/dlam2[, d h/de])`` of
    ``h = w^T T V``, by AD. ``U`` are the unscaled free variables. Built once per solver
    and kind (every curve of a structure shares them).
    """
    built = _CURVE_FUNCTIONS.setdefault(solver, {})
    if kind not in built:
        tr = solver.transcription
        sq = tr.square  # raises if the structure is not square
        n, m, q = sq.size1_in(0), sq.size1_in(1), sq.size1_in(2)
        if kind == BRANCH_POINT:  # the held full step (its free variables but a)
            n = reduction(tr)[1].size
        u, c, p = ca.SX.sym("u", n), ca.SX.sym("c", m), ca.SX.sym("p", q)
        dc1, dp1 = ca.SX.sym("dc1", m), ca.SX.sym("dp1", q)
        dc2, dp2 = ca.SX.sym("dc2", m), ca.SX.sym("dp2", q)
        if kind == BRANCH_POINT:
            G, J, Jc, Jp, T = held_square(tr, u, c, p)
        else:
            G, J, Jc, Jp = sq(u, c, p)
        G1 = ca.mtimes(Jc, dc1) + ca.mtimes(Jp, dp1)
        G2 = ca.mtimes(Jc, dc2) + ca.mtimes(Jp, dp2)
        e = ca.SX.sym("e", BORDERING[kind][1])
        inputs = [u, c, p, dc1, dp1, dc2, dp2] + ([e] if e.numel() else [])
        outputs = [G, J, ca.densify(G1), ca.densify(G2)]
        if kind == FOLD:
            T = J
        elif kind in (PERIOD_DOUBLING, NEIMARK_SACKER):
            parts = [None] * tr.layout.size  # the decision vector of (u, c)
            for j, i in enumerate(tr.free_index):
                parts[i] = u[j]
            for j, i in enumerate(tr.fixed_index):
                parts[i] = c[j]
            T = (twisted_map_matrix(tr, ca.vertcat(*parts), p) if kind == PERIOD_DOUBLING
                 else neimark_sacker_matrix(tr, ca.vertcat(*parts), p, e[0]))
        if kind != FOLD:
            outputs.append(T)
        system = SparseSystem(ca.Function(f"{kind}_system", inputs, outputs))
        w, v = ca.SX.sym("w", T.size1()), ca.SX.sym("v", T.size2())
        h = ca.dot(w, ca.mtimes(T, v))
        h_c, h_p = ca.gradient(h, c), ca.gradient(h, p)
        second = DenseOutputs(ca.Function(
            f"{kind}_second", inputs + [w, v],
            [ca.gradient(h, u), ca.dot(h_c, dc1) + ca.dot(h_p, dp1),
             ca.dot(h_c, dc2) + ca.dot(h_p, dp2)]
            + ([ca.gradient(h, e)] if e.numel() else [])))
        pattern = T.sparsity().get_ccs()
        built[kind] = (system, second, tuple(np.array(a) for a in pattern))
    return built[kind][:2]


def test_matrix_pattern(solver, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """``(indptr, indices)`` of the test matrix of ``kind`` (:func:`curve_functions`)."""
    curve_functions(solver, kind)
    return _CURVE_FUNCTIONS[solver][kind][2]


class CurveProblem:
    """The curve of the special points ``kind`` of ``base``'s branch in a second key (the
    module docstring).

    Parameters
    ----------
    base : BranchProblem
        The branch problem whose special points are followed (its parameter is
        ``lam1``); for a period doubling or a Neimark-Sacker point, of a periodic cycle
        (the full step of a symmetric gait, not its half step); for a branch point, the
        held full step (:class:`~slipcop_ocp.codim2.held_step.HeldStepBranchProblem`).
    second : str
        The second key ``lam2`` (one of the keys ``base`` offers).
    u, lam1 : the special point (approximately) at the base config's value of
        ``second``; it gives the first bordering vectors ``b``, ``c`` (the null vectors
        of the test matrix).
    kind : one of :data:`TEST_MATRICES`
    extra : sequence of float, optional
        The extra unknowns there (:data:`BORDERING`; a Neimark-Sacker point's ``kappa``:
        by default the real part of the judged gait's complex pair nearest the unit
        circle, :func:`~slipcop_ocp.codim2.neimark_sacker.kappa_of`).

    Attributes
    ----------
    n : int
        Unknowns ``x = (u, lam1[, kappa])``: ``base.n + 1`` (+ 1).
    k : int
        Bordering vectors each side (the kernel's dimension at the special point).
    x0 : numpy.ndarray
        The first point's ``x``.
    pair : ParameterPair
    """

    def __init__(self, base: BranchProblem, second: str, u, lam1: float, kind: str = FOLD,
                 extra=None):
        if kind not in TEST_MATRICES:
            raise ValueError(f"no test matrix of kind {kind!r}: {' | '.join(TEST_MATRICES)}")
        self.base, self.kind = base, kind
        self.pair = self.pair_of(base, second)
        self.parameter = second
        self.system, self.second_derivatives = curve_functions(base.solver, kind)
        self.k, n_extra = BORDERING[kind]
        indptr, indices = base.jacobian_pattern
        self.m = base.n
        self.n = self.m + 1 + n_extra
        # [[Ju, G_lam1, 0], [g_x]]: the extra unknowns enter the test equations only
        self._ju = BorderedPattern(self.m, indptr, indices, 1 + n_extra)
        # [[Ju, G_lam1], [t^T]]: the base branch's tangent system
        self._tangent = self._ju if not n_extra else BorderedPattern(self.m, indptr, indices)
        self.jacobian_pattern = (self._ju.indptr, self._ju.indices)
        self._entry_scale = np.repeat(base.scale, np.diff(indptr))
        # the test matrix: Ju (scaled columns, as the extended Jacobian's) or T (unscaled)
        self._test_pattern = (indptr, indices) if kind == FOLD else test_matrix_pattern(
            base.solver, kind)
        self.size = self._test_pattern[0].size - 1
        self._test = self._ju if kind == FOLD else BorderedPattern(
            self.size, *self._test_pattern, self.k)
        self.trivial_multipliers = base.trivial_multipliers
        self._slices: dict[float, BranchProblem] = {}
        self.evaluations = 0
        if extra is None and n_extra:
            mu = [complex(re, im) for re, im in base.gait(u, lam1).floquet_multipliers]
            extra = [kappa_of(mu, self.trivial_multipliers)]
        self.x0 = np.concatenate([u, [lam1], np.asarray(extra if n_extra else [], float)])
        self._last = None  # (V, W) of the last linearisation
        right, left = null_vectors(self._matrix(self._test_values(self.x0, self.value())),
                                   k=self.k)
        self._borders = tuple(np.reshape(a, (self.size, self.k)) for a in (left, right))
        self.reset()

    @staticmethod
    def pair_of(base: BranchProblem, second: str) -> ParameterPair:
        """The parameter pair of a curve of ``base``'s special points in ``second``
        (raises :class:`~slipcop_ocp.config.ConfigError` for a key ``base`` does not
        offer)."""
        return ParameterPair(base.config, base.parameter, second, base.allowed)

    def reset(self) -> None:
        """``b``, ``c`` back to the null vectors at the first point (a new direction)."""
        self.b, self.c = (v.copy() for v in self._borders)

    def value(self) -> float:
        """``lam2`` of the base config."""
        return self.pair.value()

    def split(self, x) -> tuple[np.ndarray, float, np.ndarray]:
        """``(u, lam1, extra)`` of a point ``x`` of the curve."""
        x = np.asarray(x, float)
        return x[:self.m], float(x[self.m]), x[self.m + 1:]

    # -- the pieces ------------------------------------------------------------------
    def _matrix(self, data, pattern=None) -> sp.csc_matrix:
        indptr, indices = pattern or self._test_pattern
        return sp.csc_matrix((data, indices, indptr), shape=(indptr.size - 1,) * 2)

    def _vectors(self, lam1, lam2):
        """``(c, p, dc1, dp1, dc2, dp2)`` at ``(lam1, lam2)``."""
        first, second = self.pair.values(lam1, lam2)
        base = self.base
        p, dp1 = base.parameter_vector(first)
        _, dp2 = base.parameter_vector(second)
        c, dc1 = base.fixed_vector(first)
        _, dc2 = base.fixed_vector(second)
        return c, p, dc1, dp1, dc2, dp2

    def _inputs(self, x, lam2) -> tuple:
        """``(U, c, p, dc1, dp1, dc2, dp2[, e])`` of the compiled functions at ``(x,
        lam2)``; ``U`` unscaled."""
        u, lam1, extra = self.split(x)
        return (u * self.base.scale, *self._vectors(lam1, lam2)) + (
            (extra,) if extra.size else ())

    def _evaluate(self, x, lam2):
        """``(G, nonzeros of Ju, G_lam1, G_lam2, nonzeros of the test matrix)``."""
        G, J, G1, G2, *T = self.system.evaluate_all(*self._inputs(x, lam2))
        ju = J * self._entry_scale
        return G, ju, G1, G2, (ju if self.kind == FOLD else T[0])

    def _test_values(self, x, lam2) -> np.ndarray:
        return self._evaluate(x, lam2)[-1]

    def _test_vector(self, v) -> np.ndarray:
        """``V`` of ``h = w^T T(U) V`` for ``v`` of the bordered system: the fold's test
        matrix ``Ju = dG/dU diag(scale)`` has scaled columns."""
        return self.base.scale * v if self.kind == FOLD else v

    def bordered(self, t_data) -> tuple[np.ndarray, np.ndarray, float]:
        """``(v, w, g)`` of the bordered system and its transpose at the test matrix's
        values; for ``k = 2`` the ``k`` columns ``V``, ``W`` and the ``k x k`` block
        ``g``."""
        k, size = self.k, self.size
        corner = np.zeros((k, k))
        lu = factorize(self._test.matrix(t_data, self.b, np.hstack([self.c.T, corner])))
        e = np.zeros((size + k, k))
        e[size:] = np.eye(k)
        vg = solve(lu, e)
        wh = lu.solve(e, trans="T")
        if k == 1:
            return vg[:-1, 0], wh[:-1, 0], float(vg[-1, 0])
        return vg[:size], wh[:size], vg[size:]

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
    def pieces(self, x, lam2) -> dict:
        """Everything one evaluation of the extended system gives at ``(x, lam2)``:
        ``G``, ``ju`` (nonzeros of ``Ju``), ``G_lam1``, ``G_lam2``, the bordered
        system's ``v``, ``w``, ``g``, the test vector ``V`` of ``v`` and the AD
        derivatives ``h_u``, ``h_1``, ``h_2`` of ``h = w^T T V`` (for ``k = 2``: of the
        first equation's entry); ``equations``: per entry of :data:`EQUATIONS`, ``(g,
        h_u, h_1, h_2, h_e)`` (``h_e`` in the extra unknowns)."""
        inputs = self._inputs(x, lam2)
        G, ju, G1, G2, t = self._evaluate(x, lam2)
        v, w, g = self.bordered(t)
        k = self.k
        V, W, g = (np.reshape(v, (self.size, k)), np.reshape(w, (self.size, k)),
                   np.reshape(g, (k, k)))
        equations = []
        for i, j in EQUATIONS[k]:
            h_u, h_1, h_2, *h_e = (np.ravel(a) for a in self.second_derivatives(
                *inputs, W[:, i], self._test_vector(V[:, j])))
            equations.append((float(g[i, j]), h_u, float(h_1[0]), float(h_2[0]),
                              h_e[0] if h_e else np.zeros(0)))
        _, h_u, h_1, h_2, _ = equations[0]
        return {"G": G, "ju": ju, "G_lam1": np.ravel(G1), "G_lam2": G2, "v": V[:, 0],
                "w": W[:, 0], "g": equations[0][0], "V": self._test_vector(V[:, 0]),
                "h_u": h_u, "h_1": h_1, "h_2": h_2, "equations": equations,
                "vectors": (V, W)}

    def linearize(self, x, lam2):
        """``(F, nonzeros of F_x in jacobian_pattern, F_lam2)`` of ``F = (G, g)``."""
        self.evaluations += 1
        q = self.pieces(x, lam2)
        self._last = q["vectors"]
        eqs = q["equations"]
        g_x = np.array([np.concatenate([-self.base.scale * h_u, [-h_1], -h_e])
                        for _, h_u, h_1, _, h_e in eqs])
        # the base system's columns in lam1 and the extra unknowns (which it lacks)
        columns = np.zeros((self.m, self._ju.r))
        columns[:, 0] = q["G_lam1"]
        data = self._ju.matrix(q["ju"], columns, g_x).data.copy()
        F = np.append(q["G"], [e[0] for e in eqs])
        return F, data, np.append(q["G_lam2"], [-e[3] for e in eqs])

    def residual(self, x, lam2) -> np.ndarray:
        return self.linearize(x, lam2)[0]

    def jacobian(self, x, lam2):
        _, data, F_lam = self.linearize(x, lam2)
        indptr, indices = self.jacobian_pattern
        return sp.csc_matrix((data, indices, indptr), shape=(self.n, self.n)), F_lam

    def admissible(self, x, lam2) -> list[tuple[str, float]]:
        """The base problem's margins at the point (bounds, inequality rows); on a curve
        of Neimark-Sacker points also the resonance bound of ``kappa``."""
        u, lam1, extra = self.split(x)
        margins = self.slice(lam2).admissible(u, lam1)
        return margins + ([kappa_margin(extra[0])] if self.kind == NEIMARK_SACKER else [])

    def events(self, x, lam2) -> list[tuple[str, str, float]]:
        """A curve of folds' codimension-2 tests (cusp, fold meeting a branch point):
        :func:`~slipcop_ocp.codim2.codim2_points.fold_events`; none on other curves."""
        return fold_events(self, x, lam2) if self.kind == FOLD else []

    # -- along the curve -------------------------------------------------------------
    def update(self, x=None, lam2=None) -> None:
        """Renew ``b``, ``c`` at an accepted point from ``w``, ``v`` of the last
        linearisation (the corrector's last iterate there: any vectors near the null
        vectors keep the bordered matrix regular, and ``g = 0`` does not depend on them),
        oriented like the old ones, so that ``g`` keeps its sign on either side of the
        curve; ``x``, ``lam2`` (the point) only if nothing was linearised yet. With
        ``k = 2`` the new pair spans the new kernel and is the orthonormal basis of it
        nearest the old pair (the orthogonal Procrustes rotation)."""
        if self._last is None:
            self.linearize(x, lam2)
        V, W = self._last
        self.c, self.b = _oriented(V, self.c), _oriented(W, self.b)

    def point_data(self, x, lam2) -> dict:
        """What makes the point special: ``g`` (the largest equation's modulus for ``k
        = 2``), the smallest and largest singular values of the test matrix (for ``k =
        2`` ``sigma_min`` is the second smallest: the kernel is two-dimensional), the
        smallest relative singular value of ``Ju`` (the base system; regular at a period
        doubling), and the ``lam1`` component of the base branch's unit tangent there
        (``0`` at a fold: ``[Ju, G_lam1] t = 0`` has ``t = (v, 0)``)."""
        u, lam1, extra = self.split(x)
        G, ju, G_lam1, _, t = self._evaluate(x, lam2)
        Ju = self._matrix(ju, self.base.jacobian_pattern)
        T = self._matrix(t)
        v, _, g = self.bordered(t)
        # the base tangent: [[Ju, G_lam1], [t_ref^T]] t = e, with t_ref = (v, 0) at a fold
        # (regular there, where t is v itself), t_ref = (0, 1) where Ju is regular
        ref = np.append(v, 0.0) if self.kind == FOLD else np.append(np.zeros(self.m), 1.0)
        e = np.zeros(self.m + 1)
        e[-1] = 1.0
        tangent = solve(factorize(self._tangent.matrix(ju, G_lam1, ref)), e)
        sigma = (smallest_singular_value(T) if self.k == 1
                 else second_smallest_singular_value(T)), largest_singular_value(T)
        base = (sigma if self.kind == FOLD
                else (smallest_singular_value(Ju), largest_singular_value(Ju)))
        g = g if self.k == 1 else max(abs(g[i, j]) for i, j in EQUATIONS[self.k])
        return {"g": g, "sigma_min": sigma[0], "sigma_max": sigma[1],
                "base_sigma_min_relative": base[0] / base[1],
                "tangent_lam1": float(tangent[-1] / np.linalg.norm(tangent)),
                "residual_norm": float(np.max(np.abs(G))), "extra": extra}


def _oriented(new: np.ndarray, old: np.ndarray) -> np.ndarray:
    """``new``'s columns as an orthonormal basis of their span nearest ``old``'s (one
    column: normalised, its sign that of ``old``)."""
    if new.ndim == 1 or new.shape[1] == 1:
        flat = np.ravel(new)
        out = flat / np.linalg.norm(flat) * np.sign(flat @ np.ravel(old) or 1.0)
        return np.reshape(out, np.shape(old))
    Q = np.linalg.qr(new)[0]
    U, _, Vt = np.linalg.svd(Q.T @ old)
    return Q @ (U @ Vt)


def second_smallest_singular_value(T: sp.spmatrix) -> float:
    """The second smallest singular value of a sparse ``T`` (a two-dimensional
    near-kernel's larger one): the larger singular value of ``T`` on the span of the
    right singular vectors of its two smallest, found by block inverse iteration
    (:func:`~slipcop_ocp.arclength.linalg.null_vectors` with ``k = 2``)."""
    right, _ = null_vectors(T, k=2)
    return float(np.linalg.svd(sp.csc_matrix(T) @ right, compute_uv=False)[0])


class FoldCurveProblem(CurveProblem):
    """The curve of folds of ``base``'s branch in ``second`` (:class:`CurveProblem` of
    kind ``fold``)."""

    def __init__(self, base: BranchProblem, second: str, u, lam1: float):
        super().__init__(base, second, u, lam1, FOLD)


__all__ = ["BORDERING", "BRANCH_POINT", "CurveProblem", "EQUATIONS", "FOLD",
           "FoldCurveProblem", "NEIMARK_SACKER", "PERIOD_DOUBLING", "TEST_MATRICES",
           "curve_functions", "second_smallest_singular_value", "test_matrix_pattern"]
