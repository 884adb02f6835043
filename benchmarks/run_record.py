"""The record of a benchmark run that its results file opens with (date, command, config,
machine, cores, load, library versions, commit), one piece for the benchmark scripts."""

from __future__ import annotations

import datetime
import os
import platform
import sys
from pathlib import Path

from slipcop_ocp.result import library_versions, provenance

ROOT = Path(__file__).resolve().parent.parent


def run_record(script: str, config: Path, load_at_start: float) -> dict:
    """``date``, ``command`` (``python benchmarks/<script>`` and its arguments), ``config``
    (relative to the checkout), ``machine``, ``cpus``, ``load_at_start`` and
    ``load_at_end`` (now), ``library_versions``, ``git_commit``."""
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": f"python benchmarks/{script} " + " ".join(sys.argv[1:]),
        "config": str(Path(config).relative_to(ROOT)), "machine": platform.machine(),
        "cpus": os.cpu_count(), "load_at_start": load_at_start,
        "load_at_end": os.getloadavg()[0], "library_versions": library_versions(),
        "git_commit": provenance()["git_commit"]}
