"""The speed range of each model from its region boundary (issue 19, item 4).

The paper's sweep (Algorithm 1) asks at which walking speeds each model has gaits, over
apex heights from sin(theta0) to 1 (theta0 and the COP bounds of Table 2 move with the
apex speed). A grid of three height fractions per speed answers only at those heights;
here the answer comes from the **boundary of the existence region** in the (apex speed,
apex height) plane: the curve of folds of the model's speed branch
(:func:`slipcop_ocp.codim2.boundary.boundary`, P1 = ``apex.speed``, P2 = ``apex.height``),
followed over the whole height range ``[min over the speeds of sin(theta0), 1]``.

Which side of the curve has the gaits follows from where the curve starts: the speed
branch of the model's seed gait (the sweep's seed: ``sweep.seed_walking_speed_mps``,
``sweep.seed_height_fraction``) is traced up in speed to its first fold, so at the seed
the gaits lie at lower speeds. Along the curve that side keeps its place relative to the
direction of travel (a fold curve changes it only at a cusp, which the engine does not
cross unnoticed: its branch would turn). At every speed of a fine grid over the paper's
speed classes the region's column is then the set of apex heights in
``[sin(theta0(v)), 1]`` on the gaits' side of every crossing of the curve
(:func:`region_columns`); a column the curve does not cross lies wholly inside or outside,
as the curve's nearest end (its leftmost or rightmost point) says, or is unknown where the
curve stopped at a bound there.

The result per model (:class:`SpeedRange`): the curve's points (speed, height, k,
verified by re-simulation), the region's lowest and highest speed in m/s and where they
are reached, the region's share of each speed class's speed-height domain, the classes it
covers and the verdict against the paper's :data:`~slipcop_ocp.claims.PAPER_SPEED_RANGE`
(:func:`classes_verdict`: the same first and last class or not).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .claims import PAPER_SPEED_RANGE
from .codim2.boundary import BoundaryFailed, boundary
from .config import Config, ConfigError, entry_config, touchdown_angle_at
from .paper_figures import shade_speed_classes
from .regions.cells import vertical_crossings
from .sweep.plan import speed_scale
from .walking_domain import SPEED_CLASSES_MPS, speed_class

#: speed step of the region's columns, m/s (a column costs only the curve's crossings)
COLUMN_STEP_MPS = 0.002
#: curve points per direction: the SLIP curve over heights 0.94-1 has ~80 (measured)
MAX_POINTS = 400
CLASS_NAMES = tuple(c[0] for c in SPEED_CLASSES_MPS)
SPEED_MIN_MPS, SPEED_MAX_MPS = SPEED_CLASSES_MPS[0][1], SPEED_CLASSES_MPS[-1][2]


def model_label(config: Config) -> str:
    """The model's label as the sweep's rows and the claims name it."""
    return "SLIP" if config.model == "slip" else f"SLIP_COP, mu = {config.mu:g}"


def seed_config(config: Config, index: int) -> Config:
    """The seed gait's config of model entry ``index`` of ``sweep.models``: the sweep's
    seed speed and height fraction of (sin(theta0), 1), the entry's COP rule."""
    base = entry_config(config, index)
    sw = config.sweep
    speed = sw.seed_walking_speed_mps / speed_scale(config)
    low = math.sin(touchdown_angle_at(base, speed))
    return base.with_apex(speed=speed, height=low + sw.seed_height_fraction * (1.0 - low))


def height_range(config: Config, speeds) -> tuple[float, float]:
    """``(min over the speeds of sin(theta0(v)), 1)``: the heights of Algorithm 1."""
    return min(math.sin(touchdown_angle_at(config, v)) for v in speeds), 1.0


def gait_side(points, seed: int) -> float:
    """+1 if the gaits lie to the right of the curve's direction of travel, -1 if to the
    left: at the seed (a fold reached going up in speed) they lie at lower speeds."""
    a, b = points[max(seed - 1, 0)], points[min(seed + 1, len(points) - 1)]
    dy = b[1] - a[1]
    if dy == 0.0:
        raise ValueError("the curve is parallel to the speed axis at its seed")
    # right normal of the travel direction (dx, dy) is (dy, -dx); gaits at -v
    return -math.copysign(1.0, dy)


def crossings(points, side: float, v: float) -> list[tuple[float, bool]]:
    """``[(height, gaits above)]`` where the curve (polyline of ``(v, y)``) crosses the
    speed ``v``, lowest first (:func:`~slipcop_ocp.regions.cells.vertical_crossings`:
    the gaits' normal ``side * (dy, -dx)`` is its ``orientation * (-dy, dx)`` with
    ``orientation = -side``)."""
    speeds, heights = zip(*points)
    return [(y, gain_up > 0) for y, gain_up, _, _ in vertical_crossings(speeds, heights,
                                                                          -side, v)]


