"""The SLIP speed-height region map, whole command, timed (issue 19's acceptance: < 30 s).

    python benchmarks/regions.py [--out benchmarks/regions.json] [--figure docs/regions.png]

Runs ``slipcop-ocp regions configs/table1_slip.yaml --parameters apex.speed apex.height``
with the default ranges (the paper's speed classes 0.70-2.19 m/s, apex heights from
sin(theta0) to 1, theta0 = 76.33 deg) as a subprocess, as a user would, and times the
whole process (interpreter start, imports, the build of the collocation solver, the
lines, the curves, the direct solves of the cells, the files and the figure). Writes the
wall time against the 30 s target, the command's own stage times, the lines, curves and
cells with their agreement counts, the machine's load before and after, and the
fingerprint of the code (``benchmarks/regions.json``); copies the figure to ``--figure``
(docs/regions.md shows it, its worked example is generated from the results file by
``python docs/generate.py``).
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from docs_generate import generate_module  # noqa: E402

from slipcop_ocp.cli import COMMANDS  # noqa: E402  (the command run: its code is fingerprinted)
from slipcop_ocp.regions.table import REGION_COLUMNS  # noqa: E402
from slipcop_ocp.result import library_versions, provenance  # noqa: E402

CONFIG = "configs/table1_slip.yaml"
RESULTS = "benchmarks/regions.json"
TARGET_S = 30.0  # issue 19: the whole process on the 2-core machine
COMMAND = ["regions", CONFIG, "--parameters", "apex.speed", "apex.height", "--no-progress"]


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / RESULTS)
    parser.add_argument("--figure", type=Path, default=ROOT / "docs" / "regions.png")
    args = parser.parse_args()
    load_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "map"
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "slipcop_ocp", *COMMAND, "--out",
                               str(out)], cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            sys.exit(f"the command failed ({proc.returncode}):\n{proc.stdout}{proc.stderr}")
        cells, lines, curves = (_rows(out / f"{n}.csv") for n in ("regions", "lines",
                                                                    "curves"))
        assert tuple(cells[0]) == REGION_COLUMNS
        shutil.copyfile(out / "regions.png", args.figure)
    stages = {}  # the command's own summary line: its stage times are in the results
    for text in proc.stdout.splitlines():
        if text.startswith("stages:"):
            stages = {k: float(v) for k, v in (p.split("=") for p in text.split()[1:])}
    data = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": "python benchmarks/regions.py " + " ".join(sys.argv[1:]),
        "regions_command": "slipcop-ocp " + " ".join(COMMAND[:-1]),
        "regions_help": COMMANDS["regions"][1],
        "config": CONFIG, "machine": platform.machine(), "cpus": os.cpu_count(),
        "load_at_start": load_start, "load_at_end": os.getloadavg()[0],
        "library_versions": library_versions(), "git_commit": provenance()["git_commit"],
        "wall_time_s": wall, "target_s": TARGET_S, "met": wall < TARGET_S,
        "stage_times_s": stages,
        "lines": [{k: r[k] for k in ("line", "second_value", "status", "points", "row",
                                     "special", "kind", "first_value", "stiffness",
                                     "stable", "curve")} for r in lines],
        "curves": curves,
        "cells": len(cells),
        "cells_classified": sum(r["agrees"] in ("yes", "no") for r in cells),
        "cells_agree": sum(r["agrees"] == "yes" for r in cells),
        "cells_exist": sum(r["exists"] == "True" for r in cells),
        "cells_stable": sum(r["stable"] == "True" for r in cells),
        "cells_disagree": [{k: r[k] for k in ("first_value", "second_value", "gaits",
                                              "stable", "solve_status", "solve_stable",
                                              "note")}
                           for r in cells if r["agrees"] == "no"],
        "cells_existence_agree": sum((r["exists"] == "True")
                                     == (r["solve_status"] == "converged") for r in cells),
        "stdout": proc.stdout,
        "fingerprint": generate_module().fingerprint(RESULTS, ROOT)}
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"regions: {wall:.1f} s whole process (target {TARGET_S:g} s), "
          f"{data['cells_agree']} of {data['cells_classified']} cells agree; wrote "
          f"{args.out} and {args.figure}")


if __name__ == "__main__":
    main()
