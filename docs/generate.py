"""Write the measured numbers of README.md and docs/*.md from the files that hold them.

    python docs/generate.py            # rewrite every generated block in place
    python docs/generate.py --check    # exit 1 with a unified diff if a block is stale

A generated block is the text between

    <!-- generated: NAME -->
    ...
    <!-- end generated -->

and NAME is one of :data:`BLOCKS`. Each block is produced from one or two source files,
never typed in:

- ``docs/paper_report/summary.json``: written by ``slipcop-ocp report`` (the shipped report
  of the paper sweep: counts, Table 1 gaits, claims and verdicts);
- ``benchmarks/results.json``: written by ``python benchmarks/run.py`` (times, the
  shooting baseline, the paper sweep's wall time);
- ``benchmarks/cop_fraction_study.json``: written by ``python benchmarks/cop_fractions.py``
  (how far the SLIP_COP branches reach per COP rule);
- ``benchmarks/build_levers.json``: written by ``python benchmarks/build_levers.py``
  (import and build times of a single solve against serialised functions);
- ``docs/asymmetry.json``: written by ``python -m slipcop_ocp.asymmetry_study
  configs/asymmetry.yaml --out DIR`` (``DIR/asymmetry.json``, copied here with its figure);
- ``benchmarks/symmetry_breaking.json``: written by ``python
  benchmarks/symmetry_breaking.py`` (the +1 points of the SLIP branches through Table 1
  and the asymmetric branch switched onto there);
- ``benchmarks/atlas.json``: written by ``python benchmarks/atlas.py`` (the gait atlas of
  the SLIP speed line through Table 1 and the shooting baseline on its branches);
- ``benchmarks/grid_limit.json``: written by ``python benchmarks/grid_limit.py`` (the
  solve at fine grids behind the grid cap; the cap itself is read from
  ``slipcop_ocp/config.py``, ``MAX_COLLOCATION_POINTS``);
- ``benchmarks/boundary.json``: written by ``python benchmarks/boundary.py`` (the SLIP
  curve of folds in apex speed and height against a grid of one-parameter runs);
- ``benchmarks/speed_range.json``: written by ``python benchmarks/speed_range.py`` (the
  existence region and speed range of each paper-sweep model from its curve of folds).
- ``benchmarks/geyer_map.json``: written by ``python benchmarks/geyer_map.py`` (the
  Geyer et al. 2006 style map of SLIP at a fixed apex energy).
- ``benchmarks/regions.json``: written by ``python benchmarks/regions.py`` (the SLIP
  speed-height region map, ``slipcop-ocp regions`` timed as a whole process).

So after re-running a source (a new engine, a new machine) one command brings the docs in
line: ``python docs/generate.py``. The paper sweep's wall time is taken from the benchmark
only (its run records machine, date and load); the report's run gives the counts.

**Stale results files (the fingerprint rule).** A block can only be as new as its source
file, so a results file listed in :data:`FINGERPRINTED` records a *fingerprint* of the code
that wrote it (its ``"fingerprint"`` field, written by its producer through
:func:`fingerprint`), and ``--check`` recomputes it from the current tree:

- the files: the producer script, every module of ``slipcop_ocp`` it imports, followed
  transitively through every import statement (also those inside functions, and the
  ``__init__.py`` of each package on the way, and the modules a lazy ``__init__``
  resolves its public names from, its ``_PUBLIC`` table), and the producer's declared
  input files (e.g. the sweep config);
- each file's digest is taken over its meaning, not its bytes or its mtime (git keeps no
  mtimes): a Python file's syntax tree without docstrings (so comments, docstrings and
  formatting do not count), a YAML file's parsed data, any other file's bytes;
- the fingerprint is the SHA-256 of the sorted (path, digest) pairs; the per-file digests
  are kept too, so a stale file's message names the files that changed.

A results file whose fingerprint is missing or differs is *stale*: ``--check`` exits 1 and
names its producer (regenerate it, then ``python docs/generate.py``); a rewrite warns.
Whoever changes code a fingerprinted results file depends on regenerates that file in the
same change (after a merge, whoever merges regenerates it once). A new results file opts in
by an entry in :data:`FINGERPRINTED` and a ``fingerprint`` field written by its producer.
The others (the paper report's ``summary.json``, ``benchmarks/results.json``,
``docs/asymmetry.json``, ``benchmarks/grid_limit.json``) are not fingerprinted yet: they
take minutes to tens of minutes to regenerate.

Exit codes: 0 up to date (or rewritten), 1 ``--check`` found a stale block or a stale
results file, 2 an unknown block name, an unclosed block or a missing source file.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import hashlib
import importlib.util
import json
import re
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"(<!-- generated: (?P<name>[\w.-]+) -->\n)(?P<body>.*?)"
                   r"(<!-- end generated -->)", re.S)
OPEN = re.compile(r"<!-- generated: ([\w.-]+) -->")
SUMMARY = "docs/paper_report/summary.json"
BENCH = "benchmarks/results.json"
FRACTIONS = "benchmarks/cop_fraction_study.json"
ASYMMETRY = "docs/asymmetry.json"
GRID_LIMIT = "benchmarks/grid_limit.json"
BUILD_LEVERS = "benchmarks/build_levers.json"
SYMMETRY = "benchmarks/symmetry_breaking.json"
BOUNDARY = "benchmarks/boundary.json"
REGIONS = "benchmarks/regions.json"
ATLAS = "benchmarks/atlas.json"
SPEED_RANGE = "benchmarks/speed_range.json"
GEYER = "benchmarks/geyer_map.json"
CLASSES = ("very slow", "slow", "normal", "fast", "very fast")
TABLE1_KEYS = {"SLIP": "slip", "SLIP_COP, mu = 0": "slip_cop_mu0",
               "SLIP_COP, mu = 1": "slip_cop_mu1"}


#: Results files that record the fingerprint of the code that writes them (module
#: docstring): results file -> (producer script, its input files besides the code).
FINGERPRINTED = {
    FRACTIONS: ("benchmarks/cop_fractions.py", ("configs/paper_sweep.yaml",)),
    SYMMETRY: ("benchmarks/symmetry_breaking.py", ("configs/table1_slip.yaml",)),
    BOUNDARY: ("benchmarks/boundary.py", ("configs/table1_slip.yaml",)),
    REGIONS: ("benchmarks/regions.py", ("configs/table1_slip.yaml",)),
    ATLAS: ("benchmarks/atlas.py", ("configs/table1_slip.yaml",)),
    SPEED_RANGE: ("benchmarks/speed_range.py", ("configs/paper_sweep.yaml",)),
    GEYER: ("benchmarks/geyer_map.py", ("configs/geyer_energy.yaml",)),
}
PACKAGE = "slipcop_ocp"


class SourceError(Exception):
    """A source file is missing or lacks what a block needs."""


class Sources:
    """The source files, read once, relative to a repository root."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self._cache = {}

    def load(self, rel: str) -> dict:
        if rel not in self._cache:
            path = self.root / rel
            if not path.is_file():
                raise SourceError(f"{rel} is missing (see docs/generate.py for what writes it)")
            self._cache[rel] = json.loads(path.read_text())
        return self._cache[rel]

    @property
    def summary(self):
        return self.load(SUMMARY)

    @property
    def bench(self):
        return self.load(BENCH)


# -- fingerprints of the code behind a results file -----------------------------------

def _module_file(root: Path, dotted: str) -> Path | None:
    """The file of package module ``dotted`` under ``root``, or None (not ours, or a name
    imported from a module rather than a module)."""
    parts = dotted.split(".")
    if parts[0] != PACKAGE:
        return None
    base = root.joinpath(*parts)
    for path in (base / "__init__.py", base.with_suffix(".py")):
        if path.is_file():
            return path
    return None


def _without_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and \
                    isinstance(getattr(body[0], "value", None), ast.Constant) and \
                    isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


_ANALYSED = {}  # (bytes digest, package) -> (meaning digest, imported names)


def _lazy_modules(tree: ast.Module, own: tuple) -> set:
    """The modules a lazy package ``__init__`` resolves its public names from (the values
    of its top-level ``_PUBLIC = {name: module}``, PEP 562 ``__getattr__``): they are
    imported by ``from package import name`` without an import statement naming them."""
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "_PUBLIC" for t in node.targets) and \
                isinstance(node.value, ast.Dict):
            return {".".join(own + (v.value,)) for v in node.value.values
                    if isinstance(v, ast.Constant) and isinstance(v.value, str)}
    return set()


