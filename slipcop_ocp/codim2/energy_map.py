"""A Geyer et al. (2006) style map: gaits in (touchdown angle, stiffness) at a fixed energy.

Geyer, Seyfarth and Blickhan (2006) drew where SLIP walks in the plane of the angle of
attack theta0 and the leg stiffness k at a fixed system energy, by grids of simulations.
Here the stiffness is an unknown of the gait and (theta0, apex height) are its conditions;
with ``apex.energy`` set the apex speed follows the height, ``sqrt(2 (E - y))``. The map
is the image of the gaits over (theta0, apex height) under their stiffness, and
:func:`energy_map` builds it from three pieces:

- the **curve of folds** in (theta0, apex height): the boundary of the region where the
  gaits exist in that plane (:func:`~slipcop_ocp.codim2.boundary.boundary`, the branch in
  the apex height folding, followed through theta0), each point with its stiffness;
- **lines of fixed theta0**: the one-parameter branch in the apex height through the fold
  at each of a few angles (``continue``'s problem and engine, with its stability monitor:
  every point judged, its special points located), which covers the stiffness range of
  the family at that angle. Its ends are the ends of the map's column at that angle: an
  admissibility bound (the margins of ``continue``) or the apex height limit 1; its
  **stiffness extrema** (:mod:`.stiffness_extrema`) are where the family, seen in k,
  folds (where the map's edge is not a bound); its **stable stretch** (every non-trivial
  Floquet multiplier inside the unit circle) and the special points that bound it (a +1
  branch point, a period doubling, a Neimark-Sacker point) give the map of stable gaits
  that Geyer et al. drew;
- **direct solves** at a few (theta0, apex height) points from several stiffness guesses:
  every gait they find should lie on the line of its angle (its k on the branch at its
  height), and none below the fold.

The fold curve's image is not an edge of the (theta0, k) map (the family passes through a
fold in the height smoothly in k); the map's edges are the lines' ends and extrema. The
curve of stiffness extrema is located on the lines only, not followed as a curve.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .. import arclength
from ..config import Config, ConfigError, apex_energy
from .boundary import BoundaryResult, Unmonitored, boundary, branch_problem
from .stiffness_extrema import StiffnessExtremum, stiffness_extrema

HEIGHT_TOP = 0.9999  # the lines end below the apex height limit 1 (a relaxed leg)
HEIGHT_FLOOR = 1e-3  # ... and this far above the touchdown height sin(theta0)
SEED_OFFSET = 2e-3  # a line's cold solve: this far above the fold, at the fold's k
LINE_DS_MAX = 0.05
LINE_MAX_POINTS = 300
MATCH = 1e-4  # a direct solve lies on a line when its k is within this of the branch's
#: the special points of a line that the map records (its ends are recorded as ends)
SPECIALS = ("fold", "branch_point", "period_doubling", "neimark_sacker")


@dataclass
class MapLine:
    """The branch in the apex height at one touchdown angle (a column of the map).

    Attributes
    ----------
    theta0_deg : float
    heights, stiffness : ndarray
        The branch's points in order.
    stable : ndarray of bool
        Per point: every non-trivial Floquet multiplier inside the unit circle.
    extrema : list of StiffnessExtremum
    specials : list of dict
        The branch's special points but its ends (``special``, ``kind``, ``height``,
        ``stiffness``): folds, branch points, period doublings, Neimark-Sacker points.
    ends : list of dict
        The two ends: ``height``, ``stiffness``, ``why`` (``bound: <margin>``, ``range``,
        ...), ``verified`` (the judge on the end gait).
    seed_status : str
        The cold solve the line started from (``converged`` or its failure).
    """

    theta0_deg: float
    heights: np.ndarray
    stiffness: np.ndarray
    stable: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    extrema: list = field(default_factory=list)
    specials: list = field(default_factory=list)
    ends: list = field(default_factory=list)
    seed_status: str = ""

    def stable_range(self) -> tuple[float, float] | None:
        """``(lowest, highest)`` stiffness of the line's stable points, or None."""
        k = self.stiffness[self.stable]
        return (float(k.min()), float(k.max())) if k.size else None

    def stiffness_at(self, height: float) -> list[float]:
        """The stiffness of the line's gaits at ``height``, a target of the line (the
        engine lands on it each time the branch crosses it)."""
        return [float(k) for y, k in zip(self.heights, self.stiffness) if y == height]


