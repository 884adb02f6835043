"""Curves of special points in two parameters: :func:`boundary` (``slipcop-ocp boundary``).

A curve starts at a special point (a fold, a period doubling, a Neimark-Sacker point or a
+1 symmetry-breaking branch point, :data:`KINDS`) of a one-parameter branch: the first one
of the branch of the config's gait in the first key (:func:`first_special`: the branch is
traced, as by ``slipcop-ocp continue``, until one is located; a fold needs the tangent
only, the others the stability monitor), or such a row of a ``continue`` run
(:func:`from_run`). From there the curve is followed in the second key over a given
range, both ways, by the arclength engine on the minimally extended system
(:class:`~slipcop_ocp.codim2.fold.CurveProblem`). A curve of period doublings or
Neimark-Sacker points is that of the full step (:func:`period_one`: the twisted map
matrices need the map rows of a periodic cycle, the symmetric half step has none); one of
symmetry breakings that of the held full step (:func:`~slipcop_ocp.codim2.held_step.
held_start`; a +1 whose mode is symmetric breaks no symmetry and is refused,
:class:`BoundaryFailed`). Each point of the curve
is a row of ``curve.csv`` (:data:`CURVE_COLUMNS`): both parameters, the gait's unknowns
(stiffness, COP speeds, the apex offset where it is free, phase durations), the test
function ``g``, the smallest singular value of the test matrix (``Ju`` for a fold, the
twisted map matrix for a period doubling; absolute and relative to the largest), that of
``Ju`` relative (regular at a period doubling), the base branch's tangent in the first
key (0 at a fold), on a curve of symmetry breakings the slope of the asymmetric branch
(:func:`~slipcop_ocp.codim2.held_step.asymmetric_slope`), on a curve of folds the two
codimension-2 test functions
(:mod:`~slipcop_ocp.codim2.codim2_points`: a sign change of either is a ``cusp`` or a
``fold_branch_point`` row, located), the Floquet multipliers (and the one nearest -1)
and the judge's verdict of the re-simulated gait.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import arclength
from .. import cycle as cyc
from ..arclength.special import KIND_PLUS
from ..arclength.state import remove_trivial
from ..branches import GaitBranchProblem, StrideBranchProblem, write_rows
from ..branches.columns import duration_columns, durations_row
from ..branches.parameters import (
    CONTINUATION_PARAMETERS,
    DS_MAX,
    STRIDE_CONTINUATION_PARAMETERS,
)
from ..branches.parameters import LAM_TOL as BRANCH_LAM_TOL
from ..config import Config, ConfigError, from_dict, load_config
from ..lifted_switch import NotOffered
from ..result import ResultFileError, load_result
from ..solver import GaitSolver, transcription_structure
from .codim2_points import CUSP, FOLD_BRANCH_POINT
from .figure import curve_figure
from .fold import BRANCH_POINT, FOLD, NEIMARK_SACKER, PERIOD_DOUBLING, CurveProblem
from .held_step import HeldStepFailed, asymmetric_slope, completed_step, held_start
from .held_step import located as held_located
from .pair import ParameterPair

#: the special points whose curves can be followed
KINDS = (FOLD, PERIOD_DOUBLING, NEIMARK_SACKER, BRANCH_POINT)
#: where the first fold is searched for by default (config units of the first key)
SEARCH_RANGES = {"apex.speed": (0.01, 3.0), "apex.height": (0.3, 1.5),
                 "touchdown_angle_deg": (30.0, 89.9), "cop.apex_speed": (-2.0, 2.0),
                 "legs.left.stiffness_scale": (0.2, 5.0), "apex.energy": (0.5, 2.0)}
SEED_MAX_POINTS = 200  # points of the one-parameter branch traced to its first fold
CURVE_DS = 0.01  # first arclength step along the curve, in (u, lam1, lam2)
CURVE_DS_MAX = 0.2
LAM_TOL = 1e-10  # location tolerance of the curve's special points, in the second key
CURVE_COLUMNS = ("index", "first", "first_value", "second", "second_value", "status",
                 "special", "kind", "margin", "stiffness", "cop_speed_apex",
                 "cop_speed_touchdown", "apex_offset", "n_segments", "g", "sigma_min",
                 "sigma_min_relative", "base_sigma_min_relative", "tangent_first",
                 "cusp_coefficient", "transversality", "kappa", "asymmetric_slope",
                 "residual_norm",
                 "max_floquet_modulus", "multipliers", "multiplier_nearest_minus_one",
                 "gait_status", "periodicity_residual", "iterations", "ds", "note")


_PLUS = {FOLD: "", PERIOD_DOUBLING: "", NEIMARK_SACKER: "", BRANCH_POINT: " of kind +1"}


class BoundaryFailed(RuntimeError):
    """No curve: the start gait failed, or its branch has no special point of the kind in
    the search range."""


class _Reached(Exception):
    def __init__(self, point):
        super().__init__("special point reached")
        self.point = point


@dataclass
class BoundaryResult:
    """A curve of special points in two keys (``curve.csv`` as ``rows``).

    Attributes
    ----------
    kind, first, second : the special point's kind and the two keys.
    seed : dict
        The special point the curve starts at (``first_value``, ``second_value``,
        ``stiffness``).
    branch : arclength.Branch
        The engine's curve (points ``(u, lam1)`` in ``lam2``).
    problem : CurveProblem
    rows : list of dict
        One per point of the curve, in order along it (:data:`CURVE_COLUMNS`).
    notes : list of str
    seed_time_s, curve_time_s, rows_time_s, wall_time_s : float
        Tracing to the first special point, following the curve, judging its points,
        all.
    """

    kind: str
    first: str
    second: str
    seed: dict
    branch: arclength.Branch
    problem: CurveProblem
    rows: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    seed_time_s: float = 0.0
    curve_time_s: float = 0.0
    rows_time_s: float = 0.0
    wall_time_s: float = 0.0

    def save(self, directory) -> Path:
        """``curve.csv`` and ``curve.png`` in ``directory`` (created); the table's path."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        table = self.write_csv(directory / "curve.csv")
        figure = curve_figure(self)
        figure.savefig(directory / "curve.png", dpi=120)
        figure.clf()
        return table

    def column(self, name: str) -> np.ndarray:
        return np.array([float(r[name]) for r in self.rows])

    def write_csv(self, path) -> Path:
        return write_rows(path, self.columns, self.rows)

    @property
    def columns(self) -> tuple:
        n = max((r["n_segments"] for r in self.rows), default=3)
        head = CURVE_COLUMNS[:CURVE_COLUMNS.index("n_segments") + 1]
        return head + duration_columns(n) + CURVE_COLUMNS[len(head):]


