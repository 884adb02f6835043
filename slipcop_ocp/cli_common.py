"""What every command of the command line shares: exit codes, the config arguments, the
output folder."""

from __future__ import annotations

from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def add_config_args(p):
    p.add_argument("config", help="YAML config file, or the name of a shipped config "
                                  "(slipcop-ocp configs); keys: slipcop-ocp help config")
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
