"""Issue 10's acceptance benchmark: the whole ``slipcop-ocp sweep`` process on branches.

Runs, one after the other on this machine (default ``--jobs 2``), each as its own process
timed from outside (wall clock around the process, like ``/usr/bin/time``: Python start-up,
imports, NLP builds, the sweep, the files):

1. ``slipcop-ocp sweep CONFIG --set sweep.families=false`` (collocation, lines only);
2. ``slipcop-ocp sweep CONFIG`` as configured (``configs/paper_sweep.yaml``: with the
   SLIP_COP families), and the families' own time (``family_time_s`` of families.csv,
   summed over the workers);
3. ``slipcop-ocp sweep CONFIG --set sweep.method=shooting`` (shooting has no families).

Every converged row of every run is checked against its saved gait: ``solution.json``
exists, the gait is ``converged`` and its independent verification (the judge's
re-simulation) passed, with the row's periodicity residual within the config's
verification tolerance. A run with an unverified converged row is reported as such.

    python benchmarks/sweep_branches.py [--config configs/paper_sweep.yaml] [--jobs 2]
        [--skip-shooting] [--out benchmarks/sweep_branches.json]

Targets (issue 10): run 1 <= 5 s, and >= 10x faster than run 3.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from slipcop_ocp.config import load_config  # noqa: E402
from slipcop_ocp.result import library_versions, load_result, package_version  # noqa: E402

TARGET_WALL_S = 5.0
TARGET_SPEEDUP = 10.0


def _rows(path: Path) -> list:
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def verify_rows(out: Path, tolerance: float) -> dict:
    """Every converged row against its gait files (see the module docstring)."""
    rows = _rows(out / "sweep.csv")
    bad = []
    converged = [r for r in rows if r["status"] == "converged"]
    for r in converged:
        try:
            gait = load_result(out / r["gait_dir"])
        except Exception as exc:  # noqa: BLE001 - reported
            bad.append(f"{r['row_id']}: {exc!r}")
            continue
        ver = gait.verification or {}
        if not gait.converged or ver.get("passed") is not True \
                or float(r["periodicity_residual"]) > tolerance:
            bad.append(f"{r['row_id']}: not verified ({gait.failure})")
    points = {(r["line"], r["point"]) for r in rows}
    return {"rows": len(rows), "grid_points": len(points), "converged_rows": len(converged),
            "no_gait_rows": sum(r["status"] == "no_gait" for r in rows),
            "failed_rows": sum(r["status"] == "failed" for r in rows),
            "unverified_converged_rows": bad[:20], "all_converged_rows_verified": not bad}


def run(config: Path, jobs: int, sets: list, label: str) -> dict:
    """One whole ``slipcop-ocp sweep`` process, timed from outside."""
    with tempfile.TemporaryDirectory(prefix="bench_branches_") as tmp:
        out = Path(tmp) / "out"
        cmd = [sys.executable, "-m", "slipcop_ocp", "sweep", str(config), "--out", str(out),
               "--jobs", str(jobs), "--no-progress"]
        for s in sets:
            cmd += ["--set", s]
        env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
        wall = time.perf_counter() - t0
        cfg = load_config(config, sets)
        result = {"label": label, "command": " ".join(["slipcop-ocp", "sweep", str(config)]
                                                      + [f"--set {s}" for s in sets]),
                  "jobs": jobs, "wall_s": wall, "returncode": proc.returncode,
                  "stderr_tail": proc.stderr[-500:] if proc.returncode else ""}
        result.update(verify_rows(out, cfg.verification.periodicity_tolerance))
        families = _rows(out / "families.csv")
        if families:
            result["families"] = len(families)
            result["families_nonempty"] = sum(f["status"] == "family" for f in families)
            result["family_time_s"] = sum(float(f["family_time_s"] or 0) for f in families)
        result["specials"] = len(_rows(out / "specials.csv"))
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "paper_sweep.yaml"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--skip-shooting", action="store_true")
    ap.add_argument("--reuse-shooting", metavar="JSON",
                    help="take the shooting run from an earlier result file of this script "
                    "(marked as such) instead of running it again")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "sweep_branches.json"))
    args = ap.parse_args(argv)
    config = Path(args.config)
    runs = [run(config, args.jobs, ["sweep.families=false"], "collocation, lines only"),
            run(config, args.jobs, [], "collocation, as configured (families)")]
    if args.reuse_shooting:
        earlier = json.loads(Path(args.reuse_shooting).read_text())
        shooting = next(r for r in earlier["runs"] if r["label"].startswith("shooting"))
        shooting = {**shooting, "label": "shooting (reused from an earlier run)",
                    "reused_from": {"package_version": earlier["package_version"],
                                    "load_average": earlier["load_average"]}}
        runs.append(shooting)
    elif not args.skip_shooting:
        runs.append(run(config, args.jobs, ["sweep.method=shooting"], "shooting"))
    lines_only = runs[0]
    summary = {"wall_s": lines_only["wall_s"], "target_wall_s": TARGET_WALL_S,
               "meets_wall": lines_only["wall_s"] <= TARGET_WALL_S
               and lines_only["all_converged_rows_verified"],
               "family_study_s": runs[1]["wall_s"] - lines_only["wall_s"],
               "family_time_s": runs[1].get("family_time_s")}
    if len(runs) > 2:
        summary["speedup_vs_shooting"] = runs[2]["wall_s"] / lines_only["wall_s"]
        summary["meets_speedup"] = summary["speedup_vs_shooting"] >= TARGET_SPEEDUP
    result = {"package_version": package_version(), "library_versions": library_versions(),
              "cpu_count": os.cpu_count(), "load_average": os.getloadavg(),
              "runs": runs, "summary": summary}
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print("| run | wall s | rows | converged | no_gait | failed | all verified |")
    print("|---|---|---|---|---|---|---|")
    for r in runs:
        print(f"| {r['label']} | {r['wall_s']:.1f} | {r['rows']} | {r['converged_rows']} | "
              f"{r['no_gait_rows']} | {r['failed_rows']} | {r['all_converged_rows_verified']} |")
    print(json.dumps(summary, indent=2))
    return 0 if all(r["returncode"] == 0 for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
