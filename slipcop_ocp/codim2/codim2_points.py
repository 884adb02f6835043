"""Codimension-2 points of a curve of folds: cusps, and a fold meeting a branch point.

Along a curve of folds (:class:`~slipcop_ocp.codim2.fold.FoldCurveProblem`) every point
has the right and left null vectors ``v``, ``w`` of ``Ju`` (from its bordered systems).
Two scalars of them are nonzero at a generic fold and vanish at the two codimension-2
points the curve can pass (Kuznetsov, *Elements of Applied Bifurcation Theory*, 3rd ed.,
sec. 8.2; Govaerts 2000, sec. 7; AUTO's and MatCont's CP and BP tests on a limit-point
curve):

- **cusp** (kind ``quadratic``): the fold's quadratic coefficient
  ``a = w^T G_uu[v, v]`` (the curvature of the branch at the fold: ``lam1 - lam1_fold ~
  -a s^2 / (2 w^T G_lam1)``) is 0; there three gaits meet, and the curve's projection on
  the ``(lam1, lam2)`` plane has a cusp (it turns in both keys at once: a turn of the curve
  in ``lam2`` located at the same point is that cusp, ``turns`` in its data);
- **fold_branch_point** (kind ``transversality``): ``w^T G_lam1 = 0``, i.e.
  ``[Ju, G_lam1]`` loses rank: the one-parameter branch does not fold there but crosses
  another (a branch point on the fold curve).

Both come from the pieces the extended system evaluates anyway: ``a = h_U . V`` with the
AD gradient ``h_U`` of ``h = w^T (dG/dU) V`` (:func:`~slipcop_ocp.codim2.fold.
curve_functions`), and ``G_lam1``. They are offered to the arclength engine as the curve
problem's ``events`` (:mod:`slipcop_ocp.arclength.protocol`): where one changes sign
between two points of the curve, the point is located to the curve's ``lam_tol`` like a
fold of the curve, and the curve goes on. Each is normalised (``v``, ``w`` unit vectors;
``a`` over the largest entry of ``|Ju|``, ``w^T G_lam1`` over ``|G_lam1|``) so that its
value in ``curve.csv`` reads as a relative size; the sign is what locates the point.
"""

from __future__ import annotations

import numpy as np

CUSP = "cusp"
FOLD_BRANCH_POINT = "fold_branch_point"
KIND_CUSP = "quadratic"
KIND_FOLD_BRANCH_POINT = "transversality"
#: the special points a curve of folds locates on itself, with their kinds
CODIM2 = {CUSP: KIND_CUSP, FOLD_BRANCH_POINT: KIND_FOLD_BRANCH_POINT}


def fold_coefficients(curve, x, lam2) -> dict:
    """``{"quadratic": a, "transversality": b}`` at a point ``(x, lam2)`` of a curve of
    folds (:class:`~slipcop_ocp.codim2.fold.CurveProblem`; normalised as the module
    docstring says; ``v`` and ``w`` oriented by the curve's borders, so both are
    continuous along the curve), from one evaluation of its extended system."""
    q = curve.pieces(x, lam2)
    nv, nw = np.linalg.norm(q["v"]), np.linalg.norm(q["w"])
    a = float(q["h_u"] @ q["V"]) / (nw * nv**2) / max(float(np.max(np.abs(q["ju"]))), 1e-300)
    g1 = q["G_lam1"]
    b = float(q["w"] @ g1) / nw / max(float(np.linalg.norm(g1)), 1e-300)
    return {KIND_CUSP: a, KIND_FOLD_BRANCH_POINT: b}


def fold_events(curve, x, lam2) -> list[tuple[str, str, float]]:
    """The curve problem's ``events`` hook: ``(special, kind, value)`` of both tests."""
    c = fold_coefficients(curve, x, lam2)
    return [(special, kind, c[kind]) for special, kind in CODIM2.items()]


__all__ = ["CODIM2", "CUSP", "FOLD_BRANCH_POINT", "KIND_CUSP", "KIND_FOLD_BRANCH_POINT",
           "fold_coefficients", "fold_events"]
