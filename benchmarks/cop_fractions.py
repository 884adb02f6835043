"""How far the SLIP_COP branches reach in walking speed, per COP selection rule.

    python benchmarks/cop_fractions.py [--jobs N] [--out benchmarks/cop_fraction_study.json]

Runs the paper sweep's speed line at one apex-height fraction (``--height``, default 0.5;
no height lines) for SLIP_COP mu = 0 and mu = 1, once per selection rule: the apex COP
speed at a fixed fraction of the Table 2 interval (0.05, 0.1, 0.3, 0.6) and the apex COP
speed left free with minimum stiffness. Writes, per rule and mu, how many of the speeds
(grid points) have a converged gait (on any side of a fold), the lowest and highest such
speed, and at how many of them a gait sits on the stiffness bound, into
``benchmarks/cop_fraction_study.json``; docs/sweep.md's table is generated from it
(``python docs/generate.py``). The families (``sweep.families``) are off: the counts are
of the lines' rows. A fixed fraction's line is traced as a branch;
``min_stiffness``'s is walked point by point (``slipcop_ocp.sweep.lines.WalkedLine``).

The JSON records the fingerprint of the code that wrote it (docs/generate.py's module
docstring): after a change to that code ``python docs/generate.py --check`` calls the file
stale until this script is run again.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from docs_generate import generate_module  # noqa: E402

from slipcop_ocp import load_config, sweep  # noqa: E402

RESULTS = "benchmarks/cop_fraction_study.json"


SELECTIONS = (
    ("fraction 0.05", {"cop.apex_speed_fraction": 0.05}),
    ("fraction 0.10", {"cop.apex_speed_fraction": 0.1}),
    ("fraction 0.30", {"cop.apex_speed_fraction": 0.3}),
    ("fraction 0.60", {"cop.apex_speed_fraction": 0.6}),
    ("`min_stiffness` (fd free in the bounds)", {"cop.selection": "min_stiffness"}),
)


def _models(settings: dict) -> str:
    """A ``sweep.models`` override: one SLIP_COP entry per mu with ``settings``."""
    body = ", ".join(f"{k}: {v}" for k, v in settings.items())
    return "[" + ", ".join(f"{{model: slip_cop, mu: {mu}, branch: mu{mu}, set: {{{body}}}}}"
                           for mu in (0, 1)) + "]"


def study(jobs: int, height: float) -> dict:
    out = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
           "command": "python benchmarks/cop_fractions.py", "height_fraction": height,
           "jobs": jobs, "fingerprint": generate_module().fingerprint(RESULTS, ROOT),
           "selections": []}
    for label, settings in SELECTIONS:
        overrides = [f"sweep.models={_models(settings)}", f"sweep.heights=[{height}]",
                     "sweep.height_lines=[]", "sweep.families=false"]
        config = load_config(ROOT / "configs" / "paper_sweep.yaml", overrides)
        with tempfile.TemporaryDirectory() as tmp:
            sweep(config, Path(tmp) / "s", jobs=jobs, progress=False)
            with open(Path(tmp) / "s" / "sweep.csv", newline="") as fh:
                rows = list(csv.DictReader(fh))
        speeds = sorted({float(r["apex_speed_mps"]) for r in rows})
        out.update(speeds=len(speeds), speed_min_mps=speeds[0], speed_max_mps=speeds[-1])
        by_mu = {}
        lower = config.stiffness.lower
        for mu in ("0", "1"):
            # per grid point: a point has a gait if any of its rows (fold sides, further
            # branches) converged; at the bound if one of its gaits is
            mine = [r for r in rows if r["mu"] == mu]
            points = {int(r["point"]) for r in mine}
            good = [r for r in mine if r["status"] == "converged"]
            reached = {int(r["point"]): float(r["apex_speed_mps"]) for r in good}
            bound = {int(r["point"]) for r in good if abs(float(r["stiffness"]) - lower) < 1e-6}
            v = sorted(reached.values())
            by_mu[mu] = {"points": len(points), "converged": len(reached),
                         "min_mps": v[0] if v else None, "max_mps": v[-1] if v else None,
                         "stiffness_at_bound": len(bound)}
        out["selections"].append({"label": label, "settings": settings, "by_mu": by_mu})
        print(label, json.dumps(by_mu), flush=True)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--height", type=float, default=0.5)
    parser.add_argument("--out", type=Path, default=ROOT / RESULTS)
    args = parser.parse_args()
    data = study(args.jobs, args.height)
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