def branch_problem(config: Config, parameter: str, solver: GaitSolver | None = None):
    """The one-parameter branch problem of ``config``'s cycle (a step, or a stride for
    unequal legs), as ``slipcop-ocp continue`` builds it; ``solver`` is reused when its
    structure fits.

    Raises
    ------
    ConfigError
        A SLIP_COP selection that is not a square system for this parameter
        (``cop.selection``): ``continue`` would switch it to ``fixed_apex_speed`` at the
        start gait, a curve of folds needs that in the config itself.
    """
    sel = config.cop.selection
    if config.model == "slip_cop" and not (
            sel == "fixed_apex_speed" or (sel == "apex_speed_fraction"
                                          and parameter != "cop.apex_speed")):
        raise ConfigError(config.source, "cop.selection", f"{sel!r} is not a square system "
                          f"for a curve in {parameter}", "fixed_apex_speed, or "
                          "apex_speed_fraction for a parameter other than cop.apex_speed")
    cycle = cyc.steps(2) if config.stride else None
    if solver is None or solver.structure != transcription_structure(config, cycle):
        solver = GaitSolver(config, cycle)
    if config.stride:
        return StrideBranchProblem(config, parameter, solver)
    return GaitBranchProblem(config, parameter, solver)


class Unmonitored:
    """A branch problem without its ``monitor`` (the Floquet multipliers of the judged
    gait at every point): a fold needs the tangent only, and judging every point of the
    branch on the way to it would cost more than the branch itself."""

    def __init__(self, problem):
        self.problem = problem
        self.jacobian_pattern = problem.jacobian_pattern
        for name in ("residual", "jacobian", "linearize", "admissible", "fallback"):
            setattr(self, name, getattr(problem, name))


