"""Whole-sweep timings: a sweep config by one method on some processes, into a tmp dir.

Part of ``benchmarks/run.py`` (issue 6). Per run: wall time (the :func:`sweep` call,
which includes the worker processes' start-up and their NLP builds; and the CPU time
of this process, which with workers is the table and gait files), gaits per second,
converged count, and per gait the solver time the continuation spent on it
(``total_solve_time_s`` of the table: every solve on the point, sub-steps and failed
tries included), split into the points reached by warm continuation and the others.
"""

from __future__ import annotations

import tempfile
import time

from gait_timing import spread

from slipcop_ocp.config import load_config
from slipcop_ocp.sweep import sweep


def _floats(rows, key, keep=lambda r: True) -> list:
    return [float(r[key]) for r in rows if keep(r) and r.get(key) not in (None, "")]


def _converged(r) -> bool:
    return r["status"] == "converged"


def _warm(r) -> bool:
    # "warm" (the grid walk, sweep/walk.py), "branch" (landed on by the branch continuation)
    return _converged(r) and r["continuation"] in ("warm", "branch")


def run_sweep(path, method: str, jobs: int) -> dict:
    """One sweep of config ``path`` by ``method`` with ``jobs`` processes (own tmp dir)."""
    # the family study is timed by benchmarks/sweep_branches.py; here the lines only
    config = load_config(path, [f"sweep.method={method}", "sweep.families=false"])
    with tempfile.TemporaryDirectory(prefix=f"bench_sweep_{method}_") as out:
        t0, cpu0 = time.perf_counter(), time.process_time()
        report = sweep(config, out, jobs=jobs, progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    rows = report.rows
    failed = [r for r in rows if not _converged(r)]
    return {
        "config": str(path), "method": method, "jobs": jobs, "wall_s": wall,
        "main_process_cpu_s": cpu,
        "points": len(rows), "converged": report.converged, "errors": report.errors,
        "gaits_per_s": len(rows) / wall, "converged_per_s": report.converged / wall,
        "warm_gait_solver_s": spread(_floats(rows, "total_solve_time_s", _warm)),
        "warm_gait_iterations": spread(_floats(rows, "total_iterations", _warm)),
        "converged_gait_solver_s": spread(_floats(rows, "total_solve_time_s", _converged)),
        "solver_s_total": sum(_floats(rows, "total_solve_time_s")),
        "solver_s_on_failed_points": sum(_floats(failed, "total_solve_time_s")),
        "residual": spread(_floats(rows, "periodicity_residual", _converged)),
        "stiffness": {r["row_id"]: float(r["stiffness"]) for r in rows if _converged(r)},
    }


def compare_sweeps(a: dict, b: dict) -> dict:
    """Agreement of two sweeps of one config (rows matched by row id)."""
    common = sorted(set(a["stiffness"]) & set(b["stiffness"]))
    diff = [abs(a["stiffness"][k] - b["stiffness"][k]) for k in common]
    return {"common_converged": len(common),
            "only_first": len(set(a["stiffness"]) - set(b["stiffness"])),
            "only_second": len(set(b["stiffness"]) - set(a["stiffness"])),
            "max_stiffness_difference": max(diff) if diff else None,
            "points_differing_over_1e-6": sum(d > 1e-6 for d in diff)}


__all__ = ["run_sweep", "compare_sweeps"]
