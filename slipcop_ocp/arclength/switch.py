"""Branch switching at a simple branch point: onto the other branch through it.

At a simple branch point ``x* = (u*, lam*)`` of ``G(u, lam) = 0`` the augmented Jacobian
``A = [Ju, G_lam]`` (n x (n+1)) has rank ``n - 1``: its kernel is two-dimensional and holds
the tangents of both branches through ``x*``. With ``t0`` the tangent of the branch that
was followed, the predictor direction onto the other branch is the kernel vector ``t1``
orthogonal to ``t0`` (exact for a symmetry-breaking pitchfork; for a transcritical
crossing the other tangent lies in the same plane and the corrector moves onto it).
``t0`` is not the tangent stored at the branch point: there the bordered system that gives
it is (nearly) singular, and its tangent is polluted by the other branch's direction; it
is the mean of the tangents of the regular neighbours on either side
(:func:`followed_tangent`). The first point of the new branch solves ``G = 0``,
``t1 . (x - x*) = ds`` (the pseudo-arclength corrector with direction ``t1``); the branch
is then followed from there with its tangent oriented along ``t1`` (AUTO-07p's and
BifurcationKit's "perpendicular" switch, Keller 1977).

``t1`` is the near-null vector of the bordered matrix ``[[Ju, G_lam], [t0^T]]``, by
inverse iteration with its sparse LU. The branch point need not be exact: at a point within
a small distance of it, that vector still spans the other direction to that order, and the
corrector lands on the other branch.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .branch import Branch
from .corrector import newton_arclength
from .engine import continuation
from .linalg import SingularMatrix, bordered, factorize, solve
from .protocol import Problem, jacobian_csc

DENSE_MAX = 4000
INVERSE_ITERATIONS = 4  # each gains the ratio of B's two smallest singular values
SHRINK = (1.0, 0.5, 0.25, 2.0)  # first-step multiples tried, in order


class SwitchFailed(RuntimeError):
    """No point of another branch was found next to the branch point."""


def switch_direction(problem: Problem, u: np.ndarray, lam: float,
                     t0: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit kernel vector of ``[Ju, G_lam]`` at ``(u, lam)`` orthogonal to ``t0``.

    The bordered matrix ``B = [[Ju, G_lam], [t0^T]]`` is (nearly) singular at a branch
    point, with its near-null vector the one sought (``t0 . t1 = 0`` by the last row);
    inverse iteration with B's sparse LU finds it (the dense SVD of a stride system, n ~
    1500, costs seconds). Returns ``(t1, ratio)`` with ``ratio = |B t1| / max(1, |B|_F)``:
    ~0 at a simple branch point, far from 0 at a regular point (no second branch to switch
    to).
    """
    Ju, G_lam = jacobian_csc(problem, u, lam)
    t0 = np.asarray(t0, float) / np.linalg.norm(t0)
    B = bordered(Ju, G_lam, t0)
    try:
        lu = factorize(B)
    except SingularMatrix:  # exactly singular: its null vector from the dense SVD
        if B.shape[0] > DENSE_MAX:
            raise SwitchFailed("singular bordered system, too large for the dense SVD") \
                from None
        z = np.linalg.svd(B.toarray())[2][-1]
    else:
        z = np.random.default_rng(0).standard_normal(B.shape[0])
        for _ in range(INVERSE_ITERATIONS):
            z = solve(lu, z)
            z /= np.linalg.norm(z)
    t1 = z - (z @ t0) * t0
    norm = np.linalg.norm(t1)
    if norm < 1e-12:
        raise SwitchFailed("the near-null vector is the followed tangent")
    t1 /= norm
    scale = max(1.0, float(np.sqrt((B.multiply(B)).sum())))
    return t1, float(np.linalg.norm(B @ t1) / scale)