def first_special(problem, direction: str = "up", search: tuple[float, float] | None = None,
                  kind: str = FOLD):
    """The first special point ``kind`` (a fold or a period doubling) of the branch of
    ``problem`` (:func:`branch_problem`) from its config's cold-solved gait, in
    ``direction`` over ``search`` (default :data:`SEARCH_RANGES`): an
    :class:`arclength.Point` of it, located to :data:`~slipcop_ocp.branches.parameters.
    LAM_TOL`. The branch is that of ``slipcop-ocp continue`` (the same problem, engine and
    steps), without the stability monitor for a fold.

    Raises
    ------
    BoundaryFailed
        The start gait failed, or no such point before the branch ended.
    """
    parameter, config = problem.parameter, problem.config
    lo, hi = search or SEARCH_RANGES[parameter]
    lam0 = problem.value()
    if not lo <= lam0 <= hi:
        raise ConfigError(config.source, "--search", f"the start value {parameter}="
                          f"{lam0:.10g} lies outside [{lo:g}, {hi:g}]",
                          "a range containing the start value")
    start = problem.solver.solve(config)
    if not start.converged:
        raise BoundaryFailed(f"the start gait failed: {start.failure}")

    def stop(point):
        if is_special(point.special, point.data.get("kind"), kind):
            raise _Reached(point)

    try:
        branch = arclength.continuation(
            Unmonitored(problem) if kind == FOLD else problem, problem.adopt(start), lam0,
            lam_range=(lo, hi), direction=+1 if direction == "up" else -1, ds=0.01,
            ds_max=DS_MAX[parameter], max_points=SEED_MAX_POINTS, lam_tol=BRANCH_LAM_TOL,
            progress=stop)
    except _Reached as reached:
        return reached.point
    raise BoundaryFailed(f"the branch in {parameter} ({direction} from {lam0:.10g}) has no "
                         f"{kind} in [{lo:g}, {hi:g}]: it ended ({branch.stop_reason}) "
                         f"after {len(branch.points)} points")


def is_special(special, point_kind, kind: str) -> bool:
    """Whether a point (``special``, its ``kind``) is a seed of a curve of ``kind``: a
    branch point only of kind ``+1`` (a multiplier through +1 without a fold, where a
    symmetry can break), not one of the bordered determinant."""
    return special == kind and (kind != BRANCH_POINT or str(point_kind) == KIND_PLUS)


def period_one(problem, point) -> tuple:
    """``(problem, u)`` of the periodic cycle of a curve of period doublings at ``point``
    of ``problem``'s branch: ``problem`` itself for a periodic cycle (a full step, a
    stride); for the symmetric half step, the full step of the same config and parameter
    (``gait.cycle: step``, apex offset free), its gait the half step's at ``point``
    completed (:func:`~slipcop_ocp.codim2.held_step.completed_step`: the same gait, the
    full step's collocation) and corrected.

    Raises
    ------
    BoundaryFailed
        The full step refuses the config, or did not correct.
    """
    if problem.transcription.structure.periodic:
        return problem, point.u
    try:
        step, config, guess, half = completed_step(problem, point)
    except NotOffered as exc:
        raise BoundaryFailed(str(exc)) from None
    start = step.solver.solve(config, warm_start={"x": guess}) if guess is not None else half
    if not start.converged:
        raise BoundaryFailed(f"the full step of the period doubling at {problem.parameter}="
                             f"{point.lam:.10g} did not correct: {start.failure}")
    return step, step.adopt(start)


def _row_kind(row: dict) -> str:
    return f"{row.get('special') or 'regular'} {row.get('kind') or ''}".strip()


