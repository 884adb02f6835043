"""The symmetry-reduced full step: the system of a curve of +1 symmetry breakings.

A symmetric gait of equal legs (apex above the stance foot, apex offset ``a = x - f =
0``) is also a root of the full step (``cycle.steps(1)``, ``a`` free). Where a real
multiplier passes +1 with a mode that moves the apex offset, the asymmetric gaits
(``a != 0``) cross the symmetric ones: a Z2 pitchfork (here transcritical, the step with
a fixed touchdown angle is not time-reversible) of the full step, whose Jacobian
``Ju_full`` is singular there with an antisymmetric kernel ``v`` (``v_a != 0``). The fold
system on the full step is singular at such a point too; the symmetry-reduced system is
not:

- **the held step** ``G_held(u) = 0``: the full step's equations with the apex offset held
  at 0 (a constant, not an unknown) and its ``y = y0`` closure row ``periodic.y`` left
  out (the reduction of the cold start's held-offset stage, :meth:`~slipcop_ocp.
  transcription.CycleTranscription.held`). Square, and regular on the symmetric gaits at a
  symmetry breaking: ``Ju_full = [J_rest, J_a]`` has rank ``n - 1`` with its kernel ``v``
  not in ``a = 0``, so ``J_rest`` (the held columns) has full column rank and its one left
  null vector is ``Ju_full``'s, ``w``; dropping a row ``r`` leaves a regular square matrix
  iff ``w_r != 0``. Which closure row that is was measured: at the SLIP Table 1 point
  (apex speed 0.362939, height 0.986) ``w`` is 0.69 on the ``y`` row and 6e-13 on the
  ``x - f`` row (the direction missing from ``Ju_full``'s range is the height's return,
  not the offset's), so dropping ``x - f`` leaves a singular system (relative smallest
  singular value 6e-17, against 8e-5 without ``y``). The dropped row holds by itself at
  a symmetric gait (its apex height returns), so the held step's roots near the symmetric
  branch are its gaits, full-step roots.
- **the test matrix** ``T = Ju_full(E(u))``: the full step's own Jacobian at the exact
  embedding ``E(u)`` (the same decision vector with ``a = 0`` inserted; linear, so the
  second derivatives of ``h = w^T T V`` in ``u`` are CasADi's AD through ``E``).

A curve of symmetry breakings is then ``G_held = 0, g = 0`` with ``g`` the bordered test
function of ``T`` (:mod:`~slipcop_ocp.codim2.fold`, kind ``branch_point``), unknowns
``(u, lam1)`` in ``lam2``. A +1 row whose mode is symmetric (the symmetric gaits at
fixed stiffness turning in energy) leaves ``Ju_full`` regular along the symmetric branch
(its determinant keeps its sign, :func:`~slipcop_ocp.symmetry_breaking.asymmetric_branch`
says so): ``g`` has no root there, and :func:`located` refuses the seed.
"""

from __future__ import annotations

import weakref

import casadi as ca
import numpy as np
from scipy.sparse import csc_matrix
from scipy.sparse.linalg import spsolve

from ..branches import GaitBranchProblem
from ..branches.system import BranchSystem
from ..cold_start import repeated_step_guess
from ..lifted_switch import cached_solver
from ..newton import NEWTON_MAX_ITER, NEWTON_TOLERANCE, SparseSystem
from ..symmetry_breaking import NotOffered, full_step_config

HELD = "apex_offset"  # the scalar held at 0 (a = x - f at the start apex)
DROPPED = "periodic.y"  # the closure row left out (it follows at a symmetric gait)
#: the seed's Newton on the extended system: tolerance and iterations; the symmetry
#: breaking it lands on must lie within SEED_TOL (config units of the first key) of the
#: half step's +1 point (the two share the mesh: measured 2e-10 in the speed)
SEED_TOL, SEED_MAX_ITER = 1e-6, 12
_HELD_SYSTEMS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_OFFSET_DERIVATIVES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class HeldStepFailed(RuntimeError):
    """No symmetry breaking: the held step did not correct, or the full step's Jacobian is
    regular along the symmetric branch there."""


def reduction(tr) -> tuple[np.ndarray, np.ndarray, int]:
    """``(rows, columns, a)``: the square system's rows and free columns the held step
    keeps, and the apex offset's position among the free variables."""
    a_index = int(tr.layout.indices(HELD))
    a = int(np.flatnonzero(tr.free_index == a_index)[0])
    names = [tr.constraint_names[i] for i in np.flatnonzero(tr.equality)]
    rows = np.array([i for i, name in enumerate(names) if name != DROPPED], int)
    if rows.size != len(names) - 1:
        raise ValueError(f"the {tr.cycle.name} system has no single {DROPPED} row")
    columns = np.delete(np.arange(tr.free_index.size), a)
    return rows, columns, a


def embedding(tr, u):
    """``E(u)``: the full step's free variables of the held step's ``u`` (``a = 0``)."""
    _, _, a = reduction(tr)
    return ca.vertcat(u[:a], ca.SX.zeros(1), u[a:])


