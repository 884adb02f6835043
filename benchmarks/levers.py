"""What each speed lever of the collocation gives, and where a solve's time goes.

Part of ``benchmarks/run.py`` (issue 6). Levers measured:

- **transcription**: polynomial degree and intervals per phase, through the config keys
  ``transcription.degree`` / ``transcription.intervals`` (fewer, higher-degree intervals
  make a smaller NLP), with the accuracy each reaches (periodicity residual of the
  independent re-simulation, stiffness against the shooting baseline's);
- **IPOPT options**: the linear solver and MUMPS's ordering through ``solver.ipopt``,
  and variants of the warm-start options (:data:`slipcop_ocp.solver.WARM_START_OPTIONS`),
  which the config cannot change (the solver applies them over ``solver.ipopt``), so
  :class:`VariantSolver` replaces them here, in the benchmark only;
- **JIT**: the NLP functions compiled to C (nlpsol ``jit``, ``compiler: shell``), again in
  the benchmark only.

Profile: the warm solve's time split into IPOPT's own timing statistics
(``print_timing_statistics``) and a fit of solve time against ``max_iter`` (fixed
per-solve cost vs cost per iteration).
"""

from __future__ import annotations

import contextlib
import io
import re
import time

import casadi as ca
import numpy as np
from gait_timing import collocation_timings, residual, spread, warm_series

from slipcop_ocp.config import Config, load_config
from slipcop_ocp.solver import WARM_START_OPTIONS, GaitSolver

#: (label, config overrides) of the transcriptions compared; the first is the default
TRANSCRIPTIONS = (
    ("Radau 7 x [2,4,2] (default)", []),
    ("Radau 3 x [8,8,8]", ["transcription.degree=3", "transcription.intervals=[8,8,8]"]),
    ("Radau 5 x [6,6,6]", ["transcription.degree=5", "transcription.intervals=[6,6,6]"]),
    ("Radau 8 x [2,3,2]", ["transcription.degree=8", "transcription.intervals=[2,3,2]"]),
)

#: (label, config overrides, warm-start options replacing WARM_START_OPTIONS or None)
IPOPT_VARIANTS = (
    ("package default (MUMPS without permutation and scaling)", [], None),
    ("linear_solver spral", ["solver.ipopt={linear_solver: spral}"], None),
    ("mumps_pivot_order 0 (AMD)", ["solver.ipopt={mumps_pivot_order: 0}"], None),
    ("mumps_pivot_order 2 (AMF)", ["solver.ipopt={mumps_pivot_order: 2}"], None),
    ("mumps_pivot_order 6 (QAMD)", ["solver.ipopt={mumps_pivot_order: 6}"], None),
    ("IPOPT's mumps_permuting_scaling 7", ["solver.ipopt={mumps_permuting_scaling: 7}"], None),
    ("IPOPT's mumps_scaling 77", ["solver.ipopt={mumps_scaling: 77}"], None),
    ("IPOPT's MUMPS defaults (permuting scaling 7, scaling 77)",
     ["solver.ipopt={mumps_permuting_scaling: 7, mumps_scaling: 77}"], None),
    ("warm mu_init 1e-4", [], {**WARM_START_OPTIONS, "mu_init": 1e-4}),
    ("warm mu_init 1e-8", [], {**WARM_START_OPTIONS, "mu_init": 1e-8}),
    ("warm pushes 1e-6", [], {**WARM_START_OPTIONS, **{
        k: 1e-6 for k in WARM_START_OPTIONS if k.endswith(("_push", "_frac"))}}),
    ("no warm-start options (primal-dual x0 only)", [], {}),
)
QUICK_IPOPT_VARIANTS = (IPOPT_VARIANTS[0], IPOPT_VARIANTS[7])
JIT_OPTIONS = {"jit": True, "compiler": "shell", "jit_cleanup": True,
               "jit_options": {"flags": ["-O1"], "verbose": False}}
PROFILE_MAX_ITER = (0, 1, 2)


