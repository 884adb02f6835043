"""A region map of a plane of two config keys: :func:`regions` (``slipcop-ocp regions``).

The map is built in three stages (each reported to ``progress``):

1. the lines (:func:`~.lines.trace_lines`): the branch of the config's gait in P1 at a few
   values of P2 (:data:`N_LINES` across P2's range);
2. the curves (:func:`~.lines.follow_curves`): every special point of the lines of a
   followed kind, followed through P2's range, once;
3. the cells (:mod:`~.cells`): a coarse reference grid, each cell's centre classified from
   the curves and the nearest line, and solved directly to check the classification.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..branches.parameters import (
    CONTINUATION_PARAMETERS,
    STRIDE_CONTINUATION_PARAMETERS,
    config_value,
)
from ..codim2.boundary import branch_problem
from ..codim2.pair import ParameterPair
from ..config import Config, ConfigError
from ..sweep.plan import speed_scale
from ..walking_domain import SPEED_CLASSES_MPS
from .cells import (
    CurvePath,
    LinePath,
    agreement,
    classify,
    direct_solve,
    nearest_curve_stiffness,
)
from .lines import follow_curves, line_values, trace_lines
from .table import save_map

N_LINES = 4  # lines across P2's range: enough to meet every fold curve that crosses it
CELLS = (10, 8)  # the reference grid: cells along P1 and P2
LINE_MAX_POINTS = 100  # per direction of a line (the continue default)
STAGES = ("lines", "curves", "cells")


def default_range(config: Config, key: str) -> tuple[float, float]:
    """The paper's domain of a key: for ``apex.speed`` the speeds of its classes
    (0.70-2.19 m/s, in units of sqrt(g L0) of the config); for ``apex.height`` from
    sin(theta0) (theta0 at the config's apex speed) to 1. Other keys have none
    (ConfigError: ``--range`` needed)."""
    if key == "apex.speed":
        scale = speed_scale(config)
        return SPEED_CLASSES_MPS[0][1] / scale, SPEED_CLASSES_MPS[-1][2] / scale
    if key == "apex.height":
        return math.sin(config.touchdown_angle_rad), 1.0
    raise ConfigError(config.source, "--range", f"no default range for {key!r}",
                      "--range LO1 HI1 LO2 HI2")


def check_ranges(config: Config, first: str, second: str, ranges=None):
    """``((lo1, hi1), (lo2, hi2))``: the given ranges or the defaults, refused
    (ConfigError naming ``--parameters`` or ``--range``) for unknown or repeated keys,
    ``LO >= HI``, non-finite ends, or the config's P1 outside its range (the lines start
    at the config's gait)."""
    ParameterPair(config, first, second, allowed_keys(config))  # checks the keys
    for key in (first, second):
        if key == "cop.apex_speed" and config.model != "slip_cop":
            raise ConfigError(config.source, "--parameters", "cop.apex_speed needs model "
                              "slip_cop", "apex.speed | apex.height | touchdown_angle_deg")
    if ranges is None:
        ranges = (default_range(config, first), default_range(config, second))
    ranges = tuple((float(lo), float(hi)) for lo, hi in ranges)
    for key, (lo, hi) in zip((first, second), ranges):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(config.source, "--range", f"{key}: LO={lo:g} must be below "
                              f"HI={hi:g}", "finite LO < HI for each key")
    lam1, (lo1, hi1) = config_value(config, first), ranges[0]
    if not lo1 <= lam1 <= hi1:
        raise ConfigError(config.source, "--range", f"the config's {first}={lam1:.10g} lies "
                          f"outside [{lo1:g}, {hi1:g}] (the lines start at its gait)",
                          "a P1 range containing the config's value")
    return ranges


def allowed_keys(config: Config) -> tuple:
    """The keys a plane of this config may have: those of ``continue`` (of a stride's
    branches for unequal legs)."""
    return STRIDE_CONTINUATION_PARAMETERS if config.stride else CONTINUATION_PARAMETERS


@dataclass
class RegionMap:
    """Where the config's branch has gaits, and stable ones, in a plane of two keys.

    Attributes
    ----------
    config, first, second, ranges
    lines : list of :class:`~.lines.Line`
    curves : list of :class:`~.lines.Curve`
    cells : list of dict
        The rows of ``regions.csv`` (:data:`~.table.REGION_COLUMNS`).
    times : dict
        Wall time of each stage and of all, seconds.
    """

    config: Config
    first: str
    second: str
    ranges: tuple
    lines: list = field(default_factory=list)
    curves: list = field(default_factory=list)
    cells: list = field(default_factory=list)
    times: dict = field(default_factory=dict)

    def paths(self):
        """``(lines, curves)`` as the plain arrays the classification reads."""
        return ([LinePath.of(ln) for ln in self.lines if ln.ok],
                [CurvePath.of(c) for c in self.curves if c.ok])

    def classify(self, v: float, h: float, curves=None):
        """The classification of ``(v, h)`` (:func:`~.cells.classify`), from this map's
        curves or from ``curves`` (CurvePath list) instead."""
        lines, own = self.paths()
        return classify(v, h, lines, own if curves is None else curves)

    def save(self, directory) -> dict:
        """The map's files in ``directory`` (:func:`~.table.save_map`): ``{name: path}``."""
        return save_map(self, directory)


def cell_centres(ranges, cells=CELLS):
    """The centres ``(P1 values, P2 values)`` of a grid of ``cells`` over ``ranges``."""
    return tuple(np.array(line_values(lo, hi, n)) for (lo, hi), n in zip(ranges, cells))


def regions(config: Config, first: str, second: str, ranges=None, *, n_lines=N_LINES,
            cells=CELLS, max_points=LINE_MAX_POINTS, progress=None) -> RegionMap:
    """The region map of ``config``'s branch in the plane (``first``, ``second``).

    Parameters
    ----------
    config : Config
    first, second : str
        P1 (the lines' key) and P2 (the curves'): two keys of ``continue``.
    ranges : ((lo1, hi1), (lo2, hi2)), optional
        Default: :func:`default_range` of each key.
    n_lines : int
        Lines across P2's range.
    cells : (int, int)
        The reference grid (cells along P1, along P2).
    max_points : int
        Points per direction of a line.
    progress : callable, optional
        ``progress(stage, done, total)`` after each line, curve and cell.

    Returns
    -------
    RegionMap

    Raises
    ------
    ConfigError
        Bad keys or ranges (:func:`check_ranges`), ``n_lines`` or ``cells`` below 1, a
        SLIP_COP ``cop.selection`` that is not a square system in P1.
    """
    ranges = check_ranges(config, first, second, ranges)
    if n_lines < 1 or min(cells) < 1:
        raise ConfigError(config.source, "--lines / --cells", f"got {n_lines}, {cells}",
                          "integers >= 1")
    t0 = time.perf_counter()
    pair = ParameterPair(config, first, second, allowed_keys(config))
    # a curve needs a square system in P1 (cop.selection of SLIP_COP): refused before
    # the lines, not as the failure of every curve after them; its solver (a step's, or
    # a stride's for unequal legs) serves the lines, the curves and the cells
    solver = branch_problem(config, first).solver
    result = RegionMap(config, first, second, ranges)
    report = progress or (lambda stage, done, total: None)
    values = line_values(*ranges[1], n_lines)
    result.lines = trace_lines(pair, ranges[0], values, solver=solver,
                               max_points=max_points,
                               done=lambda j: report("lines", j + 1, n_lines))
    t_lines = time.perf_counter()
    result.curves = follow_curves(pair, result.lines, ranges[1], solver=solver,
                                  done=lambda c: report("curves", c + 1, None))
    t_curves = time.perf_counter()
    result.cells = cell_rows(result, pair, solver, cells, report)
    t_end = time.perf_counter()
    result.times = {"lines_s": t_lines - t0, "curves_s": t_curves - t_lines,
                    "cells_s": t_end - t_curves, "wall_s": t_end - t0}
    return result


def cell_rows(result: RegionMap, pair, solver, cells, report) -> list[dict]:
    """The rows of ``regions.csv``: every cell centre classified and solved directly."""
    lines, curves = result.paths()
    (lo1, hi1), (lo2, hi2) = result.ranges
    xs, ys = cell_centres(result.ranges, cells)
    rows, total = [], len(xs) * len(ys)
    for j, h in enumerate(ys):
        for i, v in enumerate(xs):
            c = classify(v, h, lines, curves)
            row = {"index": len(rows), "cell_first": i, "cell_second": j,
                   "first": result.first, "first_value": float(v),
                   "second": result.second, "second_value": float(h),
                   "family": family(result.config)}
            if c is None:
                row.update(exists="", stable="", agrees="", note="no line: not classified")
            else:
                guess = c.guess()
                if guess is None:
                    guess = nearest_curve_stiffness(v, h, curves, hi1 - lo1, hi2 - lo2)
                if guess is None:
                    guess = result.config.stiffness.guess or result.config.stiffness.lower
                gait = direct_solve(solver, pair.config_at(v, h), guess)
                agrees = agreement(c, gait)
                row.update(
                    line_second_value=c.line, crossings=c.crossed, gaits=len(c.gaits),
                    stable_gaits=c.stable_count, exists=c.exists,
                    stable="" if c.stable is None else c.stable,
                    stiffnesses=" ".join(f"{k:.6g}" for k, _ in c.gaits),
                    guess_stiffness=guess, solve_status=gait.status,
                    solve_stiffness=gait.stiffness if gait.converged else "",
                    solve_stable="" if not gait.converged else bool(gait.stable),
                    agrees="yes" if agrees else "no",
                    note=cell_note(c, gait))
            rows.append(row)
            report("cells", len(rows), total)
    return rows


def family(config: Config) -> str:
    """The family the map is of: the branch of the config's gait, by its cycle."""
    return f"{config.model} {'stride' if config.stride else config.gait.cycle} branch"


def cell_note(c, gait) -> str:
    notes = []
    if c.exists and c.stable is None:
        notes.append("stability of a gait from a curve unknown: existence compared only")
    if not gait.converged and gait.failure:
        notes.append(f"direct solve: {gait.failure}")
    return "; ".join(notes)