def held_square(tr, u, c, p) -> tuple:
    """``(G, dG/du, dG/dc, dG/dp)`` of the held step and the test matrix ``Ju_full(E(u))``,
    CasADi expressions of the held step's free variables ``u``."""
    rows, columns, _ = reduction(tr)
    G, J, Jc, Jp = tr.square(embedding(tr, u), c, p)
    rows, columns = rows.tolist(), columns.tolist()
    return G[rows], J[rows, columns], Jc[rows, :], Jp[rows, :], J


def held_branch_system(solver) -> SparseSystem:
    """The held step as :func:`~slipcop_ocp.branches.system.branch_system` offers the
    square system: ``(u, c, p, dc, dp) -> (G, dG/du, G_lam)``; built once per solver."""
    if solver not in _HELD_SYSTEMS:
        tr = solver.transcription
        _, columns, _ = reduction(tr)
        m, q = tr.square.size1_in(1), tr.square.size1_in(2)
        u, c, p = ca.SX.sym("u", columns.size), ca.SX.sym("c", m), ca.SX.sym("p", q)
        dc, dp = ca.SX.sym("dc", m), ca.SX.sym("dp", q)
        G, J, Jc, Jp, _ = held_square(tr, u, c, p)
        G_lam = ca.mtimes(Jc, dc) + ca.mtimes(Jp, dp)
        _HELD_SYSTEMS[solver] = SparseSystem(ca.Function(
            "held_system", [u, c, p, dc, dp], [G, J, ca.densify(G_lam)]))
    return _HELD_SYSTEMS[solver]


class HeldBranchSystem(BranchSystem):
    """The full step's solver as a branch problem sees it, with the held step as its
    square system (the judge, the multipliers and the bounds stay the full step's: a root
    of the held step is a symmetric gait of the full step)."""

    def __init__(self, solver):
        super().__init__(solver)
        self._system = held_branch_system(solver)
        _, columns, _ = reduction(self.transcription)
        self.free_index = self.free_index[columns]

    def newton(self, u0, c, p):
        """Newton on the held step at fixed conditions from ``u0`` (unscaled)."""
        zeros = (np.zeros(c.size), np.zeros(p.size))  # dc, dp: no G_lam needed
        return self._system.newton(u0, c, p, *zeros, tol=NEWTON_TOLERANCE,
                                   max_iter=NEWTON_MAX_ITER)


class HeldStepBranchProblem(GaitBranchProblem):
    """The branch of symmetric gaits on the held step of a full-step ``config``
    (``gait.cycle: step``): :class:`~slipcop_ocp.branches.problem.BranchProblem` on
    :class:`HeldBranchSystem`; ``u`` leaves out the apex offset (0 in :meth:`w`)."""

    system_class = HeldBranchSystem


def offset_derivative(solver) -> ca.Function:
    """``(U_full, c, p, w, v) -> d(w^T Ju_full v)/da``: the derivative of the test
    function's ``h`` in the held apex offset (the one direction the curve's own second
    derivatives, in the held variables, do not give); by AD, built once per solver."""
    if solver not in _OFFSET_DERIVATIVES:
        tr = solver.transcription
        n, m, q = (tr.square.size1_in(i) for i in range(3))
        U, c, p = ca.SX.sym("U", n), ca.SX.sym("c", m), ca.SX.sym("p", q)
        w, v = ca.SX.sym("w", n), ca.SX.sym("v", n)
        _, J, _, _ = tr.square(U, c, p)
        h = ca.dot(w, ca.mtimes(J, v))
        _OFFSET_DERIVATIVES[solver] = ca.Function(
            "offset_derivative", [U, c, p, w, v], [ca.gradient(h, U)[reduction(tr)[2]]])
    return _OFFSET_DERIVATIVES[solver]


