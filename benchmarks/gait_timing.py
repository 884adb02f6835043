"""Single-gait timings of both methods at one config: build, cold, warm, accuracy.

Part of ``benchmarks/run.py`` (issue 6). Every number is measured here, in this
process, on whatever machine runs it; nothing is compared against a fixed time.

Times:

- ``ipopt`` / ``solver``: the solver call only (``GaitResult.solve_time_s``: the IPOPT
  call of the collocation, the Newton loop of the shooting);
- ``wall``: the whole ``solve()`` call, i.e. the default guess (cold solves: a
  simulation of the step), the solver, and the judge: independent re-simulation,
  Floquet multipliers and gait metrics (:func:`slipcop_ocp.solver.judge`).

Warm solves alternate between the config's apex speed and a neighbour
(``+ WARM_SPEED_STEP``), each from the previous gait's ``warm_start``, as a
continuation does.
"""

from __future__ import annotations

import time

import numpy as np

from slipcop_ocp.config import Config
from slipcop_ocp.metrics import gait_metrics
from slipcop_ocp.shooting import ShootingSolver
from slipcop_ocp.solver import GaitSolver
from slipcop_ocp.stability import stability
from slipcop_ocp.verify import verify

WARM_SPEED_STEP = 0.005  # neighbouring apex speed of the warm re-solves (non-dimensional)
NLP_FUNCTION_STATS = ("t_wall_nlp_f", "t_wall_nlp_g", "t_wall_nlp_grad_f", "t_wall_nlp_jac_g",
                      "t_wall_nlp_hess_l")


def spread(values) -> dict:
    """Median, quartiles, min, max and count of a sample (empty: only the count)."""
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], float)
    if v.size == 0:
        return {"n": 0}
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "min": float(v.min()),
            "max": float(v.max()), "n": int(v.size)}


def residual(result) -> float | None:
    """Periodicity residual after the independent re-simulation (None: not simulated)."""
    return (result.verification or {}).get("periodicity_residual")


def _timed_solve(solver, config, warm_start=None):
    t0 = time.perf_counter()
    result = solver.solve(config, warm_start=warm_start)
    return result, time.perf_counter() - t0


def _sample(results_walls, stats=None) -> dict:
    results = [r for r, _ in results_walls]
    out = {"solver_s": spread([r.solve_time_s for r in results]),
           "wall_s": spread([w for _, w in results_walls]),
           "iterations": spread([r.iterations for r in results]),
           "converged": sum(r.converged for r in results), "runs": len(results),
           "residual": spread([residual(r) for r in results])}
    if stats:
        out["nlp_functions_s"] = spread([sum(s.get(k, 0.0) for k in NLP_FUNCTION_STATS)
                                         for s in stats])
    return out


def warm_series(solver, config: Config, first, repeats: int, ipopt_stats=None) -> tuple:
    """``repeats`` warm solves alternating between the apex speed of ``config`` + step and
    ``config``'s, each from the previous result (``first``: a converged result at
    ``config``). Returns ``([(result, wall)], [solver stats])`` (stats only when
    ``ipopt_stats()`` is given: it returns the stats dict of the last solve)."""
    neighbours = (config.with_apex(speed=config.apex.speed + WARM_SPEED_STEP), config)
    out, stats, last = [], [], first
    for i in range(repeats):
        result, wall = _timed_solve(solver, neighbours[i % 2], last.warm_start)
        out.append((result, wall))
        if ipopt_stats is not None:
            stats.append(ipopt_stats())
        if result.converged:
            last = result
    return out, stats


def judge_breakdown(result, repeats: int) -> dict:
    """Times of the three parts of :func:`slipcop_ocp.solver.judge` on a converged gait."""
    parts = {"verify_s": lambda: verify(result), "floquet_s": lambda: stability(result),
             "metrics_s": lambda: gait_metrics(result)}
    out = {}
    for name, func in parts.items():
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            func()
            times.append(time.perf_counter() - t0)
        out[name] = spread(times)
    return out


