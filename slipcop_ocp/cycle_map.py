"""The collocated cycle map: the map rows of a periodic cycle, their Newton system and the
return map by the implicit-function theorem.

The map rows of a periodic :class:`~slipcop_ocp.transcription.CycleTranscription` (every
equation but the closure) are square in the durations and collocation states ``W`` for
given scalars ``s`` (stiffness, apex offset, COP speeds) and parameters ``p``. Two uses,
one piece of code:

- **completion** of a symmetric half step to a collocated full step: Newton on the map
  rows of the step (``cycle.steps(1)``) from the half step and its mirror image, with the
  half step's scalars (apex offset 0); the full step's five-component apex error is then
  a real check of the half step, and its trajectory is the result's;
- the **return map** ``M = dz_end/dz0`` on the section ``z = (x - f, xd, y[, fd])`` of any
  periodic cycle: ``dW/dz0 = -R_W^{-1} R_z0`` by one sparse LU (the kept factorisation of
  the last Newton step, refined iteratively, when it is close), then
  ``M = E_z0 + E_W dW/dz0``. ``z0`` is the apex offset and the apex COP speed (scalars)
  and the apex speed and height (parameters).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from . import cycle as cyc
from .newton import NEWTON_MAX_ITER, NEWTON_TOLERANCE, DenseOutputs, SparseSystem
from .transcription import CycleTranscription

REFINEMENT_STEPS = 6
REFINEMENT_TOLERANCE = 1e-10

__all__ = ["CycleMap"]


def _refined(lu, J, b, tol) -> tuple:
    """``(x, converged)``: ``J x = b`` by the factorisation ``lu`` (of ``J`` or of a nearby
    matrix) and :data:`REFINEMENT_STEPS` steps of iterative refinement, to ``tol``."""
    x = lu.solve(b)
    for _ in range(REFINEMENT_STEPS):
        r = J @ x - b
        if np.max(np.abs(r)) <= tol:
            return x, True
        x -= lu.solve(r)
    return x, False


class CycleMap:
    """The map rows of a periodic cycle's transcription, built once and re-evaluated.

    Parameters
    ----------
    transcription : CycleTranscription
        Of a periodic cycle.
    """

    def __init__(self, transcription: CycleTranscription):
        self.transcription = tr = transcription
        system, sensitivities = tr.map_functions
        self.system = SparseSystem(system)
        self.sensitivities = DenseOutputs(sensitivities)
        self.n_scalars = len(tr.scalars)

    def split(self, w) -> tuple:
        """``(W, s)`` of a decision vector (the scalars come first)."""
        w = np.asarray(w, float)
        return w[self.n_scalars:], w[:self.n_scalars]

    def complete(self, W0, s, p):
        """Newton on the map rows from ``W0``: the ``W`` that closes them, or None.

        Along a branch the factorisation of the previous point's map is kept (a chord
        step; the corrector refactorises when it is far or slow)."""
        res = self.system.newton(np.asarray(W0, float), s, p, tol=NEWTON_TOLERANCE,
                                 max_iter=NEWTON_MAX_ITER)
        return res.u if res.converged else None

    def return_map(self, W, s, p) -> np.ndarray:
        """``M`` on the section at a point ``(W, s, p)`` whose map rows hold."""
        tr = self.transcription
        sys_ = self.system
        R_s, R_p, _, E_W, E_s, E_p = self.sensitivities(W, s, p)
        cols = tr.section_columns()
        R_z = np.column_stack([(R_s if kind == "s" else R_p)[:, j] for kind, j in cols])
        E_z = np.column_stack([(E_s if kind == "s" else E_p)[:, j] for kind, j in cols])
        sys_.evaluate(W, s, p)  # the Jacobian at W into the buffer (factorised if need be)
        J_W = sys_.jacobian()
        tol = REFINEMENT_TOLERANCE * max(1.0, float(np.max(np.abs(R_z))))
        # the kept factorisation (of a nearby point) refined iteratively; a fresh one at W
        # if that does not converge, refined as far as it goes
        kept = sys_.lu
        dW, converged = _refined(kept if kept is not None else sys_.factorize(), J_W, -R_z,
                                 tol)
        if not converged and kept is not None:
            dW, _ = _refined(sys_.factorize(), J_W, -R_z, tol)
        n = 4 if tr.structure.cop_moves else 3
        return np.array(cyc.section_rows(E_z + E_W @ dW)[:n])

    def deferred_return_map(self, W, s, p):
        """A cached ``() -> M`` (the judge asks for it only of a verified gait)."""
        W, s, p = (np.array(v, float) for v in (W, s, p))

        @cache
        def return_map():
            return self.return_map(W, s, p)

        return return_map
