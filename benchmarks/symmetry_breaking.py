"""The asymmetric period-1 branch at the +1 point of the SLIP speed branch through Table 1.

    python benchmarks/symmetry_breaking.py [--out benchmarks/symmetry_breaking.json]

Traces the half-step branch of configs/table1_slip.yaml in ``apex.speed`` over
[0.30, 0.40] both ways, switches onto the asymmetric branch at every +1 branch point
(:func:`slipcop_ocp.symmetry_breaking.asymmetric_branch`), and tries the same at the +1
point of the touchdown-angle branch through Table 1 over [77, 78] deg (a +1 point whose
mode is symmetric: no asymmetric branch there). Writes the special points, each switch's
two detections of the point and, per half of the switched branch, its range of speed,
apex offset and stiffness, its stability and how it ends, into
``benchmarks/symmetry_breaking.json``; docs/continue.md's section "Symmetry breaking" is
generated from it (``python docs/generate.py``). About 15 s.

The JSON records the fingerprint of the code that wrote it (docs/generate.py's module
docstring): after a change to that code ``python docs/generate.py --check`` calls the file
stale until this script is run again.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from docs_generate import generate_module  # noqa: E402

from slipcop_ocp import load_config  # noqa: E402
from slipcop_ocp.branches import trace  # noqa: E402
from slipcop_ocp.symmetry_breaking import asymmetric_branch, symmetry_breakings  # noqa: E402

RESULTS = "benchmarks/symmetry_breaking.json"
CONFIG = "configs/table1_slip.yaml"
BRANCHES = (("apex.speed", (0.30, 0.40), []),
            ("touchdown_angle_deg", (77.0, 78.0), ["touchdown_angle_deg=77.4"]))
# points per half: past apex speed 0.373 the a < 0 half's largest multiplier grows fast
# (to 14 at 0.3753) and its steps shorten; the example stops each half at this limit
MAX_POINTS = 100


def _half(rows) -> dict:
    """What one half of a switched branch covers (its rows, the branch point left out)."""
    def span(key):
        values = [float(r[key]) for r in rows]
        return [min(values), max(values)]

    return {"points": len(rows), "parameter": span("parameter_value"),
            "apex_offset": span("apex_offset"), "stiffness": span("stiffness"),
            "stable": sum(bool(r["stable"]) for r in rows),
            "verified": sum(r["gait_status"] == "converged" for r in rows),
            "stopped": rows[-1]["special"] or "max_points",
            "specials": [[r["special"], r["kind"] or "", r["margin"] or "",
                          float(r["parameter_value"])] for r in rows if r["special"]]}


def _switch(steps, index) -> dict:
    t0 = time.perf_counter()
    asym = asymmetric_branch(steps, index, max_points=MAX_POINTS)
    row = steps.rows[index]
    out = {"row": index, "parameter_value": float(row["parameter_value"]),
           "stiffness": float(row["stiffness"]), "ok": asym.ok, "notes": asym.notes,
           "wall_time_s": time.perf_counter() - t0}
    heads = [i for i, r in enumerate(asym.rows) if r["status"] == "switch"]
    if heads:
        head = heads[0]
        out["branch_point"] = float(asym.rows[head]["parameter_value"])
        out["difference"] = abs(out["branch_point"] - out["parameter_value"])
        # each half's rows from the branch point outwards
        halves = [_half(h) for h in (asym.rows[:head][::-1], asym.rows[head + 1:]) if h]
        out["halves"] = sorted(halves, key=lambda h: h["apex_offset"][0])
    return out


def study() -> dict:
    """The branches, their special points and the switches (the module docstring)."""
    out = {}
    for parameter, (lo, hi), sets in BRANCHES:
        t0 = time.perf_counter()
        steps = trace(load_config(ROOT / CONFIG, sets), parameter, lo, hi,
                      direction="both")
        out[parameter] = {
            "config": CONFIG, "sets": sets, "range": [lo, hi], "points": len(steps.rows),
            "trace_s": time.perf_counter() - t0,
            "specials": [[r["special"], r["kind"] or "", float(r["parameter_value"]),
                          float(r["stiffness"])] for r in steps.rows
                         if r["special"] not in ("", None, "end")],
            "switches": [_switch(steps, i) for i in symmetry_breakings(steps)]}
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / RESULTS)
    args = parser.parse_args()
    data = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "branches": study(), "fingerprint": generate_module().fingerprint(RESULTS, ROOT)}
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