@dataclass
class EnergyMap:
    """The pieces of the map (module docstring): the apex energy, the base config, the
    curve of folds, the lines (:class:`MapLine`), the direct solves (one dict each:
    ``theta0_deg``, ``height``, ``guess``, ``status``, ``stiffness``, ``line_stiffness``,
    ``where``) and the wall time of each piece (``times_s``: ``fold``, ``lines``,
    ``probes``)."""

    energy: float
    config: Config
    fold: BoundaryResult
    lines: list = field(default_factory=list)
    probes: list = field(default_factory=list)
    times_s: dict = field(default_factory=dict)


def folds_at(fold: BoundaryResult, theta0_deg: float) -> list[tuple[float, float]]:
    """``(height, k)`` of every fold of the curve at ``theta0_deg`` (each arm of the curve
    that crosses the angle, interpolated between its points), highest first."""
    th, y, k = (fold.column(n) for n in ("second_value", "first_value", "stiffness"))
    out = []
    for i in range(len(th) - 1):
        lo, hi = sorted((th[i], th[i + 1]))
        if lo <= theta0_deg <= hi and hi > lo:
            t = (theta0_deg - th[i]) / (th[i + 1] - th[i])
            at = (y[i] + t * (y[i + 1] - y[i]), k[i] + t * (k[i + 1] - k[i]))
            if not any(abs(at[0] - o[0]) < 1e-9 for o in out):  # a point of two stretches
                out.append(at)
    return sorted(out, reverse=True)


def map_line(config: Config, theta0_deg: float, height: float, k_guess: float,
             solver=None, targets=(), monitored: bool = True) -> MapLine:
    """The line of ``config`` at ``theta0_deg``: a cold solve at ``height`` from
    ``k_guess``, then its branch in the apex height both ways (landing on the heights
    ``targets`` exactly), its ends, extrema, and, ``monitored`` (every point judged),
    its stability and special points; without, ``stable`` is all False and
    ``specials`` has the folds only (3-10x faster)."""
    cfg = config.with_apex(height=height) if config.apex.height != height else config
    cfg = _at_angle(cfg, theta0_deg, k_guess)
    problem = branch_problem(cfg, "apex.height", solver)
    start = problem.solver.solve(cfg)
    if not start.converged:
        return MapLine(theta0_deg, np.array([]), np.array([]), seed_status=start.failure)
    floor = math.sin(math.radians(theta0_deg)) + HEIGHT_FLOOR
    top = min(HEIGHT_TOP, apex_energy(cfg) - 1e-6)
    branch = arclength.continuation_both(
        problem if monitored else Unmonitored(problem), problem.adopt(start), height,
        lam_range=(floor, top),
        ds=0.01, ds_max=LINE_DS_MAX, max_points=LINE_MAX_POINTS, lam_tol=1e-10,
        targets=list(targets))
    pts = branch.points
    line = MapLine(theta0_deg, np.array([p.lam for p in pts]),
                   np.array([problem.stiffness(p.u) for p in pts]),
                   stable=np.array([bool(p.data.get("stable")) for p in pts], bool),
                   extrema=stiffness_extrema(problem, branch), seed_status="converged")
    line.specials = [{"special": p.special, "kind": p.data.get("kind"), "height": float(p.lam),
                      "stiffness": problem.stiffness(p.u)} for p in pts
                     if p.special in SPECIALS]
    for p, reason in zip((pts[0], pts[-1]), branch.stop_reasons):
        why = f"bound: {p.data.get('margin')}" if p.special == "bound" else reason
        line.ends.append({"height": float(p.lam), "stiffness": problem.stiffness(p.u),
                          "why": why, "verified": problem.gait(p.u, p.lam).converged})
    return line


def _at_angle(config: Config, theta0_deg: float, k_guess: float) -> Config:
    """``config`` at another touchdown angle and stiffness guess."""
    return replace(config, touchdown_angle_deg=float(theta0_deg),
                   stiffness=replace(config.stiffness, guess=float(k_guess)))


