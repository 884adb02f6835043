"""Solve one gait through the Python API and plot its COM path, leg forces and COP speeds.

    python examples/solve_one_gait.py [CONFIG] [--out FIGURE.png]
"""

import argparse
from pathlib import Path

from slipcop_ocp import load_config, solve
from slipcop_ocp.gait_figure import plot_gait

ROOT = Path(__file__).resolve().parent.parent

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("config", nargs="?", default=ROOT / "configs" / "table1_slipcop_mu1.yaml")
parser.add_argument("--out", default="gait.png")
args = parser.parse_args()

gait = solve(load_config(args.config))
print(f"{gait.status}: k = {gait.stiffness:.4f}, touchdown COP speed = "
      f"{gait.cop_speed_touchdown:.5f}, phase durations = "
      f"{[round(d, 5) for d in gait.phase_durations]}")
print(gait.verification["message"])
fig = plot_gait(gait)
fig.savefig(args.out, dpi=150)
print(f"wrote {args.out}")
