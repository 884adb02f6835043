"""The gait atlas (issue 18, items 3-4): ``slipcop-ocp atlas`` end to end, its files and
their consistency, the identity rule, bad input.

Independent checks: a period doubling is found twice, from the step map's multipliers on
the symmetric branch and from the stride system's bordered determinant at the head of
the period-2 branch, and the two must agree; the two halves of a period-2 branch are
mirror images under the exchange of the legs (apex offsets of opposite sign, one
stiffness); SLIP conserves energy, so the multiplier the atlas flags trivial is 1. The
slow study checks the points the issue found independently (a finite-difference return
map of an independent integration): the second period doubling near apex speed 0.308,
the +1 branch point at 0.362939 and asymmetric gaits at 0.364-0.368.
"""

from __future__ import annotations

import json

import pytest
from conftest import TABLE1, csv_rows

from slipcop_ocp.atlas import ATLAS_HEAD, SAME_POINT_TOL, Atlas, SpecialPoint
from slipcop_ocp.branches import BranchResult
from slipcop_ocp.cli import main
from slipcop_ocp.schema import atlas_schema, validate

FILES = ("atlas.csv", "specials.csv", "atlas.json", "atlas.png", "provenance.json")
# the two detections of a period doubling, each located to 1e-9 on its own branch, whose
# collocations differ by the discretisation error (tests/test_period_doubling.py)
TWO_DETECTIONS_TOL = 1e-7
# SLIP's energy multiplier is 1 up to the judge's integration and Floquet error (~1e-9)
TRIVIAL_TOL = 1e-6
# the high-stiffness stretch through the first period doubling (apex speed 0.31641,
# k = 55.2), started there by the stiffness guess: one switch, a period-2 branch
SMALL = ["--set", "stiffness.guess=55", "--set", "apex.speed=0.317", "--parameter",
         "apex.speed", "--range", "0.315", "0.318", "--depth", "1", "--max-points", "30",
         "--no-progress"]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("atlas") / "small"
    rc = main(["atlas", str(TABLE1["slip"]), *SMALL, "--out", str(out)])
    return rc, out


def _read(out):
    return (csv_rows(out / "atlas.csv"), csv_rows(out / "specials.csv"),
            json.loads((out / "atlas.json").read_text()))


def test_atlas_writes_its_files_by_their_schemas(small):
    rc, out = small
    assert rc == 0
    for name in FILES:
        assert (out / name).is_file(), name
    rows, specials, graph = _read(out)
    assert validate(graph, atlas_schema()) == []
    assert set(ATLAS_HEAD) <= set(rows[0])
    assert {"multiplier_1_re", "multiplier_1_im", "multiplier_1_trivial", "stable",
            "gait_status", "t_1"} <= set(rows[0])
    assert [b["cycle"] for b in graph["branches"]] == ["symmetric", "period-2"]
    assert [b["period"] for b in graph["branches"]] == [1, 2]


def test_every_special_point_once_and_every_id_consistent(small):
    _, out = small
    rows, specials, graph = _read(out)
    ids = {int(b["branch_id"]) for b in graph["branches"]}
    assert {int(r["branch_id"]) for r in rows} == ids
    assert all(r["parent_id"] == "" or int(r["parent_id"]) in ids for r in rows)
    members = [m for s in specials for m in s["rows"].split(";")]
    assert len(members) == len(set(members))  # a row belongs to one special point
    by_member = {m: int(s["special_id"]) for s in specials for m in s["rows"].split(";")}
    for r in rows:
        key = f"{r['branch_id']}:{r['row']}"
        if r["special"] or r["status"] == "switch":
            assert by_member[key] == int(r["special_id"]), key
        else:
            assert r["special_id"] == "" and key not in by_member
    for s in specials:
        assert {int(b) for b in s["branch_ids"].split(";")} <= ids
    nodes = {n["id"] for n in graph["nodes"]}
    assert len(nodes) == len(graph["nodes"])
    for e in graph["edges"]:
        assert e["source"] in nodes and e["target"] in nodes and e["branch_id"] in ids


