"""Reproduce the paper's study end to end: the sweep of Algorithm 1, then the report.

    python examples/reproduce_paper.py [--out runs/paper] [--jobs N] [--resume]

runs the same two commands a user would type:

    slipcop-ocp sweep configs/paper_sweep.yaml --out runs/paper
    slipcop-ocp report runs/paper

and between them the speed-range study of each model from its region boundary
(:func:`slipcop_ocp.speed_range.study`, a few seconds per model), written to
``runs/paper/speed_range.json`` and ``speed_range.png``, which the report judges the
paper's speed ranges on (docs/regions.md). It prints where the report is
(``runs/paper/report/report.md``, with Figs. 4-6 and the table of this package's numbers
next to the paper's). An interrupted sweep continues with ``--resume``.
"""

import argparse
import subprocess
import sys
from pathlib import Path

from slipcop_ocp import load_config
from slipcop_ocp.speed_range import study, write_results

ROOT = Path(__file__).resolve().parent.parent

parser = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--config", default=str(ROOT / "configs" / "paper_sweep.yaml"))
parser.add_argument("--out", default="runs/paper")
parser.add_argument("--jobs", help="worker processes (default: all cores)")
parser.add_argument("--resume", action="store_true", help="continue an interrupted sweep")
args = parser.parse_args()

sweep = [sys.executable, "-m", "slipcop_ocp", "sweep", args.config, "--out", args.out]
if args.jobs:
    sweep += ["--jobs", args.jobs]
if args.resume:
    sweep.append("--resume")
print("$", " ".join(sweep[2:]), flush=True)
code = subprocess.call(sweep)
if code not in (0, 1):  # 1: some grid points have no gait, which the report shows
    sys.exit(code)
print("speed ranges from the region boundary ->", Path(args.out) / "speed_range.json",
      flush=True)
write_results(study(load_config(args.config)), load_config(args.config),
              Path(args.out) / "speed_range.json", Path(args.out) / "speed_range.png")
report = [sys.executable, "-m", "slipcop_ocp", "report", args.out]
print("$", " ".join(report[2:]), flush=True)
sys.exit(subprocess.call(report))