def from_run(directory, row: int, kind: str = FOLD) -> tuple[Config, str, str, float]:
    """The seed of a curve from a ``continue`` run's row of ``kind`` (a fold, a period
    doubling or a branch point of kind +1).

    Returns ``(config, first key, direction, value)``: the config of the gait of the row
    before the special point (the row after it for row 0), its stiffness as the guess,
    and the direction towards the point.

    Raises
    ------
    ConfigError
        No ``branch.csv`` in ``directory`` (``--from``), ``row`` not a row of ``kind``
        (``--row``), or its neighbour's gait unreadable.
    """
    table = Path(directory) / "branch.csv"
    if not table.is_file():
        raise ConfigError(directory, "--from", "has no branch.csv",
                          "the --out folder of a slipcop-ocp continue run")
    with open(table, newline="") as fh:
        rows = list(csv.DictReader(fh))
    folds = [i for i, r in enumerate(rows) if is_special(r.get("special"), r.get("kind"), kind)]
    if row not in folds:
        what = (f"row {row} is a {_row_kind(rows[row])} row" if 0 <= row < len(rows)
                else f"row {row} does not exist ({len(rows)} rows)")
        raise ConfigError(table, "--row", what, f"a {kind} row{_PLUS[kind]}: " + (
            ", ".join(map(str, folds)) if folds else "(the branch has none)"))
    near = row - 1 if row > 0 else row + 1
    path = Path(directory) / "gaits" / f"{near:04d}"
    try:
        gait = load_result(path)
    except ResultFileError as exc:
        raise ConfigError(path, "--from", f"the gait of row {near} cannot be read: "
                          f"{exc.problem}", "a complete continue run") from None
    raw = gait.config
    raw["stiffness"]["guess"] = float(gait.stiffness)
    config = from_dict(raw, source=path / "solution.json")
    fold, before = float(rows[row]["parameter_value"]), float(rows[near]["parameter_value"])
    return config, rows[row]["parameter"], "up" if fold > before else "down", fold


def seed_of(config_path, overrides, from_dir, row, keys, direction, search, kind=FOLD):
    """``(config, P1, P2, direction, search, the row's value or None)`` of the arguments
    of ``slipcop-ocp boundary``: ``CONFIG --parameters P1 P2`` or ``--from DIR --row N
    --parameters [P1] P2`` (:func:`from_run`, a row of ``kind``), refused with the option
    named (:class:`~slipcop_ocp.config.ConfigError`) before anything is solved."""
    search = tuple(search) if search else None
    if (config_path is None) == (from_dir is None):
        raise ConfigError("boundary", "<config> / --from", "give exactly one of CONFIG and "
                          "--from DIR", "CONFIG --parameters P1 P2, or --from DIR --row N "
                          "--parameters P2")
    if from_dir is None:
        if len(keys) != 2:
            raise ConfigError(config_path, "--parameters", f"got {' '.join(keys)}",
                              "P1 P2 (two keys) with CONFIG")
        if row is not None:
            raise ConfigError(config_path, "--row", "needs --from", "--from DIR --row N")
        return load_config(config_path, overrides), keys[0], keys[1], direction, search, None
    if kind not in KINDS:
        raise ConfigError(from_dir, "--kind", f"unknown kind {kind!r}", " | ".join(KINDS))
    if row is None:
        raise ConfigError(from_dir, "--row", "missing", f"the row of a {kind} of the run")
    if overrides:
        raise ConfigError(from_dir, "--set", "not with --from (the run's gait is the start)",
                          "CONFIG --set KEY=VALUE")
    config, first, direction, fold = from_run(from_dir, row, kind)
    if len(keys) > 2 or len(keys) == 2 and keys[0] != first:
        raise ConfigError(from_dir, "--parameters", f"got {' '.join(keys)}; the run is a "
                          f"branch in {first}", f"P2 (or {first} P2)")
    return config, first, keys[-1], direction, search, fold