def test_every_converged_row_is_verified(small):
    _, out = small
    rows, _, _ = _read(out)
    converged = [r for r in rows if r["status"] == "converged"]
    assert len(converged) >= 6
    for r in converged:
        assert r["gait_status"] == "converged", r["note"]


def test_the_period_two_branch_leaves_at_the_period_doubling(small):
    _, out = small
    rows, specials, _ = _read(out)
    (pd,) = [s for s in specials if s["switch"] == "period2"]
    assert pd["branch_ids"] == "0;1"
    at = {m.split(":")[0]: int(m.split(":")[1]) for m in pd["rows"].split(";")}
    step = [r for r in rows if r["branch_id"] == "0"][at["0"]]
    head = [r for r in rows if r["branch_id"] == "1"][at["1"]]
    assert head["status"] == "switch"
    assert abs(float(step["parameter_value"]) - float(head["parameter_value"])) \
        < TWO_DETECTIONS_TOL
    a, b = [r for r in rows if r["branch_id"] == "1" and r["special"] == "end"]
    assert float(a["parameter_value"]) == float(b["parameter_value"]) == 0.315
    assert abs(float(a["apex_offset"])) > 1e-3
    assert abs(float(a["apex_offset"]) + float(b["apex_offset"])) < 1e-8
    assert abs(float(a["stiffness"]) - float(b["stiffness"])) < 1e-8


def test_the_trivial_multiplier_is_slips_energy(small):
    _, out = small
    rows, _, _ = _read(out)
    n = sum(1 for c in rows[0] if c.endswith("_trivial"))
    for r in rows:
        if r["gait_status"] != "converged":
            continue
        trivial = [complex(float(r[f"multiplier_{k}_re"]), float(r[f"multiplier_{k}_im"]))
                   for k in range(1, n + 1) if r[f"multiplier_{k}_trivial"] == "True"]
        assert len(trivial) == 1
        assert abs(trivial[0] - 1) < TRIVIAL_TOL


def _fake(rows):
    """A branch of synthetic rows: what the identity rule reads of a branch."""
    full = [{"parameter_value": lam, "special": special, "kind": kind, "status": status,
             "stiffness": 30.0, "apex_offset": offset}
            for lam, special, kind, status, offset in rows]
    return BranchResult(parameter="apex.speed", start=None, config=None, rows=full)


def test_a_branch_point_reached_again_from_a_child_joins_the_known_point():
    """The asymmetric branch leaves the symmetric one at one +1 point and meets it again
    at another (a crossing at zero apex offset): that point joins the symmetric branch's
    +1 point there, and is not followed again from either side."""
    atlas = Atlas(parameter="apex.speed", lo=0.3, hi=0.4, depth=2, config=None)
    lam1, lam2 = 0.36, 0.37
    root = atlas._add(_fake([(0.30, "end", "", "target", None),
                             (lam1, "branch_point", "+1", "located", None),
                             (lam2, "branch_point", "+1", "located", None),
                             (0.40, "end", "", "target", None)]),
                      None, None, "trace", ("symmetric", 1))
    child = atlas._add(_fake([(0.35, "end", "", "target", -0.01),
                              (lam1, "branch_point", "+1", "switch", 0.0),
                              (lam2 + 0.4 * SAME_POINT_TOL, "branch_point", "crossing",
                               "located", 1e-9),
                              (0.38, "fold", "", "located", 0.02)]),
                       root, 1, "asymmetric", ("asymmetric", 1))
    assert atlas.special_at(0, 1) is atlas.special_at(1, 1)  # the switch row: one point
    assert atlas._joins(root, 2, atlas._target(root, 2, "asymmetric")[0])
    assert atlas._target(child, 2, "switched") == ("symmetric", 1)
    assert atlas._joins(child, 2, "symmetric")
    joined = atlas.special_at(0, 2)
    assert joined is atlas.special_at(1, 2) and joined.branch_ids == [0, 1]
    assert len(atlas.specials) == 6  # 3 ends and a fold, 2 meeting points
    assert all(isinstance(s, SpecialPoint) for s in atlas.specials)


