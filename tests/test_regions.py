"""Region maps (issue 19, item 3): ``slipcop-ocp regions`` and :func:`regions`.

A small SLIP map near Table 1 (theta0 = 76.33 deg, the start gait at apex speed 0.365):
one line, the branch in apex speed at apex height 0.986, whose fold (0.36988542698,
``tests/test_boundary.py``) is followed as a curve of folds in the apex height; a 4 x 2
grid of cells over speeds 0.36-0.38 and heights 0.984-0.988, with cells whose count the
curve sets on both sides of it (gaits gained above the line, lost below). The cells'
classification is checked against the direct solves
(the ``agrees`` column, which must be able to say no: a cell classified from a
deliberately shifted curve) and against an independent integration (scipy only,
``asymmetric_step``): two symmetric gaits bracketed where two are classified, none near
the fold's stiffness where none are.
"""

import json
import math
from importlib import resources

import matplotlib.pyplot as plt
import numpy as np
import pytest
from asymmetric_step import periodicity
from conftest import csv_rows, run_cli

from slipcop_ocp.branches import PARAMETER_LABELS, SPECIAL_MARKERS, marker_kind
from slipcop_ocp.cli import main
from slipcop_ocp.config import load_config
from slipcop_ocp.regions import default_range, regions
from slipcop_ocp.regions.cells import CurvePath, LinePath, agreement, classify, direct_solve
from slipcop_ocp.regions.figure import region_figure
from slipcop_ocp.schema import typed_row, validate
from slipcop_ocp.solver import GaitSolver

REGION_ROW = json.loads(resources.files("slipcop_ocp").joinpath(
    "schemas", "region_row.schema.json").read_text())
CURVE_ROW = json.loads(resources.files("slipcop_ocp").joinpath(
    "schemas", "curve_row.schema.json").read_text())
SLIP = "configs/table1_slip.yaml"
THETA_DEG = 76.33
FOLD_SPEED, FOLD_HEIGHT = 0.36988542698, 0.986  # the Table 1 branch's fold (issue 19)
# a small plane across the fold: the fold speed is 0.3675 at height 0.985, 0.36989 at
# 0.986 (the line) and 0.3730 at 0.987 (docs/regions.md), so the cell centres (speeds
# 0.3698 + 0.002 j, heights 0.985 and 0.987) lie 9e-5 or more from it, on both sides and
# both ways across it (gained at 0.3718 and 0.987, lost at 0.3698 and 0.985); above
# 0.3688 the line's high-stiffness gaits pass no other special point (its Neimark-Sacker
# point is at 0.36874), so one curve is followed
START = ["apex.speed=0.3695"]
RANGES = ((0.3688, 0.3788), (0.984, 0.988))
SMALL = ["--set", START[0], "--range", "0.3688", "0.3788", "0.984", "0.988", "--lines", "1",
         "--cells", "5", "2"]


@pytest.fixture(scope="module")
def small_map():
    return regions(load_config(SLIP, START), "apex.speed", "apex.height", RANGES,
                   n_lines=1, cells=(5, 2))


def test_the_lines_fold_is_followed_once_through_the_known_fold(small_map):
    (line,) = small_map.lines
    assert line.ok and line.second_value == FOLD_HEIGHT  # the centre of the P2 range
    (curve,) = small_map.curves
    assert curve.ok and curve.kind == "fold" and curve.gait_side == -1.0
    assert abs(curve.seed_first - FOLD_SPEED) < 1e-7  # located on the line to 1e-9
    heights = [r["second_value"] for r in curve.result.rows]
    assert min(heights) == RANGES[1][0] and max(heights) == RANGES[1][1]
    assert all(r["gait_status"] == "converged" for r in curve.result.rows)