def column(points, side: float, v: float, low: float, high: float = 1.0):
    """The apex heights in ``[low, high]`` with gaits at speed ``v``: a list of
    ``(y0, y1)`` intervals, or None where the curve does not cross ``v`` and its end
    there is no fold (it stopped at a bound or a range end: unknown)."""
    cuts = crossings(points, side, v)
    if not cuts:
        speeds = [p[0] for p in points]
        end = int(np.argmin(speeds)) if v < min(speeds) else int(np.argmax(speeds))
        if end in (0, len(points) - 1):
            return None  # the curve ends there without turning back in speed
        inside = (v < speeds[end]) == (side * (points[end + 1][1] - points[end - 1][1]) < 0)
        return [(low, high)] if inside else []

    def inside(y):
        below = [above for h, above in cuts if h <= y]
        return below[-1] if below else not cuts[0][1]

    edges = [low] + [h for h, _ in cuts if low < h < high] + [high]
    out = []
    for y0, y1 in zip(edges[:-1], edges[1:]):
        if y1 > y0 and inside(0.5 * (y0 + y1)):
            if out and out[-1][1] == y0:
                out[-1] = (out[-1][0], y1)
            else:
                out.append((y0, y1))
    return out


def region_columns(points, seed: int, lowest, speeds) -> list:
    """:func:`column` at every speed: ``lowest(v)`` is the domain's lowest apex height."""
    side = gait_side(points, seed)
    return [column(points, side, v, lowest(v)) for v in speeds]


def classes_verdict(first: str | None, last: str | None, paper: tuple) -> bool:
    """The region's first and last speed class against the paper's (``PAPER_SPEED_RANGE``
    entry): agrees only if both are the same."""
    return (first, last) == tuple(paper)


@dataclass
class SpeedRange:
    """The existence region of one model and the speed range it covers.

    Attributes
    ----------
    label : str
        ``"SLIP"``, ``"SLIP_COP, mu = 0"``, ...
    curve : list of dict
        The fold curve's points in order: ``speed`` (apex), ``speed_mps``, ``height``,
        ``k``, ``verified``, ``status``, ``special``, ``margin``, ``in_domain``.
    stop_reasons : list of str
        Why the curve ended, both ways (``range``: a height range end, ``bound``: a
        margin of the gait, ...).
    lowest, highest : dict
        Where the region's speed range ends: ``speed_mps``, ``height`` (or None), and
        ``where`` (the fold curve, the ``y = 1`` edge, a bound, or the paper's speed range).
    at_height_one_mps : float or None
        The boundary's speed at apex height 1 (the curve's end there), m/s.
    classes : dict
        Per speed class: ``share`` (of its speed-height domain with gaits), ``widest``
        (the widest height interval of a column), ``unknown`` (columns the curve does not
        decide), ``inconsistent`` (columns whose crossings do not alternate in side: the
        curve alone does not bound the region there).
    covered : list of str
        The classes with gaits at some height.
    paper : tuple
        The paper's first and last class.
    agrees : bool
        :func:`classes_verdict` of the covered classes' ends against ``paper``.
    failure : str
        Why there is no curve (the seed gait failed, its branch has no fold, its COP
        rule is no square system: :func:`failed`); empty otherwise.
    """

    label: str
    curve: list
    stop_reasons: list
    lowest: dict
    highest: dict
    at_height_one_mps: float | None
    classes: dict
    covered: list
    paper: tuple
    agrees: bool
    seed: dict = field(default_factory=dict)
    heights: tuple = (0.0, 1.0)
    wall_time_s: float = 0.0
    failure: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


