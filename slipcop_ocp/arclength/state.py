"""A corrected point with everything the special-point detectors read.

Evaluated once per point from the Jacobian the corrector uses: the tangent and the sign of
the bordered determinant (folds, branch points) and its admissibility margins (bounds). The
problem's multipliers (stability) are asked for only when first read: a gait's multipliers
cost more than its correction, and the points a fold, branch point, bound or target is
located through never need them (only the points of the branch and a stability location
do).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .predictor import tangent
from .problem import Problem, jacobian_csc, trivial_multipliers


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
    Ju, G_lam : the Jacobian at the point.
    multipliers : ndarray or None
        All multipliers from ``problem.monitor`` (None without the hook), asked for on
        first read.
    nontrivial : ndarray or None
        ``multipliers`` without the problem's trivial ones.
    margins : dict
        ``problem.admissible`` as a dict (empty without the hook).
    """

    u: np.ndarray
    lam: float
    t: np.ndarray
    det_sign: int
    Ju: sp.csc_matrix
    G_lam: np.ndarray
    margins: dict[str, float] = field(default_factory=dict)
    monitor: Callable[[], np.ndarray] | None = field(default=None, repr=False)
    trivial: Sequence[complex] = ()
    _multipliers: np.ndarray | None = field(default=None, init=False, repr=False)
    _asked: bool = field(default=False, init=False, repr=False)

    @property
    def multipliers(self) -> np.ndarray | None:
        if not self._asked:
            self._asked = True
            if self.monitor is not None:
                self._multipliers = np.asarray(self.monitor(), dtype=complex)
        return self._multipliers

    @property
    def nontrivial(self) -> np.ndarray | None:
        mu = self.multipliers
        return None if mu is None else remove_trivial(mu, self.trivial)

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


def remove_trivial(mu: np.ndarray, trivial: Sequence[complex]) -> np.ndarray:
    """``mu`` without, for each value in ``trivial``, the multiplier nearest to it."""
    mu = np.asarray(mu, dtype=complex)
    keep = np.ones(mu.size, dtype=bool)
    for value in trivial:
        dist = np.where(keep, np.abs(mu - value), np.inf)
        keep[int(np.argmin(dist))] = False
    return mu[keep]


def evaluate(problem: Problem, u: np.ndarray, lam: float, t_ref: np.ndarray) -> State:
    """The :class:`State` at a corrected point, tangent oriented like ``t_ref``.

    Raises :class:`~slipcop_ocp.arclength.linalg.SingularMatrix` if the bordered
    system is singular there.
    """
    Ju, G_lam = jacobian_csc(problem, u, lam)
    t, sign = tangent(Ju, G_lam, t_ref)
    monitor = getattr(problem, "monitor", None)
    state = State(u=u, lam=float(lam), t=t, det_sign=sign, Ju=Ju, G_lam=G_lam,
                  monitor=None if monitor is None else (lambda: monitor(u, lam, Ju)),
                  trivial=trivial_multipliers(problem))
    admissible = getattr(problem, "admissible", None)
    if admissible is not None:
        state.margins = {name: float(m) for name, m in admissible(u, lam)}
    return state