def test_every_cell_agrees_with_its_direct_solve(small_map):
    cells = small_map.cells
    assert len(cells) == 10 and all(r["agrees"] == "yes" for r in cells), [
        (r["first_value"], r["second_value"], r["gaits"], r["solve_status"]) for r in cells]
    # both sides of the boundary, and cells whose count the curve set: gained, lost
    assert {r["exists"] for r in cells} == {True, False}
    assert {r["exists"] for r in cells if r["crossings"] > 0} == {True, False}
    for r in cells:
        assert r["exists"] == (r["gaits"] > 0) and r["exists"] == (
            r["solve_status"] == "converged"), r


def test_a_shifted_curve_gives_a_classification_the_direct_solve_refutes(small_map):
    """The agreement column can say no: a cell whose gaits exist only across the curve
    (the line has none at its speed) is classified from the curve moved out of the plane
    (no crossing: the line's count, none), and the direct solve finds a gait there."""
    _, curves = small_map.paths()
    (cell,) = [r for r in small_map.cells if r["crossings"] > 0 and r["exists"]][:1]
    v, h = cell["first_value"], cell["second_value"]
    wrong = small_map.classify(v, h, curves=[c.shifted(1.0) for c in curves])
    assert not wrong.exists
    solver = GaitSolver(small_map.config)
    config = small_map.config.with_apex(speed=v, height=h)
    gait = direct_solve(solver, config, cell["guess_stiffness"])
    assert gait.converged and not agreement(wrong, gait)
    assert agreement(small_map.classify(v, h), gait)


def _residual(k, speed, height):
    """The independent symmetric-gait residual (x - f_l at the next apex from an apex
    above the foot): zero at a gait, negative between the two gaits of a fold's pair."""
    return periodicity(k, 0.0, speed, height, THETA_DEG)[0]


# steps away from a classified pair's middle stiffness where the residual is sought
# positive: the pairs near a fold lie within ~1 of each other, those of a line ~20 apart
WIDTHS = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)


def test_cells_against_the_independent_integration(small_map):
    """Where two gaits are classified, the independent residual is negative at the middle
    of their stiffnesses and positive somewhere below and above it (two gaits, by the
    intermediate value theorem: the classified stiffnesses are interpolated, so the
    brackets are sought outward); where none are, it is positive over the nearest fold's
    stiffness -+ 3 (the fold's pair has not come into being there)."""
    checked = {0: 0, 2: 0}
    for r in small_map.cells:
        v, h = r["first_value"], r["second_value"]
        ks = [float(k) for k in r["stiffnesses"].split()] if r["stiffnesses"] else []
        if len(ks) == 2:
            mid = 0.5 * sum(ks)
            assert _residual(mid, v, h) < 0, r
            assert any(_residual(ks[0] - w, v, h) > 0 for w in WIDTHS), r
            assert any(_residual(ks[1] + w, v, h) > 0 for w in WIDTHS), r
        elif not ks:
            k = r["guess_stiffness"]  # the nearest curve point's stiffness
            assert min(_residual(k + d, v, h) for d in np.arange(-3.0, 3.5, 0.5)) > 0, r
        checked[len(ks)] = checked.get(len(ks), 0) + 1
    assert checked[0] >= 2 and checked[2] >= 2, checked


def test_regions_command_writes_the_map(tmp_path, small_map):
    """The command writes the map of :func:`regions` (the same cells as the API's)."""
    out = tmp_path / "map"
    proc = run_cli("regions", SLIP, "--parameters", "apex.speed", "apex.height", *SMALL,
                   "--out", out, "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for name in ("regions.csv", "lines.csv", "curves.csv", "curve-00.csv",
                 "provenance.json"):
        assert (out / name).is_file(), name
    assert (out / "regions.png").stat().st_size > 20_000
    rows = csv_rows(out / "regions.csv")
    assert len(rows) == 10
    for r, own in zip(rows, small_map.cells):  # the schema (schemas/region_row.schema.json)
        typed = typed_row(r, REGION_ROW)
        assert validate(typed, REGION_ROW) == [], r["index"]
        assert (typed["exists"], typed["gaits"]) == (own["exists"], own["gaits"])
    for r in csv_rows(out / "curve-00.csv"):  # in the boundary format
        assert validate(typed_row(r, CURVE_ROW), CURVE_ROW) == [], r["index"]
    curves = csv_rows(out / "curves.csv")
    assert len(curves) == len(small_map.curves) and all(c["status"] == "ok" for c in curves)
    (fold,) = [c for c in curves if c["kind"] == "fold"]
    folds = [r for r in csv_rows(out / "lines.csv") if r["special"] == "fold"]
    assert [r["curve"] for r in folds] == [fold["curve"]]
    assert "10 of 10 cell centres confirmed" in proc.stdout