def probe(config: Config, line: MapLine, height: float, guesses, solver,
          folds=()) -> list[dict]:
    """Cold solves at ``(line.theta0_deg, height)`` (a target of the line) from each
    stiffness guess: status, stiffness, and where the gait lies: ``on_line`` (its k within
    :data:`MATCH` of the line's at that height), ``below_lower_fold`` (under the lowest of
    ``folds``, the fold heights at the angle when there are two: the family of the
    curve's lower arm, which the line does not reach), else ``off_line``."""
    out = []
    on_line = line.stiffness_at(height)
    lower = len(folds) > 1 and height < min(folds)
    for guess in guesses:
        cfg = _at_angle(config.with_apex(height=height), line.theta0_deg, guess)
        gait = solver.solve(cfg)
        k = float(gait.stiffness) if gait.converged else math.nan
        out.append({"theta0_deg": line.theta0_deg, "height": height, "guess": guess,
                    "status": gait.status if gait.converged else gait.failure,
                    "stiffness": k, "line_stiffness": on_line,
                    "where": _where(gait.converged, k, on_line, lower)})
    return out


def _where(converged: bool, k: float, on_line: list, lower: bool) -> str:
    if not converged:
        return ""
    if any(abs(k - c) < MATCH * max(1.0, k) for c in on_line):
        return "on_line"
    return "below_lower_fold" if lower else "off_line"


def energy_map(config: Config, angles: tuple[float, float], line_angles, *,
               seed_angle: float, seed_height: float, seed_k: float,
               probe_heights=(), probe_guesses=(10.0, 20.0, 40.0, 60.0),
               fold_search=(0.9, HEIGHT_TOP), max_points: int = 400) -> EnergyMap:
    """The map of ``config`` (``apex.energy`` set) over touchdown angles ``angles``.

    Parameters
    ----------
    config : Config
        A SLIP symmetric-step config with ``apex.energy``.
    angles : (lo, hi)
        The range of theta0 (degrees) the curve of folds is followed over.
    line_angles : sequence of float
        The angles of the lines (columns) of the map.
    seed_angle, seed_height, seed_k : float
        The gait the curve of folds starts from: its branch in the apex height is traced
        down to its fold (``--direction down``).
    probe_heights : sequence of float
        Heights of the direct solves, at every line's angle, from ``probe_guesses``.
    fold_search : (lo, hi)
        Apex heights searched for the first fold.

    Raises
    ------
    ConfigError
        ``apex.energy`` not set, or a model other than SLIP.
    BoundaryFailed
        The seed gait's branch in the apex height has no fold in ``fold_search``.
    """
    if config.apex.energy is None:
        raise ConfigError(config.source, "apex.energy", "not set: the map is drawn at a "
                          "fixed energy", "a number > apex.height (instead of apex.speed)")
    if config.model != "slip":
        raise ConfigError(config.source, "model", f"{config.model!r}: the map is of SLIP "
                          "gaits", "slip")
    t0 = time.perf_counter()
    seed = _at_angle(config.with_apex(height=seed_height), seed_angle, seed_k)
    fold = boundary(seed, "apex.height", "touchdown_angle_deg", *angles, direction="down",
                    search=fold_search, max_points=max_points)
    result = EnergyMap(apex_energy(config), config, fold,
                       times_s={"fold": time.perf_counter() - t0})
    solver = fold.problem.base.solver
    t1 = time.perf_counter()
    for theta in line_angles:
        at = folds_at(fold, theta)
        height, k = (at[0][0] + SEED_OFFSET, at[0][1]) if at else (seed_height, seed_k)
        result.lines.append(map_line(config, theta, height, k, solver, probe_heights))
    t2 = time.perf_counter()
    result.times_s["lines"] = t2 - t1
    for line in result.lines:
        folds = [y for y, _ in folds_at(fold, line.theta0_deg)]
        for y in probe_heights:
            if y > math.sin(math.radians(line.theta0_deg)):
                result.probes += probe(config, line, y, probe_guesses, solver, folds)
    result.times_s["probes"] = time.perf_counter() - t2
    return result


__all__ = ["EnergyMap", "MapLine", "StiffnessExtremum", "energy_map", "map_line", "probe"]