def summarize(curve, lowest, scale, paper, step_mps=COLUMN_STEP_MPS):
    """The region of a curve (rows as in :attr:`SpeedRange.curve`) over the paper's
    speeds: ``(lowest, highest, at_height_one_mps, classes, covered, agrees, columns)``
    with ``lowest(v)`` the domain's lowest height at apex speed ``v`` and ``scale``
    sqrt(g L0)."""
    points = [(r["speed"], r["height"]) for r in curve]
    seed = next(i for i, r in enumerate(curve) if r["status"] == "start")
    speeds_mps = np.arange(SPEED_MIN_MPS, SPEED_MAX_MPS + 1e-9, step_mps)
    cols = region_columns(points, seed, lowest, speeds_mps / scale)
    side = gait_side(points, seed)
    # one curve bounds the region only if its crossings of a speed alternate in side
    # (gaits above one, below the next); where they do not, another boundary or a cusp
    # is missing from it
    odd = [not all(a[1] != b[1] for a, b in zip(c[:-1], c[1:]))
           for c in (crossings(points, side, v) for v in speeds_mps / scale)]
    with_gaits = [i for i, c in enumerate(cols) if c]
    classes = {}
    for name in CLASS_NAMES:
        idx = [i for i, v in enumerate(speeds_mps) if speed_class(v) == name]
        known = [i for i in idx if cols[i] is not None]
        span = [1.0 - lowest(speeds_mps[i] / scale) for i in known]
        filled = [sum(b - a for a, b in cols[i]) for i in known]
        classes[name] = {
            "share": float(np.mean([f / s for f, s in zip(filled, span)])) if known else None,
            "widest": max((b - a for i in known for a, b in cols[i]), default=0.0),
            "unknown": len(idx) - len(known), "inconsistent": sum(odd[i] for i in idx)}
    covered = [n for n in CLASS_NAMES if classes[n]["widest"] > 0]
    ends = (covered[0], covered[-1]) if covered else (None, None)
    low = _end(with_gaits, cols, speeds_mps, curve, scale, lowest, first=True)
    high = _end(with_gaits, cols, speeds_mps, curve, scale, lowest, first=False)
    top = [r for r in curve if r["height"] == 1.0]
    return (low, high, top[0]["speed_mps"] if top else None, classes, covered,
            classes_verdict(*ends, paper), (speeds_mps, cols))


def _where(row) -> str:
    if row["special"] == "bound":
        return f"a bound ({row['margin']}) stopped the curve"
    if row["height"] == 1.0:
        return "the y = 1 edge"
    return "the fold curve"


def _end(with_gaits, cols, speeds_mps, curve, scale, lowest, first):
    """The region's lowest (``first``) or highest speed: the paper's speed range's end if
    its end column has gaits, else the curve point in the domain between the last column
    with gaits and the next one (or that column's speed)."""
    if not with_gaits:
        return {"speed_mps": None, "height": None, "where": "no gaits at the paper's speeds"}
    i = with_gaits[0] if first else with_gaits[-1]
    if i == (0 if first else len(cols) - 1):
        a, b = cols[i][0] if first else cols[i][-1]
        return {"speed_mps": float(speeds_mps[i]), "height": None,
                "heights": [a, b], "where": "the end of the paper's speed range"}
    j = i - 1 if first else i + 1
    lo, hi = sorted((speeds_mps[i], speeds_mps[j]))
    near = [r for r in curve if lo <= r["speed_mps"] <= hi and r["in_domain"]]
    if not near:
        a, b = cols[i][0] if first else cols[i][-1]
        return {"speed_mps": float(speeds_mps[i]), "height": 0.5 * (a + b),
                "where": "the domain edge y = sin(theta0)"}
    row = (min if first else max)(near, key=lambda r: r["speed_mps"])
    return {"speed_mps": row["speed_mps"], "height": row["height"], "where": _where(row)}


def speed_range(config: Config, index: int, *, max_points: int = MAX_POINTS,
                heights: tuple | None = None, solver=None) -> SpeedRange:
    """The existence region and speed range of model entry ``index`` of ``config``'s
    ``sweep.models`` (module docstring).

    Parameters
    ----------
    config : Config
        A paper-sweep config (``configs/paper_sweep.yaml``).
    index : int
    max_points : int
        Curve points per direction.
    heights : (lo, hi), optional
        The curve's height range; default :func:`height_range` over the paper's speeds.
    solver : GaitSolver, optional
        Reused when its structure fits.
    """
    seed = seed_config(config, index)
    scale = speed_scale(config)
    label = model_label(seed)
    lo_v, hi_v = SPEED_MIN_MPS / scale, SPEED_MAX_MPS / scale
    heights = heights or height_range(seed, np.linspace(lo_v, hi_v, 301))
    result = boundary(seed, "apex.speed", "apex.height", *heights, max_points=max_points,
                      solver=solver)

    def lowest(v):
        return math.sin(touchdown_angle_at(seed, v))

    curve = [{"speed": r["first_value"], "speed_mps": r["first_value"] * scale,
              "height": r["second_value"], "k": r["stiffness"],
              "verified": r["gait_status"] == "converged", "status": r["status"],
              "special": r["special"], "margin": r["margin"],
              "in_domain": lowest(r["first_value"]) <= r["second_value"] <= 1.0}
             for r in result.rows]
    paper = PAPER_SPEED_RANGE.get(label, (None, None))
    low, high, top, classes, covered, agrees, _ = summarize(
        curve, lowest, scale, paper)
    return SpeedRange(label, curve, list(result.branch.stop_reasons), low, high, top,
                      classes, covered, tuple(paper), agrees,
                      seed={"speed": seed.apex.speed, "height": seed.apex.height,
                            "fold_speed": result.seed["first_value"],
                            "k": result.seed["stiffness"]},
                      heights=tuple(heights), wall_time_s=result.wall_time_s)


