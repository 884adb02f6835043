"""What a branch problem needs of a collocation solver, in one small interface.

:class:`BranchSystem` wraps the collocation solver of any cycle
(:class:`~slipcop_ocp.solver.GaitSolver`: the symmetric half step, the full step, the
stride, n steps) and offers the branch problem
(:class:`~slipcop_ocp.branches.problem.BranchProblem`) its pieces:

- the square system ``(u, c, p, dc, dp) -> (G, dG/du, G_lam)`` with the free variables
  ``u = w[free_index]`` and the fixed scalars ``c = w[fixed_index]`` (named
  ``fixed_names``), ``G_lam = dG/dc dc + dG/dp dp``;
- the names of the parameter vector (``parameter_names``) and the vector of a config
  (:meth:`BranchSystem.parameters`, the solver's own);
- the rows of the inequalities a branch watches (a stance leg longer than its rest
  length, an early touchdown);
- the judge of a root, the Floquet multipliers of its collocated map without the judge,
  and a correction at fixed conditions (the fallback).
"""

from __future__ import annotations

import weakref

import casadi as ca
import numpy as np

from ..config import Config
from ..newton import SparseSystem
from ..solver import NEWTON_SUCCESS, SUCCESS_STATUSES
from ..transcription import PARAMETERS

_BRANCH_SYSTEMS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def branch_system(solver) -> SparseSystem:
    """The square system of a solver with ``G_lam`` by the chain rule, into buffers
    (:class:`~slipcop_ocp.newton.SparseSystem`): ``(u, c, p, dc, dp) -> (G, dG/du,
    dG/dc dc + dG/dp dp)``; one evaluation gives the continuation corrector all it needs
    at an iterate. Built once per solver (every line and branch of a structure shares it).
    """
    if solver not in _BRANCH_SYSTEMS:
        sq = solver.transcription.square  # raises if the structure is not square
        u, c, p = (ca.SX.sym(name, sq.size1_in(i)) for i, name in enumerate("ucp"))
        dc, dp = ca.SX.sym("dc", sq.size1_in(1)), ca.SX.sym("dp", sq.size1_in(2))
        G, J, Jc, Jp = sq(u, c, p)
        G_lam = ca.mtimes(Jc, dc) + ca.mtimes(Jp, dp)
        _BRANCH_SYSTEMS[solver] = SparseSystem(ca.Function(
            "branch_system", [u, c, p, dc, dp], [G, J, ca.densify(G_lam)]))
    return _BRANCH_SYSTEMS[solver]


#: where the collocation polynomial of an interval is read, in its normalised time: fine
#: enough that a dip of the vertical speed between collocation points is seen
DENSE_TAU = np.linspace(0.0, 1.0, 41)


def _phase_vertical_speed(tr, ip: int) -> tuple[np.ndarray, np.ndarray]:
    """``(starts (n,), points (n, degree))``: the positions in ``w`` of the vertical speed
    at the start and the collocation points of every interval of phase ``ip > 0`` (its
    first interval starts at the previous phase's end)."""
    colloc, layout = tr.colloc, tr.layout
    phase, prev = colloc.phases[ip], colloc.phases[ip - 1]

    def ends(ph):  # the interval ends of a phase
        m = ph.index("yd")
        if colloc.end_is_collocated:
            return layout.indices(f"{ph.name}.colloc")[:, -1, m]
        return layout.indices(f"{ph.name}.ends")[:, m]

    points = layout.indices(f"{phase.name}.colloc")[..., phase.index("yd")]
    starts = np.concatenate([ends(prev)[-1:], ends(phase)[:-1]])
    return starts, points


def _rows(names, part: str) -> np.ndarray:
    return np.flatnonzero(np.char.find(names, part) >= 0)


