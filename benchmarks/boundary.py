"""The SLIP existence boundary by curve continuation against a grid of one-parameter runs.

    python benchmarks/boundary.py [--range 0.975 0.995] [--out benchmarks/boundary.json]

The boundary of the region where SLIP gaits of Table 1 (``configs/table1_slip.yaml``,
theta0 = 76.33 deg) exist, over apex heights 0.975-0.995, is the curve of folds of the
apex-speed branch. Measured side by side in one run, with one collocation solver shared
by both (built and used once, outside both timings):

- **curve**: :func:`slipcop_ocp.codim2.boundary.boundary` (``slipcop-ocp boundary``): the
  branch of the config's gait traced to its first fold at height 0.986, then the curve of
  folds followed both ways in the apex height on the extended system, every point judged
  (re-simulated, Floquet multipliers);
- **grid**: at each of the curve's own heights, the branch in apex speed of the config's
  gait at that height up to its first fold, located to 1e-9, and stopped there (the
  cheapest grid of one-parameter runs: nothing past the fold), in two forms:
  ``grid_trace``, :func:`slipcop_ocp.branches.trace` as ``slipcop-ocp continue`` runs it
  (every point judged for its stability), against the whole curve with its judged points;
  and ``grid_engine``, :func:`slipcop_ocp.codim2.boundary.first_special` (the same branch
  without the stability monitor), against the curve without the judging of its points.

The curve is timed three times (before, between and after the grids; the median is
used: the machine's load moves). Writes the times (the curve's in its parts: the seed
branch, the curve, the judging of its points), their ratio, the fold speed of both at
every height and their largest difference, the machine's load before and after, and the
fingerprint of the code (``benchmarks/boundary.json``; docs/regions.md's worked example
and timing are generated from it by ``python docs/generate.py``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from docs_generate import generate_module  # noqa: E402
from run_record import run_record  # noqa: E402

from slipcop_ocp import load_config  # noqa: E402
from slipcop_ocp.branches import trace  # noqa: E402
from slipcop_ocp.codim2.boundary import boundary, branch_problem, first_special  # noqa: E402
from slipcop_ocp.solver import GaitSolver  # noqa: E402

CONFIG = ROOT / "configs" / "table1_slip.yaml"
RESULTS = "benchmarks/boundary.json"
SEARCH = (0.30, 0.45)  # the apex speeds each one-parameter run may cover
#: the curve's columns kept in the results file (the worked example of docs/regions.md)
KEPT = ("second_value", "first_value", "stiffness", "g", "sigma_min_relative",
        "tangent_first", "max_floquet_modulus", "gait_status", "status", "special")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--range", nargs=2, type=float, default=(0.975, 0.995))
    parser.add_argument("--out", type=Path, default=ROOT / RESULTS)
    args = parser.parse_args()
    lo, hi = args.range
    config = load_config(CONFIG)
    load_start = os.getloadavg()[0]
    solver = GaitSolver(config)
    solver.solve(config)  # its first solve builds what it builds on first use: not timed

    curves = []  # the curve, timed before, between and after the grids (the load moves)

    def time_curve():
        t0 = time.perf_counter()
        curve = boundary(config, "apex.speed", "apex.height", lo, hi, solver=solver)
        curves.append((time.perf_counter() - t0, curve))
        print(f"curve: {len(curve.rows)} points in {curves[-1][0]:.2f} s (seed "
              f"{curve.seed_time_s:.2f}, curve {curve.curve_time_s:.2f}, judging "
              f"{curve.rows_time_s:.2f})", flush=True)
        return curve

    curve = time_curve()

    grids = {}
    for name, locate in (("grid_trace", fold_by_trace), ("grid_engine", fold_by_engine)):
        grid, t1 = [], time.perf_counter()
        for row in curve.rows:
            height = row["second_value"]
            t = time.perf_counter()
            problem = branch_problem(load_config(CONFIG, [f"apex.height={height!r}"]),
                                     "apex.speed", solver)
            fold = locate(problem)
            grid.append({"apex_height": height, "fold_speed": fold.lam,
                         "fold_stiffness": problem.stiffness(fold.u),
                         "curve_speed": row["first_value"],
                         "difference": fold.lam - row["first_value"],
                         "located": bool(fold.data.get("located", False)),
                         "time_s": time.perf_counter() - t})
        grids[name] = {"runs": len(grid), "time_s": time.perf_counter() - t1,
                       "max_abs_difference": max(abs(g["difference"]) for g in grid),
                       "all_located": all(g["located"] for g in grid), "points": grid}
        print(f"{name}: {len(grid)} runs in {grids[name]['time_s']:.2f} s", flush=True)
        time_curve()
    # the median of the three curves' times (the same curve each time)
    curve_s, curve = sorted(curves, key=lambda c: c[0])[1]
    engine_s = curve.seed_time_s + curve.curve_time_s
    trace_s, bare_s = grids["grid_trace"]["time_s"], grids["grid_engine"]["time_s"]
    data = {
        **run_record("boundary.py", CONFIG, load_start), "apex_height_range": [lo, hi],
        "curve_points": len(curve.rows), "curve_time_s": curve_s,
        "curve_times_s": [c[0] for c in curves],
        "curve_seed_time_s": curve.seed_time_s, "curve_follow_time_s": curve.curve_time_s,
        "curve_judge_time_s": curve.rows_time_s,
        "ratio": trace_s / curve_s, "ratio_engine": bare_s / engine_s,
        "max_abs_difference": max(g["max_abs_difference"] for g in grids.values()),
        "all_verified": all(r["gait_status"] == "converged" for r in curve.rows),
        "seed": curve.seed, "stop_reasons": curve.branch.stop_reasons,
        "curve": [{k: r[k] for k in KEPT} for r in curve.rows], **grids,
        "fingerprint": generate_module().fingerprint(RESULTS, ROOT)}
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"ratio {data['ratio']:.1f}x (trace grid / curve), {data['ratio_engine']:.1f}x "
          f"(engine grid / curve without judging); max |fold speed difference| "
          f"{data['max_abs_difference']:.2e}; wrote {args.out}")


class _Reached(Exception):
    pass


def fold_by_trace(problem):
    """The first fold of ``problem``'s branch by ``branches.trace`` (as ``continue``)."""
    def stop(point):
        if point.special == "fold":
            raise _Reached(point)

    try:
        trace(problem.config, "apex.speed", *SEARCH, max_points=200, solver=problem.solver,
              progress=stop)
    except _Reached as reached:
        return reached.args[0]
    raise RuntimeError(f"no fold at apex height {problem.config.apex.height}")


def fold_by_engine(problem):
    """The first fold of ``problem``'s branch without the stability monitor."""
    return first_special(problem, "up", SEARCH)

if __name__ == "__main__":
    main()