def boundary(config: Config, first: str, second: str, lo: float, hi: float, *,
             kind: str = FOLD, direction: str = "up", search=None,
             max_points: int = 200, ds: float = CURVE_DS, ds_max: float = CURVE_DS_MAX,
             progress=None, solver: GaitSolver | None = None, located=None,
             targets=None) -> BoundaryResult:
    """Follow the curve of special points ``kind`` of ``config``'s branch in ``first``
    through ``second``.

    Parameters
    ----------
    config : Config
    first, second : str
        The branch's key (the special point's parameter) and the curve's (its range
        ``[lo, hi]``).
    lo, hi : float
        The curve is followed both ways from the seed until ``second`` leaves [lo, hi]
        (or a bound becomes active, or ``max_points`` per direction).
    kind : one of :data:`KINDS`
        ``"fold"``, ``"period_doubling"`` (a multiplier -1), ``"neimark_sacker"`` (a
        pair on the unit circle; ``kappa`` its real part, seeded from the judged
        multipliers), the last two followed on the full step (:func:`period_one`), or
        ``"branch_point"`` (a +1 symmetry breaking of the symmetric half step; followed
        on the held full step, :mod:`~slipcop_ocp.codim2.held_step`).
    direction, search : the first special point: direction and range of ``first`` to
        search (:func:`first_special`).
    ds, ds_max : the arclength steps along the curve.
    progress : callable, optional
        Called with every point of the curve.
    solver : GaitSolver, optional
        Reused when its structure fits the config's.
    located : arclength.Point, optional
        A special point ``kind`` already located on the branch in ``first`` of this
        config (e.g. a ``fold`` or ``period_doubling`` point of
        :func:`~slipcop_ocp.branches.trace` at the config's value of ``second``): the
        curve starts there, and no branch is traced to it (``direction`` and ``search``
        are then unused).
    targets : sequence of float, optional
        Values of ``second`` the curve lands on exactly each time it crosses them.

    Returns
    -------
    BoundaryResult

    Raises
    ------
    ConfigError
        Unknown kind, keys or direction, ``lo >= hi``, the config's value of ``second``
        outside [lo, hi].
    BoundaryFailed
        No special point to start from (for a branch point also: the held full step did
        not correct, or the +1 point breaks no symmetry).
    """
    t0 = time.perf_counter()
    source = config.source
    if kind not in KINDS:
        raise ConfigError(source, "--kind", f"unknown kind {kind!r}", " | ".join(KINDS))
    if (kind != FOLD and config.model == "slip_cop" and config.mu != 0
            and not config.stride):
        # the curve is the full step's (period_one), square only where xd returns by itself
        raise ConfigError(source, "--kind", f"{kind} of SLIP_COP mu = {config.mu}: "
                          "its full step is not a square system", f"fold, or {kind} "
                          "with SLIP or SLIP_COP mu = 0" + (" (or unequal legs: a stride)"
                                                            if kind == PERIOD_DOUBLING else ""))
    if kind == BRANCH_POINT and (config.stride or config.gait.cycle != "symmetric_step"):
        # the seed is a +1 of the symmetric half step, the curve that of its held full step
        raise ConfigError(source, "--kind", "branch_point needs the symmetric half step "
                          f"(gait.cycle: {config.gait.cycle}"
                          + (", unequal legs" if config.stride else "") + ")",
                          "gait.cycle: symmetric_step with equal legs")
    if direction not in ("up", "down"):
        raise ConfigError(source, "--direction", f"unknown direction {direction!r}",
                          "up | down")
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ConfigError(source, "--range", f"LO={lo:g} must be below HI={hi:g}", "LO < HI")
    if search is not None and not search[0] < search[1]:
        raise ConfigError(source, "--search", f"LO1={search[0]:g} must be below "
                          f"HI1={search[1]:g}", "LO1 < HI1")
    # the keys and the start value are checked before anything is built or solved
    allowed = STRIDE_CONTINUATION_PARAMETERS if config.stride else CONTINUATION_PARAMETERS
    lam2 = ParameterPair(config, first, second, allowed).value()
    if not lo <= lam2 <= hi:
        raise ConfigError(source, "--range", f"the start value {second}={lam2:.10g} lies "
                          f"outside [{lo:g}, {hi:g}]", "a range containing the start value")
    problem = branch_problem(config, first, solver)
    point = first_special(problem, direction, search, kind) if located is None else located
    try:
        base, u = {FOLD: lambda: (problem, point.u),
                   PERIOD_DOUBLING: lambda: period_one(problem, point),
                   NEIMARK_SACKER: lambda: period_one(problem, point),
                   BRANCH_POINT: lambda: held_start(problem, point)}[kind]()
        curve = CurveProblem(base, second, u, point.lam, kind)
        x0 = curve.x0
        if kind == BRANCH_POINT:  # the full step's own symmetry breaking, or a refusal
            x0 = held_located(curve, x0, lam2, point.lam)
    except HeldStepFailed as exc:
        raise BoundaryFailed(str(exc)) from None
    t_seed = time.perf_counter() - t0
    seed = {"first_value": point.lam, "second_value": lam2, "stiffness": base.stiffness(u),
            **({"kappa": float(x0[-1])} if kind == NEIMARK_SACKER else {})}
    halves = []
    for sign in (-1, +1):
        curve.reset()

        def step(point):
            curve.update(point.u, point.lam)
            if progress is not None:
                progress(point)

        halves.append(arclength.continuation(
            curve, x0, lam2, lam_range=(lo, hi), direction=sign, ds=ds, ds_max=ds_max,
            max_points=max_points, lam_tol=LAM_TOL, branch_points=False, targets=targets,
            progress=step))
    branch = arclength.Branch.join(*halves)
    t_curve = time.perf_counter() - t0 - t_seed
    result = BoundaryResult(kind=kind, first=first, second=second, seed=seed, branch=branch,
                            problem=curve, notes=list(branch.notes),
                            seed_time_s=t_seed, curve_time_s=t_curve)
    result.rows = [curve_row(curve, i, point) for i, point in enumerate(branch.points)]
    result.rows_time_s = time.perf_counter() - t0 - t_seed - t_curve
    result.wall_time_s = time.perf_counter() - t0
    return result