class BranchSystem:
    """A collocation solver as a branch problem sees it (the module docstring).

    Parameters
    ----------
    solver : GaitSolver

    Attributes
    ----------
    solver, transcription
    free_index, fixed_index : ndarray of int
        Positions of ``u`` and ``c`` in the decision vector ``w``.
    fixed_names : tuple of str
        The layout names of ``c``, in order.
    parameter_names : tuple of str
        The names of the parameter vector ``p``, in order.
    over_length_rows, early_touchdown_rows : ndarray of int
        Inequality rows: a stance leg's length at most 1 inside its phase (not at its
        lift-off, where the event row makes it 1), the swing foot above the ground before
        its touchdown.
    apex_phase_yd : tuple of (ndarray, ndarray) of int
        Per phase that ends at an apex: the positions in ``w`` of the vertical speed at
        every interval's start ``(n,)`` and collocation points ``(n, degree)``. The COM
        must rise to that apex, not pass an apex inside the phase (the re-simulation's
        apex event would end the phase there: no walking step); between the points the
        vertical speed is the interval's polynomial (:meth:`apex_phase_vertical_speed`).
    """

    def __init__(self, solver):
        self.solver = solver
        tr = self.transcription = solver.transcription
        self._system = branch_system(solver)  # raises if the structure is not square
        names = np.array(tr.constraint_names).astype(str)
        over = _rows(names, ".compressed")
        s = tr.structure
        if tr.colloc.end_is_collocated:
            # the trailing leg's last collocation point in double stance is its lift-off
            # (L = 1 by the event row): no margin there
            lift = {f"{seg.name}[{n - 1}].compressed{s.degree}.{seg.end.leg}"
                    for seg, n in zip(tr.cycle.segments, tr.colloc.intervals)
                    if seg.end.kind == "liftoff"}
            over = np.array([i for i in over if names[i] not in lift], int)
        self.free_index, self.fixed_index = tr.free_index, tr.fixed_index
        self.fixed_names = tuple(tr.fixed_names)
        self.parameter_names = PARAMETERS
        self.over_length_rows = over
        self.early_touchdown_rows = _rows(names, ".above_td")
        self.apex_phase_yd = tuple(
            _phase_vertical_speed(tr, ip) for ip, seg in enumerate(tr.cycle.segments)
            if seg.end.kind == "apex" and ip > 0)
        self._dense = tr.colloc.scheme.basis(DENSE_TAU)

    def apex_phase_vertical_speed(self, w) -> np.ndarray:
        """The vertical speed of every phase that ends at an apex, in time order, on
        :data:`DENSE_TAU` of each interval (the collocation polynomial), its end left out;
        empty if no phase ends at an apex."""
        out = []
        for starts, points in self.apex_phase_yd:
            values = np.column_stack([w[starts], w[points]]) @ self._dense.T  # (n, m)
            out.append(values.ravel()[:-1])
        return np.concatenate(out) if out else np.zeros(0)

    @property
    def pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """``(indptr, indices)`` of ``dG/du``'s csc pattern."""
        return self._system.pattern

    def parameters(self, config: Config) -> np.ndarray:
        """The parameter vector of ``config`` (:attr:`parameter_names`)."""
        return self.solver.parameters(config)

    def linearize(self, u, c, p, dc, dp) -> tuple:
        """``(G, nonzeros of dG/du, G_lam)`` at the free variables ``u`` (unscaled)."""
        return self._system.evaluate_all(u, c, p, dc, dp)

    def judge(self, config: Config, w, p):
        """The judged gait of a root ``w`` at ``config`` (no correction)."""
        return self.solver.judge_at(config, w)

    def multipliers(self, config: Config, w, p) -> list | None:
        """Floquet multipliers (``[re, im]``) of the collocated map through a root ``w``
        whether or not it passes the judge; None if there is none."""
        try:
            return self.solver.multipliers_at(config, w)
        except RuntimeError:  # a singular collocation block: no map to linearise
            return None

    def correct(self, config: Config, w0) -> np.ndarray | None:
        """The root at ``config`` from ``w0`` (Newton, then IPOPT); None if it fails."""
        res = self.solver.solve(config, warm_start={"x": w0})
        ok = res.warm_start is not None and res.solver_status.startswith(
            (NEWTON_SUCCESS,) + SUCCESS_STATUSES)
        return np.asarray(res.warm_start["x"], float) if ok else None


__all__ = ["BranchSystem", "branch_system"]
