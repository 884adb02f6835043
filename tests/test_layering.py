"""The layering of slipcop_ocp, read from the syntax trees of its modules (issue 17, item 3).

Every import statement of every module of the package is an edge of the import graph
(top-level: run when the module is imported, also under ``if``/``try`` and in class
bodies; function-level: run when the function is called). The rules:

(a) no cycle among the top-level edges;
(b) no function-level import of a package module, except in the CLI (it imports a
    command's stack only when that command runs);
(c) every module has a layer (:data:`LAYER_ORDER`), and every edge goes to the same layer
    or a lower one, so the imports at the top of a file say which parts it stands on;

and no module is longer than :data:`MAX_LINES` (``config.py`` excepted).

A package's ``__init__`` is imported before any of its submodules, but that is the order
of initialisation, not a dependency of the submodule: only import statements are edges.
``from slipcop_ocp import NAME`` of a public name is an edge to the module the lazy
package resolves it from (``slipcop_ocp._PUBLIC``); of ``__version__``, to the package
itself, which imports nothing (the lowest layer).

The checkers are plain functions of a graph, tested on synthetic graphs here too, so a
rule that could not fail would show.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "slipcop_ocp"
#: folders under the package that are data, not modules (links to the top-level folders)
DATA_DIRS = ("docs", "configs", "data", "schemas")
#: modules allowed to import package modules inside functions for good
FUNCTION_IMPORTS_ALLOWED = {"slipcop_ocp.cli", "slipcop_ocp.cli_branches"}

#: layer name -> the modules in it (a subpackage's name stands for all its modules),
#: lowest first; an import may go to its own layer or a lower one
LAYER_ORDER = (
    # what a gait is: configuration, equations of motion, the step and its conditions, the
    # paper's relations; the package itself (``__version__`` only, its names are lazy)
    ("model", ("slipcop_ocp", "config", "walking_domain", "experiment", "model", "gait",
               "cycle", "problem", "collocation", "schema")),
    # from equations to numbers: transcription (and its layout, the cycle's map),
    # integration, Newton, the default guess and the cold starts
    ("numerics", ("transcription", "layout", "cycle_map", "simulate", "initial_guess",
                  "cold_start", "newton")),
    # is it a gait: independent re-simulation, Floquet, judge, metrics, the result
    ("check", ("verify", "stability", "judge", "metrics", "leg_asymmetry", "result")),
    # finding gaits of any cycle: collocation and shooting
    ("solve", ("solver", "shooting")),
    # branches of gaits: the generic continuation engine and the gait problems on it
    ("branches", ("arclength", "branches", "lifted_switch", "period_doubling",
                  "symmetry_breaking", "switching", "codim2")),
    # figures and text of results
    ("plotting", ("gait_figure", "paper_figures", "gait_text")),
    # studies: sweeps, the paper's claims and checks, the report, comparisons
    ("studies", ("sweep", "sweep_rows", "table1", "verdicts", "claims", "family_claims",
                 "paper_checks", "human", "invariance", "compare", "asymmetry_study",
                 "report", "atlas", "speed_range", "regions")),
    ("cli", ("cli", "cli_common", "cli_branches", "__main__")),
)


def layers_of(order=LAYER_ORDER, package: str = PACKAGE) -> dict:
    """``{dotted name or prefix: rank}`` of :data:`LAYER_ORDER`."""
    out = {}
    for rank, (_, names) in enumerate(order):
        for name in names:
            out[package if name == package else f"{package}.{name}"] = rank
    return out


def layer_of(module: str, layers: dict) -> int | None:
    """The rank of ``module``: its own entry, else its nearest package's."""
    parts = module.split(".")
    for i in range(len(parts), 0, -1):
        rank = layers.get(".".join(parts[:i]))
        if rank is not None and (i == len(parts) or i > 1):
            return rank
    return None


# -- the graph ------------------------------------------------------------------------

@dataclass(frozen=True)
class Edge:
    source: str
    target: str
    line: int
    top_level: bool


def package_modules(root: Path, package: str = PACKAGE) -> dict:
    """``{dotted name: path}`` of the package's modules (data folders left out)."""
    base = root / package
    out = {}
    for path in sorted(base.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[1] in DATA_DIRS:
            continue
        parts = list(rel.with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def lazy_names(init: Path) -> dict:
    """``{public name: module}`` of a lazy ``__init__`` (its ``_PUBLIC`` dict literal)."""
    for node in ast.parse(init.read_text()).body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "_PUBLIC" for t in node.targets):
            return ast.literal_eval(node.value)
        if isinstance(node, ast.AnnAssign) and getattr(node.target, "id", "") == "_PUBLIC":
            return ast.literal_eval(node.value)
    return {}


@cache
def _parse(text: str) -> ast.Module:
    """The syntax tree of a file's text, parsed once per content (the planted copy below
    shares all but two files with the package)."""
    return ast.parse(text)


def _imports(tree: ast.AST):
    """``(node, top_level)`` of every import statement: top-level unless inside a
    function (module-level ``if``/``try`` and class bodies run at import)."""
    def walk(node, in_function):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child, not in_function
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                      ast.Lambda))
            yield from walk(child, inner)
    yield from walk(tree, False)


