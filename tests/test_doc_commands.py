"""The fenced ```bash commands of README.md and docs/*.md run as a user runs them.

Each document's commands run top to bottom in a fresh copy of the checkout's user-facing
folders (``configs/``, ``examples/``, ``docs/``, ``benchmarks/``, README.md; the package
is imported from the checkout through PYTHONPATH), each in its own shell from that folder,
with ``slipcop-ocp`` mapped to ``python -m slipcop_ocp``. A command that needs a previous
command's output gets it from the sequence itself, so a document whose examples collide
(the same ``--out`` twice) or read a folder no earlier command wrote fails here.

The default run runs every command not named in :data:`SLOW`; a command in :data:`SLOW`, and
every later command of its document that reads its ``--out`` folder, run only under
``-m slow`` (:func:`test_doc_commands_all`, the whole sequences). A new slow command must
be named there: the default run has a budget (25 s for all documents), and a long command
left out of the list makes it overrun. :data:`NOT_RUN` names the commands no test runs,
with the reason.
"""

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
COPIED = ("configs", "examples", "docs", "benchmarks", "README.md", "pyproject.toml")

# document -> {command (as extracted: continuation lines joined, comment dropped): why it
# is slow (CPU seconds measured on the 2-core machine; each command pays about 1.5 s of
# imports)}; it, and every later command of its document that reads its --out folder,
# run only under -m slow. What runs by default: README.md's solve, shoot, verify and compare
# (about 11 s of CPU) and docs/asymmetry.md's stride solve and shoot (about 7 s).
SLOW = {
    "README.md": {
        "slipcop-ocp continue configs/table1_slip.yaml --parameter apex.speed --range 0.33 "
        "0.40 --direction up --out runs/branch":
            "7-9 s; tests/test_continue.py covers the command",
        "slipcop-ocp solve configs/table1_slip.yaml --set legs.left.stiffness_scale=0.8 "
        "--out runs/stride": "4-5 s; the same stride solve runs in docs/asymmetry.md's",
        "slipcop-ocp solve configs/table1_slip.yaml --set gait.cycle=step --set "
        "gait.apex_offset_guess=-0.04 --set apex.speed=0.366 --set touchdown_angle_deg=76.33 "
        "--out runs/asymmetric": "6-9 s; tests/test_cycle.py solves the same gait through "
        "the CLI",
        "slipcop-ocp sweep configs/paper_sweep.yaml --out runs/paper":
            "the paper's sweep (40-75 s on 2 cores)",
        "python examples/reproduce_paper.py --out runs/paper2": "the paper's sweep and report",
        "python benchmarks/run.py": "the benchmarks (over 2 minutes)",
        "python docs/generate.py": "2 s of the budget; tests/test_docs.py runs the generator",
    },
    "asymmetry.md": {
        "slipcop-ocp sweep configs/stride_sweep.yaml --out runs/stride_sweep":
            "a stride sweep of three models (about 1 minute)",
        "python -m slipcop_ocp.asymmetry_study configs/asymmetry.yaml --out runs/asymmetry":
            "the asymmetry study, four stride branches (34 s)",
        "slipcop-ocp continue configs/table1_slip.yaml --parameter apex.speed --range 0.30 "
        "0.40 --switch --out runs/slip_speed_switch": "a branch and its period-2 branch (19 s)",
    },
    "atlas.md": {
        "slipcop-ocp atlas configs/table1_slip.yaml --parameter apex.speed --range 0.30 0.40 "
        "--out runs/slip_atlas": "the gait atlas, four branches (40-50 s); tests/test_atlas.py "
        "runs it (slow)",
    },
    "continue.md": {
        "slipcop-ocp continue configs/table1_slip.yaml --parameter apex.speed --range 0.33 "
        "0.40 --target 0.335 --out runs/slip_speed_branch": "7-9 s, through a fold and back",
        "slipcop-ocp continue configs/table1_slipcop_mu1.yaml --parameter "
        "legs.left.stiffness_scale --range 0.6 1 --direction down --switch --out "
        "runs/mu1_scale": "two stride branches and the switch between them (19 s)",
        "slipcop-ocp continue configs/table1_slip.yaml --parameter legs.left.stiffness_scale "
        "--range 0.6 1 --direction down --out runs/slip_scale": "a stride branch (12 s)",
        "slipcop-ocp continue configs/table1_slip.yaml --parameter apex.speed --range 0.30 "
        "0.40 --switch --out runs/slip_speed_switch": "a branch and its period-2 branch (19 s)",
        "slipcop-ocp continue configs/table1_slip.yaml --set gait.cycle=step --set "
        "gait.apex_offset_guess=-0.04 --set apex.speed=0.366 --set touchdown_angle_deg=76.33 "
        "--parameter apex.speed --range 0.365 0.367 --out runs/asymmetric_branch":
            "8 s; tests/test_cycle.py runs the same branch",
    },
    "regions.md": {
        "slipcop-ocp boundary configs/table1_slip.yaml --parameters apex.speed apex.height "
        "--range 0.975 0.995 --out runs/slip_boundary":
            "5-8 s; tests/test_boundary.py runs the command",
        "slipcop-ocp boundary configs/table1_slip.yaml --kind period_doubling --parameters "
        "apex.speed apex.height --range 0.975 0.995 --out runs/slip_pd_curve":
            "3-5 s; tests/test_boundary_pd.py runs the command (a narrower range) and this "
            "curve through the Python call (slow)",
        "slipcop-ocp regions configs/table1_slip.yaml --parameters apex.speed apex.height "
        "--out runs/slip_regions": "the SLIP region map (12-25 s); tests/test_regions.py runs "
        "the command on a small plane",
        "python benchmarks/regions.py": "the same map, timed (12-25 s)",
        "slipcop-ocp boundary configs/table1_slip.yaml --kind neimark_sacker --parameters "
        "apex.speed apex.height --range 0.9855 0.9865 --out runs/slip_ns_curve":
            "3-4 s; tests/test_boundary_ns.py runs the same command",
        "slipcop-ocp boundary configs/table1_slip.yaml --kind branch_point --parameters "
        "apex.speed apex.height --range 0.975 0.995 --out runs/slip_sb_curve":
            "3-4 s; tests/test_boundary_sb.py runs the command (a narrower range) and this "
            "curve through the Python call (slow)",
    },
    "sweep.md": {
        "slipcop-ocp sweep configs/quick_sweep.yaml --out runs/quick "
        "--set sweep.walking_speed_points=5": "a sweep (about 1 minute on 2 cores)",
        "slipcop-ocp sweep configs/paper_sweep.yaml --out runs/paper_sweep --jobs 2":
            "the paper's sweep",
        "slipcop-ocp sweep configs/paper_sweep.yaml --out runs/paper_lines "
        "--set sweep.families=false": "the paper's sweep without families",
    },
}

