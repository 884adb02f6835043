"""A Geyer et al. (2006) style map of SLIP walking at a fixed energy.

    python benchmarks/geyer_map.py [--out benchmarks/geyer_map.json] [--figure docs/geyer_map.png]

Geyer, Seyfarth and Blickhan (2006) drew the (angle of attack, leg stiffness) region of
SLIP walking at a fixed system energy (820 J at 80 kg and L0 = 1 m: E / (m g L0) = 1.045)
by grids of simulations. ``configs/geyer_energy.yaml`` sets ``apex.energy: 1.045`` (the
apex speed follows the apex height, ``sqrt(2 (E - y))``), and
:func:`slipcop_ocp.codim2.energy_map.energy_map` builds the map from

- the curve of folds in (theta0, apex height) over theta0 = 60-80 deg, from the fold of
  the config's branch in the apex height (``slipcop-ocp boundary``'s curve);
- the lines theta0 = 62, 64, ..., 76 deg: the branch in the apex height through the fold
  at each angle, with its ends and its stiffness extrema;
- direct cold solves at apex heights 0.975, 0.985, 0.995 at every line's angle from the
  stiffness guesses 10, 20, 40, 60: where each gait lies (on its line, in the family
  below the curve's lower arm, or off both), the check of the map.

Writes the pieces, their times and the machine's load, the whole system energy
``E + k (1 - y)^2 / 2`` of the fold gaits (the spring's share the apex energy leaves out),
the fingerprint of the code (``benchmarks/geyer_map.json``; docs/regions.md's worked
example is generated from it by ``python docs/generate.py``) and the figure.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from docs_generate import generate_module  # noqa: E402
from run_record import run_record  # noqa: E402

from slipcop_ocp import load_config  # noqa: E402
from slipcop_ocp.codim2.energy_figure import energy_map_figure  # noqa: E402
from slipcop_ocp.codim2.energy_map import energy_map, folds_at  # noqa: E402

CONFIG = ROOT / "configs" / "geyer_energy.yaml"
RESULTS = "benchmarks/geyer_map.json"
ANGLES = (60.0, 80.0)
LINE_ANGLES = tuple(float(a) for a in range(62, 77, 2))
PROBE_HEIGHTS = (0.975, 0.985, 0.995)
PROBE_GUESSES = (10.0, 20.0, 40.0, 60.0)
KEPT = ("second_value", "first_value", "stiffness", "sigma_min_relative", "gait_status",
        "status", "special")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / RESULTS)
    parser.add_argument("--figure", type=Path, default=ROOT / "docs" / "geyer_map.png")
    args = parser.parse_args()
    config = load_config(CONFIG)
    load_start = os.getloadavg()[0]
    t0 = time.perf_counter()
    m = energy_map(config, ANGLES, LINE_ANGLES, seed_angle=config.touchdown_angle_deg,
                   seed_height=config.apex.height, seed_k=config.stiffness.guess,
                   probe_heights=PROBE_HEIGHTS, probe_guesses=PROBE_GUESSES)
    wall = time.perf_counter() - t0
    fold = [{k: r[k] for k in KEPT} for r in m.fold.rows]
    for r in fold:  # the whole system energy at the fold gait's apex (x = 0: L = y)
        r["system_energy"] = m.energy + r["stiffness"] * (1 - r["first_value"]) ** 2 / 2
    lines = [{"theta0_deg": ln.theta0_deg, "seed_status": ln.seed_status,
              "points": len(ln.heights), "ends": ln.ends, "specials": ln.specials,
              "stable_points": int(ln.stable.sum()), "stable_range": ln.stable_range(),
              "folds": [{"height": y, "stiffness": k}
                        for y, k in folds_at(m.fold, ln.theta0_deg)],
              "stiffness_range": [float(ln.stiffness.min()), float(ln.stiffness.max())]
              if len(ln.heights) else None,
              "height_range": [float(ln.heights.min()), float(ln.heights.max())]
              if len(ln.heights) else None,
              "extrema": [{"kind": e.kind, "height": e.lam, "stiffness": e.stiffness,
                           "residual_norm": e.residual_norm,
                           "dk_dlam_bracket": list(e.dk_dlam_bracket)} for e in ln.extrema]}
             for ln in m.lines]
    data = {
        **run_record("geyer_map.py", CONFIG, load_start), "energy": m.energy,
        "angles": list(ANGLES), "line_angles": list(LINE_ANGLES),
        "probe_heights": list(PROBE_HEIGHTS), "probe_guesses": list(PROBE_GUESSES),
        "wall_time_s": wall, "fold_time_s": m.times_s["fold"],
        "lines_time_s": m.times_s["lines"], "probes_time_s": m.times_s["probes"],
        "fold_seed": m.fold.seed, "fold_stop_reasons": m.fold.branch.stop_reasons,
        "fold": fold, "lines": lines,
        "probes": m.probes, "probe_counts": dict(Counter(p["where"] or "none"
                                                         for p in m.probes)),
        "fingerprint": generate_module().fingerprint(RESULTS, ROOT)}
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    figure = energy_map_figure(m)
    figure.savefig(args.figure, dpi=120)
    print(f"map in {wall:.2f} s (fold curve {m.times_s['fold']:.2f} s, {len(fold)} points; "
          f"{len(lines)} lines {m.times_s['lines']:.2f} s; {len(m.probes)} direct solves "
          f"{m.times_s['probes']:.2f} s: {data['probe_counts']}); wrote {args.out}, "
          f"{args.figure}")


if __name__ == "__main__":
    main()