def import_graph(root: Path, package: str = PACKAGE) -> tuple[dict, list]:
    """The modules and the edges between them (imports of anything else dropped)."""
    modules = package_modules(root, package)
    public = lazy_names(modules[package]) if package in modules else {}
    edges = []
    for name, path in modules.items():
        own = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node, top in _imports(_parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                if node.level:
                    bits = own.split(".")
                    bits = bits[:len(bits) - node.level + 1]
                    base = ".".join(bits + ([node.module] if node.module else []))
                else:
                    base = node.module or ""
                targets = []
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    if sub in modules:
                        targets.append(sub)
                    elif base == package and alias.name in public:
                        targets.append(f"{package}.{public[alias.name]}")
                    else:
                        targets.append(base)
            for target in targets:
                if target == package or target.startswith(package + "."):
                    # a dotted import of a name that is not a module: its module
                    while target not in modules and "." in target:
                        target = target.rpartition(".")[0]
                    if target != name:
                        edges.append(Edge(name, target, node.lineno, top))
    return modules, list(dict.fromkeys(edges))  # one edge per statement and target


# -- the rules --------------------------------------------------------------------------

def find_cycle(edges) -> list | None:
    """A cycle of top-level edges as ``[m0, m1, ..., m0]``, or None."""
    graph = {}
    for e in edges:
        if e.top_level:
            graph.setdefault(e.source, set()).add(e.target)
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = "done"
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def function_level_violations(edges, allowed) -> list:
    return [e for e in edges if not e.top_level and e.source not in allowed]


def layer_violations(modules, edges, layers, exempt=frozenset()) -> list:
    """Messages: modules without a layer, and edges to a higher layer (the function-level
    edges of ``exempt`` modules not checked)."""
    out = [f"{m} has no layer: add it to LAYER_ORDER" for m in modules
           if layer_of(m, layers) is None]
    for e in edges:
        if not e.top_level and e.source in exempt:
            continue
        a, b = layer_of(e.source, layers), layer_of(e.target, layers)
        if a is not None and b is not None and b > a:
            out.append(f"{e.source}:{e.line} imports {e.target} (layer {b} above {a})")
    return out


# -- the package ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def graph():
    return import_graph(ROOT)


def test_no_import_cycle_among_top_level_imports(graph):
    _, edges = graph
    assert find_cycle(edges) is None, " -> ".join(find_cycle(edges))


def test_no_function_level_import_of_a_package_module(graph):
    _, edges = graph
    bad = function_level_violations(edges, FUNCTION_IMPORTS_ALLOWED)
    assert not bad, "\n".join(f"{e.source}:{e.line} imports {e.target} inside a function"
                              for e in bad)


def test_every_import_goes_to_the_same_or_a_lower_layer(graph):
    modules, edges = graph
    bad = layer_violations(modules, edges, layers_of())
    assert not bad, "\n".join(bad)


#: the longest a module may be, in lines (issue 17: a longer one mixes concerns); the
#: config's key declarations are one concern, however many keys there are
MAX_LINES = 600
LONG_ALLOWED = {"slipcop_ocp.config"}


def test_no_module_is_over_600_lines():
    too_long = {name: n for name, path in package_modules(ROOT).items()
                if (n := len(path.read_text().splitlines())) > MAX_LINES
                and name not in LONG_ALLOWED}
    assert not too_long, f"split by concern: {too_long}"


def test_the_graph_sees_every_kind_of_import(graph):
    """The parser resolves relative, absolute, submodule and lazy public imports: known
    edges of the package are found (else the rules above would check an empty graph)."""
    modules, edges = graph
    pairs = {(e.source, e.target, e.top_level) for e in edges}
    assert len(modules) > 50
    assert ("slipcop_ocp.sweep.lines", "slipcop_ocp.arclength", True) in pairs  # from .. import
    assert ("slipcop_ocp.config", "slipcop_ocp.walking_domain", True) in pairs  # from . import
    assert ("slipcop_ocp.cli", "slipcop_ocp.solver", False) in pairs  # in a function
    assert ("slipcop_ocp.arclength.engine", "slipcop_ocp.arclength.special", True) in pairs


# -- the checkers on synthetic graphs and a planted violation ---------------------------

def test_a_cycle_is_found_and_named():
    edges = [Edge("p.a", "p.b", 1, True), Edge("p.b", "p.c", 1, True),
             Edge("p.c", "p.a", 1, True), Edge("p.c", "p.d", 1, True)]
    cycle = find_cycle(edges)
    assert cycle is not None and cycle[0] == cycle[-1] and set(cycle) == {"p.a", "p.b", "p.c"}
    # the same loop closed inside a function is not a cycle of imports at import time
    edges[2] = Edge("p.c", "p.a", 1, False)
    assert find_cycle(edges) is None


def test_an_upward_import_and_a_module_without_layer_are_violations():
    order = (("low", ("a",)), ("high", ("b", "pkg")))
    layers = layers_of(order, package="p")
    modules = {"p.a": None, "p.b": None, "p.pkg.x": None, "p.new": None}
    edges = [Edge("p.a", "p.b", 3, True), Edge("p.b", "p.a", 4, True),
             Edge("p.a", "p.pkg.x", 5, False)]
    bad = layer_violations(modules, edges, layers)
    assert bad == ["p.new has no layer: add it to LAYER_ORDER",
                   "p.a:3 imports p.b (layer 1 above 0)",
                   "p.a:5 imports p.pkg.x (layer 1 above 0)"]
    # an exempt module's function-level import is not checked, its top-level ones are
    assert layer_violations(modules, edges, layers, exempt={"p.a"})[1:] == [
        "p.a:3 imports p.b (layer 1 above 0)"]


def test_a_planted_violation_in_a_copy_of_the_package_fails_all_three_rules(tmp_path):
    """A copy of the package where the model imports the report at the top, and the
    config imports the solver inside a function: a cycle, an upward edge and a
    function-level import, each found by the rule that owns it."""
    copy = tmp_path / PACKAGE
    for path in package_modules(ROOT).values():
        target = tmp_path / path.relative_to(ROOT)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(path.read_text())
    model = copy / "model.py"
    model.write_text(model.read_text() + "\nfrom .report import write_report  # planted\n")
    config = copy / "config.py"
    config.write_text(config.read_text() + textwrap.dedent("""
        def _planted():
            from .solver import solve

            return solve
        """))
    modules, edges = import_graph(tmp_path)
    assert find_cycle(edges) is not None  # report -> ... -> metrics/result -> model -> report
    bad = function_level_violations(edges, FUNCTION_IMPORTS_ALLOWED)
    assert [(e.source, e.target) for e in bad] == [("slipcop_ocp.config",
                                                    "slipcop_ocp.solver")]
    upward = layer_violations(modules, edges, layers_of())
    assert any(v.startswith("slipcop_ocp.config:") and "slipcop_ocp.solver" in v
               for v in upward)
    # and the planted upward edge of the model
    assert any(v.startswith("slipcop_ocp.model:") and "slipcop_ocp.report" in v
               for v in upward)


# -- the lazy package -------------------------------------------------------------------

def test_importing_a_leaf_loads_nothing_else_of_the_package():
    """In a fresh interpreter: ``import slipcop_ocp.model`` loads the package (empty) and
    the model only; a public name loads its own module on first use; the import system's
    binding of a loaded subpackage (``setattr(package, "sweep", module)``, what importing
    ``slipcop_ocp.sweep`` does) does not hide the public function ``sweep``."""
    code = textwrap.dedent("""
        import sys, types
        import slipcop_ocp.model
        print(sorted(m for m in sys.modules if m.startswith("slipcop_ocp")))
        import slipcop_ocp
        print(slipcop_ocp.__version__, "load_config" in dir(slipcop_ocp))
        load_config = slipcop_ocp.load_config
        print(load_config.__module__, "slipcop_ocp.solver" in sys.modules)
        setattr(slipcop_ocp, "sweep", types.ModuleType("slipcop_ocp.sweep"))
        setattr(slipcop_ocp, "other", 1)
        print("sweep" in vars(slipcop_ocp), slipcop_ocp.other)
        try:
            slipcop_ocp.no_such_name
        except AttributeError as exc:
            print("AttributeError", exc)
        """)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0] == "['slipcop_ocp', 'slipcop_ocp.model']"
    assert lines[1].split() == [_version(), "True"]
    assert lines[2] == "slipcop_ocp.config False"
    assert lines[3] == "False 1"
    assert lines[4].startswith("AttributeError") and "no_such_name" in lines[4]


def _top_level(path: Path) -> tuple[dict, set]:
    """``(assignments, names)`` at the top of a module: literal assignments, and every
    name it defines (functions, classes, assignments)."""
    values, names = {}, set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    names.add(t.id)
                    if isinstance(node.value, ast.Constant):
                        values[t.id] = node.value.value
    return values, names


def _version() -> str:
    """``__version__`` as the package file writes it (read without importing it)."""
    return _top_level(ROOT / PACKAGE / "__init__.py")[0]["__version__"]


def test_every_public_name_is_defined_by_the_module_the_lazy_table_names():
    """Read from the files (importing them all would cost seconds): each lazy name is
    defined at the top of its module, and ``__all__`` lists exactly the lazy names."""
    modules = package_modules(ROOT)
    public = lazy_names(modules[PACKAGE])
    init = ast.parse(modules[PACKAGE].read_text())
    (listed,) = [ast.literal_eval(n.value) for n in init.body if isinstance(n, ast.Assign)
                 and getattr(n.targets[0], "id", "") == "__all__"]
    assert set(listed) == set(public) | {"__version__"}
    for name, module in public.items():
        assert name in _top_level(modules[f"{PACKAGE}.{module}"])[1], (name, module)
