"""The gait atlas of the SLIP apex-speed line through Table 1, and the shooting baseline
tracing the same branches, side by side in one run.

    python benchmarks/atlas.py [--out benchmarks/atlas.json]

1. Runs ``slipcop-ocp atlas configs/table1_slip.yaml --parameter apex.speed --range 0.30
   0.40`` as a whole process (its wall time, the machine's load) and checks its files:
   the symmetric branch, its fold, the asymmetric branch, both period-2 branches (one
   from each period doubling), every converged row re-simulated (``gait_status``).
2. Then, as a whole process too (``--shooting DIR``), traces each branch of that atlas
   with the shooting baseline: the config's branch by ``trace(..., method="shooting")``
   from the same cold start, every other by
   :class:`~slipcop_ocp.branches.ShootingBranchProblem` of its cycle (the full step,
   the stride) from the atlas row next to its switch point, both ways over the same
   range. The shooting baseline has no switching: it is given its starts.

Writes ``benchmarks/atlas.json`` (docs/atlas.md's worked example is generated from it:
``python docs/generate.py``). The JSON records the fingerprint of the code that wrote it
(docs/generate.py's module docstring).
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from docs_generate import generate_module  # noqa: E402

from slipcop_ocp import cycle as cyc  # noqa: E402
from slipcop_ocp import load_config  # noqa: E402
from slipcop_ocp.atlas import SAME_POINT_TOL  # noqa: E402
from slipcop_ocp.branches import (  # noqa: E402
    DS_MAX,
    LAM_TOL,
    SHOOTING_STEP_TOL,
    BranchResult,
    ShootingBranchProblem,
    branch_row,
    follow,
    trace,
)
from slipcop_ocp.cli import build_parser  # noqa: E402

RESULTS = "benchmarks/atlas.json"
CONFIG = "configs/table1_slip.yaml"
PARAMETER, LO, HI = "apex.speed", 0.30, 0.40
COMMAND = ["atlas", CONFIG, "--parameter", PARAMETER, "--range", str(LO), str(HI),
           "--no-progress"]
CYCLES = {"asymmetric": cyc.steps(1), "period-2": cyc.steps(2)}


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _process(args: list[str]) -> tuple[float, subprocess.CompletedProcess]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True,
                          text=True)
    return time.perf_counter() - t0, done


def _branch_summary(rows: list[dict]) -> dict:
    lam = [float(r["parameter_value"]) for r in rows]
    return {"points": len(rows), "lam_min": min(lam), "lam_max": max(lam),
            "specials": sorted(f"{r['special']} {r['kind']}".strip() for r in rows
                               if r["special"] and r["status"] != "switch")}


def atlas_part(out: Path) -> dict:
    """Run the atlas command, read its files, check what the issue asks of it."""
    build_parser().parse_args([*COMMAND, "--out", str(out)])  # the command is valid
    load = os.getloadavg()[0]
    wall, done = _process(["-m", "slipcop_ocp", *COMMAND, "--out", str(out)])
    if done.returncode != 0:
        raise SystemExit(f"the atlas failed ({done.returncode}):\n{done.stderr}")
    rows = _rows(out / "atlas.csv")
    specials = _rows(out / "specials.csv")
    graph = json.loads((out / "atlas.json").read_text())
    branches = []
    for b in graph["branches"]:
        mine = [r for r in rows if int(r["branch_id"]) == b["branch_id"]]
        branches.append({**{k: b[k] for k in ("branch_id", "parent_id", "origin_row",
                                              "switch", "cycle", "depth", "wall_time_s")},
                         **_branch_summary(mine)})
    converged = [r for r in rows if r["status"] == "converged"]
    period2 = [b for b in graph["branches"] if b["cycle"] == "period-2"
               and b["parent_id"] == 0]
    checks = {
        "symmetric branch": graph["branches"][0]["cycle"] == "symmetric",
        "its fold": any(r["branch_id"] == "0" and r["special"] == "fold" for r in rows),
        "asymmetric branch": any(b["cycle"] == "asymmetric" for b in graph["branches"]),
        "both period-2 branches": len({b["origin_row"] for b in period2}) == 2,
        "every converged row re-simulated": all(r["gait_status"] == "converged"
                                                for r in converged),
    }
    return {"command": ["slipcop-ocp", *COMMAND], "wall_time_s": wall, "load_at_start": load,
            "atlas_time_s": graph["wall_time_s"], "rows": len(rows),
            "converged_rows": len(converged),
            "verified_rows": sum(r["gait_status"] == "converged" for r in converged),
            "special_points": len(specials),
            "switches": sorted(f"{s['switch']} at {float(s['parameter_value']):.6f}"
                               for s in specials if s["switch"]),
            "branches": branches, "checks": checks}


def _start(rows: list[dict]) -> dict:
    """The row next to a branch's switch row (its first regular converged neighbour)."""
    head = next(i for i, r in enumerate(rows) if r["status"] == "switch")
    for j in sorted(range(len(rows)), key=lambda k: (abs(k - head), k)):
        r = rows[j]
        if j != head and not r["special"] and r["gait_status"] == "converged":
            return r
    raise SystemExit("no regular row next to a switch point")