# command prefix -> why no test runs it
NOT_RUN = {
    "pip install": "installs the package; the tests import it from the checkout",
    "pytest": "the test suite itself",
}


def _split_outside_quotes(line: str) -> list:
    """``line`` without its ``#`` comment, split at ``&&``; quotes are respected."""
    parts, current, quote, i = [], "", None, 0
    while i < len(line):
        c = line[i]
        if quote:
            quote = None if c == quote else quote
        elif c in "'\"":
            quote = c
        elif c == "#" and (not current or current[-1].isspace()):
            break
        elif line.startswith("&&", i):
            parts.append(current)
            current, i = "", i + 2
            continue
        current += c
        i += 1
    parts.append(current)
    return [" ".join(p.split()) for p in parts if p.strip()]


def doc_commands(path) -> list:
    """The commands of the fenced ```bash blocks of ``path``, in order: continuation
    lines (a trailing backslash) joined, comments dropped, ``a && b`` split in two."""
    commands, in_block, pending = [], False, ""
    for line in Path(path).read_text().splitlines():
        stripped = line.strip()
        if not in_block:
            in_block = stripped == "```bash"
            continue
        if stripped.startswith("```"):
            in_block = False
            continue
        if stripped.endswith("\\"):
            pending += stripped[:-1] + " "
            continue
        commands += _split_outside_quotes(pending + stripped)
        pending = ""
    return commands


