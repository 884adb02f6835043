"""Command line: a thin layer over the Python API.

Exit codes: 0 success, 1 a gait/check failed, 2 bad input (nothing written).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .config import ConfigError, load_config

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _add_config_args(p):
    p.add_argument("config", help="YAML config file (see docs/config.md)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE",
                   help="override a config key, e.g. --set apex.height=0.99 (repeatable; "
                        "validated like the file)")
    p.add_argument("--out", help="output folder (default: output.dir or runs/<config name>)")


def output_dir(args, config) -> Path:
    if args.out:
        return Path(args.out)
    if config.output.dir:
        return Path(config.output.dir)
    return Path("runs") / Path(args.config).stem


def gait_summary(result) -> str:
    mu = "" if result.mu is None else f" mu={result.mu}"
    line = (f"{result.method} {result.model}{mu} apex_speed={result.apex_speed:g} "
            f"apex_height={result.apex_height:g}: {result.status} ({result.solver_status}, "
            f"{result.iterations} it, {result.solve_time_s:.3f} s) k={result.stiffness:.6f}")
    if result.model == "slip_cop":
        line += (f" fd_apex={result.cop_speed_apex:.6f} "
                 f"fd_touchdown={result.cop_speed_touchdown:.6f}")
    ver = result.verification or {}
    if ver.get("periodicity_residual") is not None:
        line += f" residual={ver['periodicity_residual']:.1e}"
    if result.failure:
        line += f" [{result.failure}]"
    return line


def cmd_solve(args) -> int:
    from .solve import solve

    config = load_config(args.config, args.overrides)
    out = output_dir(args, config)
    result = solve(config)
    result.save(out)
    print(gait_summary(result))
    print(f"wrote {out / 'solution.json'} and {out / 'trajectory.csv'}")
    return EXIT_OK if result.converged else EXIT_FAILED


COMMANDS = {
    "solve": (cmd_solve, "solve one periodic gait of a config by direct collocation",
              _add_config_args),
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
    except KeyboardInterrupt:
        print("slipcop-ocp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