def curve_row(curve: CurveProblem, i: int, point) -> dict:
    """The row of a point of a curve (:data:`CURVE_COLUMNS`)."""
    x, lam2 = np.asarray(point.u, float), float(point.lam)
    u, lam1, extra = curve.split(x)
    base = curve.slice(lam2)
    gait = base.gait(u, lam1)
    fold = curve.point_data(x, lam2)
    # the codimension-2 tests as the engine evaluated them at the point (a curve of folds);
    # a point it did not evaluate (a failed end) has them evaluated here
    events = point.data.get("events")
    if events is None:
        events = {special: value for special, _, value in curve.events(x, lam2)}
    mu = (np.array([complex(re, im) for re, im in gait.floquet_multipliers])
          if gait.floquet_multipliers is not None else None)
    nontrivial = None if mu is None else remove_trivial(mu, curve.trivial_multipliers)
    ver = gait.verification or {}
    note = point.data.get("note", "")
    if not gait.converged:
        note = (note + "; " if note else "") + f"gait not verified: {gait.failure}"
    durations = durations_row(gait.phase_durations)
    return {
        "index": i, "first": curve.base.parameter, "first_value": lam1,
        "second": curve.parameter, "second_value": lam2, "status": point.status,
        "special": point.special or "", "kind": point.data.get("kind", "") if point.special
        else "", "margin": point.data.get("margin", ""),
        "stiffness": curve.base.stiffness(u), "cop_speed_apex": gait.cop_speed_apex,
        "cop_speed_touchdown": gait.cop_speed_touchdown,
        # a free unknown of the full step and the stride; 0 by construction otherwise
        "apex_offset": (gait.apex_offset if "apex_offset" in base.solver.unknown_scalars
                        else None), **durations,
        "g": fold["g"], "sigma_min": fold["sigma_min"],
        "sigma_min_relative": fold["sigma_min"] / fold["sigma_max"],
        "base_sigma_min_relative": fold["base_sigma_min_relative"],
        "tangent_first": fold["tangent_lam1"],
        "cusp_coefficient": events.get(CUSP, ""),
        "transversality": events.get(FOLD_BRANCH_POINT, ""),
        "kappa": float(extra[0]) if curve.kind == NEIMARK_SACKER else "",
        "asymmetric_slope": (asymmetric_slope(curve, x, lam2) if curve.kind == BRANCH_POINT
                             else ""),
        "residual_norm": fold["residual_norm"],
        "max_floquet_modulus": ("" if nontrivial is None or nontrivial.size == 0
                                else float(np.max(np.abs(nontrivial)))),
        "multipliers": "" if mu is None else " ".join(f"{m:.10g}" for m in mu),
        "multiplier_nearest_minus_one": ("" if mu is None
                                         else f"{mu[np.argmin(np.abs(mu + 1.0))]:.12g}"),
        "gait_status": gait.status,
        "periodicity_residual": ver.get("periodicity_residual", ""),
        "iterations": point.iterations, "ds": point.ds, "note": note}


__all__ = ["BoundaryFailed", "BoundaryResult", "CURVE_COLUMNS", "KINDS", "SEARCH_RANGES",
           "Unmonitored",
           "boundary", "branch_problem", "curve_row", "first_special", "from_run",
           "period_one", "seed_of"]
