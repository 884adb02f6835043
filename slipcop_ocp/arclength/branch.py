"""The result of a continuation: the points of a branch, in order of traversal, labelled."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np


@dataclass
class Point:
    """One point of a branch.

    Attributes
    ----------
    u : ndarray, shape (n,)
    lam : float
    tangent : ndarray, shape (n+1,)
        Unit tangent ``(t_u, t_lam)`` in the direction of traversal.
    ds : float
        Step length along the predictor direction from the previous regular point
        (for a located point: the ``sigma`` of its location within the step).
    iterations : int
        Newton iterations of the corrector that produced the point.
    status : str
        ``"converged"`` (continuation step), ``"start"``, ``"fallback"`` (the problem's
        fallback corrector, polished by Newton), ``"located"`` (a located special point),
        ``"target"`` (landed on a target lam), ``"failed"`` or ``"switch"`` (the branch
        point a switched branch starts from, :func:`~.switch.switch`).
    special : str or None
        ``"fold"``, ``"branch_point"``, ``"period_doubling"``, ``"neimark_sacker"``,
        ``"bound"``, ``"end"``,
        ``"failed"`` or None for a regular point.
    target : float or None
        The target lam this point was solved at exactly, if any.
    data : dict
        Monitor data: ``residual_norm``, ``max_multiplier_modulus``, ``stable``,
        ``multipliers``, ``margins``, ``solve_time_s`` (the correction that produced the
        point), ``time_s`` (all the engine spent on it: a step with its retries, tangent
        and monitors; a location or landing as a whole), and per special type e.g. ``kind``,
        ``multiplier``, ``margin``, ``t_lam``, ``sigma_min``, ``note``.
    """

    u: np.ndarray
    lam: float
    tangent: np.ndarray
    ds: float
    iterations: int
    status: str
    special: str | None = None
    target: float | None = None
    data: dict = field(default_factory=dict)


COLUMNS = ("index", "parameter", "parameter_value", "status", "special", "kind", "target",
           "iterations", "ds", "tangent_lam", "max_multiplier_modulus", "stable", "note")


@dataclass
class Branch:
    """Points of a branch in order of traversal.

    Attributes
    ----------
    points : list of Point
    stop_reasons : list of str
        Why each end of the branch stopped: ``"range"``, ``"bound"``, ``"max_points"``,
        ``"failed"``; one entry per continuation run (two for a joined branch,
        the first for its first end).
    notes : list of str
        Messages of the run (e.g. a special point that could not be located).
    """

    points: list[Point] = field(default_factory=list)
    stop_reasons: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.points)

    @property
    def stop_reason(self) -> str | None:
        """Why the (last) run stopped."""
        return self.stop_reasons[-1] if self.stop_reasons else None

    @property
    def lam(self) -> np.ndarray:
        return np.array([p.lam for p in self.points])

    def specials(self, kind: str) -> list[Point]:
        """The special points of one type, e.g. ``branch.specials("fold")``."""
        return [p for p in self.points if p.special == kind]

    @property
    def targets(self) -> list[Point]:
        return [p for p in self.points if p.target is not None]

    def to_rows(self, row_fn: Callable[[Point], dict] | None = None,
                parameter: str | None = None) -> list[dict]:
        """One dict per point for a CSV table: the :data:`COLUMNS`, then ``row_fn(point)``."""
        rows = []
        for i, p in enumerate(self.points):
            row = {"index": i, "parameter": parameter, "parameter_value": p.lam,
                   "status": p.status, "special": p.special or "", "kind": p.data.get("kind", ""),
                   "target": "" if p.target is None else p.target, "iterations": p.iterations,
                   "ds": p.ds, "tangent_lam": float(p.tangent[-1]),
                   "max_multiplier_modulus": p.data.get("max_multiplier_modulus", float("nan")),
                   "stable": p.data.get("stable", ""), "note": p.data.get("note", "")}
            if row_fn is not None:
                row.update(row_fn(p))
            rows.append(row)
        return rows

    @classmethod
    def join(cls, backward: Branch, forward: Branch) -> Branch:
        """One branch from two runs that share their start point, in order of traversal.

        ``backward`` is reversed (its tangents flipped) and ``forward`` follows it from its
        second point on.
        """
        back = [replace(p, tangent=-p.tangent) for p in reversed(backward.points)]
        return cls(points=back + forward.points[1:],
                   stop_reasons=backward.stop_reasons + forward.stop_reasons,
                   notes=backward.notes + forward.notes)
