"""The special points of a region map: one-parameter lines, and the curves through them.

A *line* is the branch of the config's gait in the first key ``P1`` over its range, at a
fixed value of the second key ``P2`` (:func:`trace_lines`: :func:`~slipcop_ocp.branches.
trace` as ``slipcop-ocp continue`` runs it, both ways, with the stability monitor). Every
special point of a line whose kind the curve code follows (:data:`~slipcop_ocp.codim2.
boundary.KINDS`) is followed as a curve in ``P2`` (:func:`follow_curves`:
:func:`~slipcop_ocp.codim2.boundary.boundary` started at that located point), unless it
lies on a curve already followed (:func:`on_curve`); the other special points (bounds,
+1 branch points, Neimark-Sacker points, ...) stay the located points of the lines.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..branches import trace
from ..codim2.boundary import KINDS, BoundaryFailed, boundary
from ..codim2.pair import ParameterPair

#: a special point of a line lies on a followed curve if the curve, landed on the line's
#: value of P2 (a target of the curve), has a point within this of it in P1: the line
#: locates its special points to ``branches.parameters.LAM_TOL`` (1e-9) in P1 and the
#: curve's points are Newton solutions (residual 1e-10), so the same fold agrees to ~1e-9;
#: two different folds at one P2 this close would be a cusp, which is not followed
ON_CURVE_P1 = 1e-6
#: ... and in stiffness, relative: near a fold k moves like the square root of the
#: distance in P1, so a location to 1e-9 in P1 leaves ~3e-5 * dk/ds in k
ON_CURVE_K = 1e-2
CURVE_MAX_POINTS = 60  # per direction of a curve: the map needs its shape, not every turn


@dataclass
class Line:
    """A one-parameter branch at a fixed ``second_value`` (``result``: a BranchResult;
    ``status``: ``ok`` or why there is none)."""

    index: int
    second_value: float
    result: object = None
    status: str = "ok"
    time_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def specials(self):
        """``[(row, point)]`` of the line's special points (not its range ends)."""
        if not self.ok:
            return []
        return [(r, p) for r, p in zip(self.result.rows, self.result.branch.points)
                if r["special"] and r["special"] != "end"]


@dataclass
class Curve:
    """A curve of special points followed from a line's point (``result``: the
    BoundaryResult, None if it failed; ``status``: ``ok`` or why not)."""

    index: int
    kind: str
    line: int
    row: int  # the line's row it started from
    seed_first: float
    seed_stiffness: float
    gait_side: float  # -1: the line's gaits lie below the fold in P1, +1 above
    result: object = None
    status: str = "ok"
    time_s: float = 0.0
    merged: list = field(default_factory=list)  # (line, row) of points found on it

    @property
    def ok(self) -> bool:
        return self.result is not None


def line_values(lo: float, hi: float, n: int) -> list[float]:
    """``n`` values of P2 inside ``(lo, hi)``, at the centres of ``n`` equal parts (the
    ends of a default height range, sin(theta0) and 1, are not gaits)."""
    return [lo + (i + 0.5) * (hi - lo) / n for i in range(n)]


def trace_lines(pair: ParameterPair, range1, values, *, solver=None, max_points=100,
                done=None) -> list[Line]:
    """The branch in ``pair.first`` over ``range1`` at each value of ``pair.second``
    (both ways from the config's gait there; ``done(j)`` after line ``j``)."""
    lines = []
    for j, value in enumerate(values):
        t0 = time.perf_counter()
        line = Line(j, float(value))
        try:
            line.result = trace(pair.with_second(value), pair.first, *range1,
                                direction="both", max_points=max_points, solver=solver)
        except (ValueError, RuntimeError) as exc:  # e.g. a height the gait cannot have
            line.status = f"failed: {exc}"
        if line.result is not None and not line.result.ok:
            line.status = "failed: " + "; ".join(line.result.notes)
        line.time_s = time.perf_counter() - t0
        lines.append(line)
        if done is not None:
            done(j)
    return lines


def gait_side(rows, i: int) -> float:
    """Where the line's gaits lie from its fold at row ``i``: -1 below it in P1 (the
    branch turns back at a maximum of P1), +1 above it (a minimum)."""
    lam = rows[i]["parameter_value"]
    near = [rows[k]["parameter_value"] for k in (i - 1, i + 1) if 0 <= k < len(rows)]
    return -1.0 if np.mean(near) < lam else 1.0


def on_curve(curve: Curve, second_value: float, first_value: float, stiffness: float):
    """Whether the point ``(first_value, second_value)`` with ``stiffness`` lies on
    ``curve`` (:data:`ON_CURVE_P1`, :data:`ON_CURVE_K`)."""
    if not curve.ok:
        return False
    for r in curve.result.rows:
        if (r["second_value"] == second_value
                and abs(r["first_value"] - first_value) < ON_CURVE_P1
                and abs(r["stiffness"] - stiffness) < ON_CURVE_K * abs(stiffness)):
            return True
    return False


def follow_curves(pair: ParameterPair, lines: list[Line], range2, *, solver=None,
                  max_points=CURVE_MAX_POINTS, done=None) -> list[Curve]:
    """A curve through every special point of the lines of a followed kind (:data:`KINDS`)
    that no curve followed before passes through; ``done(curve index)`` after each."""
    lo, hi = range2
    targets = [line.second_value for line in lines]
    curves: list[Curve] = []
    for line in lines:
        for row, point in line.specials():
            kind = row["special"]
            if kind not in KINDS:
                continue
            held = next((c for c in curves if c.kind == kind and on_curve(
                c, line.second_value, row["parameter_value"], row["stiffness"])), None)
            if held is not None:
                held.merged.append((line.index, row["index"]))
                continue
            curve = Curve(len(curves), kind, line.index, row["index"],
                          row["parameter_value"], row["stiffness"],
                          gait_side(line.result.rows, row["index"]))
            t0 = time.perf_counter()
            try:
                curve.result = boundary(
                    pair.with_second(line.second_value), pair.first, pair.second, lo, hi,
                    kind=kind, located=point, targets=targets, solver=solver,
                    max_points=max_points)
            except (BoundaryFailed, ValueError, RuntimeError) as exc:
                curve.status = f"failed: {exc}"
            curve.time_s = time.perf_counter() - t0
            curves.append(curve)
            if done is not None:
                done(curve.index)
    return curves