class VariantSolver(GaitSolver):
    """A :class:`GaitSolver` whose warm solver uses other warm-start options and whose
    nlpsol instances get extra options (e.g. JIT). Benchmark only.

    Parameters
    ----------
    config : Config
    warm_options : dict, optional
        IPOPT options used instead of ``WARM_START_OPTIONS`` for warm solves.
    nlpsol_options : dict, optional
        Further nlpsol options for both solvers (cold and warm).
    jit_cold : bool
        Apply ``nlpsol_options`` to the cold solver too (each nlpsol with ``jit``
        compiles its own code, so a JIT lever can compile only the warm one).
    """

    # the levers are IPOPT's: warm re-solves go to IPOPT, not to the Newton corrector
    newton_system = None

    def __init__(self, config: Config, warm_options: dict | None = None,
                 nlpsol_options: dict | None = None, jit_cold: bool = True):
        self.warm_options = dict(WARM_START_OPTIONS if warm_options is None else warm_options)
        self.nlpsol_options = dict(nlpsol_options or {})
        self.jit_cold = jit_cold
        super().__init__(config)

    def _solver(self, warm: bool):
        if warm not in self._solvers:
            opts = dict(self._options)
            if warm or self.jit_cold:
                opts.update(self.nlpsol_options)
            if warm:
                opts.update({f"ipopt.{k}": v for k, v in self.warm_options.items()})
            self._solvers[warm] = ca.nlpsol("gait_half_step", "ipopt", self.transcription.nlp,
                                            opts)
        return self._solvers[warm]


def _row(label, timings, reference_stiffness) -> dict:
    w, c = timings["warm"], timings["cold"]
    out = {"label": label, "variables": timings["variables"],
           "constraints": timings["constraints"], "build_s": timings["build_s"]["median"],
           "cold_solver_s": c["solver_s"].get("median"), "cold_iterations":
           c["iterations"].get("median"), "warm_solver_s": w["solver_s"].get("median"),
           "warm_iterations": w["iterations"].get("median"),
           "warm_converged": f"{w['converged']}/{w['runs']}",
           "residual": c["residual"].get("median"),
           "stiffness_error": None}
    result = timings["result"]
    if result.converged and reference_stiffness is not None:
        out["stiffness_error"] = abs(result.stiffness - reference_stiffness)
    return out


def transcription_lever(paths: dict, reference: dict, warm: int, variants=TRANSCRIPTIONS):
    """Each transcription at each model's Table 1 config (``reference``: shooting k)."""
    out = {}
    for model, path in paths.items():
        rows = []
        for label, overrides in variants:
            t = collocation_timings(load_config(path, overrides), 1, 2, warm)
            rows.append(_row(label, t, reference.get(model)))
        out[model] = rows
    return out


def ipopt_lever(paths: dict, reference: dict, warm: int, variants=IPOPT_VARIANTS):
    """Each IPOPT option variant on the default transcription at each Table 1 config."""
    out = {}
    for model, path in paths.items():
        rows = []
        for label, overrides, warm_options in variants:
            t = collocation_timings(load_config(path, overrides), 1, 2, warm,
                                    solver_class=VariantSolver, warm_options=warm_options)
            rows.append(_row(label, t, reference.get(model)))
        out[model] = rows
    return out


def jit_lever(path, reference_stiffness, warm: int) -> dict:
    """Warm solves with the NLP functions JIT-compiled (the warm nlpsol only: one
    compilation), against the same solver without JIT."""
    config = load_config(path)
    plain = collocation_timings(config, 1, 1, warm)
    solver = VariantSolver(config, nlpsol_options=JIT_OPTIONS, jit_cold=False)
    t0 = time.perf_counter()
    solver._solver(warm=True)
    compile_s = time.perf_counter() - t0
    first = solver.solve(config)
    warms, stats = warm_series(solver, config, first, warm,
                               lambda: solver._solver(warm=True).stats())
    fun = [sum(v for k, v in s.items() if k.startswith("t_wall_nlp")) for s in stats]
    return {"jit_flags": JIT_OPTIONS["jit_options"]["flags"], "compile_s": compile_s,
            "warm_solver_s": spread([r.solve_time_s for r, _ in warms]),
            "warm_nlp_functions_s": spread(fun),
            "warm_converged": sum(r.converged for r, _ in warms),
            "stiffness_error": abs(first.stiffness - reference_stiffness)
            if first.converged and reference_stiffness is not None else None,
            "plain_warm_solver_s": plain["warm"]["solver_s"],
            "plain_warm_nlp_functions_s": plain["warm"]["nlp_functions_s"]}