def test_default_ranges_are_the_papers_domain():
    cfg = load_config(SLIP)
    lo, hi = default_range(cfg, "apex.speed")
    g_l0 = cfg.physical.gravity_mps2 * cfg.physical.leg_length_m
    assert (lo * math.sqrt(g_l0), hi * math.sqrt(g_l0)) == pytest.approx((0.70, 2.19))
    assert default_range(cfg, "apex.height") == pytest.approx(
        (math.sin(math.radians(THETA_DEG)), 1.0))


@pytest.mark.parametrize("argv, key", [
    (["--parameters", "apex.speed", "apex.speed"], "--parameters"),
    (["--parameters", "apex.speed", "apex.bogus"], "--parameters"),
    (["--parameters", "apex.speed"], "--parameters"),
    (["--parameters", "apex.speed", "apex.height", "--range", "0.40", "0.33", "0.98",
      "0.99"], "--range"),
    (["--parameters", "apex.speed", "apex.height", "--range", "0.33", "0.40", "0.99",
      "0.99"], "--range"),
    (["--parameters", "apex.speed", "apex.height", "--range", "0.34", "0.40", "0.98",
      "0.99"], "--range"),
    (["--parameters", "apex.speed", "touchdown_angle_deg"], "--range"),
    (["--parameters", "apex.speed", "apex.height", "--cells", "0", "3"], "--cells"),
    (["--parameters", "apex.speed", "apex.height", "--lines", "0"], "--lines"),
    (["--parameters", "cop.apex_speed", "apex.height", "--range", "0", "1", "0.98",
      "0.99"], "--parameters"),
    (["--parameters", "apex.speed", "apex.height", "--set", "model=slip_cop", "--set", "mu=0",
      "--set", "cop.selection=min_stiffness"], "cop.selection"),
], ids=["same-key", "unknown-key", "one-key", "range-order-1", "range-empty-2",
        "start-outside", "no-default-range", "cells", "lines", "cop-key-of-slip",
        "not-square"])