def test_a_point_farther_than_the_tolerance_is_another_point():
    atlas = Atlas(parameter="apex.speed", lo=0.3, hi=0.4, depth=2, config=None)
    root = atlas._add(_fake([(0.36, "branch_point", "+1", "located", None)]),
                      None, None, "trace", ("symmetric", 1))
    atlas._add(_fake([(0.36 + 10 * SAME_POINT_TOL, "branch_point", "crossing", "located",
                       0.0)]), root, 0, "asymmetric", ("asymmetric", 1))
    assert not atlas._joins(root, 0, "asymmetric")
    assert len(atlas.specials) == 2


@pytest.mark.parametrize("args, key", [
    (["--parameter", "apex.sped", "--range", "0.30", "0.40"], "--parameter"),
    (["--parameter", "apex.speed", "--range", "0.40", "0.30"], "--range"),
    (["--parameter", "apex.speed", "--range", "0.30", "0.40", "--depth", "-1"], "--depth"),
], ids=["unknown-key", "lo-not-below-hi", "negative-depth"])
def test_bad_input_exits_2_naming_the_key_and_writes_nothing(tmp_path, capsys, args, key):
    out = tmp_path / "atlas"
    rc = main(["atlas", str(TABLE1["slip"]), *args, "--out", str(out), "--no-progress"])
    assert rc == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err
    assert not out.exists()


def test_an_existing_atlas_is_not_overwritten_without_overwrite(tmp_path, capsys):
    out = tmp_path / "atlas"
    out.mkdir()
    (out / "atlas.csv").write_text("kept\n")
    rc = main(["atlas", str(TABLE1["slip"]), "--parameter", "apex.speed", "--range", "0.30",
               "0.40", "--out", str(out), "--no-progress"])
    assert rc == 2
    assert "--out" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["atlas.csv"]
    assert (out / "atlas.csv").read_text() == "kept\n"


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    out = tmp_path_factory.mktemp("atlas") / "full"
    rc = main(["atlas", str(TABLE1["slip"]), "--parameter", "apex.speed", "--range", "0.30",
               "0.40", "--out", str(out), "--no-progress"])
    assert rc == 0
    return _read(out)


@pytest.mark.slow
def test_the_atlas_of_the_slip_speed_line_through_table1(full):
    """The issue's acceptance: the symmetric branch, its fold, the asymmetric branch and
    both period-2 branches, at the points found independently."""
    rows, specials, graph = full
    cycles = [b["cycle"] for b in graph["branches"]]
    assert cycles[0] == "symmetric" and "asymmetric" in cycles
    assert any(r["branch_id"] == "0" and r["special"] == "fold" for r in rows)
    period2 = [s for s in specials if s["switch"] == "period2"]
    lams = sorted(float(s["parameter_value"]) for s in period2)
    assert len(lams) == 2
    assert 0.3075 < lams[0] < 0.31  # the issue: multipliers -1.022 and -0.971 there
    assert {b["cycle"] for b in graph["branches"] if b["switch"] == "period2"} == {"period-2"}
    (bp,) = [s for s in specials if s["switch"] == "asymmetric"]
    assert abs(float(bp["parameter_value"]) - 0.362939) < 1e-5
    asym = {b["branch_id"] for b in graph["branches"] if b["cycle"] == "asymmetric"}
    offsets = [float(r["apex_offset"]) for r in rows if int(r["branch_id"]) in asym
               and 0.364 <= float(r["parameter_value"]) <= 0.368
               and r["gait_status"] == "converged"]
    assert offsets and min(abs(a) for a in offsets) > 1e-4


@pytest.mark.slow
def test_every_converged_row_of_the_full_atlas_re_simulates(full):
    """The period-2 branch of the second period doubling (apex speed 0.3083) comes back
    from its fold at 0.3175 towards strides that pass an apex inside their last single
    stance: the ``early_apex`` margin ends it there (before it did not, and 37 collocated
    rows were no walking strides by the re-simulation)."""
    rows, _, _ = full
    for r in rows:
        if r["status"] == "converged":
            assert r["gait_status"] == "converged", r["note"]