def collocation_timings(config: Config, builds: int, cold: int, warm: int,
                        solver_class=GaitSolver, **solver_kwargs) -> dict:
    """Build, cold and warm timings of the collocation at ``config``; the last solver
    and a cold result are returned too (``"solver"``, ``"result"``, not JSON)."""
    build_times = []
    for _ in range(builds):
        t0 = time.perf_counter()
        solver = solver_class(config, **solver_kwargs)
        build_times.append(time.perf_counter() - t0)
    # the warm-start options make a second nlpsol of the same NLP; created on first use
    t0 = time.perf_counter()
    solver._solver(warm=True)
    warm_create = time.perf_counter() - t0
    t0 = time.perf_counter()
    guess = [solver.default_guess(config) for _ in range(max(cold, 1))]
    guess_s = (time.perf_counter() - t0) / len(guess)
    colds = [_timed_solve(solver, config) for _ in range(cold)]
    first = next((r for r, _ in colds if r.converged), colds[0][0])
    warms, stats = ([], [])
    if first.converged:
        _timed_solve(solver, config, first.warm_start)  # not timed: first call of the solver
        warms, stats = warm_series(solver, config, first, warm, lambda: _ipopt_stats(solver))
    n = solver.transcription.nlp["x"].numel(), solver.transcription.nlp["g"].numel()
    return {"build_s": spread(build_times), "warm_nlpsol_s": warm_create,
            "default_guess_s": guess_s, "variables": n[0], "constraints": n[1],
            "cold": _sample(colds), "warm": _sample(warms, stats), "solver": solver,
            "result": first}


def _ipopt_stats(solver) -> dict:
    """Stats of the warm IPOPT solver's last call ({} if warm steps went to Newton)."""
    try:
        return solver._solver(warm=True).stats()
    except RuntimeError:  # CasADi: no stats before the first call
        return {}


def shooting_timings(config: Config, cold: int, warm: int) -> dict:
    """Cold and warm timings of the shooting baseline at ``config`` (nothing to build)."""
    solver = ShootingSolver(config)
    colds = [_timed_solve(solver, config) for _ in range(cold)]
    first = next((r for r, _ in colds if r.converged), colds[0][0])
    warms = warm_series(solver, config, first, warm)[0] if first.converged else []
    return {"cold": _sample(colds), "warm": _sample(warms), "result": first}


def answer_difference(a, b) -> dict:
    """Largest differences between two results of the same gait (collocation - shooting)."""
    return {"stiffness": abs(a.stiffness - b.stiffness),
            "cop_speed_apex": abs(a.cop_speed_apex - b.cop_speed_apex),
            "cop_speed_touchdown": abs(a.cop_speed_touchdown - b.cop_speed_touchdown),
            "phase_durations": float(np.max(np.abs(np.subtract(a.phase_durations,
                                                               b.phase_durations))))}


def single_gait(config: Config, builds: int, cold: int, warm: int, shoot_cold: int,
                shoot_warm: int, judge_repeats: int) -> dict:
    """Both methods at one config, and how far their answers are apart."""
    col = collocation_timings(config, builds, cold, warm)
    sh = shooting_timings(config, shoot_cold, shoot_warm)
    col.pop("solver")
    a, b = col.pop("result"), sh.pop("result")
    out = {"collocation": col, "shooting": sh,
           "stiffness": {"collocation": a.stiffness, "shooting": b.stiffness},
           "both_converged": bool(a.converged and b.converged)}
    if out["both_converged"]:
        out["difference"] = answer_difference(a, b)
        out["judge"] = judge_breakdown(a, judge_repeats)
    return out


__all__ = ["spread", "residual", "warm_series", "collocation_timings", "shooting_timings",
           "single_gait", "answer_difference", "WARM_SPEED_STEP"]