#: the package turns MUMPS's permutation and scaling off (slipcop_ocp.solver.
#: LINEAR_SOLVER_OPTIONS); this pairs it with IPOPT's own MUMPS defaults
#: (:func:`paired_comparison`)
PAIRED_OVERRIDES = ["solver.ipopt={mumps_permuting_scaling: 7, mumps_scaling: 77}"]


def paired_comparison(path, overrides, repeats: int) -> dict:
    """Warm solves of the default solver and of one with ``overrides``, interleaved
    (A B A B ...) so that both see the same machine load: medians and their ratio."""
    base, other = load_config(path), load_config(path, overrides)
    solvers = (GaitSolver(base), GaitSolver(other))
    lasts = [s.solve(c) for s, c in zip(solvers, (base, other))]
    neighbours = [(c.with_apex(speed=c.apex.speed + 0.005), c) for c in (base, other)]
    times, iterations = ([], []), ([], [])
    for i in range(repeats + 1):
        for j, solver in enumerate(solvers):
            res = solver.solve(neighbours[j][i % 2], warm_start=lasts[j].warm_start)
            lasts[j] = res if res.converged else lasts[j]
            if i:  # the first round creates the warm nlpsol instances: not timed
                times[j].append(res.solve_time_s)
                iterations[j].append(res.iterations)
    a, b = (float(np.median(t)) for t in times)
    return {"overrides": list(overrides), "default_warm_solver_s": spread(times[0]),
            "variant_warm_solver_s": spread(times[1]), "ratio": b / a,
            "iterations": [float(np.median(x)) for x in iterations],
            "stiffness_difference": abs(lasts[0].stiffness - lasts[1].stiffness)}


_TIMING_LINE = re.compile(r"^\s*(\w[\w ]*?)\.+:\s*([\d.]+) \(sys:\s*([\d.]+) wall:\s*([\d.]+)\)")


def ipopt_timing_statistics(path, repeats: int) -> dict:
    """IPOPT's ``print_timing_statistics`` of warm solves (wall seconds per entry,
    median over ``repeats``), captured from the solver's output."""
    config = load_config(path)
    solver = VariantSolver(config, warm_options={**WARM_START_OPTIONS,
                                                 "print_timing_statistics": "yes",
                                                 "print_level": 3})
    first = solver.solve(config)
    neighbour = config.with_apex(speed=config.apex.speed + 0.005)
    tables, last = [], first
    for i in range(repeats):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            res = solver.solve((neighbour, config)[i % 2], warm_start=last.warm_start)
        last = res if res.converged else last
        table = {}
        for line in buf.getvalue().splitlines():
            m = _TIMING_LINE.match(line)
            if m:
                table[m.group(1)] = float(m.group(4))
        table["solve_time_s"] = res.solve_time_s
        tables.append(table)
    keys = tables[0].keys() if tables else ()
    return {k: float(np.median([t.get(k, np.nan) for t in tables])) for k in keys}


def iteration_cost(path, repeats: int) -> dict:
    """Warm solve time against ``max_iter`` (0, 1, 2 and unlimited): the intercept is
    the cost of a solve without iterations (IPOPT set-up, first evaluations and first
    factorisation), the slope the cost of one more iteration."""
    config = load_config(path)
    base = collocation_timings(config, 1, 1, repeats)
    points = []
    for m in PROFILE_MAX_ITER:
        solver = VariantSolver(config, warm_options={**WARM_START_OPTIONS, "max_iter": m})
        first = base["result"]
        warms = warm_series(solver, config, first, repeats)[0]
        points.append((m, float(np.median([r.solve_time_s for r, _ in warms]))))
    w = base["warm"]
    points.append((w["iterations"]["median"], w["solver_s"]["median"]))
    x, y = np.array(points).T
    slope, intercept = np.polyfit(x, y, 1)
    return {"points": [{"max_iter": float(a), "solver_s": float(b)} for a, b in points],
            "per_solve_s": float(intercept), "per_iteration_s": float(slope),
            "warm_nlp_functions_s": w["nlp_functions_s"].get("median"),
            "warm_iterations": w["iterations"]["median"],
            "residual": residual(base["result"])}


__all__ = ["VariantSolver", "paired_comparison", "transcription_lever", "ipopt_lever", "jit_lever",
           "ipopt_timing_statistics", "iteration_cost", "TRANSCRIPTIONS", "IPOPT_VARIANTS"]
