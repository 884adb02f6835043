"""The plan of a sweep: config -> model entries, each a task of lines (branches).

A **line** is a grid of one continuation parameter, everything else fixed:

- a **speed line** (one per model entry x apex-height fraction of ``sweep.heights``):
  apex speeds ``walking_speed_min_mps .. walking_speed_max_mps`` / sqrt(g L0), the apex
  height at the line's fraction f of (sin(theta0), 1) at every speed (theta0 and the COP
  bounds from Table 2 or the config);
- a **height line** (one per model entry x ``sweep.height_lines`` entry): apex heights
  at the fractions ``height_line_heights`` of (sin(theta0), 1) at a fixed apex speed and
  touchdown angle (Fig. 5).

An **entry** (:class:`EntryPlan`, one per ``sweep.models`` entry) is the unit of work of
an executor: its lines share one solver (one NLP build) and one cold seed, from which
each line's start gait is reached warm (``docs/sweep.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import TABLE2, Config, entry_config, from_dict, to_dict, touchdown_angle_at
from ..walking_domain import touchdown_angle_rad

DIRECTIONS = ("speed", "height")


def model_label(model: str, mu) -> str:
    return "slip" if model == "slip" else f"slip_cop_mu{mu}"


def fractions(spec) -> list:
    """Fractions of (sin(theta0), 1): a list as given, or a count n -> i / (n + 1)."""
    if isinstance(spec, int):
        return [i / (spec + 1) for i in range(1, spec + 1)]
    return [float(f) for f in spec]


def nearest(values, target) -> int:
    return int(np.argmin(np.abs(np.asarray(values) - target)))


def walking_speeds_mps(config: Config) -> list:
    sw = config.sweep
    return [float(v) for v in np.linspace(sw.walking_speed_min_mps, sw.walking_speed_max_mps,
                                          sw.walking_speed_points)]


def speed_scale(config: Config) -> float:
    """sqrt(g L0): apex speed -> m/s."""
    return math.sqrt(config.physical.gravity_mps2 * config.physical.leg_length_m)


@dataclass(frozen=True)
class LineSpec:
    """One line (plain data, so it can be sent to a worker or a Dask task).

    Attributes
    ----------
    line_id : str
    direction : ``"speed"`` (``values`` apex speeds, ``fixed`` the apex-height fraction)
        or ``"height"`` (``values`` apex-height fractions, ``fixed`` the apex speed)
    model_label, branch : the entry's model (``slip``, ``slip_cop_mu0``, ...) and label
    base : dict
        The line's config as plain data (``to_dict``); a height line's has its apex speed
        and touchdown angle.
    values : tuple of float
        The grid, increasing.
    fixed : float
    seed_index : int
        The grid point the line starts from.
    method : ``"collocation"`` or ``"shooting"``
    step_halvings : int
        ``sweep.step_halvings``: read by the grid walk of the lines of an objective COP
        rule (:class:`~.walk.GridWalk`), not by the branch lines.
    """

    line_id: str
    direction: str
    model_label: str
    branch: str
    base: dict
    values: tuple
    fixed: float
    seed_index: int
    method: str = "collocation"
    step_halvings: int = 2

    def parameter_name(self) -> str:
        return "apex speed" if self.direction == "speed" else "apex-height fraction"

    def config_at(self, index: int) -> Config:
        """The validated config of grid point ``index``."""
        return self.config_at_value(self.values[index])

    def config_at_value(self, value: float, base: Config | None = None) -> Config:
        """The validated config at the line's parameter ``value`` (a grid value, or one
        between grid values: a step of the grid walk); ``base``: the line's base config,
        if already built. Raises ValueError where the apex height leaves
        (sin(theta0), 1)."""
        base = from_dict(self.base, source=f"line {self.line_id}") if base is None else base
        speed = value if self.direction == "speed" else self.fixed
        fraction = self.fixed if self.direction == "speed" else value
        low = math.sin(touchdown_angle_at(base, speed))
        return base.with_apex(speed=speed, height=low + fraction * (1.0 - low))

    def height_fraction(self, index: int) -> float:
        return self.fixed if self.direction == "speed" else self.values[index]

    def apex_speed(self, index: int) -> float:
        return self.values[index] if self.direction == "speed" else self.fixed


#: Lines per task: an entry's lines are split into tasks of at most this many lines, each
#: repeating the entry's one cold start (deterministic: the same seed gait), so that a
#: few entries balance over the workers.
LINES_PER_TASK = 2


@dataclass(frozen=True)
class EntryPlan:
    """A task: lines of one ``sweep.models`` entry, the entry's seed point, and whether
    it traces the SLIP_COP families at its grid points (the first entry of each SLIP_COP
    model does, with ``sweep.families``).

    ``seed`` is the config (plain data) of the entry's seed point, solved cold; ``seed_line``
    the position in ``lines`` of the line whose seed point it is (-1: not in this task).
    """

    index: int
    model_label: str
    branch: str
    lines: tuple
    seed: dict
    seed_line: int
    families: bool
    method: str = "collocation"
    part: int = 0

    @property
    def entry_id(self) -> str:
        return f"{self.model_label}-{self.branch}-{self.part}"


def row_id(line: LineSpec, index: int, side: str = "") -> str:
    """``<line>-p<index>``: the first row of a grid point; ``-<side>`` for further rows
    of the same point on other sides of a fold or other branches."""
    return f"{line.line_id}-p{index:02d}" + (f"-{side}" if side else "")


def family_id(line: LineSpec, index: int) -> str:
    return f"{line.model_label}-{line.direction}-{_line_key(line)}-p{index:02d}"


def _line_key(line: LineSpec) -> str:
    # the line id without model and branch: lines of one model on the same grid share
    # their families
    parts = line.line_id.split("-")
    return "-".join(parts[3:])


def plan_entries(config: Config) -> list:
    """All entries of the config's sweep (:class:`EntryPlan`)."""
    sw = config.sweep
    scale = speed_scale(config)
    speeds = tuple(v / scale for v in walking_speeds_mps(config))
    speed_seed = nearest(speeds, sw.seed_walking_speed_mps / scale)
    heights = tuple(fractions(sw.height_line_heights))
    height_seed = nearest(heights, sw.seed_height_fraction)
    speed_fractions = fractions(sw.heights)
    with_families = bool(getattr(sw, "families", False))
    entries, family_models = [], set()
    for i, entry in enumerate(sw.models):
        base = entry_config(config, i)
        label = model_label(base.model, base.mu)
        branch = entry.get("branch", "default")
        seed_mps = entry.get("seed_walking_speed_mps")
        seed = speed_seed if seed_mps is None else nearest(speeds, seed_mps / scale)
        lines = []
        for f in speed_fractions:
            lines.append(LineSpec(f"speed-{label}-{branch}-h{f:.3f}", "speed", label, branch,
                                  to_dict(base), speeds, f, seed, sw.method,
                                  sw.step_halvings))
        for hl in sw.height_lines if entry.get("height_lines", True) else ():
            angle = hl.get("touchdown_angle_deg", TABLE2)
            raw = to_dict(base)
            raw["touchdown_angle_deg"] = angle if angle == TABLE2 else float(angle)
            raw["apex"]["speed"] = float(hl["apex_speed"])
            cfg = _height_line_config(raw, config.source)
            tag = "table2" if angle == TABLE2 else f"{float(angle):g}"
            lines.append(LineSpec(f"height-{label}-{branch}-v{float(hl['apex_speed']):g}-"
                                  f"td{tag}", "height", label, branch, to_dict(cfg), heights,
                                  float(hl["apex_speed"]), height_seed, sw.method,
                                  sw.step_halvings))
        seed_line = nearest(speed_fractions, sw.seed_height_fraction) if speed_fractions \
            else 0
        families = (with_families and base.model == "slip_cop" and label not in family_models
                    and sw.method == "collocation")
        if families:
            family_models.add(label)
        # the seed line first, then the others in plan order
        order = [seed_line] + [j for j in range(len(lines)) if j != seed_line]
        seed = to_dict(lines[seed_line].config_at(lines[seed_line].seed_index))
        for part, k in enumerate(range(0, len(order), LINES_PER_TASK)):
            chunk = order[k:k + LINES_PER_TASK]
            entries.append(EntryPlan(i, label, branch, tuple(lines[j] for j in chunk), seed,
                                     0 if seed_line in chunk else -1, families, sw.method,
                                     part))
    return entries


def plan_lines(config: Config) -> list:
    """All lines of the config's sweep, in entry order."""
    return [line for entry in plan_entries(config) for line in entry.lines]


def _height_line_config(raw: dict, source) -> Config:
    """Validate a height line's base config, its apex height put in the middle of the
    line's interval (sin(theta0), 1) (the line sets the height at each point)."""
    angle = raw["touchdown_angle_deg"]
    theta0 = (math.radians(angle) if angle != TABLE2 else
              touchdown_angle_rad(raw["apex"]["speed"],
                                  raw["walking_domain"]["touchdown_angle_coeffs"]))
    raw = {**raw, "apex": {"speed": raw["apex"]["speed"],
                           "height": 0.5 * (math.sin(theta0) + 1)}}
    return from_dict(raw, source=source)
