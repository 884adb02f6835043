"""A corrected point with everything the special-point detectors read.

Evaluated once per point from the corrector's last linearisation (no new evaluation) and
one fresh factorisation of the bordered matrix there, which the corrector keeps for its next
chord steps: the tangent and the sign of the bordered determinant (folds, branch points)
and its admissibility margins (bounds). The
problem's multipliers (stability) are asked for only when first read: a gait's multipliers
cost more than its correction, and the points a fold, branch point, bound or target is
located through never need them (only the points of the branch and a crossing's location
do).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .corrector import Corrector
from .predictor import tangent_from
from .protocol import Linearization, Problem, trivial_multipliers


@dataclass
class State:
    """A point ``(u, lam)`` on the branch and its test-function data.

    Attributes
    ----------
    u, lam : the point.
    t : ndarray, shape (n+1,)
        Unit tangent, oriented like the reference it was computed with.
    det_sign : int
        Sign of ``det [[Ju, G_lam], [t_ref^T]]``.
    lin : Linearization
        ``G``, ``Ju`` and ``G_lam`` at the point (properties ``Ju``, ``G_lam``,
        ``residual_norm``).
    multipliers : ndarray or None
        All multipliers from ``problem.monitor`` (None without the hook), asked for on
        first read.
    nontrivial : ndarray or None
        ``multipliers`` without the problem's trivial ones.
    margins : dict
        ``problem.admissible`` as a dict (empty without the hook).
    events : dict
        ``problem.events`` as ``{(special, kind): value}`` (empty without the hook).
    solve_time_s : float
        Wall time of the correction that produced the point.
    """

    u: np.ndarray
    lam: float
    t: np.ndarray
    det_sign: int
    lin: Linearization = field(repr=False)
    margins: dict[str, float] = field(default_factory=dict)
    events: dict[tuple[str, str], float] = field(default_factory=dict)
    solve_time_s: float = 0.0
    monitor: Callable[[], np.ndarray] | None = field(default=None, repr=False)
    trivial: Sequence[complex] = ()
    _multipliers: np.ndarray | None = field(default=None, init=False, repr=False)
    _asked: bool = field(default=False, init=False, repr=False)
    _nontrivial: np.ndarray | None = field(default=None, init=False, repr=False)

    @property
    def multipliers(self) -> np.ndarray | None:
        if not self._asked:
            self._asked = True
            if self.monitor is not None:
                self._multipliers = np.asarray(self.monitor(), dtype=complex)
        return self._multipliers

    @property
    def nontrivial(self) -> np.ndarray | None:
        # read many times (every test of a crossing's location): removed once
        if self._nontrivial is None and self.multipliers is not None:
            self._nontrivial = remove_trivial(self.multipliers, self.trivial)
        return self._nontrivial

    @property
    def Ju(self) -> sp.csc_matrix:
        return self.lin.Ju

    @property
    def G_lam(self) -> np.ndarray:
        return self.lin.G_lam

    @property
    def residual_norm(self) -> float:
        return float(np.max(np.abs(self.lin.G))) if self.lin.G.size else 0.0

    @property
    def x(self) -> np.ndarray:
        return np.append(self.u, self.lam)

    @property
    def max_modulus(self) -> float:
        """Largest nontrivial multiplier modulus (nan without multipliers)."""
        if self.nontrivial is None or self.nontrivial.size == 0:
            return float("nan")
        return float(np.max(np.abs(self.nontrivial)))

    @property
    def stable(self) -> bool | None:
        """All nontrivial multipliers inside the unit circle (None without multipliers)."""
        m = self.max_modulus
        return None if np.isnan(m) else bool(m < 1.0)


def trivial_mask(mu: np.ndarray, trivial: Sequence[complex]) -> np.ndarray:
    """True for the trivial multipliers of ``mu``: for each value in ``trivial``, the
    multiplier nearest to it (each multiplier counted once)."""
    mu = np.asarray(mu, dtype=complex)
    trivial_ = np.zeros(mu.size, dtype=bool)
    for value in trivial:
        dist = np.where(trivial_, np.inf, np.abs(mu - value))
        trivial_[int(np.argmin(dist))] = True
    return trivial_


def remove_trivial(mu: np.ndarray, trivial: Sequence[complex]) -> np.ndarray:
    """``mu`` without, for each value in ``trivial``, the multiplier nearest to it."""
    mu = np.asarray(mu, dtype=complex)
    return mu[~trivial_mask(mu, trivial)]


def evaluate(problem: Problem, u: np.ndarray, lam: float, t_ref: np.ndarray,
             corrector=None, lin: Linearization | None = None,
             solve_time_s: float = 0.0) -> State:
    """The :class:`State` at a corrected point, tangent oriented like ``t_ref``.

    ``corrector`` (a :class:`~.corrector.Corrector` of ``problem``) factorises the
    bordered matrix and keeps it; ``lin``, its last linearisation at ``(u, lam)``, saves
    the evaluation; ``solve_time_s`` is recorded. Raises
    :class:`~slipcop_ocp.arclength.linalg.SingularMatrix` if the bordered system is
    singular there.
    """
    if corrector is None:
        corrector = Corrector(problem)
    if lin is None:
        lin = corrector.linearize(u, lam)
    t, sign = tangent_from(corrector.factor(lin, np.asarray(t_ref, dtype=float)), t_ref)
    monitor = getattr(problem, "monitor", None)
    state = State(u=u, lam=float(lam), t=t, det_sign=sign, lin=lin,
                  monitor=None if monitor is None else (lambda: monitor(u, lam, lin.Ju)),
                  trivial=trivial_multipliers(problem), solve_time_s=solve_time_s)
    admissible = getattr(problem, "admissible", None)
    if admissible is not None:
        state.margins = {name: float(m) for name, m in admissible(u, lam)}
    events = getattr(problem, "events", None)
    if events is not None:
        state.events = {(special, kind): float(value) for special, kind, value in events(u, lam)}
    return state
