"""The gait engine's targets (issue 9): warm continuation steps, the judge, cold solves,
builds; collocation and shooting side by side with the same predictor.

For each Table 1 config, in one process:

- **build**: ``GaitSolver(config)`` (gait system, IPOPT) and, on first use, the step map
  (the collocated full step of the judge);
- **cold**: ``solve()`` from the default guess (IPOPT), solver time and whole wall;
- **warm continuation steps**: ``steps`` steps of the apex speed (``SPEED_STEP`` apart)
  from the Table 1 gait; each predicted by a secant through the last two gaits' unknowns
  (the first one from the last gait alone), then corrected: Newton on the square gait
  system and the bounds/inequality check (collocation), or the shooting baseline's own
  Newton (shooting). The step's time is predictor + corrector (``solve_time_s`` plus the
  predictor's vector arithmetic, timed);
- **judged gait**: the warm step plus its judge (``judge_time_s``: completion to the full
  step, apex-error check, re-simulation, Floquet multipliers, metrics), and the judge's
  parts timed one by one on the last gait.
"""

from __future__ import annotations

import time

from gait_timing import spread

from slipcop_ocp.config import Config
from slipcop_ocp.metrics import gait_metrics
from slipcop_ocp.shooting import ShootingSolver
from slipcop_ocp.solver import GaitSolver
from slipcop_ocp.verify import verify

SPEED_STEP = 0.001  # apex-speed step of the warm continuation (non-dimensional)


def _continuation(solver, config: Config, first, steps: int) -> list:
    """``steps`` predicted and corrected steps up in apex speed: per step a dict."""
    out, prev, last = [], None, first
    for i in range(1, steps + 1):
        cfg = config.with_apex(speed=config.apex.speed + i * SPEED_STEP)
        t0 = time.perf_counter()
        x = last.warm_start["x"]
        if prev is not None:
            x = 2 * x - prev.warm_start["x"]  # secant predictor (equal parameter steps)
        predict = time.perf_counter() - t0
        r = solver.solve(cfg, warm_start={"x": x})
        out.append({"step_s": predict + r.solve_time_s, "judge_s": r.judge_time_s,
                    "iterations": r.iterations, "converged": r.converged,
                    "status": r.solver_status, "stiffness": r.stiffness, "result": r})
        if not r.converged:
            break
        prev, last = last, r
    return out


def _timed(fun, repeats: int) -> dict:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fun()
        times.append(time.perf_counter() - t0)
    return spread(times)


def engine_timings(config: Config, builds: int, cold: int, steps: int, repeats: int) -> dict:
    """The engine's measurements at one config (see the module docstring)."""
    build = []
    for _ in range(builds):
        t0 = time.perf_counter()
        solver = GaitSolver(config)
        build.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    solver.cycle_map  # noqa: B018 -- built on first use; timed here
    step_map_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    solver.newton_system  # noqa: B018
    newton_build = time.perf_counter() - t0
    colds = []
    for _ in range(cold):
        t0 = time.perf_counter()
        r = solver.solve(config)
        colds.append((r, time.perf_counter() - t0))
    first = colds[0][0]
    col = _continuation(solver, config, first, steps)
    shooter = ShootingSolver(config)
    sh_first = shooter.solve(config, warm_start={"x": _shooting_unknowns(shooter, first)})
    sh = _continuation(shooter, config, sh_first, steps)
    last = next((s["result"] for s in reversed(col) if s["converged"]), first)
    w, p = last.warm_start["x"], solver.parameters(last_config(config, last))
    parts = {
        # _complete, not the cached _full_step: every repeat completes the step again
        "completion_and_return_map_s": _timed(lambda: solver._complete(w, p)[3](), repeats),
        "verification_s": _timed(lambda: verify(last), repeats),
        "metrics_s": _timed(lambda: gait_metrics(last), repeats),
    }
    both = [(a, b) for a, b in zip(col, sh) if a["converged"] and b["converged"]]
    return {
        "build_s": spread(build), "step_map_build_s": step_map_build,
        "newton_system_build_s": newton_build,
        "free_variables": int(solver.transcription.free_index.size),
        "equations": int(solver.transcription.equality.sum()),
        "cold_solver_s": spread([r.solve_time_s for r, _ in colds]),
        "cold_wall_s": spread([w for _, w in colds]),
        "cold_converged": sum(r.converged for r, _ in colds), "cold_runs": len(colds),
        "collocation": _summary(col), "shooting": _summary(sh),
        "judge_parts": parts,
        "max_stiffness_difference": max((abs(a["stiffness"] - b["stiffness"])
                                         for a, b in both), default=None),
    }


def last_config(config: Config, result) -> Config:
    return config.with_apex(speed=result.apex_speed)


def _shooting_unknowns(shooter, result):
    vals = {"stiffness": result.stiffness, "cop_speed_apex": result.cop_speed_apex,
            "cop_speed_touchdown": result.cop_speed_touchdown}
    return [vals[n] for n in shooter.names]


def _summary(steps) -> dict:
    ok = [s for s in steps if s["converged"]]
    return {"steps": len(steps), "converged": len(ok),
            "step_s": spread([s["step_s"] for s in ok]),
            "judge_s": spread([s["judge_s"] for s in ok]),
            "judged_s": spread([s["step_s"] + s["judge_s"] for s in ok]),
            "iterations": spread([s["iterations"] for s in ok]),
            "statuses": sorted({s["status"] for s in steps})}


__all__ = ["SPEED_STEP", "engine_timings"]
