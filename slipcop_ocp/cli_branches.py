"""The commands of branches: ``continue``, ``boundary`` and ``atlas`` (a thin layer over
:mod:`slipcop_ocp.branches`, :mod:`slipcop_ocp.codim2` and :mod:`slipcop_ocp.atlas`,
imported when a command runs, so that ``slipcop-ocp --help`` stays fast)."""

from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

from tqdm import tqdm

from .cli_common import EXIT_FAILED, EXIT_OK, add_config_args, output_dir
from .config import ConfigError, load_config, writable_dir
from .result import write_provenance


def _add_continue_args(p):
    add_config_args(p)
    p.add_argument("--parameter", required=True, metavar="KEY",
                   help="config key to continue in: apex.speed | apex.height | "
                        "touchdown_angle_deg | cop.apex_speed | legs.left.stiffness_scale "
                        "(stride gaits; slipcop-ocp help continue)")
    p.add_argument("--range", required=True, nargs=2, type=float, metavar=("LO", "HI"),
                   help="the branch stops where the parameter leaves [LO, HI]")
    p.add_argument("--direction", default="up", help="up | down | both (default: up)")
    p.add_argument("--max-points", type=int, default=200, metavar="N",
                   help="at most N points per direction (default: 200)")
    p.add_argument("--method", default="collocation",
                   help="collocation (default) or shooting (the shooting solver's own "
                        "corrector; step gaits only)")
    p.add_argument("--target", dest="targets", type=float, action="append", default=[],
                   metavar="VALUE", help="a parameter value to land on exactly (repeatable)")
    p.add_argument("--switch", action="store_true",
                   help="also follow every branch leaving this one: the other branch "
                        "through every crossing branch point, into OUT/switched-NNNN/; the "
                        "period-2 stride branch of equal legs at every period doubling (a "
                        "multiplier -1), into OUT/period2-NNNN/; on a symmetric step "
                        "branch the asymmetric full steps at every +1 branch point, into "
                        "OUT/asymmetric-NNNN/ (NNNN: the special point's row)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace branch.csv, branch.png and gaits/ in an existing --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _summary(result) -> str:
    specials = {}
    for row in result.rows:
        if row["special"]:
            specials[row["special"]] = specials.get(row["special"], 0) + 1
    return (f"{len(result.rows)} points, stop: {', '.join(result.branch.stop_reasons)}; "
            f"special points: {specials or 'none'}; {result.wall_time_s:.1f} s")


def _check_range(bounds, targets) -> None:
    """``--range LO HI``: finite numbers (a branch never ends at infinity); every
    ``--target`` inside it (one outside is never landed on)."""
    lo, hi = bounds
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ConfigError("--range", "range", f"{lo:g} {hi:g} is not finite",
                          "two finite numbers LO < HI")
    for value in targets:
        if not (math.isfinite(value) and lo <= value <= hi):
            raise ConfigError("--target", "target", f"{value:g} is outside --range "
                              f"[{lo:g}, {hi:g}]", "a value in [LO, HI]")


class RangeBar:
    """The progress of a branch: the part of the parameter range ``[lo, hi]`` its points
    have covered, from the start value towards ``hi`` (``up``), ``lo`` (``down``) or both.

    A branch that stops early (a fold, a failed step, ``--max-points``) ends below 100 %.
    The bar is drawn only on a terminal (tqdm's ``disable=None``): a log gets no
    carriage-return lines.
    """

    def __init__(self, lo, hi, direction, parameter, disable=False, desc="continue"):
        self.lo, self.hi, self.direction, self.parameter = lo, hi, direction, parameter
        self.start = self.low = self.high = None
        self.bar = tqdm(total=hi - lo, desc=desc, disable=True if disable else None,
                        dynamic_ncols=True, unit=parameter,
                        bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} {unit} {postfix}")

    def update(self, lam, special=None):
        lam = min(max(float(lam), self.lo), self.hi)
        if self.start is None:  # the first point is the start gait
            self.start = self.low = self.high = lam
            self.bar.total = {"up": self.hi - lam, "down": lam - self.lo}.get(
                self.direction, self.hi - self.lo)
        self.low, self.high = min(self.low, lam), max(self.high, lam)
        covered = {"up": self.high - self.start, "down": self.start - self.low}.get(
            self.direction, self.high - self.low)
        self.bar.n = covered
        self.bar.set_postfix_str(f"{self.parameter}={lam:.6g}"
                                 + (f" {special}" if special else ""))

    def close(self):
        self.bar.close()


def _held_folder(out: Path, overwrite: bool, what: str) -> bool:
    """Whether ``--out`` holds files; refused (ConfigError) unless ``overwrite``, and
    always if it is a file."""
    if out.exists() and not out.is_dir():
        raise ConfigError(out, "--out", "exists and is not a folder",
                          "a folder that can be created and written")
    held = out.is_dir() and any(out.iterdir())
    if held and not overwrite:
        raise ConfigError(str(out), "--out", f"exists and is not empty; pass --overwrite to "
                          f"replace {what}", "a new or empty folder")
    return held


def _traced(bar, run):
    """``run()`` (a trace or an atlas) with its progress ``bar`` closed after it, its
    notes printed; None, after saying why, if its start gait failed."""
    try:
        result = run()
    finally:
        bar.close()
    for note in result.notes:
        print(f"note: {note}")
    if not result.ok:
        print(f"slipcop-ocp: the start gait failed: {result.start.failure}", file=sys.stderr)
        return None
    return result


def cmd_continue(args) -> int:
    from .branches import branch_figure, overview_figure, trace
    from .period_doubling import NotOffered
    from .switching import SWITCH_NAMES, follow_switch, switch_points

    _check_range(args.range, args.targets)
    config = load_config(args.config, args.overrides)
    out = Path(args.out) if args.out else output_dir(args, config) / "continue"
    if _held_folder(out, args.overwrite, "its branch"):
        shutil.rmtree(out / "gaits", ignore_errors=True)
        for name in SWITCH_NAMES:
            for old in out.glob(f"{name}-*"):
                shutil.rmtree(old, ignore_errors=True)
        (out / "overview.png").unlink(missing_ok=True)
    lo, hi = args.range
    bar = RangeBar(lo, hi, args.direction, args.parameter, disable=args.no_progress)

    def progress(point):
        bar.update(point.lam, point.special)

    result = _traced(bar, lambda: trace(
        config, args.parameter, lo, hi, direction=args.direction, max_points=args.max_points,
        method=args.method, targets=args.targets or None, progress=progress))
    if result is None:
        return EXIT_FAILED
    table = result.save(out)
    write_provenance(out)
    branch_figure(result).savefig(out / "branch.png", dpi=120)
    print(_summary(result))
    print(f"wrote {table}, {out / 'branch.png'} and {out / 'gaits'}")
    if args.switch:
        followed = []  # (name, row, branch) for the overview figure
        for i, name in switch_points(result):
            try:
                other = follow_switch(result, i, name, max_points=args.max_points)
            except NotOffered as exc:
                print(f"note: no {name} branch at row {i}: {exc}")
                continue
            for note in other.notes:
                print(f"note: {note}")
            if not other.ok:
                continue
            folder = out / f"{name}-{i:04d}"
            table = other.save(folder)
            write_provenance(folder)
            branch_figure(other, kind=name).savefig(folder / "branch.png", dpi=120)
            followed.append((name, i, other))
            print(f"{name} at row {i}: {_summary(other)}; wrote {table}")
        overview_figure(result, followed).savefig(out / "overview.png", dpi=120)
        print(f"wrote {out / 'overview.png'} (the branch and the {len(followed)} followed "
              "from it)")
    return EXIT_OK


def _add_boundary_args(p):
    p.add_argument("config", nargs="?", help="YAML config file or shipped config name: the "
                   "curve starts at the first special point of --kind of its gait's branch "
                   "in P1 (or --from)")
    p.add_argument("--from", dest="from_dir", metavar="DIR",
                   help="start at a row of --kind of the continue run in DIR instead")
    p.add_argument("--row", type=int, metavar="N", help="with --from: the row (a row of "
                   "--kind: fold, period_doubling, neimark_sacker, or branch_point of kind "
                   "+1)")
    p.add_argument("--kind", default="fold", help="the special point followed: fold (the "
                   "default) | period_doubling (a Floquet multiplier -1) | neimark_sacker "
                   "(a pair on the unit circle), both followed on the full step | "
                   "branch_point (a +1 symmetry breaking of the symmetric half step, "
                   "followed on the held full step)")
    p.add_argument("--parameters", nargs="+", required=True, metavar="KEY",
                   help="P1 P2: the branch's key (whose special point is followed) and the "
                        "curve's; with --from only P2 (P1 is the run's parameter)")
    p.add_argument("--range", required=True, nargs=2, type=float, metavar=("LO2", "HI2"),
                   help="the curve is followed both ways until P2 leaves [LO2, HI2]")
    p.add_argument("--direction", default="up",
                   help="up | down: the direction of P1 in which the first special point "
                        "is searched (default: up; --from: towards the row)")
    p.add_argument("--search", nargs=2, type=float, metavar=("LO1", "HI1"),
                   help="the range of P1 searched for the first special point (default: "
                        "wide)")
    p.add_argument("--max-points", type=int, default=200, metavar="N",
                   help="at most N points per direction of the curve (default: 200)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a config key (with CONFIG)")
    p.add_argument("--out", help="output folder (default: runs/<config name>/boundary)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace curve.csv and curve.png in an existing --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def cmd_boundary(args) -> int:
    from .codim2.boundary import BoundaryFailed, boundary, seed_of

    config, first, second, direction, search, fold = seed_of(
        args.config, args.overrides, args.from_dir, args.row, args.parameters,
        args.direction, args.search, args.kind)
    if args.out:
        out = Path(args.out)
    elif args.from_dir:
        out = Path(args.from_dir) / f"boundary-{args.row:04d}"
    else:
        out = output_dir(args, config) / "boundary"
    if out.exists() and any(out.iterdir()) and not args.overwrite:
        raise ConfigError(str(out), "--out", "exists and is not empty; pass --overwrite to "
                          "replace its curve", "a new or empty folder")
    if out.exists() and not out.is_dir():
        raise ConfigError(str(out), "--out", "exists and is not a folder", "a folder")
    if args.max_points < 1:
        raise ConfigError(config.source, "--max-points", f"got {args.max_points}",
                          "an integer >= 1")
    lo, hi = args.range
    bar = RangeBar(lo, hi, "both", second, disable=args.no_progress)
    try:
        result = boundary(config, first, second, lo, hi, kind=args.kind,
                          direction=direction, search=search, max_points=args.max_points,
                          progress=lambda point: bar.update(point.lam, point.special))
    except BoundaryFailed as exc:
        print(f"slipcop-ocp: no curve: {exc}", file=sys.stderr)
        return EXIT_FAILED
    finally:
        bar.close()
    for note in result.notes:
        print(f"note: {note}")
    seed = result.seed
    if fold is not None and abs(seed["first_value"] - fold) > 1e-6:
        print(f"note: the {args.kind} found ({first}={seed['first_value']:.10g}) is not the "
              f"row's ({fold:.10g})")
    writable_dir(out)
    table = result.save(out)
    write_provenance(out)
    verified = sum(r["gait_status"] == "converged" for r in result.rows)
    values = result.column("second_value")
    what = result.kind.replace("_", " ")
    print(f"curve of {what}s of the {first} branch in {second}: {len(result.rows)} "
          f"points over {second} {values.min():.6g}..{values.max():.6g} (seed {first}="
          f"{seed['first_value']:.10g}, {second}={seed['second_value']:.10g}, "
          f"k={seed['stiffness']:.6g}); {verified} verified; ends: "
          f"{', '.join(result.branch.stop_reasons)}")
    print(f"wrote {table}, {out / 'curve.png'} and {out / 'provenance.json'}")


def _add_atlas_args(p):
    add_config_args(p)
    p.add_argument("--parameter", required=True, metavar="KEY",
                   help="config key to continue in: apex.speed | apex.height | "
                        "touchdown_angle_deg | cop.apex_speed (slipcop-ocp help atlas)")
    p.add_argument("--range", required=True, nargs=2, type=float, metavar=("LO", "HI"),
                   help="every branch stops where the parameter leaves [LO, HI]")
    p.add_argument("--depth", type=int, default=2, metavar="D",
                   help="switches from the config's branch to follow (default: 2; 0: that "
                        "branch only)")
    p.add_argument("--max-points", type=int, default=100, metavar="N",
                   help="at most N points per direction of a branch (default: 100)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the atlas files in an existing non-empty --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")


class BranchBars:
    """One :class:`RangeBar` per branch of an atlas, opened at the branch's first point
    and closed when the next branch starts (``progress(key, point)`` of
    :func:`slipcop_ocp.atlas.atlas`)."""

    def __init__(self, lo, hi, parameter, disable=False):
        self.lo, self.hi, self.parameter, self.disable = lo, hi, parameter, disable
        self.key, self.bar = None, None

    def __call__(self, key, point):
        if key != self.key:
            self.close()
            parent, row, name = key
            desc = "branch" if parent is None else f"{name} from {parent}:{row}"
            self.key = key
            self.bar = RangeBar(self.lo, self.hi, "both", self.parameter,
                                disable=self.disable, desc=desc)
        self.bar.update(point.lam, point.special)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def cmd_atlas(args) -> int:
    from .atlas import atlas

    _check_range(args.range, [])
    config = load_config(args.config, args.overrides)
    if args.depth < 0:
        raise ConfigError("--depth", "depth", f"got {args.depth}", "an integer >= 0")
    out = Path(args.out) if args.out else output_dir(args, config) / "atlas"
    _held_folder(out, args.overwrite, "its atlas")
    lo, hi = args.range
    bars = BranchBars(lo, hi, args.parameter, disable=args.no_progress)
    result = _traced(bars, lambda: atlas(config, args.parameter, lo, hi, depth=args.depth,
                                         max_points=args.max_points, progress=bars))
    if result is None:
        return EXIT_FAILED
    writable_dir(out)
    paths = result.save(out)
    for b in result.branches:
        origin = "" if b.parent_id is None else f" from branch {b.parent_id} row {b.origin}"
        print(f"branch {b.branch_id}: {b.cycle}{origin}: {_summary(b.result)}")
    print(f"{len(result.branches)} branches, {len(result.specials)} special points; "
          f"{result.wall_time_s:.1f} s; wrote "
          + ", ".join(str(paths[n]) for n in ("atlas.csv", "specials.csv", "atlas.json",
                                               "atlas.png")))
    return EXIT_OK


def _add_regions_args(p):
    add_config_args(p)
    p.add_argument("--parameters", nargs="+", required=True, metavar="KEY",
                   help="P1 P2: the lines' key (a branch in P1 at a few values of P2) and "
                        "the curves' (slipcop-ocp help regions)")
    p.add_argument("--range", nargs=4, type=float, metavar=("LO1", "HI1", "LO2", "HI2"),
                   help="the plane (default: the paper's domain: apex.speed over the "
                        "speed classes 0.70-2.19 m/s, apex.height from sin(theta0) to 1)")
    p.add_argument("--lines", type=int, default=None, metavar="N",
                   help="one-parameter lines across P2's range (default: 4)")
    p.add_argument("--cells", type=int, nargs=2, default=None, metavar=("N1", "N2"),
                   help="the reference grid of regions.csv (default: 10 8)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the map's files in an existing non-empty --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


class StageBar:
    """One bar over a region map's lines and cells (``progress(stage, done, total)`` of
    :func:`slipcop_ocp.regions.regions`), the curves counted in its postfix; its ETA is
    tqdm's."""

    def __init__(self, lines, cells, disable=False):
        self.lines = lines
        self.bar = tqdm(total=lines + cells, desc="regions", unit="step",
                        disable=True if disable else None, dynamic_ncols=True)

    def __call__(self, stage, done, total):
        self.bar.n = done if stage == "lines" else self.lines + (done if stage == "cells"
                                                                 else 0)
        self.bar.set_postfix_str(f"{stage} {done}" + (f"/{total}" if total else ""))

    def close(self):
        self.bar.close()


def cmd_regions(args) -> int:
    from .regions import CELLS, N_LINES, regions
    from .regions.map import check_ranges

    config = load_config(args.config, args.overrides)
    if len(args.parameters) != 2:
        raise ConfigError(config.source, "--parameters", f"got {' '.join(args.parameters)}",
                          "P1 P2 (two keys)")
    first, second = args.parameters
    ranges = None if args.range is None else (tuple(args.range[:2]), tuple(args.range[2:]))
    ranges = check_ranges(config, first, second, ranges)
    n_lines = N_LINES if args.lines is None else args.lines
    cells = CELLS if args.cells is None else tuple(args.cells)
    for option, values in (("--lines", (n_lines,)), ("--cells", cells)):
        if min(values) < 1:
            raise ConfigError(config.source, option, f"got {' '.join(map(str, values))}",
                              "integers >= 1")
    out = Path(args.out) if args.out else output_dir(args, config) / "regions"
    _held_folder(out, args.overwrite, "its region map")
    bar = StageBar(n_lines, cells[0] * cells[1], disable=args.no_progress)
    try:
        result = regions(config, first, second, ranges, n_lines=n_lines, cells=cells,
                         progress=bar)
    finally:
        bar.close()
    for line in result.lines:
        if not line.ok:
            print(f"note: line {line.index} ({second}={line.second_value:.6g}): "
                  f"{line.status}")
    for c in result.curves:
        if not c.ok:
            print(f"note: curve {c.index} ({c.kind} of line {c.line} row {c.row}): "
                  f"{c.status}")
    writable_dir(out)
    for old in out.glob("curve-*.csv"):
        old.unlink()
    paths = result.save(out)
    write_provenance(out)
    cells_done = [r for r in result.cells if r["agrees"]]
    print(f"{sum(ln.ok for ln in result.lines)} of {len(result.lines)} lines, "
          f"{sum(c.ok for c in result.curves)} of {len(result.curves)} curves, "
          f"{sum(r['agrees'] == 'yes' for r in cells_done)} of {len(cells_done)} cell "
          f"centres confirmed by a direct solve; {result.times['wall_s']:.1f} s")
    print("stages: " + " ".join(f"{k}={v:.3f}" for k, v in result.times.items()))
    print("wrote " + ", ".join(str(p) for p in paths.values())
          + f" and {out / 'provenance.json'}")
    return EXIT_OK
