"""docs/generate.py: the README's and docs' measured numbers are the generated ones.

The check runs on the committed files; the failure cases run on a temporary copy of the
documents and their source files, so nothing in the tree is touched.
"""

import json
import re
import shutil
import subprocess
import sys

import pytest
from conftest import ROOT

GENERATE = ROOT / "docs" / "generate.py"
SOURCES = ("docs/paper_report/summary.json", "benchmarks/results.json",
           "benchmarks/cop_fraction_study.json", "docs/asymmetry.json",
           "benchmarks/grid_limit.json", "benchmarks/build_levers.json",
           "benchmarks/symmetry_breaking.json", "benchmarks/boundary.json",
           "benchmarks/atlas.json", "benchmarks/speed_range.json",
           "benchmarks/geyer_map.json", "benchmarks/regions.json")


def _run(*args, root=None):
    cmd = [sys.executable, str(GENERATE), *args]
    if root is not None:
        cmd += ["--root", str(root)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


@pytest.fixture
def copy(tmp_path):
    """README.md, docs/*.md and the source files, copied to a temporary root."""
    (tmp_path / "docs").mkdir()
    shutil.copy(ROOT / "README.md", tmp_path / "README.md")
    for md in (ROOT / "docs").glob("*.md"):
        shutil.copy(md, tmp_path / "docs" / md.name)
    for rel in SOURCES:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, tmp_path / rel)
    # the code and inputs behind the fingerprinted results files (docs/generate.py)
    shutil.copytree(ROOT / "slipcop_ocp", tmp_path / "slipcop_ocp",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "configs", tmp_path / "configs")
    for script in (ROOT / "benchmarks").glob("*.py"):
        shutil.copy(script, tmp_path / "benchmarks" / script.name)
    return tmp_path


def test_committed_docs_agree_with_their_sources():
    run = _run("--check")
    assert run.returncode == 0, run.stdout + run.stderr


def test_every_readme_block_is_known_and_filled():
    text = (ROOT / "README.md").read_text()
    names = re.findall(r"<!-- generated: ([\w.-]+) -->\n(.*?)<!-- end generated -->", text,
                       re.S)
    assert {"table1", "paper-sweep", "paper-claims", "benchmark-table"} <= {n for n, _ in names}
    assert all(body.strip() for _, body in names)


@pytest.mark.slow  # 11 s; a changed source number failing the check runs by default
def test_a_hand_edited_readme_number_fails_the_check(copy):
    readme = copy / "README.md"
    text = readme.read_text()
    # the paper sweep's converged count, as generated from summary.json
    converged = json.loads((ROOT / SOURCES[0]).read_text())["converged"]
    needle = f"{converged} converged"
    assert needle in text
    readme.write_text(text.replace(needle, f"{converged + 1} converged", 1))
    run = _run("--check", root=copy)
    assert run.returncode == 1
    lines = run.stdout.splitlines()
    # the diff shows the hand edit and the generated value, in README.md only
    assert any(ln.startswith("-") and f"{converged + 1} converged" in ln for ln in lines)
    assert any(ln.startswith("+") and needle in ln and f"{converged + 1} converged" not in ln
               for ln in lines)
    assert "README.md (generated)" in run.stdout
    assert "sweep.md (generated)" not in run.stdout  # only the edited file is stale
    # writing restores the generated text, and the check passes again
    assert _run(root=copy).returncode == 0
    assert readme.read_text() == text
    assert _run("--check", root=copy).returncode == 0


def test_a_changed_source_number_fails_the_check(copy):
    bench = copy / SOURCES[1]
    data = json.loads(bench.read_text())
    paper = next(e for e in data["sweeps"] if e["config"].endswith("paper_sweep.yaml")
                 and e["method"] == "collocation" and e["jobs"] == 2)
    paper["wall_s"] += 100.0
    bench.write_text(json.dumps(data))
    run = _run("--check", root=copy)
    assert run.returncode == 1
    # every place that quotes the paper sweep's wall time follows its one source
    assert f"{paper['wall_s']:.1f} s" in run.stdout
    assert "docs/sweep.md (generated)" in run.stdout and "README.md (generated)" in run.stdout


def test_unknown_block_and_missing_source_are_errors(copy):
    readme = copy / "README.md"
    readme.write_text(readme.read_text() + "\n<!-- generated: nope -->\n<!-- end generated -->\n")
    run = _run("--check", root=copy)
    assert run.returncode == 2 and "unknown generated block 'nope'" in run.stderr
    shutil.copy(ROOT / "README.md", readme)
    (copy / SOURCES[1]).unlink()
    run = _run("--check", root=copy)
    assert run.returncode == 2 and "benchmarks/results.json is missing" in run.stderr
