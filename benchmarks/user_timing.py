"""What a user pays: whole commands, the collocation and the shooting baseline side by side.

Every command runs as its own process (``python -m slipcop_ocp ...``: interpreter start,
import, builds, the work, the writes), the collocation and its shooting baseline
alternating in one run on this machine, so that their ratio is taken under the same load
(the load averages before and after are recorded with it). Measured:

- ``solve configs/table1_*.yaml`` against ``shoot`` of the same config;
- the README's ``continue`` command against the same with ``--method shooting``;
- the paper sweep, lines only (``--set sweep.families=false``) against the same by shooting
  (``--set sweep.method=shooting``), and as shipped (families on; no shooting baseline);
- per converged gait of the paper sweep (lines only) on one process, end to end:
  ``(wall - import - builds) / converged rows``, with the import and the builds timed in
  the same process before the sweep (:func:`per_gait`);
- a plain scipy peer on the SLIP speed line of the paper sweep: ``scipy.optimize.brentq``
  on the half-step residual of the simulated step (``solve_ivp``, no sensitivities),
  warm-started along the line from the previous gait's stiffness (:func:`scipy_peer`),
  against this package's rows of the same line.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))  # a clean clone runs without installing the package

from scipy.optimize import brentq  # noqa: E402

from slipcop_ocp.config import load_config  # noqa: E402
from slipcop_ocp.problem import conditions_of  # noqa: E402
from slipcop_ocp.simulate import simulate_step  # noqa: E402
from slipcop_ocp.sweep.plan import plan_lines  # noqa: E402

PAPER = "configs/paper_sweep.yaml"
LINES_ONLY = ["--set", "sweep.families=false"]
CONTINUE = ["continue", "configs/table1_slip.yaml", "--parameter", "apex.speed", "--range",
            "0.33", "0.40", "--direction", "up"]
TABLE1 = {"slip": "configs/table1_slip.yaml", "slip_cop_mu0": "configs/table1_slipcop_mu0.yaml",
          "slip_cop_mu1": "configs/table1_slipcop_mu1.yaml"}
#: the SLIP speed line of the paper sweep the scipy peer follows
PEER_LINE = "speed-slip-low_stiffness-h0.500"


def _command_text(args) -> str:
    return "slipcop-ocp " + " ".join(args)


def timed(args, out: Path) -> float:
    """Wall seconds of ``python -m slipcop_ocp ARGS --out OUT`` (a new folder)."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "slipcop_ocp", *args, "--out", str(out)], cwd=ROOT,
                   env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def side_by_side(pairs: dict, repeats: int, tmp: Path) -> dict:
    """Each ``name -> (args, baseline args or None)``, alternating, ``repeats`` times."""
    out = {}
    for name, (args, base) in pairs.items():
        col, sh = [], []
        for r in range(repeats):
            col.append(timed(args, tmp / f"{name}-c{r}"))
            if base is not None:
                sh.append(timed(base, tmp / f"{name}-s{r}"))
        entry = {"command": _command_text(args), "collocation_s": col}
        if base is not None:
            entry.update(baseline_command=_command_text(base), shooting_s=sh,
                         ratio=statistics.median(sh) / statistics.median(col))
        out[name] = entry
    return out


PER_GAIT_SCRIPT = """
import json, sys, time
t0 = time.perf_counter()
from slipcop_ocp.config import from_dict, load_config
from slipcop_ocp.sweep import sweep
from slipcop_ocp.sweep.lines import solver_for
from slipcop_ocp.sweep.plan import plan_entries
from slipcop_ocp.branches import branch_system
t_import = time.perf_counter() - t0
cfg = load_config("configs/paper_sweep.yaml", ["sweep.families=false"])
t1 = time.perf_counter()
for entry in plan_entries(cfg):
    solver = solver_for(entry.method, from_dict(entry.seed))
    solver.cycle_map, branch_system(solver)
t_build = time.perf_counter() - t1
t2 = time.perf_counter()
summary = sweep(cfg, sys.argv[1], jobs=1)
t_sweep = time.perf_counter() - t2
print(json.dumps({"import_s": t_import, "build_s": t_build, "sweep_s": t_sweep,
                  "converged_rows": summary.converged}))
"""