def _analyse(root: Path, path: Path) -> tuple:
    """``(digest, imported)`` of a file, parsed once per content. ``digest``: SHA-256 of
    what the file means (a Python file's syntax tree without docstrings, a YAML file's
    data, else its bytes); ``imported``: the dotted names of everything a Python file
    imports (every import statement, resolved against its own package), with the packages
    on the way."""
    raw = path.read_bytes()
    own = tuple(path.relative_to(root).parts[:-1])  # the file's package (also __init__'s)
    key = (hashlib.sha256(raw).hexdigest(), own)
    if key in _ANALYSED:
        return _ANALYSED[key]
    names = set()
    if path.suffix == ".py":
        tree = ast.parse(raw, str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = list(own[:len(own) - node.level + 1])
                    base = ".".join(anchor + ([base] if base else []))
                names.add(base)
                names.update(f"{base}.{a.name}" for a in node.names)
        names.update(_lazy_modules(tree, own))
        data = ast.dump(_without_docstrings(tree), include_attributes=False).encode()
    elif path.suffix in (".yaml", ".yml"):
        data = json.dumps(yaml.safe_load(raw), sort_keys=True).encode()
    else:
        data = raw
    imported = set()
    for name in names:
        bits = name.split(".")
        imported.update(".".join(bits[:i]) for i in range(1, len(bits) + 1))
    _ANALYSED[key] = hashlib.sha256(data).hexdigest(), frozenset(imported)
    return _ANALYSED[key]


def code_files(root: Path, producer: str) -> list:
    """The producer and every package module it imports, transitively (paths relative to
    ``root``, sorted)."""
    root = Path(root)
    start = root / producer
    if not start.is_file():
        raise SourceError(f"{producer} is missing (it writes a fingerprinted results file)")
    seen, todo = {start}, [start]
    while todo:
        for name in _analyse(root, todo.pop())[1]:
            path = _module_file(root, name)
            if path is not None and path not in seen:
                seen.add(path)
                todo.append(path)
    return sorted(str(p.relative_to(root)) for p in seen)


def fingerprint(results: str, root: Path = ROOT) -> dict:
    """The fingerprint a results file of :data:`FINGERPRINTED` records (its producer
    stores it under ``"fingerprint"``): ``{"sha256", "files": {path: digest}}``."""
    producer, inputs = FINGERPRINTED[results]
    files = code_files(root, producer) + sorted(inputs)
    digests = {}
    for rel in files:
        if not (Path(root) / rel).is_file():
            raise SourceError(f"{rel} is missing (an input of {results})")
        digests[rel] = _analyse(Path(root), Path(root) / rel)[0]
    total = hashlib.sha256("".join(f"{k}\0{v}\n" for k, v in sorted(digests.items()))
                           .encode()).hexdigest()
    return {"sha256": total, "files": digests}


def stale_results(root: Path) -> list:
    """A message per fingerprinted results file written by other code than the tree's."""
    out = []
    for results, (producer, _) in FINGERPRINTED.items():
        path = Path(root) / results
        if not path.is_file():
            continue  # a block that reads it reports it missing
        recorded = json.loads(path.read_text()).get("fingerprint")
        now = fingerprint(results, root)
        if recorded is not None and recorded.get("sha256") == now["sha256"]:
            continue
        if recorded is None:
            why = "it records no fingerprint"
        else:
            old = recorded.get("files", {})
            changed = sorted(k for k in set(old) | set(now["files"])
                             if old.get(k) != now["files"].get(k))
            why = "changed since: " + ", ".join(changed[:12]) + \
                (f" and {len(changed) - 12} more" if len(changed) > 12 else "")
        out.append(f"{results} is older than the code that writes it ({why}): run "
                   f"python {producer}, then python docs/generate.py")
    return out


# -- formatting -----------------------------------------------------------------------

def _table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _e(x) -> str:
    """An order of magnitude as prose gives it: 2.9e-10 -> '3e-10'."""
    return f"{x:.0e}".replace("e-0", "e-")


def _range(values, fmt="{:.0f}") -> str:
    lo, hi = min(values), max(values)
    a, b = fmt.format(lo), fmt.format(hi)
    return a if a == b else f"{a}-{b}"


def _median(d):
    return d["median"] if isinstance(d, dict) else d


def _paper_sweep_bench(b, method="collocation", jobs=2):
    for e in b["sweeps"]:
        if Path(e["config"]).name == "paper_sweep.yaml" and e["method"] == method \
                and e["jobs"] == jobs:
            return e
    raise SourceError(f"{BENCH} has no paper_sweep.yaml {method} sweep on {jobs} processes")


def _class_range(lo_mps, hi_mps):
    a, b = f"{lo_mps:.2f}", f"{hi_mps:.2f}"
    return f"{a} m/s" if a == b else f"{a}-{b} m/s"


# -- blocks ---------------------------------------------------------------------------

def block_solve_output(src: Sources) -> str:
    """The one-line summary ``slipcop-ocp solve`` prints for the mu = 1 Table 1 config."""
    g = next(t for t in src.summary["table1"] if t["label"] == "SLIP_COP, mu = 1")
    return f"```\n{g['solve_line']}\n```\n"


def block_table1(src: Sources) -> str:
    """README's headline table: Table 1 by this package, its shooting baseline, the
    independent values of issue 2 and the paper, with the report's verdict."""
    s, b = src.summary, src.bench
    claims = {c["id"]: c for c in s["claims"]}
    rows = []
    for g in s["table1"]:
        key = TABLE1_KEYS[g["label"]]
        shoot = b["single_gait"][key]["stiffness"]["shooting"]
        mine = f"{g['stiffness']:.4f}"
        if g["label"] != "SLIP" and g["cop_speed_touchdown"] is not None \
                and g["label"].endswith("1"):
            mine += f" (fd_TD {g['cop_speed_touchdown']:.5f})"
        fd = "-" if g["label"] == "SLIP" else f"{g['cop_speed_apex']:.3f}"
        ind = "-" if g["independent_stiffness"] is None else f"{g['independent_stiffness']:g}"
        c = next((c for cid, c in claims.items() if cid.startswith("table1_k_")
                  and c["statement"].endswith(g["label"])), None)
        verdict = "n/a" if c is None else (
            f"{c['verdict']} (within {c['tolerance']:.2f})" if c["tolerance"] is not None
            else c["verdict"])
        rows.append((f"`{g['config']}`", g["label"], fd, mine, f"{shoot:.4f}", ind,
                     f"{g['paper_stiffness']:g}", verdict))
    text = _table(["config", "model", "apex COP speed", "k (this package)",
                   "k (this package's shooting baseline)",
                   "k (independent: issue 2's shooting code)", "k (paper)",
                   "paper agrees (rule table1)"], rows)
    return (text + "\n\nThis package: `docs/paper_report/summary.json` (`slipcop-ocp report`); its "
            "shooting baseline: `benchmarks/results.json`; the independent values: "
            f"{s['table1_independent_source']}; the tolerance is the report's rule `table1` "
            "(the paper's printed digits of k and of its inputs, see "
            "[the report](docs/paper_report/report.md#verdict-policy)).\n")


def block_table1_stability(src: Sources) -> str:
    gaits = src.summary["table1"]
    stable = [g["stable"] for g in gaits]
    mult = ", ".join(f"{g['largest_multiplier']:.3f}" for g in gaits)
    if not any(stable):
        head = f"All {len(gaits)} Table 1 gaits are unstable"
    elif all(stable):
        head = f"All {len(gaits)} Table 1 gaits are stable"
    else:
        head = "Table 1 gaits: " + ", ".join(
            f"{g['label']} {'stable' if g['stable'] else 'unstable'}" for g in gaits)
    return f"{head} (largest multipliers {mult}).\n"


def block_shooting_agreement(src: Sources) -> str:
    sg = src.bench["single_gait"]
    dk = max(abs(m["difference"]["stiffness"]) for m in sg.values())
    dfd = max(max(abs(m["difference"]["cop_speed_apex"]),
                  abs(m["difference"]["cop_speed_touchdown"])) for m in sg.values())
    dt = max(abs(m["difference"]["phase_durations"]) for m in sg.values())
    return (f"On the Table 1 configs it agrees with `solve` to {_e(dk)} in k, {_e(dfd)} in "
            f"COP speeds and {_e(dt)} in phase durations (`benchmarks/results.json`).\n")


def block_paper_sweep(src: Sources) -> str:
    s = src.summary
    bench = _paper_sweep_bench(src.bench)
    m = src.bench["machine"]
    speed = [ln for ln in s["lines"] if ln["direction"] == "speed"]
    height = [ln for ln in s["lines"] if ln["direction"] == "height"]
    rows = [(ln["curve"],) + tuple(
        f"{ln['classes'][c]['converged']}/{ln['classes'][c]['points']}" for c in CLASSES)
        for ln in speed]
    text = (f"The shipped report's run (`docs/paper_report/`): {s['points']} rows of "
            f"`sweep.csv` (one per grid point and branch side), {s['converged']} converged "
            f"(the benchmark's lines-only run, `benchmarks/results.json` of "
            f"{m['date'][:10]}: {bench['points']} rows, {bench['converged']} converged). "
            "Converged rows / rows per model, branch and speed class:\n\n"
            + _table(["model [branch], COP rule", *CLASSES], rows) + "\n\n")
    text += ("Height lines (Fig. 5), converged rows / rows: " + "; ".join(
        f"{ln['label']} {ln['converged']}/{ln['points']}" for ln in height) + ".\n")
    return text + _speed_ranges(src, s)


def _grid_range(summary, label) -> str:
    """The grid's speed range of a model in the shipped report's claims (or nothing)."""
    slug = {"SLIP": "slip", "SLIP_COP, mu = 0": "slip_cop_mu_0",
            "SLIP_COP, mu = 1": "slip_cop_mu_1"}.get(label)
    c = next((c for c in summary["claims"] if c["id"] == f"speeds_{slug}"), None)
    if not c or not c.get("extra") or c["extra"].get("max_mps") is None:
        return ""
    e = c["extra"]
    e = e["grid"]["extra"] if e.get("grid") else e
    return (f"; the sweep's grid of three heights per speed: {e['min_mps']:.2f}-"
            f"{e['max_mps']:.2f} m/s ({e['first_class']} to {e['last_class']})")


def _speed_ranges(src: Sources, summary) -> str:
    """Each model's speed range from its existence region (benchmarks/speed_range.json),
    the grid's beside it, and the paper's."""
    d = src.load(SPEED_RANGE)
    lines = []
    for label, r in d["models"].items():
        if r.get("failure"):
            lines.append(f"- {label}: no region (no curve of folds: {r['failure']})"
                         f"{_grid_range(summary, label)}.")
            continue
        covered, high, top = r["covered"], r["highest"], r["at_height_one_mps"]
        band = ""
        if top is not None and high["speed_mps"] > top + 1e-9:
            shares = ", ".join(f"{100 * r['classes'][n]['share']:.0f} % of the {n} "
                               "class" for n in covered
                               if r["classes"][n]["share"] is not None
                               and r["classes"][n]["share"] < 0.995)
            band = (f", but above {top:.2f} m/s (its boundary speed at apex height 1) only "
                    f"in a band of apex heights next to sin(theta0) (the region covers "
                    f"{shares} of apex heights)")
        lines.append(
            f"- {label}: gaits at {covered[0]} to {covered[-1]} speeds, "
            f"{r['lowest']['speed_mps']:.2f}-{high['speed_mps']:.2f} m/s (the highest at "
            f"{high['where']}){band}; the paper: {' to '.join(r['paper'])} "
            f"({'same' if r['agrees'] else 'different'} classes){_grid_range(summary, label)}.")
    return ("Speed ranges with the Table 2 touchdown angle, from each model's existence "
            "region over the whole height range of Algorithm 1 (the curve of folds, "
            f"`{d['command'].strip()}`, {d['date'][:10]}; docs/regions.md):\n\n"
            + "\n".join(lines) + "\n")


def block_paper_claims(src: Sources) -> str:
    rows = [(c["statement"], c["paper"], c["ours"], c["rule"], c["verdict"])
            for c in src.summary["claims"]]
    return _table(["statement", "paper", "this package", "rule", "agrees"], rows) + "\n"


def block_family_claims(src: Sources) -> str:
    """The paper's COP claims against the whole SLIP_COP family (report summary)."""
    if str(ROOT) not in sys.path:  # the package of this checkout, installed or not
        sys.path.insert(0, str(ROOT))
    from slipcop_ocp.family_claims import markdown

    entries = src.summary.get("family_claims") or []
    lines = markdown(entries)[4:]  # the table only: the heading and intro are the README's
    return "\n".join(lines).rstrip("\n") + "\n"


def block_benchmark_command(src: Sources) -> str:
    b = src.bench
    if b.get("process_s"):
        seconds, what = b["process_s"], "the whole process"
    else:  # a results file from before the whole process was timed
        seconds, what = sum(b["stage_s"].values()), "its stages; the process takes longer"
    return ("```bash\npython benchmarks/run.py          # about "
            f"{max(1, round(seconds / 60))} minutes ({seconds:.0f} s, {what}) on its last "
            "run; --quick for a short smoke run (in the tests)\n```\n")


# -- what a user pays: whole commands (benchmarks/user_timing.py) -----------------------

def _user(src: Sources) -> dict:
    u = src.bench.get("user")
    if not u:
        raise SourceError(f"{BENCH} has no 'user' stage (python benchmarks/run.py --only user)")
    return u


def _med(values) -> float:
    values = sorted(values)
    n = len(values)
    return values[n // 2] if n % 2 else 0.5 * (values[n // 2 - 1] + values[n // 2])


def _load(u) -> str:
    return (f"{u['cores']} cores, load {u['load_average_start'][0]:.1f} at the start and "
            f"{u['load_average_end'][0]:.1f} at the end")


def _side(entry) -> str:
    """``X s`` (median of n), and the shooting baseline's with the ratio."""
    n = len(entry["collocation_s"])
    text = f"{_med(entry['collocation_s']):.1f} s" + (f" (median of {n})" if n > 1 else "")
    if "shooting_s" in entry:
        text += (f"; the shooting baseline (`{entry['baseline_command']}`) "
                 f"{_med(entry['shooting_s']):.1f} s, {entry['ratio']:.1f}x")
    return text


def block_time_solve(src: Sources) -> str:
    u = _user(src)
    e = u["solve_slip_cop_mu1"]
    return (f"Whole process (`python benchmarks/run.py`, {_load(u)}): `{e['command']}` "
            f"{_side(e)}.\n")


def block_time_continue(src: Sources) -> str:
    u = _user(src)
    return (f"Whole process of this command (`python benchmarks/run.py`, {_load(u)}): "
            f"{_side(u['continue'])}.\n")


def block_time_sweep(src: Sources) -> str:
    u = _user(src)
    text = f"Whole process (`python benchmarks/run.py`, {_load(u)}): "
    if "paper_sweep" in u:
        shipped = u["paper_sweep"]
        text += f"`{shipped['command']}` as shipped (families on) {_side(shipped)}; "
    lines = u["paper_sweep_lines"]
    return text + f"lines only, `{lines['command']}`, {_side(lines)}.\n"


def block_build_levers(src: Sources) -> str:
    """What a single solve pays before it solves (benchmarks/build_levers.py)."""
    d = src.load(BUILD_LEVERS)
    i, b = d["import_s"], d["builds_s"]
    needs = ("imports `scipy.optimize` itself" if d["scipy_integrate_imports_scipy_optimize"]
             else "does not import `scipy.optimize`")
    return (f"Before a `solve` solves (`python benchmarks/build_levers.py`, {d['cores']} cores, "
            f"load {d['load_average'][0]:.1f}): the import of the package {i['slipcop_ocp']:.2f} "
            f"s, of which `scipy.integrate` (`solve_ivp`, which the default guess and the "
            f"re-simulation need) {i['scipy.integrate']:.2f} s; it {needs}, so a lighter import "
            "cannot leave that out, and `shoot` pays the same import. The builds: the half-step "
            f"transcription {b['half_step_transcription_s']:.2f} s, IPOPT's `nlpsol` "
            f"{b['nlpsol_s']:.2f} s, the step map of the judge {b['step_map_s']:.2f} s; the same "
            f"CasADi functions load from their serialised form in {b['nlp_load_s']:.2f} s and "
            f"{b['step_map_load_s']:.2f} s (`nlpsol` from the loaded function "
            f"{b['nlpsol_from_loaded_s']:.2f} s). A cache on disk would pay; it is not built "
            "yet (the transcriptions build their layouts together with their expressions).\n")


def block_user_timing(src: Sources) -> str:
    u = _user(src)
    rows = []
    for entry in u.values():
        if not isinstance(entry, dict) or "collocation_s" not in entry:
            continue
        base = ratio = "-"
        if "shooting_s" in entry:
            base, ratio = f"{_med(entry['shooting_s']):.2f}", f"{entry['ratio']:.1f}x"
        rows.append((f"`{entry['command']}`", len(entry["collocation_s"]),
                     f"{_med(entry['collocation_s']):.2f}", base, ratio))
    g, peer = u["per_gait"], u["scipy_peer"]
    text = (f"Whole processes, side by side in one run ({_load(u)}); the baseline is the same "
            "command with the shooting method (`shoot`, `--method shooting`, "
            "`--set sweep.method=shooting`):\n\n"
            + _table(["command", "runs", "this package [s]", "shooting baseline [s]",
                      "ratio"], rows) + "\n\n"
            "Medians of the runs; the ratio is median over median, except for the sweep "
            "(one shooting run): against the collocation run next to it, under the same load. "
            "Absolute times scale with the load; the ratios are the measurement.\n\n")
    text += (f"Per converged gait of the paper sweep (lines only) on one process, end to end: "
             f"{g['per_gait_ms']:.1f} ms ((wall {g['wall_s']:.1f} s - import "
             f"{g['import_s']:.1f} s - builds {g['build_s']:.1f} s) / {g['converged_rows']} "
             "converged rows). A plain scipy peer (`scipy.optimize.brentq` on the half-step "
             f"residual of the simulated step, warm-started along the line `{peer['line']}`): "
             f"{peer['converged']} gaits of {peer['points']} points in {peer['total_s']:.1f} s, "
             f"{peer['per_gait_ms']:.0f} ms per gait found (the unreached points' bracket "
             "searches included).\n")
    return text


def block_benchmark_machine(src: Sources) -> str:
    m = src.bench["machine"]
    load = src.bench.get("load_average_start")
    text = (f"From its last run ({m['date'][:16].replace('T', ' ')} UTC, {m['cores']} cores, "
            f"{m['cpu']}, casadi {m['libraries']['casadi']}")
    if load:
        text += f", load {load[0]:.1f} at the start"
    return text + "):\n"


def _ratios(b):
    """shooting / collocation solver time per warm-continued gait, per (config, jobs)."""
    by = {}
    for e in b["sweeps"]:
        w = e.get("warm_gait_solver_s")
        if w:
            by.setdefault((Path(e["config"]).name, e["jobs"]), {})[e["method"]] = _median(w)
    return [d["shooting"] / d["collocation"] for d in by.values()
            if "shooting" in d and "collocation" in d]


def block_benchmark_table(src: Sources) -> str:
    b = src.bench
    sg = b["single_gait"]
    keys = ("slip", "slip_cop_mu0", "slip_cop_mu1")
    build = [_median(sg[k]["collocation"]["build_s"]) for k in keys]
    cold = [_median(sg[k]["collocation"]["cold"]["wall_s"]) for k in keys]
    warm = [_median(sg[k]["collocation"]["warm"]["solver_s"]) for k in keys]

    def met(values, limit):
        n = sum(v < limit for v in values)
        return "met" if n == len(values) else ("missed" if n == 0 else
                                                f"met for {n} of {len(values)}")

    ratios = _ratios(b)
    paper = _paper_sweep_bench(b)
    rows = [
        ("NLP build", *(f"{v:.2f} s" for v in build), f"< 1 s: {met(build, 1.0)}"),
        ("cold solve, whole `solve()` (guess, IPOPT, verification, Floquet, metrics)",
         *(f"{1e3 * v:.0f} ms" for v in cold), f"< 0.3 s: {met(cold, 0.3)}"),
        ("warm re-solve, IPOPT call, median", *(f"{1e3 * v:.1f} ms" for v in warm),
         f"< 20 ms: {met(warm, 0.020)}"),
        ("shooting / collocation, solver time per warm-continued gait (sweeps)", "",
         _range(ratios, "{:.1f}") + "x", "",
         ">= 20x: " + ("met" if ratios and min(ratios) >= 20 else "missed")),
        (f"paper sweep, lines only (`sweep.families=false`, {paper['points']} rows), "
         f"{paper['jobs']} cores", "",
         f"{paper['wall_s']:.1f} s wall", "",
         "< 60 s: " + ("met" if paper["wall_s"] < 60 else "missed")),
    ]
    return _table(["", "SLIP", "SLIP_COP mu=0", "SLIP_COP mu=1", "target"], rows) + "\n"


def block_benchmark_notes(src: Sources) -> str:
    b = src.bench
    sg = b["single_gait"]
    dk = max(abs(m["difference"]["stiffness"]) for m in sg.values())
    res = [_median(m[meth]["warm"]["residual"]) for m in sg.values()
           for meth in ("collocation", "shooting")]
    s_it = [_median(m["shooting"]["warm"]["iterations"]) for m in sg.values()]
    s_ms = [1e3 * _median(m["shooting"]["warm"]["solver_s"]) for m in sg.values()]
    per_step = sum(t / i for t, i in zip(s_ms, s_it)) / len(s_it)
    c_it = [_median(m["collocation"]["warm"]["iterations"]) for m in sg.values()]
    c_ms = [1e3 * _median(m["collocation"]["warm"]["solver_s"]) for m in sg.values()]
    per_it = sum(t / i for t, i in zip(c_ms, c_it)) / len(c_it)
    needed = sum(s_ms) / len(s_ms) / 20
    where = "below" if needed < 0.95 * per_it else ("about" if needed < 1.05 * per_it
                                                    else "above")
    text = (f"Both methods agree to {_e(dk)} in k at the Table 1 gaits, with periodicity "
            f"residuals near {_e(sorted(res)[len(res) // 2])}. The shooting baseline is honest "
            "(Newton with exact variational Jacobians, warm-started): a warm shooting solve is "
            f"{_range(s_it)} Newton steps of about {per_step:.0f} ms each, so 20x would need a "
            f"collocation re-solve of about {needed:.1f} ms, {where} the time of one IPOPT "
            f"iteration here (about {per_it:.1f} ms")
    prof = (b.get("profile") or {}).get("ipopt_timing_statistics") or {}
    shares = [p["ComputeSearchDirection"] / p["OverallAlgorithm"] for p in prof.values()
              if p.get("OverallAlgorithm")]
    if shares:
        text += (f", {100 * sum(shares) / len(shares):.0f} % of IPOPT's time in the search "
                 "direction, i.e. the MUMPS solves")
    text += ")."
    lev = (b.get("levers") or {}).get("ipopt") or {}
    ratio = []
    for entries in lev.values():
        d = {e["label"]: e["warm_solver_s"] for e in entries}
        default = next((v for k, v in d.items() if k.startswith("package default")), None)
        mumps = next((v for k, v in d.items() if k.startswith("IPOPT's MUMPS defaults")), None)
        if default and mumps:
            ratio.append(default / mumps)
    if ratio:
        text += (" The one lever that paid off was turning MUMPS's permutation and scaling "
                 f"off (now the default, {_range(ratio, '{:.2f}')}x the warm time with IPOPT's "
                 "MUMPS defaults).")
    return text + "\n"


def block_sweep_slip_range(src: Sources) -> str:
    slip = next((c for c in src.summary["claims"] if c["id"] == "speeds_slip"), None)
    if not slip or not slip.get("extra"):
        return "The shipped report has no SLIP speed line.\n"
    return (f"SLIP has no gaits above {slip['extra']['max_mps']:.2f} m/s with the Table 2 "
            "touchdown angle in the shipped report's sweep (the paper: SLIP solutions only for "
            "very slow to slow speeds); its rows there are `failed` with the branch end and "
            "the failed re-seeds.\n")


def block_sweep_cost(src: Sources) -> str:
    b = src.bench
    paper = _paper_sweep_bench(b)
    cv = b["continuation_vs_cold"]
    a = cv["by_model"]["all"]
    s = src.summary
    it = s.get("iterations_converged") or {}
    text = (f"Measured by `python benchmarks/run.py` ({b['machine']['cores']} cores, load "
            f"{b['load_average_start'][0]:.1f} at its start): the paper sweep's lines "
            f"(`--set sweep.families=false`), {paper['points']} rows ({paper['converged']} "
            "converged), take "
            f"{paper['wall_s']:.1f} s wall on {paper['jobs']} processes, "
            f"{paper['solver_s_on_failed_points']:.0f} s of its {paper['solver_s_total']:.0f} s "
            "solver time on points without a gait. On "
            f"{Path(cv['config']).name} ({a['gaits']} gaits reached warm) the continuation "
            f"spends {a['warm_it']:.1f} IPOPT iterations ({a['warm_ms']:.0f} ms) per warm "
            f"gait, a cold solve from the default guess {a['cold_it']:.1f} ({a['cold_ms']:.0f} "
            f"ms IPOPT, {a['cold_all_ms']:.0f} ms with the default guess's stiffness scan and "
            f"the checks), a cold solve from a guess at the seed's stiffness "
            f"{a['fixed_it']:.1f}")
    if a.get("fixed_other"):
        text += f" (and {a['fixed_other']} times lands on another gait)"
    text += (": the default guess is already a simulation-based near-solution, so warm "
             "starts save time per gait and keep the branch more than they save iterations. "
             "Most of a sweep's time goes to points without a gait (every re-seed beyond a "
             "branch end fails after up to `solver.max_iter` iterations), which is why the "
             "paper sweep caps `solver.max_iter`")
    if it:
        text += (f"; its converged gaits need at most {it['max']:.0f} iterations (median "
                 f"{it['median']:.0f}, the shipped report's run)")
    return text + ".\n"


def block_cop_fractions(src: Sources) -> str:
    d = src.load(FRACTIONS)
    rows = []
    for sel in d["selections"]:
        cells = []
        for mu in ("0", "1"):
            r = sel["by_mu"].get(mu)
            if not r or not r["converged"]:
                cells.append("none")
            elif r["converged"] == r["points"]:
                cells.append(f"all {r['points']}, " + _class_range(r["min_mps"], r["max_mps"]))
            else:
                cells.append(f"{r['converged']}/{r['points']}: "
                             + _class_range(r["min_mps"], r["max_mps"]))
            if r and r.get("stiffness_at_bound"):
                cells[-1] += f", {r['stiffness_at_bound']} at the stiffness bound"
        rows.append((sel["label"], *cells))
    return (f"Measured by `python benchmarks/cop_fractions.py` ({d['date'][:10]}; the speed "
            f"line at height fraction {d['height_fraction']:g}, {d['speeds']} speeds "
            f"{d['speed_min_mps']:.2f}-{d['speed_max_mps']:.2f} m/s, the paper sweep's other "
            "settings; `benchmarks/cop_fraction_study.json`):\n\n"
            + _table(["selection", "mu = 0: gaits at", "mu = 1: gaits at"], rows) + "\n")


def _code_constant(root: Path, rel: str, name: str):
    """A module-level constant of a source file, read from its syntax tree (no import);
    the file of the checkout at ``root``, else that of the package Python finds (a
    folder holding the docs and results without the package's sources)."""
    path = Path(root) / rel
    if not path.is_file():
        spec = importlib.util.find_spec(rel.split("/")[0])
        if spec is None or spec.origin is None:
            raise SourceError(f"{rel}: not in {root}, and the package is not importable")
        path = Path(spec.origin).parent.joinpath(*rel.split("/")[1:])
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == name
                                                for t in node.targets):
            return ast.literal_eval(node.value)
    raise SourceError(f"{rel} has no constant {name}")


def block_grid_limit(src: Sources) -> str:
    """The fine-grid solves behind the grid cap (benchmarks/grid_limit.json)."""
    d = src.load(GRID_LIMIT)
    cap = _code_constant(src.root, "slipcop_ocp/config.py", "MAX_COLLOCATION_POINTS")
    rows = []
    for r in d["sizes"]:
        status = r["status"] + (f" ({r['solver_status']}, {r['iterations']} it)"
                                if r.get("solver_status") else f" ({r.get('failure')})")
        rows.append((f"degree {r['degree']} x {r['intervals_per_phase']} per phase",
                     r["collocation_points"], status, f"{r['cpu_s']:.0f}",
                     f"{r['max_rss_mb']:.0f}"))
    good = [r["collocation_points"] for r in d["sizes"] if r["status"] == "converged"]
    text = (f"Measured by `{d['command']}` ({d['date'][:10]}; {d['config']}, one process "
            f"per size, {d['cpus']} cores, load {d['load_at_start']:.1f} at the start and "
            f"{d['load_at_end']:.1f} at the end, so the times are those of a shared "
            "machine):\n\n"
            + _table(["grid", "collocation points", "status", "CPU s (build, solve, judge)",
                      "peak memory MB"], rows) + "\n\n")
    text += (f"The cap is {cap} collocation points"
             + (f"; the largest grid measured to converge has {max(good)}" if good else "")
             + ".\n")
    return text


def block_boundary_example(src: Sources) -> str:
    """The SLIP curve of folds in (apex speed, apex height) (benchmarks/boundary.json)."""
    d = src.load(BOUNDARY)
    curve, seed = d["curve"], d["seed"]
    step = max(1, len(curve) // 10)
    picked = curve[::step] + ([curve[-1]] if (len(curve) - 1) % step else [])
    rows = [(f"{r['second_value']:.6f}", f"{r['first_value']:.10f}", f"{r['stiffness']:.4f}",
             _e(r["sigma_min_relative"]), _e(max(abs(r["tangent_first"]), 1e-300)),
             "yes" if r["gait_status"] == "converged" else "no") for r in picked]
    lo, hi = d["apex_height_range"]
    low = min(curve, key=lambda r: r["first_value"])
    verified = sum(r["gait_status"] == "converged" for r in curve)
    return (f"The curve from the fold at apex height {seed['second_value']:g} (apex speed "
            f"{seed['first_value']:.11f}, k = {seed['stiffness']:.2f}), followed both ways "
            f"over heights {lo:g}-{hi:g}: {d['curve_points']} points, {verified} of them "
            f"verified gaits (`{d['command'].strip()}`, {d['date'][:10]}; "
            f"{'every row' if step == 1 else f'one row in {step}'}):\n\n"
            + _table(["apex height", "fold speed", "k", "sigma_min / sigma_max of Ju",
                      "tangent_first", "verified"], rows)
            + f"\n\nThe lowest fold speed of the curve's points is {low['first_value']:.4f}, "
            f"at apex height {low['second_value']:.4f}; it is "
            f"{curve[0]['first_value']:.4f} at height {lo:g} and "
            f"{curve[-1]['first_value']:.4f} at {hi:g}.\n")


def block_boundary_benchmark(src: Sources) -> str:
    """Curve continuation against a grid of one-parameter runs (benchmarks/boundary.json)."""
    d = src.load(BOUNDARY)
    gt, ge = d["grid_trace"], d["grid_engine"]
    return (f"Measured by `{d['command'].strip()}` ({d['date'][:10]}, {d['cpus']} cores, load "
            f"{d['load_at_start']:.1f} at the start and {d['load_at_end']:.1f} at the end, one "
            "process, one solver shared by both; the curve's times are the median of "
            f"{len(d['curve_times_s'])} runs, "
            + ", ".join(f"{t:.2f}" for t in d["curve_times_s"]) + " s):\n\n"
            + _table(["", "runs / points", "wall time s"], [
                ("curve (`boundary`): seed branch to the fold", 1,
                 f"{d['curve_seed_time_s']:.2f}"),
                ("curve: following the curve", d["curve_points"],
                 f"{d['curve_follow_time_s']:.2f}"),
                ("curve: judging its points", d["curve_points"],
                 f"{d['curve_judge_time_s']:.2f}"),
                ("grid of `trace` runs to the first fold (judged, as `continue`)", gt["runs"],
                 f"{gt['time_s']:.2f}"),
                ("grid of the same branches without the stability monitor", ge["runs"],
                 f"{ge['time_s']:.2f}")])
            + f"\n\nRatio: {d['ratio']:.1f}x (the `trace` grid against the whole curve) and "
            f"{d['ratio_engine']:.1f}x (the unmonitored grid against the curve without "
            f"judging); the fold speeds of curve and grid differ by at most "
            f"{_e(d['max_abs_difference'])}. A point of the curve costs "
            f"{1e3 * d['curve_follow_time_s'] / d['curve_points']:.0f} ms to follow and "
            f"{1e3 * d['curve_judge_time_s'] / d['curve_points']:.0f} ms to judge (the "
            "re-simulation and Floquet multipliers behind `gait_status`); a grid line costs a "
            f"cold solve and a branch to its fold, {1e3 * ge['time_s'] / ge['runs']:.0f} ms "
            f"unmonitored and {1e3 * gt['time_s'] / gt['runs']:.0f} ms as `trace` runs it. "
            + _boundary_verdict(d))


def block_regions_example(src: Sources) -> str:
    """The SLIP speed-height region map, timed as a whole process (benchmarks/regions.json)."""
    d = src.load(REGIONS)
    st = d["stage_times_s"]
    lines = {}
    for r in d["lines"]:
        lines.setdefault(r["line"], []).append(r)
    rows = []
    for rs in lines.values():
        folds = [r for r in rs if r["special"] == "fold"]
        kinds = sorted({r["special"] for r in rs if r["special"]})
        rows.append((f"{float(rs[0]['second_value']):.6f}", rs[0]["status"], rs[0]["points"],
                     ", ".join(f"{float(r['first_value']):.5f} (curve {r['curve']})"
                               for r in folds) or "none", ", ".join(kinds)))
    curves = [(c["curve"], c["kind"], f"line {c['line']} row {c['row']}", c["status"],
               c["points"], c["verified"],
               f"{float(c['second_min']):.6f}-{float(c['second_max']):.6f}" if c["points"]
               else "", c["stop_reasons"], c["on_it"] or "none") for c in d["curves"]]
    wrong = d["cells_disagree"]
    why = ("" if not wrong else " The disagreeing cells: " + "; ".join(
        f"speed {float(r['first_value']):.4f}, height {float(r['second_value']):.4f} "
        f"(classified {r['gaits']} gaits, stable {r['stable'] or 'unknown'}; the direct "
        f"solve {r['solve_status']}, stable {r['solve_stable'] or '-'})" for r in wrong)
           + ".")
    return (f"`{d['regions_command']}` ran in {d['wall_time_s']:.1f} s as a whole process "
            f"({'under' if d['met'] else 'over'} the {d['target_s']:g} s of issue 19; "
            f"`{d['command'].strip()}`, {d['date'][:10]}, {d['cpus']} cores, load "
            f"{d['load_at_start']:.1f} at the start and {d['load_at_end']:.1f} at the end; "
            f"in the command: lines {st['lines_s']:.1f} s, curves {st['curves_s']:.1f} s, "
            f"cells {st['cells_s']:.1f} s).\n\nThe lines:\n\n"
            + _table(["apex height", "status", "points", "folds (apex speed)",
                      "special points"], rows)
            + "\n\nThe curves:\n\n"
            + _table(["curve", "kind", "from", "status", "points", "verified",
                      "apex heights", "ends", "line points on it"], curves)
            + f"\n\nThe region table: {d['cells']} cells, {d['cells_exist']} with gaits of "
            f"the branch, {d['cells_stable']} with a stable one; the direct solve at the "
            f"centre agrees in {d['cells_agree']} of {d['cells_classified']} cells (on "
            f"existence alone in {d['cells_existence_agree']}).{why}\n")


def _boundary_verdict(d) -> str:
    """Whether the curve meets issue 19's 20x, and what bounds the ratios: with many
    heights they tend to a grid line's cost over a curve point's."""
    gt, ge, n = d["grid_trace"], d["grid_engine"], d["curve_points"]
    follow, judge = d["curve_follow_time_s"] / n, d["curve_judge_time_s"] / n
    limits = (gt["time_s"] / gt["runs"] / (follow + judge), ge["time_s"] / ge["runs"] / follow)
    met = [r >= 20 for r in (d["ratio"], d["ratio_engine"])]
    head = ("Both ratios meet the 20x target of issue 19" if all(met) else
            "The 20x target of issue 19 is met by " + ("one ratio only" if any(met) else
                                                       "neither ratio"))
    return (f"{head}; with more heights they tend to {limits[0]:.0f}x and {limits[1]:.0f}x "
            "(a grid line's cost over a curve point's).\n")


def block_speed_range(src: Sources) -> str:
    """Each model's existence region and speed range (benchmarks/speed_range.json)."""
    d = src.load(SPEED_RANGE)
    rows = []
    for label, r in d["models"].items():
        if r.get("failure"):
            rows.append((label, "0", r["failure"], *["n/a"] * 9, " to ".join(r["paper"]),
                         "n/a"))
            continue
        n_ok = sum(p["verified"] for p in r["curve"])
        top = r["at_height_one_mps"]
        rows.append((label, f"{len(r['curve'])} ({n_ok})", " / ".join(r["stop_reasons"]),
                     f"{r['lowest']['speed_mps']:.2f}-{r['highest']['speed_mps']:.2f}",
                     "n/a" if top is None else f"{top:.3f}",
                     *(f"{100 * r['classes'][n]['share']:.1f}"
                       if r["classes"][n]["share"] is not None else "?" for n in CLASSES),
                     sum(c["unknown"] + c.get("inconsistent", 0)
                         for c in r["classes"].values()),
                     " to ".join(r["paper"]), "yes" if r["agrees"] else "no"))
    lo, hi = next(r["heights"] for r in d["models"].values() if not r.get("failure"))
    return (f"Measured by `{d['command'].strip()}` ({d['date'][:10]}): per model the curve "
            f"of folds over apex heights {lo:.4f}-{hi:g} (points, verified by "
            "re-simulation; why it ended both ways), the region's speed range over the "
            "paper's classes (m/s), the boundary's speed at apex height 1, the share (%) of "
            "each class's speed-height domain (apex heights sin(theta0)-1) with gaits, the "
            f"speeds of its {d['column_step_mps']} m/s grid the curve alone does not decide "
            "(it ends before them, or its crossings of them do not alternate in side), and "
            "the verdict on the classes:\n\n"
            + _table(["model", "curve points (verified)", "curve ends", "speeds m/s",
                      "at height 1 m/s", *CLASSES, "speeds undecided", "paper",
                      "same classes"], rows)
            + "\n\n" + "\n".join(
                f"- {label}: the highest speed at {r['highest']['where']}"
                + (f" (apex heights {r['highest']['heights'][0]:.4f}-"
                   f"{r['highest']['heights'][1]:.4f} there)" if r["highest"].get("heights")
                   else "") + "." for label, r in d["models"].items()
                if not r.get("failure")) + "\n")

def block_geyer_map(src: Sources) -> str:
    """The fixed-energy map in (theta0, k) (benchmarks/geyer_map.json)."""
    d = src.load(GEYER)
    fold, c = d["fold"], d["probe_counts"]
    turn = max(fold, key=lambda r: r["second_value"])
    e_sys = [r["system_energy"] for r in fold]
    rows = []
    for ln in d["lines"]:
        top = max(ln["ends"], key=lambda e: e["height"])
        bound = min(ln["ends"], key=lambda e: e["height"])
        kmax = max(ln["extrema"], key=lambda e: e["stiffness"]) if ln["extrema"] else None
        folds = ", ".join(f"{f['height']:.5f} (k {f['stiffness']:.2f})" for f in ln["folds"])
        rows.append((f"{ln['theta0_deg']:g}", f"{top['stiffness']:.3f}",
                     f"{kmax['stiffness']:.3f} at y = {kmax['height']:.5f}" if kmax else "-",
                     f"{bound['why']} at y = {bound['height']:.5f} (k {bound['stiffness']:.3f})",
                     folds or "-", _stable_stretch(ln)))
    return (f"Measured by `{d['command'].strip()}` ({d['date'][:10]}, {d['cpus']} cores, load "
            f"{d['load_at_start']:.1f}-{d['load_at_end']:.1f}) at apex energy E = "
            f"{d['energy']:g} (`{d['config']}`): {d['wall_time_s']:.1f} s in all, the curve of "
            f"folds {d['fold_time_s']:.1f} s ({len(fold)} points over theta0 "
            f"{d['angles'][0]:g}-{d['angles'][1]:g} deg, "
            f"{sum(r['gait_status'] == 'converged' for r in fold)} of them verified gaits; it "
            f"turns back at theta0 = {turn['second_value']:.3f} deg, apex height "
            f"{turn['first_value']:.5f}), {len(d['lines'])} lines {d['lines_time_s']:.1f} s, "
            f"{len(d['probes'])} direct solves {d['probes_time_s']:.1f} s.\n\n"
            + _table(["theta0 deg", "k at apex height 0.9999", "k maximum (stiffness extremum)",
                      "upper end of the line", "folds in apex height (upper, lower arm)",
                      "stable k (between the line's special points)"], rows)
            + "\n\nDirect cold solves at apex heights "
            + ", ".join(f"{y:g}" for y in d["probe_heights"]) + " at every line's angle, from "
            "the stiffness guesses " + ", ".join(f"{k:g}" for k in d["probe_guesses"])
            + f": {c.get('on_line', 0)} found a gait on the line of its angle (k within 1e-4 "
            f"relative of the line's at that height), {c.get('below_lower_fold', 0)} one of "
            f"the family below the curve's lower arm, {c.get('off_line', 0)} one off both, "
            f"and {c.get('none', 0)} none. The whole system energy of the fold gaits, "
            f"E + k (1 - y)^2 / 2, ranges over {min(e_sys):.4f}-{max(e_sys):.4f}.\n")


def _stable_stretch(line) -> str:
    """The stiffness range of a line's stable points and the nearest stability changes
    (special points of the line other than its fold) below and above it."""
    if not line["stable_range"]:
        return "none"
    lo, hi = line["stable_range"]
    changes = [s for s in line["specials"] if s["special"] != "fold"]
    below = max((s for s in changes if s["stiffness"] <= lo + 1e-9),
                key=lambda s: s["stiffness"], default=None)
    above = min((s for s in changes if s["stiffness"] >= hi - 1e-9),
                key=lambda s: s["stiffness"], default=None)
    name = {"branch_point": "branch point", "period_doubling": "period doubling",
            "neimark_sacker": "Neimark-Sacker"}
    ends = [f"{name[s['special']]} {s['kind']} at k {s['stiffness']:.2f}" if s else "-"
            for s in (below, above)]
    return f"{lo:.2f}-{hi:.2f} ({ends[0]}; {ends[1]})"


def block_shooting_time(src: Sources) -> str:
    """Shooting and collocation solve times at the Table 1 gaits (benchmarks)."""
    b = src.bench
    sg = b["single_gait"]

    def ms(method, kind):
        return [1e3 * _median(m[method][kind]["solver_s"]) for m in sg.values()]

    def it(method, kind):
        return [_median(m[method][kind]["iterations"]) for m in sg.values()]

    m = b["machine"]
    return (f"  on {m['cores']} cores ({m['date'][:10]}, load {b['load_average_start'][0]:.1f} at "
            f"the start): shooting cold {_range(ms('shooting', 'cold'))} ms "
            f"({_range(it('shooting', 'cold'))} Newton iterations), warm "
            f"{_range(ms('shooting', 'warm'))} ms ({_range(it('shooting', 'warm'))} "
            f"iterations); the collocation's IPOPT call cold {_range(ms('collocation', 'cold'))}"
            f" ms, warm {_range(ms('collocation', 'warm'))} ms.\n")


def block_transcription_accuracy(src: Sources) -> str:
    """Accuracy of the default and the alternative transcriptions at the Table 1 gaits."""
    lev = src.bench["levers"]["transcription"]
    by_label = {}
    failed = set()
    for entries in lev.values():
        for e in entries:
            d = by_label.setdefault(e["label"], {"dk": [], "res": [], "n": e["variables"]})
            if e["stiffness_error"] is None or e["residual"] is None:
                failed.add(e["label"])  # that transcription found no verified gait here
                continue
            d["dk"].append(abs(e["stiffness_error"]))
            d["res"].append(e["residual"])
    for label in failed:
        by_label.pop(label)
    default = next(k for k in by_label if "(default)" in k)
    text = (f"Measured by `python benchmarks/run.py` at the {len(lev)} Table 1 gaits against "
            f"this package's shooting baseline: the default ({by_label[default]['n']} variables "
            "for SLIP) reproduces k to "
            f"{_e(max(by_label[default]['dk']))} with a re-simulated periodicity residual of at "
            f"most {_e(max(by_label[default]['res']))}. The alternatives measured there: ")
    text += "; ".join(f"{k} ({d['n']} variables for SLIP; k to {_e(max(d['dk']))}, residual "
                      f"{_e(max(d['res']))})"
                      for k, d in by_label.items() if k != default)
    if failed:
        text += ("; without a verified gait at every Table 1 config: "
                 + ", ".join(sorted(failed)))
    return text + ".\n"


def block_floquet_cost(src: Sources) -> str:
    """Time of the Floquet multipliers against the re-simulation (benchmarks)."""
    sg = src.bench["single_gait"]
    fl = [1e3 * _median(m["judge"]["floquet_s"]) for m in sg.values()]
    ver = [1e3 * _median(m["judge"]["verify_s"]) for m in sg.values()]
    ratio = [f / v for f, v in zip(fl, ver)]
    return (f"measured by `python benchmarks/run.py` at the Table 1 gaits: {_range(fl)} ms per "
            f"gait, {_range(ratio, '{:.1f}')}x the re-simulation of `verify` "
            f"({_range(ver)} ms).\n")


def _asym_row(r) -> tuple:
    off = r["apex_offset"]
    return (f"{r['parameter_value']:.6f}", r["special"] or "", f"{r['stiffness']:.6f}",
            f"{r['stiffness_left']:.6f}", "-" if off is None else f"{off:.3e}",
            str(r["stable"]), r["note"] or "")


def block_asymmetry_table(src: Sources) -> str:
    """The asymmetry study's special points (docs/asymmetry.json)."""
    rows = [(label, *_asym_row(r)) for label, m in src.load(ASYMMETRY).items()
            for r in m["specials"]]
    return _table(("model", "scale", "special", "k_r", "k_l", "apex offset", "stable",
                   "note"), rows) + "\n"


def block_asymmetry_numbers(src: Sources) -> str:
    """Per model: the branch's start and end, stability, and the end's symmetry indices."""
    lines = []
    for label, m in src.load(ASYMMETRY).items():
        a, b = m["first"], m["last"]
        lo, hi = m["max_floquet_modulus_range"]
        stab = [f"{r['parameter_value']:.4f} ({r['kind']})" for r in m["specials"]
                if str(r["kind"]) in ("+1", "-1", "complex")]
        lines.append(
            f"- {label}: {m['points']} points from scale {a['parameter_value']:.3g} "
            f"(k_r = {a['stiffness']:.4f}) to {b['parameter_value']:.3g} "
            f"(k_r = {b['stiffness']:.4f}, {100 * (b['stiffness'] / a['stiffness'] - 1):+.0f} %);"
            f" largest Floquet modulus {lo:.3f}-{hi:.3f}; multiplier crossings: "
            f"{', '.join(stab) or 'none'}; at scale {b['parameter_value']:.3g} the symmetry "
            f"index of step length is {b['si_step_length_m']:.3f}, of stance time "
            f"{b['si_stance_time_s']:.3f}, of peak vertical GRF "
            f"{b['si_peak_vertical_grf_bw']:.3f}.")
    return "\n".join(lines) + "\n"


def block_engine_table(src: Sources) -> str:
    """The gait engine's warm steps, judged gaits, cold solves and builds (issue 9)."""
    e = src.bench["engine"]
    names = {"slip": "SLIP", "slip_cop_mu0": "SLIP_COP, mu = 0",
             "slip_cop_mu1": "SLIP_COP, mu = 1"}
    rows = []
    for m, x in e.items():
        c, sh = x["collocation"], x["shooting"]
        step, shoot = _median(c["step_s"]), _median(sh["step_s"])
        build = _median(x["build_s"]) + x["step_map_build_s"] + x["newton_system_build_s"]
        rows.append((names.get(m, m), f"{x['equations']} / {x['free_variables']}",
                     f"{1e3 * step:.2f}", f"{_median(c['iterations']):.0f}",
                     f"{1e3 * shoot:.1f}", f"{shoot / step:.0f}x",
                     f"{1e3 * _median(c['judged_s']):.1f}",
                     f"{1e3 * _median(x['cold_solver_s']):.0f}", f"{build:.2f}"))
    return _table(("model", "equations / free variables", "warm step [ms]", "Newton it.",
                   "shooting warm step [ms]", "shooting / collocation",
                   "judged gait [ms]", "cold solve [ms]", "build [s]"), rows) + "\n"


def block_engine_counts(src: Sources) -> str:
    """Equations against free variables of the gait system, per model (from the engine
    benchmark, which reads them off the built system)."""
    e = src.bench["engine"]
    names = {"slip": "SLIP", "slip_cop_mu0": "SLIP_COP with mu = 0",
             "slip_cop_mu1": "SLIP_COP with mu = 1"}
    parts = [f"{names.get(m, m)} {x['equations']} equations in {x['free_variables']} free "
             "variables" for m, x in e.items()]
    return ("With the default transcription (read off the built system by "
            "`python benchmarks/run.py`): " + "; ".join(parts) + ".\n")


def _ends(half) -> str:
    """How a half of a switched branch ends, and its folds."""
    parts = []
    for special, kind, margin, lam in half["specials"]:
        what = {"bound": f"bound ({margin})", "end": "range end"}.get(special,
                                                                     special or kind)
        parts.append(f"{what} at {lam:.5f}")
    if half["stopped"] == "max_points":
        parts.append("point limit")
    return "; ".join(parts) or "-"


def block_symmetry_breaking(src: Sources) -> str:
    """The +1 points of the SLIP branches through Table 1 and the switches there
    (benchmarks/symmetry_breaking.json)."""
    b = src.load(SYMMETRY)["branches"]
    speed, angle = b["apex.speed"], b["touchdown_angle_deg"]
    lines = []
    for sw in speed["switches"]:
        lo, hi = speed["range"]
        lines.append(
            f"On the SLIP speed branch through Table 1 (apex speed {lo:g}-{hi:g}, "
            f"{speed['points']} points) a real multiplier passes +1 without a fold at apex "
            f"speed {sw['parameter_value']:.9f} (k = {sw['stiffness']:.4f}); the full "
            f"step's bordered determinant changes sign at {sw['branch_point']:.9f} "
            f"(difference {sw['difference']:.1e}). The asymmetric branch switched onto "
            f"there, both halves:\n")
        rows = [(("a < 0" if h["apex_offset"][1] <= 0 else "a > 0"),
                 "{:.5f} - {:.5f}".format(*h["parameter"]),
                 "{:+.4f} .. {:+.4f}".format(*h["apex_offset"]),
                 "{:.2f} - {:.2f}".format(*h["stiffness"]),
                 f"{h['stable']} of {h['points']}", f"{h['verified']} of {h['points']}",
                 _ends(h)) for h in sw["halves"]]
        lines.append(_table(("half", "apex speed", "apex offset a", "k", "stable rows",
                             "re-simulated rows", "specials"), rows))
    for sw in angle["switches"]:
        lines.append(
            f"\nOn the touchdown-angle branch through Table 1 ({angle['range'][0]:g}-"
            f"{angle['range'][1]:g} deg) a multiplier passes +1 at "
            f"{sw['parameter_value']:.5f} deg (k = {sw['stiffness']:.4f}); "
            + ("the switch there found an asymmetric branch.\n" if sw["ok"] else
               "the full step's determinant keeps its sign across it: no asymmetric "
               "branch (`ok` False, the notes say so).\n"))
    return "\n".join(lines) + ("" if lines[-1].endswith("\n") else "\n")
def _specials_text(specials) -> str:
    counts = {}
    for name in specials:
        counts[name] = counts.get(name, 0) + 1
    return ", ".join(f"{n} x{c}" if c > 1 else n for n, c in sorted(counts.items())) or "-"


def block_atlas_example(src: Sources) -> str:
    """The atlas of the SLIP speed line through Table 1 (benchmarks/atlas.json)."""
    d = src.load(ATLAS)
    a = d["atlas"]
    rows = []
    for b in a["branches"]:
        origin = "-" if b["parent_id"] is None else \
            f"{b['switch']} from {b['parent_id']}, row {b['origin_row']}"
        rows.append((b["branch_id"], b["cycle"], origin,
                     f"{b['lam_min']:.4f}-{b['lam_max']:.4f}", b["points"],
                     _specials_text(b["specials"])))
    checks = ", ".join(f"{name}: {'yes' if ok else '**no**'}"
                       for name, ok in a["checks"].items())
    return (f"Measured by `python benchmarks/atlas.py` ({d['date'][:10]}, {d['cpus']} cores, "
            f"load {a['load_at_start']:.1f} at the start; `benchmarks/atlas.json`): "
            f"`{' '.join(a['command'])}` found {len(a['branches'])} branches and "
            f"{a['special_points']} special points in {a['wall_time_s']:.1f} s as a whole "
            f"process ({a['atlas_time_s']:.1f} s in `atlas()`), switching at "
            f"{'; '.join(a['switches']) or 'no point'}:\n\n"
            + _table(("branch", "cycle", "leaves", "apex speed", "rows", "special points"),
                     rows)
            + f"\n\n{a['verified_rows']} of its {a['converged_rows']} converged rows "
            f"re-simulate (`gait_status` converged). The issue's checks: {checks}.\n")


def block_atlas_shooting(src: Sources) -> str:
    """The shooting baseline on the atlas's branches (benchmarks/atlas.json)."""
    d = src.load(ATLAS)
    sh = d["shooting"]
    rows = [(b["branch_id"], b["cycle"], f"{b['wall_time_s']:.1f}",
             b.get("points", "-"), f"{b['lam_min']:.4f}-{b['lam_max']:.4f}" if b["ok"]
             else "failed", _specials_text(b.get("specials", ())),
             ", ".join(b.get("stop_reasons", ())))
            for b in sh["branches"]]
    return (f"The shooting baseline, in the same run (load {sh['load_at_start']:.1f} at its "
            f"start), traced the same {len(sh['branches'])} branches from the same starts "
            f"in {sh['wall_time_s']:.1f} s as a whole process: the atlas took "
            f"{d['ratio_atlas_to_shooting']:.2f} times its time, switching and "
            "re-simulating every row included.\n\n"
            + _table(("branch", "cycle", "shooting s", "rows", "apex speed",
                      "special points", "stops"), rows) + "\n")


BLOCKS = {
    "solve-output": block_solve_output,
    "table1": block_table1,
    "table1-stability": block_table1_stability,
    "shooting-agreement": block_shooting_agreement,
    "paper-sweep": block_paper_sweep,
    "paper-claims": block_paper_claims,
    "benchmark-command": block_benchmark_command,
    "benchmark-machine": block_benchmark_machine,
    "benchmark-table": block_benchmark_table,
    "benchmark-notes": block_benchmark_notes,
    "sweep-slip-range": block_sweep_slip_range,
    "sweep-cost": block_sweep_cost,
    "cop-fractions": block_cop_fractions,
    "shooting-time": block_shooting_time,
    "transcription-accuracy": block_transcription_accuracy,
    "floquet-cost": block_floquet_cost,
    "engine-table": block_engine_table,
    "family-claims": block_family_claims,
    "asymmetry-table": block_asymmetry_table,
    "asymmetry-numbers": block_asymmetry_numbers,
    "engine-counts": block_engine_counts,
    "user-timing": block_user_timing,
    "time-solve": block_time_solve,
    "time-continue": block_time_continue,
    "time-sweep": block_time_sweep,
    "grid-limit": block_grid_limit,
    "build-levers": block_build_levers,
    "symmetry-breaking": block_symmetry_breaking,
    "boundary-example": block_boundary_example,
    "boundary-benchmark": block_boundary_benchmark,
    "geyer-map": block_geyer_map,
    "regions-example": block_regions_example,
    "atlas-example": block_atlas_example,
    "atlas-shooting": block_atlas_shooting,
    "speed-range": block_speed_range,
}


# -- rewriting ------------------------------------------------------------------------

def documents(root: Path) -> list:
    """README.md and docs/*.md (the shipped report is itself generated: not here)."""
    return [p for p in [root / "README.md", *sorted((root / "docs").glob("*.md"))]
            if p.is_file()]


def render(text: str, src: Sources, path="") -> str:
    """``text`` with every generated block rewritten from the sources."""
    opened = OPEN.findall(text)
    closed = BLOCK.findall(text)
    if len(opened) != len(closed):
        raise SourceError(f"{path}: a '<!-- generated: NAME -->' without its "
                          "'<!-- end generated -->'")

    def one(m):
        name = m.group("name")
        if name not in BLOCKS:
            raise SourceError(f"{path}: unknown generated block {name!r} (known: "
                              + ", ".join(BLOCKS) + ")")
        return m.group(1) + BLOCKS[name](src) + m.group(4)

    return BLOCK.sub(one, text)


def run(root: Path, check: bool) -> int:
    src = Sources(root)
    stale = 0
    for path in documents(root):
        old = path.read_text()
        new = render(old, src, path.relative_to(root))
        if new == old:
            continue
        rel = str(path.relative_to(root))
        if check:
            stale += 1
            sys.stdout.writelines(difflib.unified_diff(
                old.splitlines(True), new.splitlines(True), f"{rel} (as committed)",
                f"{rel} (generated)"))
        else:
            path.write_text(new)
            print(f"rewrote {rel}")
    old_results = stale_results(root)
    for message in old_results:
        print(("stale: " if check else "warning: ") + message, file=sys.stderr)
    if check and stale:
        print(f"\n{stale} file(s) with stale generated blocks: run python docs/generate.py",
              file=sys.stderr)
    return 1 if check and (stale or old_results) else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true",
                        help="do not write; exit 1 with a diff if a block is stale")
    parser.add_argument("--root", type=Path, default=ROOT,
                        help="repository root (default: this file's repository)")
    args = parser.parse_args(argv)
    try:
        return run(args.root, args.check)
    except (SourceError, KeyError, StopIteration) as exc:
        print(f"docs/generate.py: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
