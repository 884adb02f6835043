"""The speed range of each model of the paper sweep from its region boundary (issue 19).

    python benchmarks/speed_range.py [--config configs/paper_sweep.yaml]
                                     [--out benchmarks/speed_range.json]
                                     [--figure docs/speed_range.png]

For each model of ``sweep.models`` (SLIP low-stiffness branch; SLIP_COP mu = 0 and
mu = 1 with their COP rules; theta0 and the COP bounds of Table 2 moving with the apex
speed), :func:`slipcop_ocp.speed_range.speed_range` follows the curve of folds of the
model's speed branch in (apex speed, apex height) over the heights of Algorithm 1 and
reads the existence region and its speed range off it. Writes, per model, the curve's
points (speed, height, k, verified), the region's lowest and highest speed and where they
are reached, its share of each speed class, the classes it covers and the verdict against
the paper; the figure of the regions (``docs/regions.md``, "The speed range of each
model"); and the fingerprint of the code (``python docs/generate.py`` writes the README's
and docs/regions.md's speed-range lines from this file). ``slipcop-ocp report RUN`` uses
``RUN/speed_range.json`` when it is there (``--out RUN/speed_range.json``).
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from docs_generate import generate_module  # noqa: E402

from slipcop_ocp import load_config  # noqa: E402
from slipcop_ocp.result import library_versions, provenance  # noqa: E402
from slipcop_ocp.speed_range import COLUMN_STEP_MPS, study, write_results  # noqa: E402

CONFIG = ROOT / "configs" / "paper_sweep.yaml"
RESULTS = "benchmarks/speed_range.json"
FIGURE = ROOT / "docs" / "speed_range.png"


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", type=Path, default=CONFIG)
    parser.add_argument("--out", type=Path, default=ROOT / RESULTS)
    parser.add_argument("--figure", type=Path, default=FIGURE)
    args = parser.parse_args()
    config = load_config(args.config)
    ranges = study(config)
    for r in ranges:
        if r.failure:
            print(f"{r.label}: no curve: {r.failure}", flush=True)
            continue
        print(f"{r.label}: {len(r.curve)} curve points ({sum(p['verified'] for p in r.curve)}"
              f" verified) in {r.wall_time_s:.1f} s; speeds {r.lowest['speed_mps']:.3f}-"
              f"{r.highest['speed_mps']:.3f} m/s ({r.highest['where']}), classes "
              f"{', '.join(r.covered)}; paper {' to '.join(r.paper)}: "
              f"{'agrees' if r.agrees else 'differs'}", flush=True)
    meta = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": "python benchmarks/speed_range.py " + " ".join(sys.argv[1:]),
        "config": _shown(args.config), "machine": platform.machine(),
        "cpus": os.cpu_count(), "library_versions": library_versions(),
        "git_commit": provenance()["git_commit"], "figure": _shown(args.figure),
        "column_step_mps": COLUMN_STEP_MPS}
    if args.out.resolve() == (ROOT / RESULTS).resolve():
        meta["fingerprint"] = generate_module().fingerprint(RESULTS, ROOT)
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    write_results(ranges, config, args.out, args.figure, meta)
    print(f"wrote {args.out} and {args.figure}")


def _shown(path: Path) -> str:
    """A path relative to the repository where it lies inside it."""
    path = path.resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


if __name__ == "__main__":
    main()
