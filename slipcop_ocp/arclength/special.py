"""Special points: detection between two branch points and location along the arclength.

Between consecutive points ``a`` and ``b`` (a step of length ``ds`` along the unit
direction ``d`` from ``a``), the branch is parametrised by ``sigma = d . (x - x_a)`` in
``[0, ds]``: ``phi(sigma)`` is the pseudo-arclength correction from ``x_a`` at step
``sigma``. A test function ``psi`` that changes sign between ``a`` and ``b`` is located by
Brent's method on ``psi(phi(sigma))``. Its tolerance in ``sigma`` is chosen so that the
error in ``lam`` is at most ``lam_tol``: ``|dlam| <= |t_lam| |dsigma|`` (up to the factor
``1 / (d . t)``, close to 1 within a step), with ``|t_lam|`` bounded by its values at the
ends. At a fold ``lam`` is quadratic in ``sigma``, so the error is far smaller still.

Special points (``Point.special``), their ``kind`` (``Point.data["kind"]``) and test
functions:

===================  ===========  ==========================================  ==============
special              kind         test function                               the branch
===================  ===========  ==========================================  ==============
``fold``             ``turn``     ``t_lam``, the lam component of the tangent  turns, goes on
``branch_point``     ``crossing`` sign of the bordered determinant             goes on
``branch_point``     ``+1``       ``prod (mu - 1)``: a real multiplier         goes on
                                  through +1 where the branch does not turn
``period_doubling``  ``-1``       ``prod (mu + 1)``: a real multiplier         goes on
                                  through -1
``neimark_sacker``   ``complex``  ``prod (|mu|^2 - 1)`` over the pairs: a       goes on
                                  complex pair through the unit circle
``bound``            the margin   an admissibility margin                      stops there
===================  ===========  ==========================================  ==============

The multiplier crossings are detected by counting, at every point, the nontrivial
multipliers outside the unit circle by kind (:class:`Counts`: real positive, real
negative, complex pairs), whatever the stability: a step whose counts change by more than
one elementary event (two crossings, or a crossing and a collision of a pair with the real
axis), or in which a multiplier passes close to the circle for how far it moved (it may
have left and come back), is halved until each piece holds one event
(:func:`multiplier_crossings`); the step-length control bounds how far a multiplier moves
in one step (:attr:`~.stepsize.StepControl.max_multiplier_move`). ``kind`` is taken from
the multiplier nearest to the circle at the located point, and the special from the kind;
a ``+1`` crossing located at a fold or at a bordered-determinant branch point is that
point, not a second one. Whether the branch is stable is a property of each point
(``stable``), not a special point: before issue 18 these crossings were all called
``stability`` (:data:`OLD_NAMES`).

``failed`` (kind ``corrector``: the corrector failed after all retries) and ``end`` (kind
``range``: the branch left the parameter range) are set by the engine; a failure is never
called a fold.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from .linalg import SingularMatrix, smallest_singular_value
from .state import State

FOLD = "fold"
BRANCH_POINT = "branch_point"
PERIOD_DOUBLING = "period_doubling"
NEIMARK_SACKER = "neimark_sacker"
BOUND = "bound"
FAILED = "failed"
END = "end"
#: the ``kind`` of the specials that are not a multiplier's crossing
KIND_TURN, KIND_CROSSING, KIND_RANGE, KIND_CORRECTOR = "turn", "crossing", "range", "corrector"
#: the kinds of a multiplier's crossing of the unit circle
CROSSING_KINDS = ("+1", "-1", "complex")
#: names before issue 18: ``stability`` with its kind
OLD_NAMES = {("stability", "+1"): BRANCH_POINT, ("stability", "-1"): PERIOD_DOUBLING,
             ("stability", "complex"): NEIMARK_SACKER}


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
    return {"kind": KIND_TURN, "t_lam": t_lam, "sigma_min": smallest_singular_value(state.Ju),
            "lam_error_estimate": t_lam**2 / (2 * kappa) if kappa > 0 else float("nan")}


def branch_point_crossed(a: State, b: State) -> bool:
    """The bordered determinant changes sign from ``a`` to ``b``."""
    return a.det_sign != b.det_sign


def branch_point_test(state: State) -> float:
    return float(state.det_sign)


def branch_point_data(state: State) -> dict:
    return {"kind": KIND_CROSSING, "sigma_min": smallest_singular_value(state.Ju)}


# --- multipliers: +1, -1 and complex pairs through the unit circle ------------------------

#: a multiplier is real when its imaginary part is at most this fraction of its modulus:
#: a nontrivial multiplier passing the trivial +1 makes a (near-)double eigenvalue whose
#: computed pair splits by about the square root of the rounding error (~1e-5 i)
REAL_TOL = 1e-3
#: refinement of a step whose multiplier counts do not change by one elementary event
MAX_REFINE_DEPTH = 4
KIND_PLUS, KIND_MINUS, KIND_COMPLEX = "+1", "-1", "complex"
#: the special point of each kind of crossing (a ``+1`` where the branch turns is its fold)
CROSSING_SPECIAL = {KIND_PLUS: BRANCH_POINT, KIND_MINUS: PERIOD_DOUBLING,
                    KIND_COMPLEX: NEIMARK_SACKER}


@dataclass(frozen=True)
class Counts:
    """Nontrivial multipliers outside the unit circle, by kind: real and positive
    (``plus``), real and negative (``minus``) and complex pairs (``pairs``)."""

    plus: int = 0
    minus: int = 0
    pairs: int = 0

    def __sub__(self, other: Counts) -> tuple[int, int, int]:
        return (self.plus - other.plus, self.minus - other.minus, self.pairs - other.pairs)


def is_multiplier_crossing(special: str, kind: str) -> bool:
    """Whether a row's special point is a multiplier's crossing of the unit circle (where
    ``stable`` may flip): a ``+1`` branch point or fold, a period doubling, a
    Neimark-Sacker point."""
    return str(kind) in CROSSING_KINDS and special in (FOLD, BRANCH_POINT, PERIOD_DOUBLING,
                                                       NEIMARK_SACKER)


def upgrade_special(special: str, kind: str) -> tuple[str, str]:
    """A row's ``(special, kind)`` in today's names (a table written before issue 18
    called every crossing ``stability``)."""
    return OLD_NAMES.get((special, str(kind)), special), kind


def is_real(mu: complex) -> bool:
    return abs(mu.imag) <= REAL_TOL * abs(mu)


def counts(mu: np.ndarray | None) -> Counts | None:
    """The :class:`Counts` of the nontrivial multipliers ``mu`` (None without them)."""
    if mu is None:
        return None
    outside = [m for m in np.asarray(mu, complex) if abs(m) > 1.0]
    real = [m for m in outside if is_real(m)]
    return Counts(plus=sum(m.real > 0 for m in real), minus=sum(m.real < 0 for m in real),
                  pairs=sum(m.imag > 0 for m in outside if not is_real(m)))


#: the count changes of one event: a crossing of one kind (either way), or a collision of
#: a pair with the real axis outside the circle (two real multipliers outside become a
#: pair or back: no crossing)
_CROSSING = {(1, 0, 0): KIND_PLUS, (0, 1, 0): KIND_MINUS, (0, 0, 1): KIND_COMPLEX}
_COLLISIONS = {(2, 0, -1), (0, 2, -1)}


def elementary(ca: Counts, cb: Counts) -> list[str] | None:
    """The crossings between two points whose counts differ by at most one elementary
    event: ``[]`` (none, or a collision outside the circle), ``[kind]``; None if the
    change needs more than one event (the step is refined)."""
    delta = cb - ca
    if delta == (0, 0, 0):
        return []
    for sign in (1, -1):
        signed = tuple(sign * d for d in delta)
        if signed in _CROSSING:
            return [_CROSSING[signed]]
        if signed in _COLLISIONS:
            return []
    return None


def decompose(ca: Counts, cb: Counts) -> list[str]:
    """The fewest events that explain the change of counts where refinement could not
    separate them: ``c_p`` crossings of +1, ``c_m`` of -1, ``n`` pairs through the circle
    and ``k_p``, ``k_m`` collisions of a pair outside with the real axis (on either side),
    with ``dp = c_p + 2 k_p``, ``dm = c_m + 2 k_m``, ``dc = n - k_p - k_m``; of equally
    few events, the one with fewer pairs (a real crossing is the generic event)."""
    dp, dm, dc = cb - ca
    best = None
    for k_p in range(-4, 5):
        for k_m in range(-4, 5):
            c_p, c_m, n = dp - 2 * k_p, dm - 2 * k_m, dc + k_p + k_m
            cost = (abs(c_p) + abs(c_m) + abs(n) + abs(k_p) + abs(k_m), abs(n))
            if best is None or cost < best[0]:
                best = (cost, abs(c_p), abs(c_m), abs(n))
    _, c_p, c_m, n = best
    return [KIND_PLUS] * c_p + [KIND_MINUS] * c_m + [KIND_COMPLEX] * n


def matched(a: State, b: State) -> list[tuple[complex, complex]]:
    """The nontrivial multipliers of ``a`` and ``b`` paired by least total distance."""
    mu_a, mu_b = a.nontrivial, b.nontrivial
    if mu_a is None or mu_b is None or mu_a.size != mu_b.size:
        return []
    rows, cols = linear_sum_assignment(np.abs(mu_a[:, None] - mu_b[None, :]))
    return [(complex(mu_a[i]), complex(mu_b[j])) for i, j in zip(rows, cols)]


def multiplier_move(a: State, b: State) -> float:
    """How far a multiplier moved from ``a`` to ``b``, relative to its size: the largest
    matched distance over ``max(1, |mu|)`` (a multiplier of modulus 14 moving by 1 is no
    nearer to crossing the unit circle than one of modulus 1 moving by 0.07)."""
    return max((abs(mb - ma) / max(1.0, min(abs(ma), abs(mb))) for ma, mb in matched(a, b)),
               default=0.0)


def near_miss(a: State, b: State) -> bool:
    """A multiplier close enough to the circle at both ends, for how far it moved, that
    it may have crossed and come back within the step."""
    return any(min(abs(abs(ma) - 1.0), abs(abs(mb) - 1.0)) < 0.5 * abs(mb - ma)
               for ma, mb in matched(a, b))


def multiplier_crossings(phi: Callable[[float], State], s0: float, s1: float, a: State,
                         b: State, depth: int = 0) -> list[tuple[str, float, float]]:
    r"""The crossings of the unit circle between ``a = phi(s0)`` and ``b = phi(s1)``, each
    as ``(kind, s_lo, s_hi)`` with one sign change of its test function in ``[s_lo,
    s_hi]``: the counts at the ends must differ by one elementary event and no multiplier
    may pass near the circle, else the interval is halved (``phi`` at its midpoint), to
    :data:`MAX_REFINE_DEPTH`; there the change is :func:`decompose`\ d."""
    ca, cb = counts(a.nontrivial), counts(b.nontrivial)
    if ca is None or cb is None:
        return []
    kinds = elementary(ca, cb)
    if (kinds is None or (not kinds and near_miss(a, b))) and depth < MAX_REFINE_DEPTH:
        mid = 0.5 * (s0 + s1)
        try:
            m = phi(mid)
        except LocationFailed:
            m = None
        if m is not None and m.nontrivial is not None:
            return (multiplier_crossings(phi, s0, mid, a, m, depth + 1)
                    + multiplier_crossings(phi, mid, s1, m, b, depth + 1))
    if kinds is None:
        kinds = decompose(ca, cb)
    return [(kind, s0, s1) for kind in kinds]


def _product(values) -> float:
    return float(np.real(np.prod(values))) if len(values) else 1.0


def plus_test(state: State) -> float:
    """``prod (mu - 1)`` over the nontrivial multipliers: its sign is ``(-1)^n`` with n
    the real multipliers above +1 (a pair contributes ``|mu - 1|^2 > 0``)."""
    return _product(state.nontrivial - 1.0)


def minus_test(state: State) -> float:
    """``prod (mu + 1)``: sign ``(-1)^n``, n the real multipliers below -1."""
    return _product(state.nontrivial + 1.0)


def complex_test(state: State) -> float:
    """``prod (|mu|^2 - 1)`` over the complex pairs (one member each): its sign is
    ``(-1)^n``, n the pairs outside. (The bialternate product ``prod_{i<j} (mu_i mu_j -
    1)`` would also vanish wherever two real multipliers have the product 1, a neutral
    saddle: with several multipliers such zeros lie in the same bracket.)"""
    return _product([abs(m) ** 2 - 1.0 for m in state.nontrivial
                     if m.imag > 0 and not is_real(m)])


MULTIPLIER_TESTS = {KIND_PLUS: plus_test, KIND_MINUS: minus_test, KIND_COMPLEX: complex_test}


def critical_multiplier(state: State) -> complex:
    """The nontrivial multiplier nearest to the unit circle."""
    mu = state.nontrivial
    return complex(mu[int(np.argmin(np.abs(np.abs(mu) - 1.0)))])


def classify_multiplier(mu: complex) -> str:
    """``"complex"`` (a pair), ``"+1"`` or ``"-1"`` (real, by its sign)."""
    if not is_real(mu):
        return KIND_COMPLEX
    return KIND_PLUS if mu.real > 0 else KIND_MINUS


def multiplier_data(state: State, detected: str) -> dict:
    """Record of a located crossing: ``kind`` from the multiplier nearest to the circle
    there, that ``multiplier``, and the kind the counts detected if it differs."""
    mu = critical_multiplier(state)
    kind = classify_multiplier(mu)
    data = {"kind": kind, "multiplier": mu}
    if kind != detected:
        data["detected_kind"] = detected
    return data


# --- bounds --------------------------------------------------------------------------------

def bound_crossings(a: State, b: State) -> list[str]:
    """Names of the margins that are ``>= 0`` at ``a`` and ``< 0`` at ``b``."""
    return [name for name, m in b.margins.items() if m < 0 and a.margins.get(name, -1.0) >= 0]


def bound_test(name: str) -> Callable[[State], float]:
    return lambda state: state.margins[name]


def event_crossings(a: State, b: State) -> list[tuple[str, str]]:
    """The ``(special, kind)`` of the problem's test functions (``State.events``) whose
    sign changes from ``a`` to ``b`` (a value of exactly 0 at ``b`` counts, at ``a``
    not: it was ``b`` of the step before)."""
    return [key for key, value in b.events.items()
            if key in a.events and a.events[key] != 0.0
            and (np.sign(value) != np.sign(a.events[key]))]


def event_test(key: tuple[str, str]) -> Callable[[State], float]:
    return lambda state: state.events[key]
