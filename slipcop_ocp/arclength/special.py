"""Special points: detection between two branch points and location along the arclength.

Between consecutive points ``a`` and ``b`` (a step of length ``ds`` along the unit
direction ``d`` from ``a``), the branch is parametrised by ``sigma = d . (x - x_a)`` in
``[0, ds]``: ``phi(sigma)`` is the pseudo-arclength correction from ``x_a`` at step
``sigma``. A test function ``psi`` that changes sign between ``a`` and ``b`` is located by
Brent's method on ``psi(phi(sigma))``. Its tolerance in ``sigma`` is chosen so that the
error in ``lam`` is at most ``lam_tol``: ``|dlam| <= |t_lam| |dsigma|`` (up to the factor
``1 / (d . t)``, close to 1 within a step), with ``|t_lam|`` bounded by its values at the
ends. At a fold ``lam`` is quadratic in ``sigma``, so the error is far smaller still.

Test functions and their special points (``Point.special``):

=================  ===========================================  =========================
``fold``           ``t_lam``, the lam component of the tangent   branch turns, goes on
``branch_point``   sign of the bordered determinant              recorded, branch goes on
``stability``      ``|mu| - 1`` of a crossing multiplier         kind ``+1``, ``-1`` or
                                                                 ``complex``
``bound``          an admissibility margin                       branch stops there
=================  ===========================================  =========================

``failed`` (the corrector failed after all retries) and ``end`` (the branch left the
parameter range) are set by the engine; a failure is never called a fold.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from .linalg import SingularMatrix, smallest_singular_value
from .state import State

FOLD = "fold"
BRANCH_POINT = "branch_point"
STABILITY = "stability"
BOUND = "bound"
FAILED = "failed"
END = "end"


class LocationFailed(RuntimeError):
    """The corrector failed inside the bracket of a special point.

    ``bracket``: ``(sigma, lam_width)``, the end nearer the sign change of the tightest
    bracket reached before the failure and that bracket's width in lam, or None.
    """

    bracket: tuple[float, float] | None = None


def locate(phi: Callable[[float], State], psi: Callable[[State], float], s0: float, s1: float,
           lam_tol: float) -> float:
    """The ``sigma`` in ``[s0, s1]`` where ``psi(phi(sigma))`` changes sign.

    ``psi(phi(s0))`` and ``psi(phi(s1))`` must have opposite signs (or one be zero).
    Raises :class:`LocationFailed` if the corrector fails on the way; if by then the
    bracket has shrunk, the exception's ``bracket`` gives its end nearer the sign change
    (the end with the smaller ``|psi|``) and its width in lam.
    """
    a, b = phi(s0), phi(s1)
    t_lam = max(abs(a.t[-1]), abs(b.t[-1]), 1e-300)
    xtol = max(min(lam_tol / t_lam, 1e-3 * abs(s1 - s0)), 1e-15)
    seen = {}  # sigma -> (psi, lam) of every corrected point

    def f(s):
        state = phi(s)
        seen[s] = (psi(state), state.lam)
        return seen[s][0]

    try:
        f(s0), f(s1)
        return float(brentq(f, s0, s1, xtol=xtol, maxiter=200))
    except LocationFailed as exc:
        exc.bracket = _narrowed(f, seen, xtol)
        raise


def _narrowed(f, seen: dict, xtol: float, max_tries: int = 200) -> tuple[float, float] | None:
    """Bisection on the tightest sign-change bracket of the points in ``seen`` that steps
    around the points where the corrector fails: the midpoint, else the quarter points,
    else the eighth points... (a hole in the branch where it cannot be corrected, next to
    a singular point); it stops when the bracket is below ``xtol`` or every candidate
    fails. Returns ``(sigma of its end with the smaller |psi|, width in lam)``, or None
    if the bracket never shrank."""
    order = sorted(seen)
    pairs = [(lo, hi) for lo, hi in zip(order[:-1], order[1:])
             if seen[lo][0] * seen[hi][0] <= 0]
    if not pairs:
        return None
    lo, hi = pairs[0]
    start = (order[0], order[-1])
    tries = 0
    while hi - lo > xtol and tries < max_tries:
        width, moved = hi - lo, False
        for denominator in (2, 4, 8, 16):
            for c in sorted({lo + width * k / denominator for k in range(1, denominator)},
                            key=lambda c: abs(c - (lo + hi) / 2)):
                if c in seen:
                    continue
                tries += 1
                try:
                    value = f(c)
                except (LocationFailed, SingularMatrix, ValueError):
                    continue
                if value * seen[lo][0] > 0:
                    lo = c
                else:
                    hi = c
                moved = True
                break
            if moved:
                break
        if not moved:
            break
    if (lo, hi) == start:
        return None
    (p_lo, l_lo), (p_hi, l_hi) = seen[lo], seen[hi]
    return (lo if abs(p_lo) <= abs(p_hi) else hi), abs(l_hi - l_lo)


# --- folds and branch points ---------------------------------------------------------------

def fold_crossed(a: State, b: State) -> bool:
    """The lam component of the tangent changes sign from ``a`` to ``b``."""
    return a.t[-1] * b.t[-1] < 0


def fold_test(state: State) -> float:
    return float(state.t[-1])


def fold_data(state: State, a: State, b: State, ds: float) -> dict:
    """Record of a located fold: ``t_lam``, ``sigma_min`` of ``Ju``, an error estimate.

    Near a fold ``lam = lam* - kappa s^2 / 2`` and ``t_lam = -kappa s``, so the distance in
    lam to the true fold is about ``t_lam^2 / (2 kappa)``, ``kappa`` from the bracket ends.
    """
    kappa = abs(b.t[-1] - a.t[-1]) / ds
    t_lam = float(state.t[-1])
    return {"t_lam": t_lam, "sigma_min": smallest_singular_value(state.Ju),
            "lam_error_estimate": t_lam**2 / (2 * kappa) if kappa > 0 else float("nan")}


def branch_point_crossed(a: State, b: State) -> bool:
    """The bordered determinant changes sign from ``a`` to ``b``."""
    return a.det_sign != b.det_sign


def branch_point_test(state: State) -> float:
    return float(state.det_sign)


def branch_point_data(state: State) -> dict:
    return {"sigma_min": smallest_singular_value(state.Ju)}


# --- stability -----------------------------------------------------------------------------

def stability_crossings(a: State, b: State) -> list[complex]:
    """Multipliers that cross the unit circle from ``a`` to ``b``, interpolated at the crossing.

    The nontrivial multipliers of ``a`` and ``b`` are matched by least total distance; a
    complex pair is reported once (by its member of non-negative imaginary part).
    """
    mu_a, mu_b = a.nontrivial, b.nontrivial
    if mu_a is None or mu_b is None or mu_a.size != mu_b.size or mu_a.size == 0:
        return []
    rows, cols = linear_sum_assignment(np.abs(mu_a[:, None] - mu_b[None, :]))
    refs = []
    for i, j in zip(rows, cols):
        fa, fb = abs(mu_a[i]) - 1.0, abs(mu_b[j]) - 1.0
        if fa * fb < 0 or (fb == 0 and fa != 0):
            if mu_a[i].imag + mu_b[j].imag < 0:
                continue
            refs.append(mu_a[i] + fa / (fa - fb) * (mu_b[j] - mu_a[i]))
    return refs


def nearest_multiplier(state: State, ref: complex) -> complex:
    return complex(state.nontrivial[int(np.argmin(np.abs(state.nontrivial - ref)))])


def stability_test(ref: complex) -> Callable[[State], float]:
    """``|mu| - 1`` of the multiplier nearest to ``ref``."""
    return lambda state: abs(nearest_multiplier(state, ref)) - 1.0


def classify_multiplier(mu: complex, rel_tol: float = 1e-6) -> str:
    """``"complex"`` (a pair, torus), ``"+1"`` (real, through +1) or ``"-1"`` (period doubling)."""
    if abs(mu.imag) > rel_tol * abs(mu):
        return "complex"
    return "+1" if mu.real > 0 else "-1"


def stability_data(state: State, ref: complex) -> dict:
    mu = nearest_multiplier(state, ref)
    return {"kind": classify_multiplier(mu), "multiplier": mu}


# --- bounds --------------------------------------------------------------------------------

def bound_crossings(a: State, b: State) -> list[str]:
    """Names of the margins that are ``>= 0`` at ``a`` and ``< 0`` at ``b``."""
    return [name for name, m in b.margins.items() if m < 0 and a.margins.get(name, -1.0) >= 0]


def bound_test(name: str) -> Callable[[State], float]:
    return lambda state: state.margins[name]
