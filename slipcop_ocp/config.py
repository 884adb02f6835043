"""YAML configuration -> validated, frozen dataclasses.

Every key is declared once, below, with its type, default, allowed values and
meaning; ``docs/config.md`` is generated from these declarations
(:func:`config_reference`). Unknown keys, wrong types and values out of their domain
are refused with a :class:`ConfigError` that names the file, the dotted key and
what is allowed, before anything is solved or written.

All model quantities are non-dimensional (lengths / L0, time / sqrt(L0/g),
speeds / sqrt(g L0), forces / m g) unless a key name carries a unit
(``_deg``, ``_m``, ``_mps``, ``_s``).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import re
import tempfile
from dataclasses import dataclass, field, fields
from pathlib import Path

import yaml

from . import walking_domain

TABLE2 = "table2"
# Upper limits that keep every run finite (no config makes a solve or a sweep run
# without end): iterations of a solver, collocation intervals per phase, grid points.
MAX_ITERATIONS = 100_000
MAX_INTERVALS = 1000
# Collocation points of a step, degree x (sum of the three phases' intervals): grids up to
# this size were measured to converge (benchmarks/grid_limit.py, docs/config.md "Grid
# size"); 1000 intervals per phase at degree 9 (27000 points) took 145 s and 1.7 GB and
# did not converge (issue 22).
MAX_COLLOCATION_POINTS = 2700
MAX_GRID_POINTS = 1000
COP_SELECTIONS = ("fixed_apex_speed", "apex_speed_fraction", "target_mean_speed",
                  "target_cop_distance", "min_stiffness")
# the selections that fix the apex COP speed (the others leave it free for an objective)
FIXING_SELECTIONS = COP_SELECTIONS[:2]


class ConfigError(ValueError):
    """A config that cannot be used; the message names the source, the key and the rule."""

    def __init__(self, source, key, problem, allowed=None):
        self.source, self.key, self.problem, self.allowed = str(source), key, problem, allowed
        msg = f"{source}: key '{key}': {problem}"
        if allowed:
            msg += f" (allowed: {allowed})"
        super().__init__(msg)


def _key(default, doc, allowed, check=None, types=(float,)):
    """Declare a config key (a dataclass field with its rule in the metadata)."""
    meta = {"doc": doc, "allowed": allowed, "check": check, "types": types}
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: copy.deepcopy(default), metadata=meta)
    return field(default=default, metadata=meta)


def _positive(v):
    return v > 0


def _number_or_table2(v):
    return v == TABLE2 or isinstance(v, float)


@dataclass(frozen=True)
class ApexConfig:
    speed: float = _key(0.335, "Forward COM speed at apex, in units of sqrt(g L0) (follows "
                        "the height when apex.energy is given instead).",
                        "a number > 0", _positive)
    height: float = _key(0.986, "COM height at apex, in units of L0.",
                         "a number in (sin(theta0), 1)")
    energy: float | None = _key(
        None, "Fixed apex energy E = xd^2/2 + y of the COM at the apex (units m g L0; the "
        "stance spring's energy k (1 - y)^2/2 not included): the apex speed follows from "
        "the height, sqrt(2 (E - y)). Give it instead of apex.speed (exactly one); null: "
        "the speed is apex.speed.", "null or a number > apex.height", types=(float, type(None)))


@dataclass(frozen=True)
class WalkingDomainConfig:
    touchdown_angle_coeffs: list = _key(
        list(walking_domain.TOUCHDOWN_ANGLE_COEFFS),
        "Cubic theta0(xd) in radians, highest power first (Table 2).",
        "a list of numbers", types=(list,))
    cop_speed_lower_coeffs: list = _key(
        list(walking_domain.COP_SPEED_LOWER_COEFFS),
        "Polynomial fd_LB(xd), highest power first (Table 2).", "a list of numbers",
        types=(list,))
    cop_speed_upper_coeffs: list = _key(
        list(walking_domain.COP_SPEED_UPPER_COEFFS),
        "Polynomial fd_UB(xd), highest power first (Table 2).", "a list of numbers",
        types=(list,))


@dataclass(frozen=True)
class CopConfig:
    selection: str = _key(
        "apex_speed_fraction",
        "How one member of the SLIP_COP gait family is chosen: fix the apex COP speed "
        "to `apex_speed`; fix it to `apex_speed_fraction` of the way from the lower to the "
        "upper bound; or leave it free and minimise (mean COP speed over a stance - "
        "`target_mean_speed`)^2, (COP travel over a stance D_COP - "
        "`target_cop_distance_m`)^2, or the stiffness. Ignored for SLIP.",
        " | ".join(COP_SELECTIONS), lambda v: v in COP_SELECTIONS, types=(str,))
    apex_speed: float | None = _key(
        None, "Right COP speed at the starting apex (selection fixed_apex_speed).",
        "null or a number within the COP bounds", types=(float, type(None)))
    apex_speed_fraction: float = _key(
        0.1, "Position of the apex COP speed in [lower_bound, upper_bound] (selection "
        "apex_speed_fraction). The default 0.1 lies near the Table 1 values (0.05-0.09 of "
        "the interval): the COP is slowest at mid-stance.", "a number in [0, 1]",
        lambda v: 0 <= v <= 1)
    target_mean_speed: float | None = _key(
        None, "Target mean COP speed over one stance (selection target_mean_speed).",
        "null or a number > 0", types=(float, type(None)))
    target_cop_distance_m: float | None = _key(
        None, "Target COP travel over one stance D_COP, metres (selection "
        "target_cop_distance; e.g. the paper's 0.152 h, or a family member's value from "
        "families.csv).", "null or a number > 0", types=(float, type(None)))
    lower_bound: float | str = _key(
        TABLE2, "Lower bound fd_LB on the apex and touchdown COP speeds.",
        "'table2' or a number >= 0", _number_or_table2, types=(float, str))
    upper_bound: float | str = _key(
        TABLE2, "Upper bound fd_UB on the apex and touchdown COP speeds.",
        "'table2' or a number > 0", _number_or_table2, types=(float, str))
    touchdown_speed_guess: float | None = _key(
        None, "Initial guess of the left COP speed at touchdown; null: from a short "
        "simulation (the right COP speed at lift-off, which symmetry makes equal).",
        "null or a number", types=(float, type(None)))
    apex_speed_guess: float | None = _key(
        None, "Initial guess of the apex COP speed when it is free (objective selections); "
        "null: the middle of the bounds' lower quarter.", "null or a number",
        types=(float, type(None)))


@dataclass(frozen=True)
class StiffnessConfig:
    """The relative leg stiffness k L0 / (m g): its bounds and the gait sought."""

    lower: float = _key(5.0, "Lower bound on the relative stiffness k L0 / (m g).",
                        "a number > 0", _positive)
    upper: float = _key(80.0, "Upper bound on the relative stiffness.", "a number > lower",
                        _positive)
    guess: float | None = _key(
        None, "Stiffness of the gait to look for. Several periodic gaits coexist; the solve "
        "returns the one this guess leads to (the shipped Table 1 configs use the paper's "
        "value). null: scan the bounds by simulation and take the lowest-stiffness branch.",
        "null or a number within [lower, upper]", types=(float, type(None)))


@dataclass(frozen=True)
class TranscriptionConfig:
    scheme: str = _key("radau", "Collocation points.", "radau | legendre",
                       lambda v: v in ("radau", "legendre"), types=(str,))
    degree: int = _key(7, "Polynomial degree per interval.", "an integer in [1, 9]",
                       lambda v: 1 <= v <= 9, types=(int,))
    intervals: list = _key([2, 4, 2], "Intervals in single stance 1, double stance, single "
                           "stance 2 (or one integer for all).",
                           "an integer in [1, 1000] or a list of three, within the grid cap "
                           "(Grid size, above)", types=(list, int))


@dataclass(frozen=True)
class SolverConfig:
    tol: float = _key(1e-10, "IPOPT convergence tolerance.", "a number > 0", _positive)
    max_iter: int = _key(300, "IPOPT iteration limit.", "an integer in [1, 100000]",
                         lambda v: 1 <= v <= MAX_ITERATIONS, types=(int,))
    print_level: int = _key(0, "IPOPT output level (0 silent - 12).", "an integer in [0, 12]",
                            lambda v: 0 <= v <= 12, types=(int,))
    ipopt: dict = _key({}, "Further IPOPT options, passed as they are (they override the "
                       "package's mumps_permuting_scaling: 0, mumps_scaling: 0).",
                       "a mapping of IPOPT option names to values", types=(dict,))


@dataclass(frozen=True)
class VerificationConfig:
    periodicity_tolerance: float = _key(
        1e-6, "Largest |component| of the five-component apex error after an independent "
        "re-simulation of the step for the gait to pass.", "a number > 0", _positive)
    duration_tolerance: float = _key(
        1e-5, "Largest difference between collocated and simulated phase durations.",
        "a number > 0", _positive)
    rtol: float = _key(1e-10, "Relative tolerance of the re-simulation (DOP853).",
                       "a number > 0", _positive)
    atol: float = _key(1e-12, "Absolute tolerance of the re-simulation.", "a number > 0",
                       _positive)


@dataclass(frozen=True)
class ShootingConfig:
    tol: float = _key(
        1e-11, "Newton stops when the imposed apex error is below this and the last Newton "
        "step is below `step_tol` (relative); shooting method only.", "a number > 0",
        _positive)
    step_tol: float = _key(1e-10, "Relative size of the last Newton step at convergence.",
                           "a number > 0", _positive)
    max_iter: int = _key(50, "Newton (or SLSQP) iteration limit.", "an integer in [1, 100000]",
                         lambda v: 1 <= v <= MAX_ITERATIONS, types=(int,))
    rtol: float = _key(1e-10, "Relative tolerance of the shooting integration (DOP853, "
                       "with its variational equations).", "a number > 0", _positive)
    atol: float = _key(1e-12, "Absolute tolerance of the shooting integration.",
                       "a number > 0", _positive)


GAIT_CYCLES = ("symmetric_step", "step")


@dataclass(frozen=True)
class GaitConfig:
    cycle: str = _key(
        "symmetric_step", "The cycle solved (docs/formulation.md, 'The cycle'): "
        "symmetric_step, the half step closed by the symmetric-point conditions (the apex "
        "above the stance COP); step, the full step with the apex offset x - f free "
        "(periodic with the legs relabelled), which also finds the asymmetric period-1 "
        "gaits (SLIP, or SLIP_COP with mu = 0 and a fixed apex COP speed). Unequal legs "
        "(legs.left.*) always solve a stride.", " | ".join(GAIT_CYCLES),
        lambda v: v in GAIT_CYCLES, types=(str,))
    apex_offset_guess: float = _key(
        0.0, "Starting apex offset x - f, units L0, of a full step (gait.cycle: step): held "
        "while the stiffness that returns it is found, then freed.", "a number in "
        "[-0.5, 0.5]", lambda v: -0.5 <= v <= 0.5)


@dataclass(frozen=True)
class PhysicalConfig:
    """The physical units the non-dimensional results are scaled back to."""

    leg_length_m: float = _key(
        1.0, "Rest leg length L0 used to dimensionalise.", "a number > 0", _positive)
    gravity_mps2: float = _key(9.81, "Gravitational acceleration g.", "a number > 0",
                               _positive)
    body_height_m: float = _key(1.7, "Body height h (for D_COP = 0.152 h).", "a number > 0",
                                _positive)


@dataclass(frozen=True)
class OutputConfig:
    dir: str | None = _key(None, "Output folder; null: runs/<config file name>. The "
                           "command line's --out wins.", "null or a path",
                           types=(str, type(None)))



def _finite(v):
    return isinstance(v, float) and math.isfinite(v)


def _scale(v):
    return _finite(v) and 0 < v <= 2


def _angle_or_table2(v):
    return v == TABLE2 or (_finite(v) and 0 < v < 90)


@dataclass(frozen=True)
class LegConfig:
    """Parameters of one leg that may differ from the right (reference) leg."""

    stiffness_scale: float = _key(
        1.0, "This leg's stiffness relative to the right leg's: k_l = scale * k_r. Not 1: the "
        "legs differ and the gait is periodic over a stride (slipcop-ocp help formulation, 'The "
        "stride'). Above 2 the legs are not legs of one walker; 0 has no stance.",
        "a number in (0, 2]", _scale)
    mu: int | None = _key(
        None, "COP mode of this leg (SLIP_COP only); null: as `mu`.",
        "null, 0 or 1 (slip_cop); null (slip)", lambda v: v in (0, 1), types=(int, type(None)))
    touchdown_angle_deg: float | str | None = _key(
        None, "This leg's touchdown angle theta0, degrees, or the Table 2 relation; null: as "
        "`touchdown_angle_deg`.", "null, 'table2' or a number in (0, 90)", _angle_or_table2,
        types=(float, str, type(None)))
    cop_lower_bound: float | None = _key(
        None, "Lower bound on this leg's touchdown COP speed; null: as `cop.lower_bound`.",
        "null or a finite number >= 0", lambda v: _finite(v) and v >= 0,
        types=(float, type(None)))
    cop_upper_bound: float | None = _key(
        None, "Upper bound on this leg's touchdown COP speed; null: as `cop.upper_bound`.",
        "null or a finite number > 0", lambda v: _finite(v) and v > 0,
        types=(float, type(None)))


@dataclass(frozen=True)
class LegsConfig:
    """Per-leg parameters: the right leg is the reference (the top-level keys)."""

    left: LegConfig = field(default_factory=LegConfig)


SWEEP_METHODS = ("collocation", "shooting")
SWEEP_MODEL_KEYS = ("model", "mu", "branch", "stiffness_guess", "touchdown_speed_guess", "set",
                    "seed_walking_speed_mps", "height_lines")
SWEEP_HEIGHT_LINE_KEYS = ("apex_speed", "touchdown_angle_deg")


def _count_or_fractions(v):
    if isinstance(v, int):
        return 1 <= v <= MAX_GRID_POINTS
    return all(isinstance(f, (int, float)) and not isinstance(f, bool) and 0 < f < 1
               for f in v) and 1 <= len(v) <= MAX_GRID_POINTS and list(v) == sorted(set(v))


@dataclass(frozen=True)
class SweepConfig:
    """The study of ``slipcop-ocp sweep`` (see ``docs/sweep.md``); ignored by ``solve``."""

    models: list = _key(
        [{"model": "slip", "branch": "low_stiffness"},
         {"model": "slip_cop", "mu": 0, "branch": "low_stiffness"},
         {"model": "slip_cop", "mu": 1, "branch": "paper", "stiffness_guess": 11.48}],
        "Models to sweep, one continuation branch each: mappings with `model`, `mu`, "
        "`branch` (its label in the table), `stiffness_guess` and `touchdown_speed_guess` "
        "(the seed's default-guess parameters, which select the branch; null: as "
        "`stiffness.guess` / `cop.touchdown_speed_guess`), `set` (further config keys "
        "for this entry, dotted, e.g. {cop.apex_speed_fraction: 0.2}), "
        "`seed_walking_speed_mps` (this entry's seed speed; default the sweep's) and "
        "`height_lines` (false: no height lines for this entry; default true).",
        "a list of mappings with keys " + ", ".join(SWEEP_MODEL_KEYS), types=(list,))
    walking_speed_min_mps: float = _key(
        0.7, "Slowest walking speed of the speed lines (apex speed = v / sqrt(g L0)).",
        "a number > 0", _positive)
    walking_speed_max_mps: float = _key(
        2.19, "Fastest walking speed of the speed lines.", "a number >= walking_speed_min_mps",
        _positive)
    walking_speed_points: int = _key(
        16, "Number of evenly spaced walking speeds (the table's grid).",
        "an integer in [1, 1000]", lambda v: 1 <= v <= MAX_GRID_POINTS, types=(int,))
    seed_walking_speed_mps: float = _key(
        1.05, "Walking speed where each speed line is seeded from the default guess (the "
        "grid point nearest to it); the default is Table 1's apex speed 0.335 at L0 = 1 m.",
        "a number in [walking_speed_min_mps, walking_speed_max_mps]", _positive)
    heights: list | int = _key(
        3, "Apex heights of the speed lines, as fractions of the interval (sin(theta0), 1) "
        "at each speed (one speed line per fraction), or a count n (fractions i/(n+1)).",
        "an integer in [1, 1000] or an increasing list of numbers in (0, 1)", _count_or_fractions,
        types=(list, int))
    height_lines: list = _key(
        [{"apex_speed": 0.335, "touchdown_angle_deg": 76.33}],
        "Continuation lines along the apex height at a fixed apex speed (non-dimensional) "
        "and touchdown angle (degrees or 'table2'), for every model (the paper's Fig. 5 "
        "study); [] for none.",
        "a list of mappings with keys apex_speed, touchdown_angle_deg", types=(list,))
    height_line_heights: list | int = _key(
        15, "Apex heights of the height lines: fractions of (sin(theta0), 1) or a count n "
        "(fractions i/(n+1)).",
        "an integer in [1, 1000] or an increasing list of numbers in (0, 1)",
        _count_or_fractions, types=(list, int))
    seed_height_fraction: float = _key(
        0.5, "Height fraction where each height line is seeded (the nearest grid point).",
        "a number in (0, 1)", lambda v: 0 < v < 1)
    step_halvings: int = _key(
        2, "Lines of an objective `cop.selection` (walked grid point by grid point, "
        "docs/sweep.md): halvings of a failed step before the point is recorded as the end "
        "(or fold) of the branch and the line re-seeds beyond it. The branch lines (every "
        "other rule) are traced by arclength continuation and do not read it.",
        "an integer in [0, 10]", lambda v: 0 <= v <= 10, types=(int,))
    location_tolerance: float = _key(
        1e-8, "Tolerance in the line's parameter (apex speed or height) to which the "
        "special points of the lines are located (folds, branch points, period doublings, "
        "Neimark-Sacker points, bounds); `slipcop-ocp continue` uses 1e-9. 1e-8 keeps them "
        "within 1e-7 of a location to 1e-9 at fewer corrections.", "a number in [1e-12, 1e-4]",
        lambda v: 1e-12 <= v <= 1e-4)
    method: str = _key("collocation", "Gait solver along the lines.",
                       " | ".join(SWEEP_METHODS), lambda v: v in SWEEP_METHODS, types=(str,))
    asymmetry_range: list = _key(
        [], "Also run the asymmetry study (docs/asymmetry.md) into SWEEP_DIR/asymmetry: the "
        "stride branch of every `models` entry in legs.left.stiffness_scale over [low, high] "
        "from equal legs; the report then includes it. []: no study.",
        "[] or [low, high] with 0 < low < high <= 2 and low <= 1 <= high",
        lambda v: v == [] or (len(v) == 2 and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
            for x in v) and 0 < v[0] < v[1] <= 2 and v[0] <= 1 <= v[1]), types=(list,))
    # -- sweep on branches (issue 10) --
    families: bool = _key(
        False, "Trace the SLIP_COP family in the apex COP speed within the COP bounds at "
        "every grid point of each SLIP_COP model (families.csv, docs/sweep.md).",
        "true or false", types=(bool,))


@dataclass(frozen=True)
class Config:
    """A validated run configuration (see ``docs/config.md``)."""

    # one scalar key between each few sections (the sections are alike line by line)
    model: str = _key("slip_cop", "Model: SLIP (fixed pivot) or SLIP_COP (translating COP).",
                      "slip | slip_cop", lambda v: v in ("slip", "slip_cop"), types=(str,))
    apex: ApexConfig = field(default_factory=ApexConfig)
    cop: CopConfig = field(default_factory=CopConfig)
    stiffness: StiffnessConfig = field(default_factory=StiffnessConfig)
    walking_domain: WalkingDomainConfig = field(default_factory=WalkingDomainConfig)
    mu: int | None = _key(None, "COP mode of SLIP_COP: 0 constant COP speed, 1 COP "
                          "accelerated by the fore-aft GRF. Must be null for SLIP.",
                          "0 or 1 (slip_cop); null (slip)", types=(int, type(None)))
    transcription: TranscriptionConfig = field(default_factory=TranscriptionConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    verification: VerificationConfig = field(default_factory=VerificationConfig)
    shooting: ShootingConfig = field(default_factory=ShootingConfig)
    physical: PhysicalConfig = field(default_factory=PhysicalConfig)
    touchdown_angle_deg: float | str = _key(
        TABLE2, "Leg angle theta0 at touchdown, degrees, or the Table 2 relation.",
        "'table2' or a number in (0, 90)", _number_or_table2, types=(float, str))
    output: OutputConfig = field(default_factory=OutputConfig)
    sweep: SweepConfig = field(default_factory=SweepConfig)
    legs: LegsConfig = field(default_factory=LegsConfig)
    gait: GaitConfig = field(default_factory=GaitConfig)
    source: str = field(default="<dict>", compare=False, metadata={"internal": True})

    # -- derived quantities, all from one place -------------------------------------
    @property
    def touchdown_angle_rad(self) -> float:
        return touchdown_angle_at(self, self.apex.speed)

    @property
    def cop_bounds(self) -> tuple:
        return cop_bounds_at(self, self.apex.speed)

    @property
    def left_touchdown_angle_rad(self) -> float:
        """theta0 of the left leg (``legs.left.touchdown_angle_deg``, null: as the right)."""
        a = self.legs.left.touchdown_angle_deg
        if a is None:
            return self.touchdown_angle_rad
        if a == TABLE2:
            return walking_domain.touchdown_angle_rad(self.apex.speed,
                                                      self.walking_domain.touchdown_angle_coeffs)
        return math.radians(a)

    @property
    def left_mu(self) -> int | None:
        return self.mu if self.legs.left.mu is None else self.legs.left.mu

    @property
    def left_cop_bounds(self) -> tuple:
        lo, hi = self.cop_bounds
        left = self.legs.left
        return (lo if left.cop_lower_bound is None else left.cop_lower_bound,
                hi if left.cop_upper_bound is None else left.cop_upper_bound)

    @property
    def stride(self) -> bool:
        """True when the legs differ: the gait is periodic over a stride, not a step."""
        same = (self.legs.left.stiffness_scale == 1.0 and self.left_mu == self.mu
                and self.left_touchdown_angle_rad == self.touchdown_angle_rad)
        if self.model == "slip_cop":
            same = same and self.left_cop_bounds == tuple(self.cop_bounds)
        return not same

    @property
    def intervals(self) -> tuple:
        n = self.transcription.intervals
        return (n, n, n) if isinstance(n, int) else tuple(n)

    def with_apex(self, speed=None, height=None) -> Config:
        """A copy at another apex speed and/or height (validated like the file)."""
        raw = to_dict(self)
        if speed is not None:  # a speed of its own: the energy no longer sets it
            raw["apex"]["speed"], raw["apex"]["energy"] = float(speed), None
        elif self.apex.energy is not None:  # the energy sets the speed at the new height
            del raw["apex"]["speed"]
        if height is not None:
            raw["apex"]["height"] = float(height)
        return from_dict(raw, source=self.source)


def entry_config(config: Config, index: int) -> Config:
    """The config of model entry ``index`` of ``sweep.models`` (validated; the sweep and its
    asymmetry study)."""
    entry = config.sweep.models[index]
    raw = to_dict(config)
    raw["model"], raw["mu"] = entry["model"], entry.get("mu")
    if entry.get("stiffness_guess") is not None:
        raw["stiffness"]["guess"] = float(entry["stiffness_guess"])
    if entry.get("touchdown_speed_guess") is not None:
        raw["cop"]["touchdown_speed_guess"] = float(entry["touchdown_speed_guess"])
    source = f"{config.source} (sweep.models[{index}])"
    sets = [f"{k}={json.dumps(v)}" for k, v in (entry.get("set") or {}).items()]
    return from_dict(apply_overrides(raw, sets, source), source=source)


def with_legs(config: Config, **left) -> Config:
    """A copy of ``config`` with ``legs.left`` keys replaced (validated like the file)."""
    raw = to_dict(config)
    raw["legs"]["left"].update(left)
    return from_dict(raw, source=config.source)


def touchdown_angle_at(config: Config, apex_speed: float) -> float:
    """theta0 in radians: the configured value or the Table 2 relation at ``apex_speed``."""
    if config.touchdown_angle_deg == TABLE2:
        return walking_domain.touchdown_angle_rad(apex_speed,
                                                  config.walking_domain.touchdown_angle_coeffs)
    return math.radians(config.touchdown_angle_deg)


def cop_bounds_at(config: Config, apex_speed: float) -> tuple:
    """``(fd_LB, fd_UB)``: configured values or the Table 2 relations at ``apex_speed``."""
    lo, hi = walking_domain.cop_speed_bounds(apex_speed,
                                             config.walking_domain.cop_speed_lower_coeffs,
                                             config.walking_domain.cop_speed_upper_coeffs)
    c = config.cop
    return (lo if c.lower_bound == TABLE2 else c.lower_bound,
            hi if c.upper_bound == TABLE2 else c.upper_bound)


# -- parsing ----------------------------------------------------------------------------

class YamlLoader(yaml.SafeLoader):
    """PyYAML's safe loader, plus YAML 1.2 floats without a dot (``1e-8``, ``1E+3``).

    YAML 1.1, which PyYAML follows, reads ``1e-8`` as a string; every config file and
    ``--set`` value is read with this loader instead.
    """


class DuplicateKeyError(yaml.constructor.ConstructorError):
    """A mapping of a YAML file that gives one key twice (YAML forbids it; PyYAML would
    keep the last value silently)."""

    def __init__(self, key, first, mark):
        self.key, self.first_line, self.line = key, first.line + 1, mark.line + 1
        super().__init__(None, None, f"duplicate key {key!r} (first at line "
                         f"{self.first_line})", mark)


def _construct_mapping(loader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            first = seen.setdefault(key, key_node.start_mark)
        except TypeError:  # an unhashable key: PyYAML's own error follows
            continue
        if first is not key_node.start_mark:
            raise DuplicateKeyError(key, first, key_node.start_mark)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


YamlLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
YamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def yaml_load(text):
    """Parse YAML text with :class:`YamlLoader`."""
    return yaml.load(text, Loader=YamlLoader)  # noqa: S506 (a SafeLoader subclass)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite_number(v) -> bool:
    return _is_number(v) and math.isfinite(v)


def _coerce(value, types, source, key, allowed):
    if float in types and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if (int in types and float not in types and isinstance(value, float)
            and math.isfinite(value) and value.is_integer()):
        value = int(value)  # mu: 1.0 is mu: 1
    if (isinstance(value, bool) and bool not in types) or not isinstance(value, types):
        raise ConfigError(source, key, f"wrong type {type(value).__name__} ({value!r})",
                          allowed)
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(source, key, f"value {value!r} is not a finite number", allowed)
    return value


def _build(cls, raw, source, prefix):
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(source, prefix.rstrip(".") or "<top>", "expected a mapping",
                          "a mapping of keys")
    known = {f.name: f for f in fields(cls) if not f.metadata.get("internal")}
    for name in raw:
        if name not in known:
            raise ConfigError(source, prefix + str(name), "unknown key",
                              ", ".join(sorted(known)))
    values = {}
    for name, f in known.items():
        key = prefix + name
        if name in _sections_of(cls):
            values[name] = _build(_sections_of(cls)[name], raw.get(name), source, key + ".")
            continue
        if name not in raw:
            continue
        meta = f.metadata
        value = _coerce(raw[name], meta["types"], source, key, meta["allowed"])
        check = meta["check"]
        if check is not None and value is not None and not check(value):
            raise ConfigError(source, key, f"value {value!r} out of its domain",
                              meta["allowed"])
        values[name] = value
    return cls(**values)


_SECTIONS = {
    "apex": ApexConfig, "cop": CopConfig, "stiffness": StiffnessConfig,
    "walking_domain": WalkingDomainConfig, "transcription": TranscriptionConfig,
    "solver": SolverConfig, "verification": VerificationConfig, "shooting": ShootingConfig,
    "physical": PhysicalConfig,
    "output": OutputConfig, "sweep": SweepConfig, "legs": LegsConfig, "gait": GaitConfig,
}
# sections inside sections
_SUBSECTIONS = {LegsConfig: {"left": LegConfig}}


def _sections_of(cls) -> dict:
    return _SECTIONS if cls is Config else _SUBSECTIONS.get(cls, {})


def _check_numbers(seq, source, key, length=None):
    ok = isinstance(seq, list) and all(_finite_number(v) for v in seq)
    if not ok or (length is not None and len(seq) != length) or not seq:
        want = f"a list of {length} finite numbers" if length else "a list of finite numbers"
        raise ConfigError(source, key, f"got {seq!r}", want)


def _validate(cfg: Config) -> None:
    """Checks that involve several keys (run after every key passed on its own)."""
    s = cfg.source
    if cfg.model == "slip_cop" and cfg.mu not in (0, 1):
        raise ConfigError(s, "mu", f"got {cfg.mu!r}; slip_cop needs its COP mode", "0 or 1")
    if cfg.model == "slip" and cfg.mu is not None:
        raise ConfigError(s, "mu", f"got {cfg.mu!r}; SLIP has a fixed pivot",
                          "null (or omit it) for slip")
    if cfg.touchdown_angle_deg != TABLE2 and not 0 < cfg.touchdown_angle_deg < 90:
        raise ConfigError(s, "touchdown_angle_deg", f"value {cfg.touchdown_angle_deg!r}",
                          "'table2' or a number in (0, 90)")
    wd = cfg.walking_domain
    _check_numbers(wd.touchdown_angle_coeffs, s, "walking_domain.touchdown_angle_coeffs")
    _check_numbers(wd.cop_speed_lower_coeffs, s, "walking_domain.cop_speed_lower_coeffs")
    _check_numbers(wd.cop_speed_upper_coeffs, s, "walking_domain.cop_speed_upper_coeffs")
    theta0 = cfg.touchdown_angle_rad
    if not 0 < theta0 < math.pi / 2:
        raise ConfigError(s, "touchdown_angle_deg", f"theta0 = {math.degrees(theta0):.3f} deg "
                          f"at apex speed {cfg.apex.speed}", "a touchdown angle in (0, 90) deg")
    lo_y = math.sin(theta0)
    if not lo_y < cfg.apex.height < 1:
        raise ConfigError(s, "apex.height", f"value {cfg.apex.height!r} with theta0 = "
                          f"{math.degrees(theta0):.4f} deg",
                          f"a number in (sin(theta0), 1) = ({lo_y:.6f}, 1)")
    n = cfg.transcription.intervals
    if isinstance(n, list):
        if len(n) != 3 or not all(isinstance(v, int) and not isinstance(v, bool)
                                  and 1 <= v <= MAX_INTERVALS for v in n):
            raise ConfigError(s, "transcription.intervals", f"got {n!r}",
                              "an integer in [1, 1000] or a list of three")
    elif not 1 <= n <= MAX_INTERVALS:
        raise ConfigError(s, "transcription.intervals", f"got {n!r}",
                          "an integer in [1, 1000] or a list of three")
    points = cfg.transcription.degree * sum(cfg.intervals)
    if points > MAX_COLLOCATION_POINTS:
        raise ConfigError(s, "transcription.intervals",
                          f"{n!r} at transcription.degree {cfg.transcription.degree}: "
                          f"{points} collocation points in a step",
                          f"at most {MAX_COLLOCATION_POINTS} points, degree x (sum of the "
                          "three phases' intervals), e.g. 100 intervals per phase at degree "
                          "9: grids up to this size were measured to converge, finer ones "
                          "cost minutes and gigabytes, and the finest did not converge "
                          "(slipcop-ocp help config, 'Grid size')")
    st = cfg.stiffness
    if not st.lower < st.upper:
        raise ConfigError(s, "stiffness.upper", f"{st.upper} <= lower {st.lower}",
                          "a number > stiffness.lower")
    if st.guess is not None and not st.lower <= st.guess <= st.upper:
        raise ConfigError(s, "stiffness.guess", f"value {st.guess}",
                          f"a number in [{st.lower}, {st.upper}]")
    if cfg.model == "slip_cop":
        _validate_cop(cfg)
    _validate_legs(cfg)
    _validate_sweep(cfg)
    _validate_ipopt(cfg)


def _validate_ipopt(cfg: Config) -> None:
    """Refuse a ``solver.ipopt`` option IPOPT does not know or whose value it rejects.

    IPOPT checks its options when a solver is built, which is after the output folder
    was made; building a one-variable probe NLP with each option (milliseconds) finds a
    bad one at validation instead, and names it.
    """
    options = cfg.solver.ipopt
    if not options:
        return
    import casadi  # only for a config that passes IPOPT options

    x = casadi.MX.sym("x")
    for name, value in options.items():
        try:
            casadi.nlpsol("probe", "ipopt", {"x": x, "f": x ** 2},
                          {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                           f"ipopt.{name}": value})
        except (RuntimeError, TypeError, NotImplementedError) as exc:  # CasADi's refusals
            reason = str(exc).strip().splitlines()[-1].split(": ", 1)[-1]
            raise ConfigError(cfg.source, f"solver.ipopt.{name}", f"IPOPT refuses "
                              f"{name}: {value!r} ({reason})", "an IPOPT option name with a "
                              "value of its type and range (IPOPT's options reference)"
                              ) from None


def _validate_legs(cfg: Config) -> None:
    """Cross-key checks of ``legs.left`` (its keys passed on their own)."""
    s, left = cfg.source, cfg.legs.left
    if cfg.model == "slip" and left.mu is not None:
        raise ConfigError(s, "legs.left.mu", f"got {left.mu!r}; SLIP has a fixed pivot",
                          "null (or omit it) for slip")
    theta = cfg.left_touchdown_angle_rad
    if not 0 < theta < math.pi / 2:
        raise ConfigError(s, "legs.left.touchdown_angle_deg", f"theta0 = "
                          f"{math.degrees(theta):.3f} deg", "a touchdown angle in (0, 90) deg")
    if not math.sin(theta) < cfg.apex.height:
        raise ConfigError(s, "legs.left.touchdown_angle_deg", f"sin(theta0) = "
                          f"{math.sin(theta):.6f} >= apex.height {cfg.apex.height}",
                          "an angle whose touchdown height is below the apex")
    if cfg.gait.cycle == "step" and cfg.stride:
        raise ConfigError(s, "gait.cycle", "step with unequal legs (legs.left.*): their gait "
                          "is periodic over a stride", "symmetric_step (a stride is solved)")
    if cfg.gait.cycle == "step" and cfg.model == "slip_cop" and (
            cfg.mu != 0 or cfg.cop.selection not in FIXING_SELECTIONS):
        raise ConfigError(s, "gait.cycle", f"step with slip_cop mu = {cfg.mu} and "
                          f"cop.selection {cfg.cop.selection!r}: the full step's periodicity "
                          "rows are square only where xd returns on its own (SLIP; SLIP_COP "
                          "mu = 0 with a fixed apex COP speed)", "symmetric_step")
    if cfg.model == "slip_cop" and cfg.stride and cfg.cop.selection not in FIXING_SELECTIONS:
        raise ConfigError(s, "cop.selection", f"{cfg.cop.selection!r} with unequal legs "
                          "(legs.left.*): the stride problem needs a fixed apex COP speed",
                          " | ".join(FIXING_SELECTIONS))
    if cfg.model == "slip_cop":
        lo, hi = cfg.left_cop_bounds
        if not 0 <= lo < hi:
            raise ConfigError(s, "legs.left.cop_lower_bound", f"left bounds ({lo:.6g}, "
                              f"{hi:.6g})", "0 <= lower < upper")
    elif left.cop_lower_bound is not None or left.cop_upper_bound is not None:
        raise ConfigError(s, "legs.left.cop_lower_bound", "set for SLIP (no COP motion)",
                          "null (or omit it) for slip")


def _validate_cop(cfg: Config) -> None:
    s, c = cfg.source, cfg.cop
    lo, hi = cfg.cop_bounds
    if not 0 <= lo < hi:
        raise ConfigError(s, "cop.lower_bound", f"bounds ({lo:.6g}, {hi:.6g}) at apex speed "
                          f"{cfg.apex.speed}", "0 <= lower_bound < upper_bound")
    if c.selection == "fixed_apex_speed":
        if c.apex_speed is None:
            raise ConfigError(s, "cop.apex_speed", "missing; cop.selection is fixed_apex_speed",
                              f"a number in [{lo:.6g}, {hi:.6g}]")
        if not lo <= c.apex_speed <= hi:
            raise ConfigError(s, "cop.apex_speed", f"value {c.apex_speed} outside the COP "
                              "bounds", f"a number in [{lo:.6g}, {hi:.6g}]")
    if c.selection == "target_mean_speed" and (c.target_mean_speed is None
                                                or c.target_mean_speed <= 0):
        raise ConfigError(s, "cop.target_mean_speed",
                          f"got {c.target_mean_speed!r}; cop.selection is target_mean_speed",
                          "a number > 0")
    if c.selection == "target_cop_distance" and (c.target_cop_distance_m is None
                                                  or c.target_cop_distance_m <= 0):
        raise ConfigError(s, "cop.target_cop_distance_m",
                          f"got {c.target_cop_distance_m!r}; cop.selection is "
                          "target_cop_distance", "a number > 0 (metres)")


def _check_entry_keys(source, key, entry, allowed) -> None:
    """An entry of a list in the sweep section: a mapping with only ``allowed`` keys."""
    if not isinstance(entry, dict):
        raise ConfigError(source, key, f"got {entry!r}", "a mapping")
    for name in entry:
        if name not in allowed:
            raise ConfigError(source, f"{key}.{name}", "unknown key", ", ".join(allowed))


def _validate_sweep(cfg: Config) -> None:
    """Cross-key checks of the ``sweep`` section (each entry of its lists)."""
    s, sw = cfg.source, cfg.sweep
    if sw.families and cfg.gait.cycle != "symmetric_step":
        raise ConfigError(s, "sweep.families", f"true with gait.cycle {cfg.gait.cycle!r}: the "
                          "families are traced on the symmetric half step",
                          "false (or gait.cycle: symmetric_step)")
    if sw.walking_speed_max_mps < sw.walking_speed_min_mps:
        raise ConfigError(s, "sweep.walking_speed_max_mps", f"{sw.walking_speed_max_mps} < "
                          f"walking_speed_min_mps {sw.walking_speed_min_mps}",
                          "a number >= sweep.walking_speed_min_mps")
    if not sw.walking_speed_min_mps <= sw.seed_walking_speed_mps <= sw.walking_speed_max_mps:
        raise ConfigError(s, "sweep.seed_walking_speed_mps", f"value {sw.seed_walking_speed_mps}",
                          f"a number in [{sw.walking_speed_min_mps}, {sw.walking_speed_max_mps}]")
    scale = math.sqrt(cfg.physical.gravity_mps2 * cfg.physical.leg_length_m)
    for v in (sw.walking_speed_min_mps, sw.walking_speed_max_mps):
        theta0 = walking_domain.touchdown_angle_rad(v / scale,
                                                    cfg.walking_domain.touchdown_angle_coeffs)
        if cfg.touchdown_angle_deg == TABLE2 and not 0 < theta0 < math.pi / 2:
            raise ConfigError(s, "sweep.walking_speed_min_mps", f"theta0 = "
                              f"{math.degrees(theta0):.3f} deg at {v} m/s",
                              "speeds where the touchdown angle is in (0, 90) deg")
    if not isinstance(sw.models, list) or not sw.models:
        raise ConfigError(s, "sweep.models", "empty", "at least one model")
    seen = set()
    for i, entry in enumerate(sw.models):
        key = f"sweep.models[{i}]"
        _check_entry_keys(s, key, entry, SWEEP_MODEL_KEYS)
        model, mu = entry.get("model"), entry.get("mu")
        if isinstance(mu, float) and mu in (0, 1):
            mu = entry["mu"] = int(mu)  # mu: 1.0 is mu: 1
        if model not in ("slip", "slip_cop"):
            raise ConfigError(s, f"{key}.model", f"got {model!r}", "slip | slip_cop")
        if model == "slip_cop" and mu not in (0, 1) or model == "slip" and mu is not None:
            raise ConfigError(s, f"{key}.mu", f"got {mu!r} for {model}",
                              "0 or 1 (slip_cop); null (slip)")
        seed = entry.get("seed_walking_speed_mps")
        if seed is not None and (not _finite_number(seed)
                                 or not sw.walking_speed_min_mps <= seed
                                 <= sw.walking_speed_max_mps):
            raise ConfigError(s, f"{key}.seed_walking_speed_mps", f"got {seed!r}",
                              f"a number in [{sw.walking_speed_min_mps}, "
                              f"{sw.walking_speed_max_mps}]")
        if not isinstance(entry.get("height_lines", True), bool):
            raise ConfigError(s, f"{key}.height_lines", f"got {entry['height_lines']!r}",
                              "true or false")
        for name in ("stiffness_guess", "touchdown_speed_guess"):
            v = entry.get(name)
            if v is not None and not _finite_number(v):
                raise ConfigError(s, f"{key}.{name}", f"wrong type or not finite ({v!r})",
                                  "null or a finite number")
        k = entry.get("stiffness_guess")
        if k is not None and not cfg.stiffness.lower <= k <= cfg.stiffness.upper:
            raise ConfigError(s, f"{key}.stiffness_guess", f"value {k}",
                              f"a number in [{cfg.stiffness.lower}, {cfg.stiffness.upper}]")
        branch = entry.get("branch", "default")
        if not isinstance(branch, str) or not branch.replace("_", "").replace(
                "-", "").replace(".", "").isalnum():
            raise ConfigError(s, f"{key}.branch", f"got {branch!r}",
                              "a label of letters, digits, '_', '-' and '.'")
        if not isinstance(entry.get("set", {}), dict):
            raise ConfigError(s, f"{key}.set", f"got {entry['set']!r}",
                              "a mapping of dotted config keys to values")
        ident = (model, mu, branch)
        if ident in seen:
            raise ConfigError(s, key, f"model {model} mu {mu} branch {branch!r} twice",
                              "distinct branch labels for one model")
        seen.add(ident)
    for i, entry in enumerate(sw.height_lines):
        key = f"sweep.height_lines[{i}]"
        _check_entry_keys(s, key, entry, SWEEP_HEIGHT_LINE_KEYS)
        speed, angle = entry.get("apex_speed"), entry.get("touchdown_angle_deg", TABLE2)
        if not _finite_number(speed) or speed <= 0:
            raise ConfigError(s, f"{key}.apex_speed", f"got {speed!r}", "a number > 0")
        if angle != TABLE2 and (not _finite_number(angle) or not 0 < angle < 90):
            raise ConfigError(s, f"{key}.touchdown_angle_deg", f"got {angle!r}",
                              "'table2' or a number in (0, 90)")


def speed_at_energy(energy: float, height: float) -> float:
    """The apex speed of a fixed apex energy, ``sqrt(2 (E - y))`` (``apex.energy``); nan
    where the height leaves no kinetic energy (a corrector's trial point can lie there:
    the engine then shortens its step)."""
    kinetic = energy - height
    return math.sqrt(2.0 * kinetic) if kinetic > 0 else math.nan


def apex_energy(config: Config) -> float:
    """The apex energy ``xd^2/2 + y`` of a config: ``apex.energy``, or that of its apex
    speed and height."""
    a = config.apex
    return a.energy if a.energy is not None else a.speed ** 2 / 2 + a.height


def _with_energy_speed(cfg: Config, raw_apex: dict) -> Config:
    """``cfg`` with the apex speed that its ``apex.energy`` gives (when it is set).

    A file gives one of the two (:func:`_check_one_apex_speed`); a recorded config
    (``solution.json``, a copy of a config) carries both, and they must agree."""
    a = cfg.apex
    if a.energy is None:
        return cfg
    if not a.energy > a.height:
        raise ConfigError(cfg.source, "apex.energy", f"value {a.energy!r} with apex.height "
                          f"{a.height!r}: no kinetic energy left", "a number > apex.height")
    speed = speed_at_energy(a.energy, a.height)
    if "speed" in raw_apex and not math.isclose(raw_apex["speed"], speed, rel_tol=1e-12,
                                                abs_tol=1e-12):
        raise ConfigError(cfg.source, "apex.speed", f"value {raw_apex['speed']!r} with "
                          f"apex.energy {a.energy!r} (the energy gives {speed!r})",
                          "exactly one of apex.speed and apex.energy")
    return dataclasses.replace(cfg, apex=dataclasses.replace(a, speed=speed))


def _check_one_apex_speed(raw: dict, source) -> None:
    """A config file sets the apex speed once: by ``apex.speed`` or by ``apex.energy``."""
    apex = raw.get("apex")
    if isinstance(apex, dict) and apex.get("energy") is not None and "speed" in apex:
        raise ConfigError(source, "apex.energy", f"given with apex.speed {apex['speed']!r} "
                          "(the energy sets the speed)",
                          "exactly one of apex.speed and apex.energy")


def from_dict(raw: dict, source="<dict>") -> Config:
    """Validate a nested dict (as read from YAML) into a :class:`Config`."""
    cfg = _build(Config, raw, source, "")
    cfg = dataclasses.replace(cfg, source=str(source))
    apex = raw.get("apex") if isinstance(raw, dict) else None
    cfg = _with_energy_speed(cfg, apex if isinstance(apex, dict) else {})
    _validate(cfg)
    return cfg


def to_dict(cfg: Config) -> dict:
    """The config as plain data (what ``solution.json`` records), without ``source``."""
    d = dataclasses.asdict(cfg)
    d.pop("source", None)
    return d


def parse_override(text: str, source="--set") -> tuple:
    """``"dotted.key=value"`` -> ``(["dotted", "key"], value)``, the value read as YAML."""
    if "=" not in text:
        raise ConfigError(source, text, "expected KEY=VALUE", "dotted.key=value")
    key, value = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError(source, text, "empty key", "dotted.key=value")
    try:
        parsed = yaml_load(value)
    except yaml.YAMLError as exc:
        raise ConfigError(source, key, f"value is not valid YAML: {exc}") from None
    return key.split("."), parsed


def apply_overrides(raw: dict, overrides, source) -> dict:
    """Return a copy of ``raw`` with ``--set`` overrides applied (validated later)."""
    raw = copy.deepcopy(raw) if raw else {}
    for text in overrides or ():
        path, value = parse_override(text, source=f"{source} (--set {text})")
        node = raw
        for part in path[:-1]:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ConfigError(f"{source} (--set {text})", ".".join(path),
                                  f"'{part}' is not a section")
            node = child
        node[path[-1]] = value
    return raw


def read_yaml(path) -> dict:
    """Read a YAML file into a dict, with errors that name the file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(path, "<file>", f"cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ConfigError(path, "<file>", "not a text file", "a YAML config") from None
    try:
        raw = yaml_load(text)
    except DuplicateKeyError as exc:
        raise ConfigError(path, str(exc.key), f"given twice, at lines {exc.first_line} and "
                          f"{exc.line}", "each key once per section") from None
    except yaml.YAMLError as exc:
        raise ConfigError(path, "<file>", f"not valid YAML: {exc}") from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(path, "<top>", "expected a mapping of keys")
    return raw


def writable_dir(path, option="--out") -> Path:
    """Create folder ``path`` if needed and check that a file can be written in it.

    Raises
    ------
    ConfigError
        ``path`` names an existing file, lies under one, or cannot be written.
    """
    path = Path(path)
    allowed = "a folder that can be created and written"
    if path.exists() and not path.is_dir():
        raise ConfigError(path, option, "exists and is not a folder", allowed)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise ConfigError(path, option, f"cannot be written: {exc.strerror or exc}",
                          allowed) from None
    return path


def package_data_dir(name: str) -> Path:
    """A folder of the package's data: ``configs`` or ``docs``.

    Found with :mod:`importlib.resources` (package data ``slipcop_ocp/<name>``), so that a
    non-editable install has it too; in a source checkout it is the top-level folder
    (``slipcop_ocp/<name>`` is a link to it).
    """
    from importlib import resources

    shipped = resources.files("slipcop_ocp").joinpath(name)
    if shipped.is_dir():
        return Path(str(shipped))
    return Path(__file__).resolve().parents[1] / name


def shipped_configs_dir() -> Path:
    """The folder of the configs shipped with the package (``configs/``: Table 1, sweeps)."""
    return package_data_dir("configs")


def shipped_configs() -> dict:
    """``{name: path}`` of the shipped configs (``table1_slip`` -> ``.../table1_slip.yaml``)."""
    return {p.stem: p for p in sorted(shipped_configs_dir().glob("*.yaml"))}


def resolve_config_path(path) -> Path:
    """The file a config argument names: ``path`` if it exists, else the shipped config
    of that bare name (``table1_slip`` or ``table1_slip.yaml``: found from any folder,
    also after a non-editable install).

    Raises
    ------
    ConfigError
        No such file, with the shipped config of that file name if there is one, and how
        to list and copy them.
    """
    path = Path(path)
    if path.exists():
        return path
    shipped = shipped_configs()
    name = path.name.removesuffix(".yaml").removesuffix(".yml")
    if name in shipped and path.parent == Path("."):  # a bare name
        return shipped[name]
    listing = "the shipped configs are listed by `slipcop-ocp configs`"
    if name in shipped:
        raise ConfigError(path, "<file>", f"not found (a shipped config has this name: "
                          f"give it bare, `{name}`, or copy it with `slipcop-ocp configs "
                          f"--copy {name} DIR`)", f"a YAML file, or a bare name: "
                          f"{', '.join(shipped)}")
    raise ConfigError(path, "<file>", f"not found ({listing})",
                      f"a YAML file, or a bare name: {', '.join(shipped)}")


def load_config(path, overrides=()) -> Config:
    """Load and validate a YAML config file, with optional ``--set`` style overrides.

    Parameters
    ----------
    path : str or Path
        A YAML file, or the bare name of a shipped config (``table1_slip``; see
        :func:`resolve_config_path`).
    overrides : sequence of str, or str
        ``"dotted.key=value"`` items; values are read as YAML. One string is one
        override.

    Raises
    ------
    ConfigError
        Unknown key, wrong type, or value out of its domain.
    TypeError
        ``path`` is not a str or Path, or ``overrides`` is not a str or a sequence of str.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"load_config: path must be a str or Path of a YAML config, got "
                        f"{type(path).__name__}")
    if isinstance(overrides, str):
        overrides = [overrides]
    overrides = list(overrides or ())
    bad = [o for o in overrides if not isinstance(o, str)]
    if bad:
        raise TypeError(f"load_config: overrides must be 'dotted.key=value' strings, got "
                        f"{bad[0]!r}")
    path = resolve_config_path(path)
    raw = apply_overrides(read_yaml(path), overrides, path)
    source = str(path)
    if overrides:
        source += " (with --set " + ", ".join(overrides) + ")"
    _check_one_apex_speed(raw, source)
    return from_dict(raw, source=source)


def as_config(config, caller: str) -> Config:
    """``config`` as a :class:`Config`: a Config as it is, a str or Path loaded with
    :func:`load_config`.

    Raises
    ------
    TypeError
        Anything else (a dict: validate it with :func:`from_dict` first), naming
        ``caller`` and what it takes.
    ConfigError
        A path whose config cannot be used.
    """
    if isinstance(config, Config):
        return config
    if isinstance(config, (str, os.PathLike)):
        return load_config(config)
    hint = " (validate a dict with slipcop_ocp.config.from_dict first)" \
        if isinstance(config, dict) else ""
    raise TypeError(f"{caller}() takes a Config (slipcop_ocp.load_config(path)) or the path "
                    f"of a YAML config, got {type(config).__name__}{hint}")


def config_reference() -> str:
    """Markdown reference of every key (the body of ``docs/config.md``)."""
    lines = ["| key | default | allowed | meaning |", "|---|---|---|---|"]

    def walk(cls, prefix):
        for f in fields(cls):
            if f.metadata.get("internal"):
                continue
            if f.name in _sections_of(cls):
                walk(_sections_of(cls)[f.name], prefix + f.name + ".")
                continue
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            lines.append(f"| `{prefix}{f.name}` | `{default!r}` | {f.metadata['allowed']} | "
                         f"{f.metadata['doc']} |".replace("None", "null"))

    walk(Config, "")
    return "\n".join(lines) + "\n"
