"""The branch layer's structure and its one column schema (issue 17, items 2, 3, 6).

Structure: the branch modules import package modules at the top only (so that their
imports say their dependencies, issue 17's layering), and none is over 600 lines.
Schema: a table of schema version 1 (other duration names) is read, and resumed, under
the version-2 names, its values unchanged (the values written are the reference).
"""

from __future__ import annotations

import ast
import csv

import pytest
from conftest import ROOT

from slipcop_ocp.branches import branch_columns
from slipcop_ocp.branches.columns import LEG_COLUMNS, duration_columns, table_version
from slipcop_ocp.sweep.table import COLUMNS, SweepTable
from slipcop_ocp.sweep_rows import read_sweep

PACKAGE = ROOT / "slipcop_ocp"
BRANCH_LAYER = sorted((PACKAGE / "branches").glob("*.py")) + [
    PACKAGE / name for name in ("asymmetry_study.py", "period_doubling.py", "sweep_rows.py")]
MAX_LINES = 600
# the one function-level import left: the sweep imports the study, so the study reaches
# the sweep's plan (entry_config) late; it goes when entry_config moves below both
ALLOWED = {("asymmetry_study.py", "sweep.plan")}


def _late_imports(path):
    """(file name, module) of every import of a package module inside a function."""
    tree = ast.parse(path.read_text())
    out = []
    for fn in ast.walk(tree):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "")
                                                     .startswith("slipcop_ocp")):
                out.append((path.name, node.module or ""))
            elif isinstance(node, ast.Import):
                out += [(path.name, a.name) for a in node.names
                        if a.name.startswith("slipcop_ocp")]
    return out


@pytest.mark.parametrize("path", BRANCH_LAYER, ids=lambda p: p.name)
def test_branch_modules_import_at_the_top_and_stay_small(path):
    assert set(_late_imports(path)) <= ALLOWED, _late_imports(path)
    assert len(path.read_text().splitlines()) <= MAX_LINES


def test_both_tables_name_durations_and_legs_alike():
    stride = branch_columns(5, legs=True)
    for name in ("n_segments", *duration_columns(5), "stiffness_left", "apex_offset",
                 "cop_speed_touchdown_right"):
        assert name in stride and name in COLUMNS, name
    assert set(stride) - set(COLUMNS) <= {"index", "parameter", "parameter_value", "special",
                                          "kind", "target", "ds", "tangent_lam",
                                          "sigma_min", "margin", "gait_status", "status"}
    assert set(LEG_COLUMNS) <= set(COLUMNS)


def _version_1_table(path):
    """A sweep.csv as schema version 1 wrote it: one step row, one stride row."""
    legacy = {"t_1": "t_single_1", "t_2": "t_double", "t_3": "t_single_2"}
    header = [legacy.get(c, c) for c in COLUMNS if c not in ("n_segments", "t_4", "t_5")]
    header += [f"t_stride_{i}" for i in range(1, 6)]
    step = {"row_id": "s0", "status": "no_gait", "model": "slip", "apex_speed": "0.3",
            "stiffness": "20.5", "t_single_1": "1.1", "t_double": "0.2", "t_single_2": "1.3"}
    stride = {"row_id": "s1", "status": "no_gait", "model": "slip", "apex_speed": "0.31",
              "stiffness": "21", "period": "stride",
              **{f"t_stride_{i}": f"0.{i}" for i in range(1, 6)}}
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=header)
        writer.writeheader()
        for row in (step, stride):
            writer.writerow({c: row.get(c, "") for c in header})
    return header


def test_a_version_1_sweep_table_is_read_and_resumed_under_the_version_2_names(tmp_path):
    header = _version_1_table(tmp_path / "sweep.csv")
    assert table_version(header) == 1
    step, stride = read_sweep(tmp_path)  # the report's reader
    assert (step["n_segments"], step["t_1"], step["t_2"], step["t_3"]) == (3, 1.1, 0.2, 1.3)
    assert stride["n_segments"] == 5
    assert [stride[f"t_{i}"] for i in range(1, 6)] == [0.1, 0.2, 0.3, 0.4, 0.5]
    assert "t_single_1" not in step and "t_stride_1" not in stride
    table = SweepTable(tmp_path / "sweep.csv")  # sweep --resume
    rows = table.load()
    assert table.dropped == 0 and [r["t_2"] for r in rows] == ["0.2", "0.2"]
    with open(tmp_path / "sweep.csv", newline="") as fh:
        reread = csv.DictReader(fh)
        assert table_version(reread.fieldnames) == 2
        assert list(reread.fieldnames[:len(COLUMNS)]) == list(COLUMNS)
        assert [r["n_segments"] for r in reread] == ["3", "5"]