def asymmetric_slope(curve, x, lam2: float) -> float:
    """``d lam1 / d a`` of the asymmetric branch through the symmetry breaking ``(x,
    lam2)`` of a curve (kind ``branch_point``): the asymmetric gaits of apex offset ``a``
    lie at ``lam1 + slope a`` (to first order), those with ``a > 0`` on the side of the
    slope's sign.

    The full step's branch directions at its branch point are ``alpha (v, 0) + beta t``
    (``v`` the kernel of ``Ju_full``, ``t = (du/dlam1, 1)`` the symmetric branch's tangent
    from the held step); the algebraic bifurcation equation ``alpha^2 A + 2 alpha beta B =
    0`` (its ``beta^2`` term vanishes: the symmetric branch is a branch) with ``A = w^T
    G_uu[v, v]`` and ``B = d(w^T Ju_full v)/dlam1`` along the symmetric branch gives the
    asymmetric one, ``alpha / beta = -2 B / A``: ``slope = beta / (alpha v_a) = -A / (2 B
    v_a)``. ``A`` and ``B`` are the AD derivatives of ``h = w^T Ju_full(E(u)) v`` (the
    curve's :meth:`~slipcop_ocp.codim2.fold.CurveProblem.pieces`, and
    :func:`offset_derivative` for the offset's part of ``A``); Kuznetsov, *Elements of
    Applied Bifurcation Theory*, 3rd ed., sec. 10.2 (branch switching).
    """
    q = curve.pieces(x, lam2)
    base, (_, _, a) = curve.base, reduction(curve.base.transcription)
    u, lam1 = np.asarray(x[:-1], float), float(x[-1])
    c, p = curve._vectors(lam1, lam2)[:2]
    U = u * base.scale
    V = q["V"]
    h_a = float(offset_derivative(base.solver)(np.insert(U, a, 0.0), c, p, q["w"], V))
    A = float(q["h_u"] @ np.delete(V, a)) + h_a * V[a]
    indptr, indices = base.jacobian_pattern
    du = spsolve(csc_matrix((q["ju"], indices, indptr), shape=(base.n,) * 2), -q["G_lam1"])
    B = float(q["h_u"] @ (base.scale * du)) + q["h_1"]
    return -A / (2.0 * B * V[a])


def completed_step(problem, point, problem_class=GaitBranchProblem) -> tuple:
    """``(full-step problem, config, guess, half-step gait)`` at ``point`` of a half-step
    branch ``problem``: a ``problem_class`` of the config's full step (``gait.cycle:
    step`` from apex offset 0, its solver kept per structure: a region map follows many
    curves), the config at ``point`` and the half step's gait there completed to the full
    step (:func:`~slipcop_ocp.cold_start.repeated_step_guess`; ``guess`` None if it does
    not complete). The start of every curve followed on the full step.

    Raises
    ------
    NotOffered
        The full step refuses the config (:func:`~slipcop_ocp.symmetry_breaking.
        full_step_config`).
    """
    step_config = full_step_config(problem.config)
    step = problem_class(step_config, problem.parameter, cached_solver(step_config),
                         problem.height_fraction)
    config = step.config_at(point.lam)
    guess, half = repeated_step_guess(step.solver, config,
                                      step=problem.gait(point.u, point.lam))
    return step, config, guess, half


def held_start(problem, point) -> tuple:
    """``(held problem, u)`` at ``point`` (a +1 branch point) of a half-step branch
    ``problem``: the half step's gait completed to its full step (:func:`completed_step`,
    an exact root at apex offset 0) and corrected by Newton on the held step.

    Raises
    ------
    HeldStepFailed
        The full step refuses the config, or the held step did not correct.
    """
    try:
        held, config, guess, half = completed_step(problem, point, HeldStepBranchProblem)
    except NotOffered as exc:
        raise HeldStepFailed(str(exc)) from None
    if guess is None:
        raise HeldStepFailed(f"the half step's gait at {problem.parameter}={point.lam:.10g} "
                             f"does not complete to a full step: {half.failure}")
    res = held.system.newton(np.asarray(guess, float)[held.free_index],
                             held.fixed(point.lam)[0], held.parameters(point.lam)[0])
    if not res.converged:
        raise HeldStepFailed(f"the held full step at {problem.parameter}={point.lam:.10g} did "
                             f"not correct ({res.status})")
    return held, res.u / held.scale


def located(curve, x0, lam2: float, lam1: float) -> np.ndarray:
    """The symmetry breaking next to the seed ``x0``: Newton on the curve's extended
    system at fixed ``lam2``; its ``lam1`` within :data:`SEED_TOL` of ``lam1``.

    Raises
    ------
    HeldStepFailed
        Newton did not converge, or converged elsewhere: the full step's Jacobian has no
        singularity on the symmetric branch there (a +1 of a symmetric mode).
    """
    x = np.asarray(x0, float).copy()
    for _ in range(SEED_MAX_ITER):
        F, data, _ = curve.linearize(x, lam2)
        if not np.all(np.isfinite(F)):
            break
        if np.max(np.abs(F)) <= NEWTON_TOLERANCE:
            if abs(x[-1] - lam1) <= SEED_TOL:
                return x
            break
        indptr, indices = curve.jacobian_pattern
        x -= spsolve(csc_matrix((data, indices, indptr), shape=(x.size,) * 2), F)
    seed = curve.point_data(x0, lam2)
    raise HeldStepFailed(
        f"the +1 point at {curve.base.parameter}={lam1:.10g} breaks no symmetry: the full "
        "step's Jacobian (apex offset free) is regular along the symmetric branch there "
        f"(its smallest singular value {seed['sigma_min'] / seed['sigma_max']:.2g} of its "
        "largest; the mode is symmetric, no asymmetric branch leaves)")


__all__ = ["DROPPED", "HELD", "HeldBranchSystem", "HeldStepBranchProblem", "HeldStepFailed",
           "asymmetric_slope", "embedding", "held_branch_system", "held_square", "held_start",
           "located", "offset_derivative", "reduction"]
