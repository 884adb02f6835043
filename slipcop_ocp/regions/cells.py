"""The region table: which gaits exist, and whether one is stable, at a point of the plane.

A point ``(v, h)`` of the plane (P1 = v, P2 = h) is classified from the curves and the
lines (:func:`classify`):

- the nearest line (the branch at P2 = h_j) gives its gaits at P1 = v: every piece of
  the branch between two consecutive points whose P1 interval holds v, its stiffness
  interpolated along the piece and its stability that of the piece's end nearest in P1
  (the stability monitor of ``continue``);
- between h_j and h the number of gaits changes only where the vertical segment from
  ``(v, h_j)`` to ``(v, h)`` crosses a curve of folds: by 2 at each crossing (a fold is
  where two gaits of the branch meet), gained when the segment enters the curve's gait
  side, lost when it leaves it. The gait side of a curve is that of its seed on its line
  (the branch's gaits lie below a fold that is a maximum of P1, above one that is a
  minimum) carried along the curve as its normal (it turns with the curve; only a cusp
  would flip it, and cusps are not followed). A lost pair is the pair of gaits nearest
  in stiffness to the fold's; a gained pair has the fold's stiffness and an unknown
  stability (no curve of stability changes enters the count).

A cell's centre is then solved directly (:func:`direct_solve`: ``GaitSolver.solve`` of
the config at the centre, the stiffness guess that of the classified gait: the stable
one if there is one, else the softest; outside the region the stiffness of the nearest
curve point), judged (re-simulated; stable by its Floquet multipliers), and
:func:`agreement` says whether the solve agrees with the classification.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


def vertical_crossings(first, second, orientation: float, v: float) -> list[tuple]:
    """``[(P2 value, gain_up, segment m, fraction s)]``, lowest first: where the line
    ``P1 = v`` crosses the polyline ``(first, second)`` whose gait side has the normal
    ``orientation * (-dy, dx)`` at a segment of direction ``(dx, dy)`` (segments whose P1
    interval holds ``v``, its upper end excluded); ``gain_up`` is +1 where moving up in
    P2 enters the gait side, -1 where it leaves it."""
    out = []
    for m in range(len(first) - 1):
        dx = first[m + 1] - first[m]
        if dx == 0 or not min(first[m], first[m + 1]) <= v < max(first[m], first[m + 1]):
            continue
        s = (v - first[m]) / dx
        # the normal's P2 component is orientation * dx
        out.append((second[m] + s * (second[m + 1] - second[m]),
                    1 if orientation * dx > 0 else -1, m, s))
    return sorted(out)


@dataclass(frozen=True)
class CurvePath:
    """A followed curve as plain arrays (``first``, ``second``, ``stiffness`` along it)
    and the orientation of its gait side: the gait side's normal at a segment with
    direction ``(dx, dy)`` is ``orientation * (-dy, dx)``."""

    kind: str
    first: np.ndarray
    second: np.ndarray
    stiffness: np.ndarray
    orientation: float

    @classmethod
    def seeded(cls, kind, first, second, stiffness, seed: int, gait_side: float):
        """The curve through ``(first, second)`` (arrays along it), oriented by the gait
        side ``s`` of its point ``seed`` on a line (its normal there ``(s, 0)``, the
        curve's direction there from its neighbours)."""
        first, second = np.asarray(first, float), np.asarray(second, float)
        a, b = max(seed - 1, 0), min(seed + 1, len(second) - 1)
        orientation = float(np.sign(gait_side * -(second[b] - second[a])) or 1.0)
        return cls(kind, first, second, np.asarray(stiffness, float), orientation)

    @classmethod
    def of(cls, curve) -> CurvePath:
        """Of a followed :class:`~.lines.Curve` (seeded at its ``start`` row)."""
        rows = curve.result.rows
        seed = next(i for i, r in enumerate(rows) if r["status"] == "start")
        return cls.seeded(curve.kind, *([r[c] for r in rows] for c in (
            "first_value", "second_value", "stiffness")), seed, curve.gait_side)

    def shifted(self, d_first: float) -> CurvePath:
        """The same curve moved by ``d_first`` in P1 (a wrong curve: tests)."""
        return replace(self, first=self.first + d_first)

    def crossings(self, v: float, h0: float, h1: float):
        """``[(gain, stiffness)]`` where the segment from ``(v, h0)`` to ``(v, h1)`` crosses
        the curve (``h0`` excluded, ``h1`` included): ``gain`` +1 entering its gait side,
        -1 leaving it."""
        lo, hi = min(h0, h1), max(h0, h1)
        up = 1 if h1 > h0 else -1
        k, out = self.stiffness, []
        for yc, gain_up, m, s in sorted(vertical_crossings(self.first, self.second,
                                                           self.orientation, v),
                                        key=lambda c: (c[2], c[3])):  # along the curve
            if lo <= yc <= hi and yc != h0:
                out.append((up * gain_up, float(k[m] + s * (k[m + 1] - k[m]))))
        return out


@dataclass(frozen=True)
class LinePath:
    """A line's branch as plain arrays: P1 value, stiffness and stability of each point
    (``usable`` False for a failed point)."""

    second_value: float
    first: np.ndarray
    stiffness: np.ndarray
    stable: tuple
    usable: np.ndarray

    @classmethod
    def of(cls, line) -> LinePath:
        rows = line.result.rows
        return cls(line.second_value,
                   np.array([r["parameter_value"] for r in rows], float),
                   np.array([r["stiffness"] for r in rows], float),
                   tuple(r["stable"] if isinstance(r["stable"], bool) else None
                         for r in rows),
                   np.array([r["status"] != "failed" and r["gait_status"] == "converged"
                             for r in rows], bool))

    def gaits(self, v: float) -> list[tuple[float, bool | None]]:
        """``[(stiffness, stable)]`` of the branch's gaits at P1 = ``v``."""
        x, out = self.first, []
        for m in range(len(x) - 1):
            a, b = x[m], x[m + 1]
            if not (self.usable[m] and self.usable[m + 1]) or a == b:
                continue
            if min(a, b) <= v < max(a, b) or v == max(a, b) == x.max():
                s = (v - a) / (b - a)
                k = self.stiffness[m] + s * (self.stiffness[m + 1] - self.stiffness[m])
                out.append((float(k), self.stable[m] if s < 0.5 else self.stable[m + 1]))
        return out


@dataclass
class Classified:
    """The classification of a point: its gaits ``[(stiffness, stable or None)]``, the
    line it was read from, and what the curves changed."""

    gaits: list
    line: float
    crossed: int = 0  # curve crossings between the line and the point

    @property
    def exists(self) -> bool:
        return bool(self.gaits)

    @property
    def stable(self) -> bool | None:
        """Whether one of the gaits is stable (None: none known stable, one unknown)."""
        flags = [s for _, s in self.gaits]
        if any(s is True for s in flags):
            return True
        return None if any(s is None for s in flags) else False

    @property
    def stable_count(self) -> int:
        return sum(s is True for _, s in self.gaits)

    def guess(self) -> float | None:
        """The stiffness of the gait a direct solve looks for: the stable one, else the
        softest (None without gaits)."""
        if not self.gaits:
            return None
        stable = [k for k, s in self.gaits if s is True]
        return min(stable) if stable else min(k for k, _ in self.gaits)


def classify(v: float, h: float, lines: list[LinePath], curves: list[CurvePath]):
    """The gaits at ``(v, h)`` from the nearest line and the curves between it and
    ``h`` (module docstring); None without a line."""
    if not lines:
        return None
    line = min(lines, key=lambda ln: abs(ln.second_value - h))
    gaits = list(line.gaits(v))
    crossed = 0
    for curve in curves:
        if curve.kind != "fold":  # only a fold changes the number of gaits
            continue
        for gain, k in curve.crossings(v, line.second_value, h):
            crossed += 1
            if gain > 0:
                gaits += [(k, None), (k, None)]
            else:  # the pair that met at this fold: the two nearest to its stiffness
                for _ in range(min(2, len(gaits))):
                    gaits.pop(int(np.argmin([abs(g - k) for g, _ in gaits])))
    return Classified(sorted(gaits), line.second_value, crossed)


def nearest_curve_stiffness(v, h, curves: list[CurvePath], span1, span2):
    """The stiffness of the curve point nearest to ``(v, h)`` (distances in units of the
    ranges' spans), or None without curves."""
    best = None
    for c in curves:
        d = np.hypot((c.first - v) / span1, (c.second - h) / span2)
        m = int(np.argmin(d))
        if best is None or d[m] < best[0]:
            best = (d[m], float(c.stiffness[m]))
    return None if best is None else best[1]


def direct_solve(solver, config, guess: float):
    """``solver.solve`` of ``config`` with the stiffness guess ``guess`` (clipped into
    the config's bounds): a cold solve, judged."""
    st = config.stiffness
    k = float(np.clip(guess, st.lower, st.upper))
    return solver.solve(replace(config, stiffness=replace(st, guess=k)))


def agreement(classified: Classified, gait) -> bool:
    """Whether a direct solve agrees with the classification: a verified gait where
    gaits exist and none where none do; where the classified gait's stability is known,
    the same stability by the solved gait's multipliers."""
    if gait.converged != classified.exists:
        return False
    if not gait.converged:
        return True
    stable = classified.stable
    return stable is None or bool(gait.stable) == stable
