"""Would a single ``solve`` pay less with CasADi functions cached on disk or a lighter import?

Measures, in fresh processes on this machine (issue 21, item 5):

- the import of the package, and of what it cannot do without: ``scipy.integrate``
  (``solve_ivp``: the default guess and the independent re-simulation) imports
  ``scipy.optimize`` itself, so a lighter import cannot leave it out;
- the builds of a ``solve`` (the half-step transcription, IPOPT's ``nlpsol``, the step
  map for the judge) against loading the same CasADi functions from their serialised
  form (``Function.serialize`` / ``Function.deserialize``).

Writes ``build_levers.json`` next to this file (``--out`` elsewhere) and prints it.
Usage: ``python benchmarks/build_levers.py [--repeats N] [--out FILE]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

IMPORTS = {"slipcop_ocp": "import slipcop_ocp",
           "scipy.integrate": "import scipy.integrate",
           "scipy.optimize": "import scipy.optimize",
           "casadi": "import casadi"}
#: whether scipy.integrate alone brings scipy.optimize (then no import can leave it out)
INTEGRATE_NEEDS_OPTIMIZE = ("import sys, scipy.integrate; "
                            "print(json.dumps('scipy.optimize' in sys.modules))")

BUILD_SCRIPT = """
import casadi as ca
from slipcop_ocp.config import load_config
from slipcop_ocp import cycle
from slipcop_ocp.solver import transcription_structure
from slipcop_ocp.transcription import CycleTranscription
cfg = load_config("configs/table1_slip.yaml")
st = transcription_structure(cfg)
st_step = transcription_structure(cfg, cycle.steps(1))
out, opts = {}, {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}
def timed(name, f):
    t = time.perf_counter()
    value = f()
    out[name] = time.perf_counter() - t
    return value
tr = timed("half_step_transcription_s", lambda: CycleTranscription(st))
timed("nlpsol_s", lambda: ca.nlpsol("s", "ipopt", tr.nlp, opts))
sm = timed("step_map_s", lambda: CycleTranscription(st_step).map_functions[0])
nlp = ca.Function("nlp", [tr.nlp["x"], tr.nlp["p"]], [tr.nlp["g"]])
blobs = {"nlp": nlp.serialize(), "step_map": sm.serialize()}
g = timed("nlp_load_s", lambda: ca.Function.deserialize(blobs["nlp"]))
x, p = ca.SX.sym("x", nlp.size1_in(0)), ca.SX.sym("p", nlp.size1_in(1))
timed("nlpsol_from_loaded_s", lambda: ca.nlpsol(
    "s", "ipopt", {"x": x, "p": p, "f": ca.SX(0), "g": g(x, p)}, opts))
timed("step_map_load_s", lambda: ca.Function.deserialize(blobs["step_map"]))
out["serialised_bytes"] = {k: len(v) for k, v in blobs.items()}
print(json.dumps(out))
"""


def _run(code: str) -> str:
    """stdout of ``code`` in a new Python process (the last line)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", "import json, time\n" + code], cwd=ROOT,
                          env=env, capture_output=True, text=True, check=True)
    return done.stdout.strip().splitlines()[-1]


def _import_s(statement: str) -> float:
    return json.loads(_run(f"t = time.perf_counter()\n{statement}\n"
                           "print(json.dumps(time.perf_counter() - t))"))


def measure(repeats: int) -> dict:
    imports = {name: statistics.median(_import_s(code) for _ in range(repeats))
               for name, code in IMPORTS.items()}
    builds = [json.loads(_run(BUILD_SCRIPT)) for _ in range(repeats)]
    keys = [k for k in builds[0] if k.endswith("_s")]
    return {"load_average": list(os.getloadavg()), "cores": os.cpu_count(),
            "import_s": imports,
            "scipy_integrate_imports_scipy_optimize": json.loads(_run(INTEGRATE_NEEDS_OPTIMIZE)),
            "builds_s": {k: statistics.median(b[k] for b in builds) for k in keys},
            "serialised_bytes": builds[0]["serialised_bytes"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=str(HERE / "build_levers.json"))
    args = parser.parse_args(argv)
    result = measure(args.repeats)
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