def followed_tangent(branch: Branch, index: int) -> np.ndarray:
    """The followed branch's direction at ``branch.points[index]``: the normalised mean of
    the tangents of the nearest regular points before and after it (either alone at an
    end of the branch)."""
    points = branch.points

    def regular(indices):
        return next((points[i].tangent for i in indices if points[i].special is None
                     and points[i].status not in ("failed", "switch")), None)

    before = regular(range(index - 1, -1, -1))
    after = regular(range(index + 1, len(points)))
    found = [t for t in (before, after) if t is not None]
    if not found:
        return np.asarray(points[index].tangent, float)
    t = np.sum(found, axis=0)
    return t / np.linalg.norm(t)


def switch(problem: Problem, branch: Branch, index: int, *, lam_range: tuple[float, float],
           ds: float = 0.01, side: int = +1, tol: float = 1e-10, step_tol: float = 1e-10,
           max_newton: int = 10, max_ratio: float = 1e-5, **options) -> Branch:
    """Follow the other branch through the branch point ``branch.points[index]`` (a
    ``branch_point`` of a branch of ``problem``; BifurcationKit's ``continuation(br, ind)``).

    Parameters
    ----------
    problem : Problem
    branch : Branch
        The followed branch.
    index : int
        Index of the branch point in ``branch.points``.
    lam_range : (lo, hi)
        As for :func:`~.engine.continuation`.
    ds : float
        Distance of the new branch's first point from the branch point along ``t1``
        (tried at 1, 1/2, 1/4 and 2 times this if the corrector fails or lands back on
        the followed branch).
    side : +1 or -1
        Which half of the new branch (``+t1`` or ``-t1``); for a pitchfork of a symmetric
        problem the two halves are images of each other.
    tol, step_tol, max_newton : Newton's test, the step-length control's step size
        (:func:`~.engine.continuation`) and the iteration limit.
    max_ratio : float
        Largest ``ratio`` of :func:`switch_direction` accepted as singular; a point above
        it is not a branch point (``SwitchFailed``).
    options : passed on to :func:`~.engine.continuation`.

    Returns
    -------
    Branch
        Its first point is the branch point (``status="switch"``, ``data["t1"]``,
        ``data["kernel_ratio"]``: the ``ratio`` of :func:`switch_direction`), then the new
        branch from its first corrected point on.

    Raises
    ------
    SwitchFailed
        Not a branch point (``max_ratio``), or no point off the followed branch found.
    """
    if side not in (1, -1):
        raise ValueError(f"side must be +1 or -1, got {side!r}")
    point = branch.points[index]
    t0 = followed_tangent(branch, index)
    t1, ratio = switch_direction(problem, point.u, point.lam, t0)
    if ratio > max_ratio:
        raise SwitchFailed(f"not a branch point: |B t1| / |B| = {ratio:.3g} for the "
                           f"bordered matrix (above {max_ratio:g})")
    t1 = side * t1
    x_bp = np.append(point.u, point.lam)
    newton = dict(tol=tol, max_iter=max_newton, step_tol=step_tol)
    tried = []
    for factor in SHRINK:
        h = ds * factor
        res = newton_arclength(problem, x_bp, t1, h, **newton)
        if not res.converged:
            tried.append(f"ds={h:.3g}: {res.status}")
            continue
        x1 = np.append(res.u, res.lam)
        # off the followed branch: the step from x* is not along t0 (on it, it would be)
        offset = x1 - x_bp
        if abs(offset @ t0) > 0.9 * np.linalg.norm(offset):
            tried.append(f"ds={h:.3g}: back on the followed branch")
            continue
        new = continuation(problem, res.u, res.lam, lam_range=lam_range, tol=tol,
                           step_tol=step_tol, max_newton=max_newton, tangent0=t1, ds=ds,
                           **options)
        head = replace(point, status="switch", ds=0.0, tangent=t1,
                       data={**point.data, "t1": t1, "kernel_ratio": ratio,
                             "switch_ds": h})
        return Branch(points=[head] + new.points, notes=list(new.notes),
                      stop_reasons=list(new.stop_reasons))
    raise SwitchFailed("no point of another branch: " + "; ".join(tried))


__all__ = ["SwitchFailed", "followed_tangent", "switch", "switch_direction"]
