"""Trace the SLIP apex-speed branch of Table 1's conditions through its fold.

From the Table 1 SLIP gait (apex speed 0.335, height 0.986, theta0 = 76.33 deg fixed,
k = 28.56) the branch climbs in speed to a fold near 0.370, turns, and comes back on
the high-stiffness gaits (k = 53.12 at 0.335). The figure shows k against the apex speed,
stable stretches solid and unstable ones dashed, the fold, the branch point, the
Neimark-Sacker point and the period doublings marked.

    python examples/trace_speed_branch.py [CONFIG] [--out FIGURE.png]
"""

import argparse
from pathlib import Path

from slipcop_ocp import load_config
from slipcop_ocp.branches import branch_figure, trace

ROOT = Path(__file__).resolve().parent.parent

parser = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("config", nargs="?", default=ROOT / "configs" / "table1_slip.yaml")
parser.add_argument("--range", nargs=2, type=float, default=(0.33, 0.40), metavar=("LO", "HI"))
parser.add_argument("--out", default="speed_branch.png")
args = parser.parse_args()

branch = trace(load_config(args.config), "apex.speed", *args.range, direction="up",
               targets=[0.335])
for row in branch.rows:
    if row["special"] or row["target"] != "":
        # the multiplier's kind of a crossing (+1, -1, complex); a fold's is "turn"
        kind = f" ({row['kind']})" if row["kind"] in ("+1", "-1", "complex") else ""
        print(f"{row['special'] or 'target'}{kind}: apex speed {row['parameter_value']:.8f}, "
              f"k = {row['stiffness']:.4f}, max |mu| = {row['max_floquet_modulus']:.4f}")
print(f"{len(branch.rows)} points in {branch.wall_time_s:.1f} s, "
      f"stop: {', '.join(branch.branch.stop_reasons)}")
fig = branch_figure(branch)
fig.savefig(args.out, dpi=150)
print(f"wrote {args.out}")