def shooting_part(atlas_dir: Path) -> dict:
    """Trace every branch of the atlas in ``atlas_dir`` by shooting (module docstring)."""
    config = load_config(ROOT / CONFIG)
    rows = _rows(atlas_dir / "atlas.csv")
    graph = json.loads((atlas_dir / "atlas.json").read_text())
    out = []
    for b in graph["branches"]:
        t0 = time.perf_counter()
        if b["parent_id"] is None:
            result = trace(config, PARAMETER, LO, HI, direction="both", method="shooting")
        else:
            mine = [r for r in rows if int(r["branch_id"]) == b["branch_id"]]
            start = _start(mine)
            lam = float(start["parameter_value"])
            problem = ShootingBranchProblem(config, PARAMETER, cycle=CYCLES[b["cycle"]])
            cfg = problem.config_at(lam)
            values = {"stiffness": float(start["stiffness"]),
                      "apex_offset": float(start["apex_offset"])}
            polished = problem.solver.solve(cfg, x0=[values[n] for n in problem.names])
            result = BranchResult(parameter=PARAMETER, start=polished, config=cfg)
            if polished.converged:
                follow(problem, problem.u_of(polished.warm_start["x"]), lam, "both",
                       dict(lam_range=(LO, HI), ds=0.01, ds_max=DS_MAX[PARAMETER],
                            max_points=100, lam_tol=LAM_TOL, tol=config.shooting.tol,
                            step_tol=SHOOTING_STEP_TOL), result, PARAMETER, branch_row)
        entry = {"branch_id": b["branch_id"], "cycle": b["cycle"],
                 "wall_time_s": time.perf_counter() - t0, "ok": result.ok}
        if result.ok:
            entry.update(_branch_summary([{k: str(v) for k, v in r.items()}
                                          for r in result.rows]))
            entry["stop_reasons"] = list(result.branch.stop_reasons)
        out.append(entry)
    return {"branches": out}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=str(ROOT / RESULTS))
    parser.add_argument("--shooting", metavar="ATLAS_DIR", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.shooting:  # the shooting part, as its own process
        print(json.dumps(shooting_part(Path(args.shooting))))
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        atlas = atlas_part(Path(tmp) / "atlas")
        load = os.getloadavg()[0]
        wall, done = _process([str(Path(__file__).resolve()), "--shooting",
                               str(Path(tmp) / "atlas")])
        if done.returncode != 0:
            raise SystemExit(f"the shooting part failed:\n{done.stderr}")
        shooting = {"wall_time_s": wall, "load_at_start": load,
                    **json.loads(done.stdout.splitlines()[-1])}
    data = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "cpus": os.cpu_count(), "load_at_end": os.getloadavg()[0],
            "parameter": PARAMETER, "range": [LO, HI], "config": CONFIG,
            "same_point_tol": SAME_POINT_TOL, "atlas": atlas,
            "shooting": shooting, "ratio_atlas_to_shooting":
                atlas["wall_time_s"] / shooting["wall_time_s"],
            "fingerprint": generate_module().fingerprint(RESULTS, ROOT)}
    Path(args.out).write_text(json.dumps(data, indent=1) + "\n")
    failed = [name for name, ok in atlas["checks"].items() if not ok]
    print(f"atlas {atlas['wall_time_s']:.1f} s, shooting {shooting['wall_time_s']:.1f} s "
          f"(ratio {data['ratio_atlas_to_shooting']:.2f}); checks failed: "
          f"{', '.join(failed) or 'none'}; wrote {args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