def per_gait(tmp: Path) -> dict:
    """The paper sweep (lines only) on one process: wall, import, builds, converged rows."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", PER_GAIT_SCRIPT, str(tmp / "per_gait")],
                          cwd=ROOT, env=env, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    data = json.loads(done.stdout.strip().splitlines()[-1])
    data["wall_s"] = wall
    data["per_gait_ms"] = 1e3 * (wall - data["import_s"] - data["build_s"]) / max(
        data["converged_rows"], 1)
    return data


def scipy_peer() -> dict:
    """brentq on the SLIP half-step residual along the paper sweep's SLIP speed line."""
    cfg = load_config(ROOT / PAPER, ["sweep.families=false"])
    line = next(ln for ln in plan_lines(cfg) if ln.line_id == PEER_LINE)
    configs = [line.config_at(i) for i in range(len(line.values))]
    seed = line.seed_index
    order = list(range(seed, len(configs))) + list(range(seed - 1, -1, -1))

    def residual(config, k):
        sh = config.shooting
        step = simulate_step(conditions_of(config), k, 0.0, 0.0, rtol=sh.rtol, atol=sh.atol,
                             half_step=True)
        if not step.ok:
            return float("nan")
        s = step.final_state
        return float(2 * s[0] - s[4] - s[6])

    found, times = {}, []
    k_prev = 28.56  # Table 1's SLIP gait (low-stiffness branch), the line's seed
    for i in order:
        if i == seed - 1:
            k_prev = found.get(seed, k_prev)
        config = configs[i]
        t0 = time.perf_counter()
        root = None
        for width in (0.5, 1.0, 2.0, 4.0):  # a bracket around the previous gait's k
            lo, hi = k_prev - width, k_prev + width
            f_lo, f_hi = residual(config, lo), residual(config, hi)
            if f_lo * f_hi < 0:
                root = brentq(lambda k, c=config: residual(c, k), lo, hi, xtol=1e-10)
                break
        times.append(time.perf_counter() - t0)
        if root is not None:
            found[i] = k_prev = root
    converged = len(found)
    return {"line": PEER_LINE, "points": len(configs), "converged": converged,
            "stiffness": {str(i): k for i, k in sorted(found.items())},
            "total_s": sum(times),
            "per_gait_ms": 1e3 * sum(times) / max(converged, 1)}


def user_timing(repeats: int = 3, sweep_repeats: int = 1, shooting_sweep: bool = True,
                shipped: bool = True, models=tuple(TABLE1), sweeps: bool = True) -> dict:
    """All of the module docstring's measurements; ``repeats`` per command (the sweeps:
    ``sweep_repeats``, the shooting sweep once if ``shooting_sweep``; no sweeps and no
    per-gait run without ``sweeps``), ``solve`` for the Table 1 ``models``."""
    load_start = list(os.getloadavg())
    with tempfile.TemporaryDirectory(prefix="slipcop_user_") as tmp:
        tmp = Path(tmp)
        pairs = {f"solve_{m}": (["solve", TABLE1[m]], ["shoot", TABLE1[m]]) for m in models}
        pairs["continue"] = (CONTINUE, CONTINUE + ["--method", "shooting"])
        out = side_by_side(pairs, repeats, tmp)
        if not sweeps:
            out["scipy_peer"] = scipy_peer()
            out["load_average_start"], out["load_average_end"] = load_start, list(
                os.getloadavg())
            out["cores"] = os.cpu_count()
            return out
        sweeps = {"paper_sweep_lines": (["sweep", PAPER, *LINES_ONLY],
                                        ["sweep", PAPER, *LINES_ONLY, "--set",
                                         "sweep.method=shooting"] if shooting_sweep else None)}
        out.update(side_by_side(sweeps, 1, tmp))
        lines = out["paper_sweep_lines"]
        for r in range(1, sweep_repeats):
            lines["collocation_s"].append(timed(["sweep", PAPER, *LINES_ONLY],
                                                tmp / f"lines-{r}"))
        if "shooting_s" in lines:  # the shooting run's neighbour, under the same load
            lines["ratio"] = lines["shooting_s"][0] / lines["collocation_s"][0]
        if shipped:
            out.update(side_by_side({"paper_sweep": (["sweep", PAPER], None)}, 1, tmp))
        out["per_gait"] = per_gait(tmp)
    out["scipy_peer"] = scipy_peer()
    out["load_average_start"], out["load_average_end"] = load_start, list(os.getloadavg())
    out["cores"] = os.cpu_count()
    return out


if __name__ == "__main__":
    print(json.dumps(user_timing(repeats=1, sweep_repeats=1, shooting_sweep=False,
                                 shipped=False), indent=1))
