"""Command line: a thin layer over the Python API.

Exit codes: 0 success, 1 a gait/check failed, 2 bad input (nothing written): a config,
an output folder that cannot be written or holds results, a saved file that cannot be
read. No user error ends in a traceback.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import warnings
from pathlib import Path

from .cli_branches import (
    _add_atlas_args,
    _add_boundary_args,
    _add_continue_args,
    _add_regions_args,
    cmd_atlas,
    cmd_boundary,
    cmd_continue,
    cmd_regions,
)
from .cli_common import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, add_config_args, output_dir
from .config import (
    ConfigError,
    load_config,
    package_data_dir,
    shipped_configs,
    shipped_configs_dir,
    writable_dir,
)
from .gait_text import gait_summary
from .result import RESULT_FILES
from .walking_domain import SPEED_CLASSES_MPS


def _add_solve_args(p):
    add_config_args(p)
    p.add_argument("--overwrite", action="store_true",
                   help="replace solution.json and trajectory.csv of an existing run folder")


def _check_run_folder(out: Path, overwrite: bool) -> None:
    """Refuse a run folder holding results (unless ``overwrite``), then check it is
    writable; both before anything is solved."""
    held = [name for name in RESULT_FILES if (out / name).exists()]
    if held and not overwrite:
        raise ConfigError(out, "--out", f"holds {' and '.join(held)} (a gait was saved "
                          "here)", "another --out, or --overwrite to replace them")
    writable_dir(out)


def speed_hint(config) -> str | None:
    """Why a gait may not exist: an apex speed outside the paper's walking speeds (the
    range of its Table 2 relations), or None inside it."""
    scale = math.sqrt(config.physical.gravity_mps2 * config.physical.leg_length_m)
    lo, hi = SPEED_CLASSES_MPS[0][1], SPEED_CLASSES_MPS[-1][2]
    v = config.apex.speed * scale
    if lo <= v <= hi:
        return None
    return (f"apex.speed {config.apex.speed:g} is {v:.3g} m/s (L0 = "
            f"{config.physical.leg_length_m:g} m), outside the walking speeds the model and "
            f"its Table 2 relations describe ({lo:g}-{hi:g} m/s: apex.speed "
            f"{lo / scale:.3f}-{hi / scale:.3f}); a walking gait may not exist there")


def _solve_and_save(args, solve_one) -> int:
    config = load_config(args.config, args.overrides)
    out = output_dir(args, config)
    _check_run_folder(out, args.overwrite)
    result = solve_one(config)
    result.save(out, overwrite=args.overwrite)
    print(gait_summary(result))
    written = [out / name for name in RESULT_FILES if (out / name).exists()]
    print("wrote " + " and ".join(map(str, written)))
    hint = None if result.converged else speed_hint(config)
    if hint:
        print(f"slipcop-ocp: hint: {hint}", file=sys.stderr)
    return EXIT_OK if result.converged else EXIT_FAILED


def cmd_solve(args) -> int:
    from .solver import solve

    return _solve_and_save(args, solve)


def cmd_shoot(args) -> int:
    from .shooting import shoot

    return _solve_and_save(args, shoot)


def _add_verify_args(p):
    p.add_argument("path", help="a solution.json, a run folder, or a folder of them "
                                "(searched recursively)")


def cmd_verify(args) -> int:
    """Exit 0 all passed, 1 some failed verification, 2 some file could not be read (every
    file is still reported)."""
    from .result import ResultFileError
    from .verify import saved_results, verification_report, verify_saved

    paths = saved_results(args.path)
    if not paths:
        raise ConfigError(args.path, "<path>", "no solution.json found",
                          "a solution.json or a folder holding them")
    failed, unreadable = 0, []
    for path in paths:
        print(f"{path}:")
        try:
            result, ver = verify_saved(path)
        except ResultFileError as exc:
            print(f"  unreadable: {exc}")
            unreadable.append((path, exc))
            continue
        print(verification_report(result, ver))
        failed += not ver["passed"]
    readable = len(paths) - len(unreadable)
    if len(paths) > 1:
        print(f"{readable - failed} of {len(paths)} passed, {failed} failed, "
              f"{len(unreadable)} unreadable")
    if unreadable:
        print(f"slipcop-ocp: error: {len(unreadable)} of {len(paths)} file(s) could not be "
              "read:", file=sys.stderr)
        for path, exc in unreadable:
            print(f"  {path}: {exc.problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_OK if failed == 0 else EXIT_FAILED


def _add_compare_args(p):
    for name in ("a", "b"):
        p.add_argument(name, help="a solution.json, a folder of them (recursive), a sweep "
                                  "table CSV or a minimal shooting CSV (slipcop-ocp help "
                                  "shooting)")
    p.add_argument("--out", default="runs/compare",
                   help="folder for compare.csv and compare.png (default: runs/compare)")
    p.add_argument("--decimals", type=int, default=6,
                   help="match apex speed and height after rounding to this many decimals")


def cmd_compare(args) -> int:
    from .compare import compare, format_table, write_comparison

    comp = compare(args.a, args.b, decimals=args.decimals)
    writable_dir(args.out)
    print(format_table(comp))
    table, figure = write_comparison(comp, args.out)
    print(f"wrote {table}" + (f" and {figure}" if comp.rows else ""))
    return EXIT_OK if comp.rows else EXIT_FAILED


def _add_sweep_args(p):
    add_config_args(p)
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="worker processes, one continuation line each (default: all cores)")
    p.add_argument("--resume", action="store_true",
                   help="continue the sweep in --out: points already in sweep.csv are kept")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the lines on a Dask distributed scheduler (pip install "
                        "'slipcop_ocp[dask]')")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def cmd_sweep(args) -> int:
    from .sweep import sweep

    config = load_config(args.config, args.overrides)
    out = output_dir(args, config)
    if out.exists() and not out.is_dir():
        raise ConfigError(out, "--out", "exists and is not a folder",
                          "a folder that can be created and written")
    try:
        report = sweep(config, out, jobs=args.jobs, resume=args.resume,
                       scheduler=args.scheduler, progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"slipcop-ocp: interrupted; finished rows are in {out / 'sweep.csv'}; "
              "continue with --resume", file=sys.stderr)
        return 130
    if report.dropped_rows:
        print(f"slipcop-ocp: resume: dropped {report.dropped_rows} damaged row(s) of "
              f"{out / 'sweep.csv'} and solved those points again", file=sys.stderr)
    if report.retried_rows:
        print(f"slipcop-ocp: resume: solved again {report.retried_rows} row(s) whose "
              "worker process was lost", file=sys.stderr)
    print(report.summary, end="")
    print(f"wall time {report.wall_time_s:.1f} s; wrote {out / 'sweep.csv'} "
          f"({len(report.rows)} rows) and {out / 'gaits'}")
    return EXIT_FAILED if report.errors or not report.converged else EXIT_OK


def _add_report_args(p):
    p.add_argument("sweep_dir", metavar="SWEEP_DIR", help="folder written by slipcop-ocp sweep")
    p.add_argument("--out", help="folder for report.md and the figures "
                                 "(default: SWEEP_DIR/report)")
    p.add_argument("--no-continuation", action="store_true",
                   help="Fig. 5 and its claims from the sweep's height grid only (skips "
                        "tracing the Table 1 gaits' height branches to the ends of "
                        "(sin theta0, 1))")


def cmd_report(args) -> int:
    from .report import PartialSweepWarning, read_sweep, write_report

    read_sweep(args.sweep_dir)  # a missing, empty or damaged table: write nothing
    if args.out:
        writable_dir(args.out)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PartialSweepWarning)
        path = write_report(args.sweep_dir, args.out,
                            continuation=not args.no_continuation)
    for w in caught:
        if issubclass(w.category, PartialSweepWarning):
            print(f"slipcop-ocp: warning: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    print(f"wrote {path} and its figures (PNG and PDF) in {path.parent}")
    return EXIT_OK


def _add_configs_args(p):
    p.add_argument("--copy", nargs=2, metavar=("NAME", "DIR"),
                   help="copy the shipped config NAME into folder DIR (to edit it)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace DIR/NAME.yaml if it exists")


def _first_comment(path: Path) -> str:
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""


def cmd_configs(args) -> int:
    """List the shipped configs, or copy one (``--copy NAME DIR``)."""
    shipped = shipped_configs()
    if not args.copy:
        width = max(map(len, shipped))
        for name, path in shipped.items():
            print(f"{name:<{width}}  {_first_comment(path)}")
        print(f"\nfrom {shipped_configs_dir()}; run one by name (slipcop-ocp solve "
              "table1_slip) or copy it: slipcop-ocp configs --copy NAME DIR")
        return EXIT_OK
    name, folder = args.copy
    name = name.removesuffix(".yaml")
    if name not in shipped:
        raise ConfigError("--copy", "NAME", f"no shipped config {name!r}", ", ".join(shipped))
    target = Path(folder) / f"{name}.yaml"
    if target.exists() and not args.overwrite:
        raise ConfigError(target, "--copy", "exists", "another DIR, or --overwrite")
    writable_dir(folder, "--copy DIR")
    shutil.copyfile(shipped[name], target)
    print(f"wrote {target}")
    return EXIT_OK


def help_topics() -> dict:
    """``{topic: path}``: the documentation shipped with the package (``docs/*.md``)."""
    return {p.stem: p for p in sorted(package_data_dir("docs").glob("*.md"))}


def _add_help_args(p):
    p.add_argument("topic", nargs="?", help="a topic (without one: the list of topics)")


def cmd_help(args) -> int:
    """Print a documentation page shipped with the package (e.g. ``help config``: every
    config key, its default, what is allowed and what it means)."""
    topics = help_topics()
    if args.topic is None:
        width = max(map(len, topics))
        for name, path in topics.items():
            title = path.read_text().split("\n", 1)[0].lstrip("# ")
            print(f"{name:<{width}}  {title}")
        print("\nslipcop-ocp help TOPIC prints one (Markdown)")
        return EXIT_OK
    if args.topic not in topics:
        raise ConfigError("help", "TOPIC", f"unknown topic {args.topic!r}", ", ".join(topics))
    print(topics[args.topic].read_text(), end="")
    return EXIT_OK


COMMANDS = {
    "solve": (cmd_solve, "solve one periodic gait of a config by direct collocation",
              _add_solve_args),
    "shoot": (cmd_shoot, "find one periodic gait of a config by shooting (the baseline)",
              _add_solve_args),
    "verify": (cmd_verify, "re-simulate saved gaits and check that they are limit cycles",
               _add_verify_args),
    "compare": (cmd_compare, "compare two sets of gaits matched by condition",
                _add_compare_args),
    "sweep": (cmd_sweep, "continuation study over walking speeds and apex heights "
              "(slipcop-ocp help sweep)", _add_sweep_args),
    "continue": (cmd_continue, "follow a branch of gaits in one parameter by pseudo-arclength "
                 "continuation, through folds (slipcop-ocp help continue)",
                 _add_continue_args),
    "boundary": (cmd_boundary, "follow a curve of folds (the boundary where gaits exist) in "
                 "two parameters (slipcop-ocp help regions)", _add_boundary_args),
    "regions": (cmd_regions, "map where the gaits of a config's branch exist and are stable "
                "in two parameters: lines, curves, a checked region table (slipcop-ocp "
                "help regions)", _add_regions_args),
    "atlas": (cmd_atlas, "a branch and every branch leaving it at branch points and period "
              "doublings, recursively: the gait atlas (slipcop-ocp help atlas)",
              _add_atlas_args),
    "report": (cmd_report, "gait metrics against experiment and the paper's figures "
               "for a sweep folder (slipcop-ocp help metrics)", _add_report_args),
    "configs": (cmd_configs, "list the shipped configs, or copy one to edit it",
                _add_configs_args),
    "help": (cmd_help, "print a documentation page (help config: every config key)",
             _add_help_args),
}


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="slipcop-ocp",
        description="Periodic walking gaits of SLIP and SLIP_COP by direct collocation.")
    parser.add_argument("--version", action="version", version=f"slipcop_ocp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (func, help_text, add_args) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        add_args(p)
        p.set_defaults(func=func)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"slipcop-ocp: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # a file or folder the user named that cannot be used
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"slipcop-ocp: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("slipcop-ocp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
