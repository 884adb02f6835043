"""Where the stiffness is stationary along a one-parameter branch of gaits.

Along a branch of ``continue`` in a key ``lam`` (the apex height, say, at a fixed touchdown
angle) the gait's stiffness ``k`` is an unknown. Where ``dk/ds = 0`` along the branch
(``s`` its arclength) the branch, seen with ``k`` as its parameter, folds: in the plane of
``lam``'s partner key and ``k`` (the (touchdown angle, stiffness) map of Geyer et al. 2006)
the gaits of the branch stop there. :func:`stiffness_extrema` finds these points on a traced
branch: the ``k`` component of the unit tangent changes sign between two consecutive points
(the engine's tangents), and the point is located in ``lam`` between them by Brent's method
on ``dk/dlam = -(Ju^{-1} G_lam)_k`` of the gait corrected by Newton at fixed ``lam`` (the
engine's corrector, the branch problem's own ``Ju`` and ``G_lam``, no finite differences).

These are points of the curve of stiffness extrema, one per branch, not the curve itself:
the curve as a solution of an extended system (the fold system of ``[Ju | G_lam]`` with
the stiffness column taken out) is not built (``docs/regions.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..arclength import linalg
from ..arclength.corrector import newton_fixed

LAM_TOL = 1e-10  # location tolerance of an extremum, in lam's units


@dataclass
class StiffnessExtremum:
    """A point of a branch where the stiffness is stationary.

    Attributes
    ----------
    lam : float
        The branch parameter there.
    stiffness : float
    kind : ``"max"`` or ``"min"``
        Of ``k`` along the branch.
    u : ndarray
        The gait's free variables (the branch problem's scaling).
    residual_norm : float
        max |G| of the corrected gait.
    dk_dlam_bracket : tuple of float
        ``dk/dlam`` at the two ends of the bracket it was located in (opposite signs).
    """

    lam: float
    stiffness: float
    kind: str
    u: np.ndarray
    residual_norm: float
    dk_dlam_bracket: tuple


def dk_dlam(problem, u, lam) -> float:
    """``dk/dlam`` along the branch at a corrected gait: ``-(Ju^{-1} G_lam)`` in the
    stiffness (the tangent of the branch with ``lam`` as its parameter)."""
    Ju, G_lam = problem.jacobian(u, lam)
    du = -linalg.solve(linalg.factorize(Ju), np.asarray(G_lam, float))
    return float(du[problem.k_position] * problem.scale[problem.k_position])


def _brackets(problem, points):
    """Pairs of consecutive points whose tangents' stiffness components change sign while
    their lam components keep it (no fold of the branch in lam between them)."""
    k = problem.k_position
    for a, b in zip(points[:-1], points[1:]):
        if a.tangent is None or b.tangent is None:
            continue
        if a.tangent[k] * b.tangent[k] < 0 and a.tangent[-1] * b.tangent[-1] > 0:
            yield a, b


def stiffness_extrema(problem, branch, tol: float = 1e-10) -> list[StiffnessExtremum]:
    """The stiffness extrema of a traced branch of ``problem``.

    Parameters
    ----------
    problem : BranchProblem
        The branch's problem (``jacobian``, ``k_position``, ``scale``, ``stiffness``).
    branch : arclength.Branch
        Traced by the engine on ``problem`` (points with tangents).
    tol : float
        Newton's tolerance (max |G|) of the gaits at fixed lam.

    Returns
    -------
    list of StiffnessExtremum
        In the order of the branch. A bracket whose gaits Newton cannot correct is
        skipped (it raises nothing: the branch's own points stand).
    """
    out = []
    for a, b in _brackets(problem, branch.points):
        def gait(lam, a=a, b=b):
            t = (lam - a.lam) / (b.lam - a.lam)
            res = newton_fixed(problem, (1 - t) * a.u + t * b.u, lam, tol=tol)
            if not res.converged:
                raise linalg.SingularMatrix(f"no gait at lam={lam:.12g}: {res.status}")
            return res.u

        try:
            f_a, f_b = dk_dlam(problem, a.u, a.lam), dk_dlam(problem, b.u, b.lam)
            if f_a * f_b >= 0:
                continue
            lam = brentq(lambda x: dk_dlam(problem, gait(x), x), a.lam, b.lam,
                         xtol=LAM_TOL, rtol=4 * np.finfo(float).eps)
            u = gait(lam)
        except (linalg.SingularMatrix, ValueError):
            continue
        # k rises before a maximum: dk/ds > 0 there, with s the direction of traversal
        kind = "max" if a.tangent[problem.k_position] > 0 else "min"
        out.append(StiffnessExtremum(
            lam=float(lam), stiffness=problem.stiffness(u), kind=kind, u=u,
            residual_norm=float(np.max(np.abs(problem.residual(u, lam)))),
            dk_dlam_bracket=(f_a, f_b)))
    return out


__all__ = ["StiffnessExtremum", "dk_dlam", "stiffness_extrema"]