def test_bad_regions_input_exits_2_naming_the_option(tmp_path, capsys, argv, key):
    """Refused before any line is traced, nothing written (the SLIP_COP selection that
    is not a square system in P1 once the solver is built, before the lines)."""
    out = tmp_path / "out"
    assert main(["regions", SLIP, *argv, "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"key '{key}'" in err and "Traceback" not in err
    assert not out.exists()


def test_an_existing_out_is_kept_without_overwrite(tmp_path, capsys):
    held = tmp_path / "held"
    held.mkdir()
    (held / "regions.csv").write_text("x\n")
    assert main(["regions", SLIP, "--parameters", "apex.speed", "apex.height", *SMALL,
                 "--out", str(held)]) == 2
    assert "key '--out'" in capsys.readouterr().err
    assert (held / "regions.csv").read_text() == "x\n" and len(list(held.iterdir())) == 1


@pytest.mark.slow
def test_the_default_slip_map_confirms_its_cells():
    """The acceptance map (the default plane of Table 1's SLIP): every line traced, the
    fold curve followed once (the other kinds' curves each followed or failed with a
    reason), and nearly every cell confirmed by its direct solve (a
    cell's stability is read from the nearest line: between lines it may differ)."""
    m = regions(load_config(SLIP), "apex.speed", "apex.height")
    assert all(ln.ok for ln in m.lines)
    (fold,) = [c for c in m.curves if c.kind == "fold"]
    assert len(fold.merged) == len(m.lines) - 1  # every line's fold on it
    # the curves of the stability changes: each followed, or failed with its reason
    assert all(c.ok or c.status.startswith("failed: ") for c in m.curves)
    agree = [r["agrees"] == "yes" for r in m.cells]
    assert len(agree) == 80 and np.mean(agree) >= 0.95
    for r in m.cells:  # existence itself is never contradicted
        assert r["exists"] == (r["solve_status"] == "converged"), r


def test_the_region_figure_says_what_it_draws(small_map):
    """Axis labels in words (m/s below, the non-dimensional speed above), one legend
    naming what is drawn (the shading, the curve by kind, the line's special points by
    their markers, the cells), the speed class of the plane shaded and named."""
    fig = region_figure(small_map)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "walking speed at apex [m/s]"
    assert ax.get_ylabel() == PARAMETER_LABELS["apex.height"]
    texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert len(fig.legends) == 1 and ax.get_legend() is None and len(texts) == len(set(texts))
    kinds = {marker_kind(r) for r, _ in small_map.lines[0].specials()}
    assert {SPECIAL_MARKERS[k][2] for k in kinds} <= set(texts)
    assert {"gaits exist (none known stable)", "a stable gait exists",
            "curve of folds (existence boundary)",
            "cell centre: direct solve agrees"} <= set(texts)
    assert "cell centre: direct solve disagrees" not in texts  # none disagrees here
    assert [t.get_text() for t in ax.texts] == ["slow"]  # 1.13-1.19 m/s: the slow class
    assert "theta0 = 76.33 deg" in ax.get_title()
    plt.close(fig)


def test_the_classification_counts_across_a_closed_curve_of_folds():
    """An analytic case (no solve): a branch that is an isola, its gaits inside the unit
    circle about (0.4, 0.98) (radius 0.01 in both keys), the curve of folds that circle.
    From one line at height 0.985 (its two folds at 0.4 -+ 0.01 cos 30 deg), every point
    inside the circle has the isola's two gaits and every point outside none: above and
    below the line, beside it, across the circle's turns in both keys. (The gait side
    turned the wrong way, +1, would count the gaits outside.)"""
    c, h0, r, hj = 0.4, 0.98, 0.01, 0.985
    t = np.linspace(0.0, 2 * np.pi, 721)
    x, y = c + r * np.cos(t), h0 + r * np.sin(t)
    seed = int(np.argmin(np.hypot(x - (c + r * math.cos(math.pi / 6)), y - hj)))
    curve = CurvePath.seeded("fold", x, y, 40 + 0 * t, seed, -1.0)  # gaits below in P1
    s = np.linspace(0.0, 2 * np.pi, 361)  # the isola along the line: P1 and stiffness
    w = r * math.cos(math.pi / 6)
    line = LinePath(hj, c + w * np.cos(s), 40 + 10 * np.sin(s), (None,) * s.size,
                    np.ones(s.size, bool))
    rng = np.random.default_rng(7)
    seen = {0: 0, 2: 0}
    for v, h in zip(rng.uniform(c - 1.5 * r, c + 1.5 * r, 400),
                    rng.uniform(h0 - 1.5 * r, h0 + 1.5 * r, 400)):
        d = math.hypot(v - c, h - h0) / r
        if abs(d - 1) < 0.01:
            continue  # on the circle (within its polygon's distance from it)
        got = classify(v, h, [line], [curve])
        assert len(got.gaits) == (2 if d < 1 else 0), (v, h, got)
        seen[len(got.gaits)] += 1
    assert min(seen.values()) > 50, seen
