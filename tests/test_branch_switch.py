"""Branch switching on gait branches: the two SLIP_COP mu = 1 stride branches that cross
at equal legs (docs/asymmetry.md), through ``slipcop-ocp continue --switch``.

Independent checks: the branch point lies at equal legs (the symmetry of the equations;
its discrete position differs from scale 1 by the discretisation error, 2e-6 measured),
where the stride is two copies of the paper's Table 1 gait (k = 11.6116, the issue's
independent value); every switched stride re-simulates (the CVODES verification); the
shooting baseline started from a switched stride converges to it.
"""

from __future__ import annotations

import json
from importlib import resources

from conftest import TABLE1, assert_stride_shooting_returns, csv_rows

from slipcop_ocp import load_config
from slipcop_ocp.cli import main
from slipcop_ocp.config import with_legs
from slipcop_ocp.schema import typed_row, validate

BRANCH_ROW = json.loads(resources.files("slipcop_ocp").joinpath(
    "schemas", "branch_row.schema.json").read_text())
K_TABLE1_MU1 = 11.6116  # Table 1 (issue 2's independent value), 4 decimals
METHODS_TOL = 1e-8


def test_continue_switches_onto_the_other_stride_branch_at_equal_legs(tmp_path):
    out = tmp_path / "mu1"
    rc = main(["continue", str(TABLE1["slipcop_mu1"]), "--parameter",
               "legs.left.stiffness_scale", "--range", "0.97", "1.0", "--direction", "down",
               "--switch", "--out", str(out), "--no-progress"])
    assert rc == 0
    followed = csv_rows(out / "branch.csv")
    (bp_index,) = [i for i, r in enumerate(followed) if r["special"] == "branch_point"]
    bp = followed[bp_index]
    assert abs(float(bp["parameter_value"]) - 1.0) < 1e-4
    assert abs(float(bp["stiffness"]) - K_TABLE1_MU1) < 1e-3
    folder = out / f"switched-{bp_index:04d}"
    assert (folder / "branch.png").stat().st_size > 10000
    assert (out / "overview.png").stat().st_size > 10000  # main and switched overlaid
    switched = csv_rows(folder / "branch.csv")
    head = [r for r in switched if r["status"] == "switch"]
    assert len(head) == 1 and head[0]["special"] == "branch_point"
    assert abs(float(head[0]["stiffness"]) - float(bp["stiffness"])) < 1e-9
    for rows in (followed, switched):
        for r in rows:
            assert r["gait_status"] == "converged", r
            # the documented row schema, the stride's columns included
            assert validate(typed_row(r, BRANCH_ROW), BRANCH_ROW) == [], r["index"]
            assert int(r["n_segments"]) == 5 and r["t_5"] != "" and r["si_step_length_m"]
    # two branches: the followed one keeps the COM above the right foot at the apex, the
    # switched one does not (away from the branch point)
    away = [r for r in switched if abs(float(r["parameter_value"]) - 1.0) > 0.01]
    assert away and min(abs(float(r["apex_offset"])) for r in away) > 1e-4
    # (at the branch point itself the bordered system is nearly singular: a ~1e-8 there)
    assert max(abs(float(r["apex_offset"])) for r in followed
               if r["special"] != "branch_point") < 1e-9
    scales = [float(r["parameter_value"]) for r in switched]
    assert min(scales) < 0.975 and max(scales) > 1.0  # both halves, down and up
    # the shooting baseline from the switched stride at the lowest scale converges to it
    low = min(away, key=lambda r: float(r["parameter_value"]))
    cfg = with_legs(load_config(TABLE1["slipcop_mu1"]),
                    stiffness_scale=float(low["parameter_value"]))
    x0 = [float(low[k]) for k in ("stiffness", "apex_offset", "cop_speed_touchdown",
                                  "cop_speed_touchdown_right")]
    assert_stride_shooting_returns(cfg, x0, METHODS_TOL)


def test_switch_without_a_branch_point_says_so():
    from slipcop_ocp.branches import switch_branch, trace

    cfg = load_config(TABLE1["slip"])
    res = trace(cfg, "apex.speed", 0.33, 0.34, direction="up", max_points=5)
    assert res.ok and not res.specials("branch_point")
    other = switch_branch(res)
    assert not other.ok and other.notes == ["no branch point where two branches cross to switch at"]
