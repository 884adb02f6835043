"""Benchmark of the sweep (issue 4): warm continuation vs cold solves, and the paper sweep.

1. Runs the full default paper sweep (``configs/paper_sweep.yaml``) with ``--jobs``
   workers (default 2) and reports its wall time, the gait count and the converged
   count per model and speed class (the sweep's summary table).
2. Runs every line again in one process and, for every gait the continuation reached
   warm, solves the same point cold right after (same NLP, same machine load): from the
   default initial guess (the line's branch selection), and from a guess with the
   stiffness fixed at the line seed's. Compares IPOPT iterations per gait (warm = all
   iterations the continuation spent on the point, sub-steps and failed tries
   included), IPOPT time, and how often a cold solve fails or lands on another gait.

Usage::

    python benchmarks/continuation_iterations.py [--jobs 2] [--config FILE] [--method M]

Speed targets are measured here, never in timed unit tests.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from slipcop_ocp.config import from_dict, load_config  # noqa: E402
from slipcop_ocp.solver import GaitSolver  # noqa: E402
from slipcop_ocp.sweep import plan_lines, sweep  # noqa: E402
from slipcop_ocp.sweep.walk import GridWalk, with_guesses  # noqa: E402


def warm_vs_cold(config):
    """Run every line in this process (sequentially, one solver per model) and, right
    after each gait the continuation reached warm, solve the same point cold: from the
    default guess as configured, and from a guess with the stiffness fixed at the line
    seed's (no simulation scan; how the Table 1 configs pick a gait)."""
    solvers, rows = {}, []
    for line in plan_lines(config):
        base = from_dict(line.base)
        if line.model_label not in solvers:
            solvers[line.model_label] = GaitSolver(base)
        solver = solvers[line.model_label]
        outcomes = []
        GridWalk(line, solver).run(outcomes.append)
        seed = next(o for o in outcomes if o.how == "seed")
        for o in outcomes:
            if not (o.converged and o.how == "warm"):
                continue
            row = {"model": line.model_label, "warm_it": o.total_iterations,
                   "warm_ms": 1e3 * o.total_solve_time_s}
            cold_cfgs = [("default", o.config)]
            if seed.converged:
                cold_cfgs.append(("fixed", with_guesses(o.config, seed.result.stiffness,
                                                        seed.result.cop_speed_touchdown)))
            for name, cfg in cold_cfgs:
                t0 = time.perf_counter()
                res = solver.solve(cfg)
                row[f"{name}_all_ms"] = 1e3 * (time.perf_counter() - t0)
                row[f"{name}_it"] = res.iterations
                row[f"{name}_ms"] = 1e3 * res.solve_time_s
                row[f"{name}_ok"] = res.converged
                row[f"{name}_same"] = (res.converged
                                       and abs(res.stiffness - o.result.stiffness) <= 1e-6)
            rows.append(row)
    return rows


def summarise(rows) -> dict:
    """Per model (and ``all``): gaits, mean warm / cold iterations and ms, cold failures
    and cold solves that land on another gait (``|dk| > 1e-6``), as plain data."""
    mean = statistics.mean
    out = {}
    for model in sorted({r["model"] for r in rows}) + ["all"]:
        sel = [r for r in rows if model in ("all", r["model"])]
        fixed = [r for r in sel if "fixed_it" in r]
        out[model] = {
            "gaits": len(sel), "warm_it": mean(r["warm_it"] for r in sel),
            "warm_ms": mean(r["warm_ms"] for r in sel),
            "cold_it": mean(r["default_it"] for r in sel),
            "cold_ms": mean(r["default_ms"] for r in sel),
            "cold_all_ms": mean(r["default_all_ms"] for r in sel),
            "cold_fail": sum(not r["default_ok"] for r in sel),
            "cold_other": sum(r["default_ok"] and not r["default_same"] for r in sel),
            "fixed_it": mean(r["fixed_it"] for r in fixed) if fixed else float("nan"),
            "fixed_fail": sum(not r["fixed_ok"] for r in fixed),
            "fixed_other": sum(r["fixed_ok"] and not r["fixed_same"] for r in fixed)}
    return out


def print_comparison(rows):
    head = (f"{'model':14s} {'gaits':>5s} | {'warm it':>7s} {'ms':>5s} | "
            f"{'cold it':>7s} {'ratio':>5s} {'ms':>5s} {'all ms':>6s} {'fail':>4s} "
            f"{'other':>5s} | {'fixed-k it':>10s} {'ratio':>5s} {'fail':>4s} {'other':>5s}")
    print(head)
    for model, s in summarise(rows).items():
        w, c, f = s["warm_it"], s["cold_it"], s["fixed_it"]
        print(f"{model:14s} {s['gaits']:5d} | {w:7.2f} {s['warm_ms']:5.1f} | "
              f"{c:7.2f} {c / w:5.2f} {s['cold_ms']:5.1f} {s['cold_all_ms']:6.1f} "
              f"{s['cold_fail']:4d} {s['cold_other']:5d} | "
              f"{f:10.2f} {f / w:5.2f} {s['fixed_fail']:4d} {s['fixed_other']:5d}")
    print("warm: IPOPT iterations / ms the continuation spent per gait (sub-steps and failed "
          "tries included); cold: one solve from the default guess (ms: IPOPT, all ms: with "
          "the guess's simulation scan and the verification); fixed-k: cold from a guess with "
          "the stiffness of the line's seed; fail: no gait; other: another gait than the "
          "continuation's (|dk| > 1e-6)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--config", default=str(ROOT / "configs" / "paper_sweep.yaml"))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--method", default=None, help="override sweep.method")
    parser.add_argument("--out", default=None, help="sweep folder (default: a temporary one)")
    parser.add_argument("--no-sweep", action="store_true",
                        help="only the warm vs cold comparison")
    args = parser.parse_args(argv)
    overrides = [f"sweep.method={args.method}"] if args.method else []
    config = load_config(args.config, overrides)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="sweep_bench_"))
    if (out / "sweep.csv").exists():
        sys.exit(f"{out} already holds a sweep")

    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    if not args.no_sweep:
        print(f"sweep with {args.jobs} workers into {out}")
        t0 = time.perf_counter()
        result = sweep(config, out, jobs=args.jobs, progress=False)
        wall = time.perf_counter() - t0
        print(f"\n== paper sweep ({args.config}, method {config.sweep.method}) ==")
        print(f"wall time {wall:.1f} s for {len(result.rows)} gaits "
              f"({result.converged} converged)\n")
        print(result.summary)
    if config.sweep.method != "collocation":
        return
    print("== warm continuation vs cold solves at the same points (sequential, 1 core) ==")
    print_comparison(warm_vs_cold(config))


if __name__ == "__main__":
    main()