def failed(label: str, why: str) -> SpeedRange:
    """A model without a curve, reported with the reason (never dropped)."""
    return SpeedRange(label, [], [], {"speed_mps": None, "height": None, "where": why},
                      {"speed_mps": None, "height": None, "where": why}, None, {}, [],
                      tuple(PAPER_SPEED_RANGE.get(label, (None, None))), False,
                      failure=why)


def study(config: Config, **options) -> list[SpeedRange]:
    """:func:`speed_range` of every model entry of the config's sweep; a model whose
    curve cannot be followed is a :func:`failed` entry."""
    out = []
    for i in range(len(config.sweep.models)):
        try:
            out.append(speed_range(config, i, **options))
        except BoundaryFailed as exc:
            out.append(failed(model_label(entry_config(config, i)), str(exc)))
        except ConfigError as exc:
            out.append(failed(model_label(entry_config(config, i)),
                              f"{exc.key}: {exc.problem}"))
    return out


def write_results(ranges: list, config: Config, path, figure=None, meta=None) -> dict:
    """Write ``speed_range.json`` (``{**meta, "models": {label: region}}``; the file
    ``slipcop-ocp report`` reads from a sweep folder) and, with ``figure``, the
    :func:`region_figure` of the models with a curve; returns the data written."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    drawn = [r for r in ranges if r.curve]
    if figure is not None and drawn:
        fig = region_figure(drawn, config)
        fig.savefig(figure, dpi=110)
        plt.close(fig)
    data = {**(meta or {}), "models": {r.label: r.as_dict() for r in ranges}}
    path.write_text(json.dumps(data, indent=1) + "\n")
    return data


def region_figure(ranges: list, config: Config):
    """Fig. 6-style: the existence region of each model in the (walking speed, apex
    height) plane, the fold curve drawn (verified points as dots), the domain's lower edge
    sin(theta0), the paper's speed classes shaded. ``ranges``: :class:`SpeedRange` or
    their :meth:`~SpeedRange.as_dict`."""
    scale = speed_scale(config)
    fig, axes = plt.subplots(1, len(ranges), figsize=(4.2 * len(ranges), 3.8), sharey=True,
                             squeeze=False)
    for ax, r in zip(axes[0], ranges):
        r = r if isinstance(r, dict) else r.as_dict()
        base = seed_config(config, [model_label(entry_config(config, i)) for i in
                                    range(len(config.sweep.models))].index(r["label"]))

        def lowest(v, base=base):
            return math.sin(touchdown_angle_at(base, v))

        *_, (speeds, cols) = summarize(r["curve"], lowest, scale, r["paper"])
        shade_speed_classes(ax)
        for v, c in zip(speeds, cols):
            for a, b in c or ():
                ax.plot([v, v], [a, b], color="tab:green", lw=1.2, alpha=0.5,
                        solid_capstyle="butt")
        ax.plot([], [], color="tab:green", lw=6, alpha=0.5, label="gaits (the region)")
        ax.plot(speeds, [lowest(v / scale) for v in speeds], "k--", lw=0.8,
                label="sin(theta0): lowest apex height")
        pts = np.array([(p["speed_mps"], p["height"]) for p in r["curve"]])
        ok = np.array([p["verified"] for p in r["curve"]])
        ax.plot(pts[:, 0], pts[:, 1], "-", color="tab:red", lw=1, label="curve of folds")
        ax.plot(pts[ok, 0], pts[ok, 1], ".", color="tab:red", ms=3)
        if (~ok).any():
            ax.plot(pts[~ok, 0], pts[~ok, 1], "x", color="k", ms=4, label="not verified")
        ax.set_xlim(SPEED_MIN_MPS - 0.05, SPEED_MAX_MPS + 0.05)
        ax.set_ylim(r["heights"][0] - 0.002, 1.002)
        ax.set_title(r["label"], fontsize=9)
        ax.set_xlabel("walking speed (m/s)")
    axes[0][0].set_ylabel("apex height (L0)")
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


__all__ = ["COLUMN_STEP_MPS", "SpeedRange", "classes_verdict", "column", "crossings",
           "gait_side", "height_range", "model_label", "region_columns", "region_figure",
           "seed_config", "speed_range", "study", "summarize", "failed", "write_results"]