def _not_run(command: str):
    return next((why for prefix, why in NOT_RUN.items() if command.startswith(prefix)), None)


def _fresh_folder(tmp: Path) -> dict:
    """Copy the user-facing folders into ``tmp`` and return the environment of its
    commands: ``slipcop-ocp`` and ``python`` on PATH are this interpreter."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pdf")
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, tmp / name, ignore=ignore)
        elif src.exists():
            shutil.copy2(src, tmp / name)
    bin_dir = tmp / ".bin"
    bin_dir.mkdir()
    for name, tail in (("slipcop-ocp", " -m slipcop_ocp"), ("python", "")):
        script = bin_dir / name
        script.write_text(f'#!/bin/sh\nexec "{sys.executable}"{tail} "$@"\n')
        script.chmod(script.stat().st_mode | stat.S_IXUSR)
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    return env


def _outputs(command: str) -> list:
    """The ``--out`` folders a command names."""
    words = command.split()
    return [b for a, b in zip(words, words[1:]) if a == "--out"]


def _reads(command: str, folders) -> bool:
    """Whether ``command`` names one of ``folders`` or a path under one."""
    return any(w == f or w.startswith(f.rstrip("/") + "/") for w in command.split()
               for f in folders)


def planned(path, slow: bool) -> list:
    """The commands of document ``path`` a test runs, in order. Unless ``slow``, the
    commands of :data:`SLOW` are left out, and with them every later command that names
    one of their ``--out`` folders."""
    run, left_out = [], []
    for command in doc_commands(path):
        if _not_run(command):
            continue
        if not slow and (command in SLOW.get(Path(path).name, ())
                         or _reads(command, left_out)):
            left_out += _outputs(command)
            continue
        run.append(command)
    return run


def run_sequence(path, folder: Path, slow: bool) -> list:
    """Run the :func:`planned` commands of document ``path`` in ``folder`` in order;
    fail at the first that exits non-zero. Returns the commands run."""
    env = _fresh_folder(folder)
    commands = planned(path, slow)
    for i, command in enumerate(commands):
        r = subprocess.run(["bash", "-c", command], cwd=folder, env=env,
                           capture_output=True, text=True, timeout=1800)
        assert r.returncode == 0, (
            f"{Path(path).name}: `{command}` exited {r.returncode} after {i} earlier "
            f"command(s):\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}")
    return commands


WITH_COMMANDS = [p for p in DOCS if planned(p, slow=True)]
WITH_FAST = [p for p in DOCS if planned(p, slow=False)]


# asymmetry.md's fast commands (8 s) repeat the stride solves and branches of
# tests/test_stride.py: slow
@pytest.mark.parametrize("path", [pytest.param(p, id=p.name, marks=pytest.mark.slow
                                               if p.name == "asymmetry.md" else ())
                                  for p in WITH_FAST])
def test_doc_commands_fast(path, tmp_path):
    assert run_sequence(path, tmp_path, slow=False)


@pytest.mark.slow
@pytest.mark.parametrize("path", WITH_COMMANDS, ids=[p.name for p in WITH_COMMANDS])
def test_doc_commands_all(path, tmp_path):
    assert run_sequence(path, tmp_path, slow=True)


def test_every_listed_command_is_in_a_doc():
    # a renamed or removed doc command must leave the lists, or the slow list stops
    # protecting the default run's budget
    names = {p.name: doc_commands(p) for p in DOCS}
    assert [(d, c) for d, listed in SLOW.items() for c in listed
            if c not in names.get(d, ())] == []
    commands = [c for listed in names.values() for c in listed]
    assert [p for p in NOT_RUN if not any(c.startswith(p) for c in commands)] == []


def test_extraction_joins_continuations_and_drops_comments(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text("text\n```bash\npip install . && slipcop-ocp solve a.yaml \\\n"
                   "    --out 'runs/#1'   # a comment\n```\n```\nnot bash\n```\n")
    assert doc_commands(doc) == ["pip install .", "slipcop-ocp solve a.yaml --out 'runs/#1'"]
