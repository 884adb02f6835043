"""What the branch, overview, asymmetry and compare figures show, on hand-made rows
(no solve): axis labels in words, each kind of marked row with its own marker, one legend
per figure naming only what is drawn, titles that say what is drawn, no 1e-8 noise drawn
as a feature, relative differences of near-zero metrics floored."""

import math
from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest

from slipcop_ocp.asymmetry_study import asymmetry_figure
from slipcop_ocp.branches import (
    APEX_OFFSET_FLOOR,
    PARAMETER_LABELS,
    SPECIAL_MARKERS,
    branch_figure,
    overview_figure,
)
from slipcop_ocp.compare import (
    RELATIVE_FLOOR,
    Comparison,
    plot_comparison,
    relative_metric_differences,
)


def _row(lam, k, *, special="", kind="", status="converged", target="", stable=False,
         k_left=None, offset=None, fd=None):
    return {"parameter_value": lam, "stiffness": k, "special": special, "kind": kind,
            "status": status, "target": target, "stable": stable, "gait_status": "converged",
            "stiffness_left": k_left, "apex_offset": offset, "cop_speed_apex": fd,
            "cop_speed_touchdown": None if fd is None else 2 * fd,
            "si_step_length_m": 0.1 * (1 - lam), "si_stance_time_s": 0.05 * (1 - lam),
            "si_peak_vertical_grf_bw": 0.2 * (1 - lam)}


def _branch(rows, model="slip", mu=None, parameter="apex.speed"):
    return SimpleNamespace(rows=rows, config=SimpleNamespace(model=model, mu=mu),
                           parameter=parameter)


def _step_branch():
    # start, a target, a +1 branch point, a fold, a period doubling, the end
    return _branch([_row(0.33, 28.0, status="start"), _row(0.335, 28.5, target=0.335),
                    _row(0.34, 29.0, special="branch_point", kind="+1", stable=True),
                    _row(0.37, 35.0, special="fold", stable=True),
                    _row(0.36, 45.0, special="period_doubling", kind="-1"),
                    _row(0.33, 55.0, special="end")])


def _legend_texts(fig):
    return [t.get_text() for leg in fig.legends for t in leg.get_texts()]


def _marked(ax):
    return {line.get_marker() for line in ax.get_lines() if line.get_linestyle() == "None"}


def test_branch_figure_labels_markers_and_one_legend():
    fig = branch_figure(_step_branch())
    ax = fig.axes[0]
    assert ax.get_xlabel() == PARAMETER_LABELS["apex.speed"] == "apex speed [sqrt(g L0)]"
    assert "[" in ax.get_ylabel() and "stiffness" in ax.get_ylabel()
    kinds = ("start", "target", "branch_point +1", "fold", "period_doubling", "end")
    assert _marked(ax) == {SPECIAL_MARKERS[k][0] for k in kinds}
    assert len({SPECIAL_MARKERS[k][0] for k in SPECIAL_MARKERS}) == len(SPECIAL_MARKERS)
    texts = _legend_texts(fig)
    assert len(fig.legends) == 1 and all(a.get_legend() is None for a in fig.axes)
    assert len(texts) == len(set(texts))  # each entry once per figure
    assert {SPECIAL_MARKERS[k][2] for k in kinds} <= set(texts)
    assert "branch_point" not in " ".join(texts) and "bound" not in texts  # not drawn
    assert {"stable", "unstable"} <= set(texts)
    assert ax.get_title() == "SLIP: branch in apex speed"
    plt.close(fig)


def test_stride_branch_figure_shows_both_legs_and_floors_the_offset_axis():
    # a switched stride branch whose offset is corrector noise (1e-8) on one half
    rows = [_row(s, 30 - 10 * s, k_left=s * (30 - 10 * s), offset=1e-8 * (-1) ** i,
                 status="switch" if i == 2 else "converged",
                 special="branch_point" if i == 2 else "")
            for i, s in enumerate((0.6, 0.8, 1.0, 1.005, 1.01))]
    branch = _branch(rows, "slip_cop", 1, "legs.left.stiffness_scale")
    fig = branch_figure(branch, kind="switched")
    k_ax, cop_ax, offset_ax = fig.axes
    drawn = [np.asarray(line.get_ydata(), float) for line in k_ax.get_lines()]
    k_left = np.array([r["stiffness_left"] for r in rows])
    assert any(len(y) == 2 and np.allclose(y, k_left[:2]) for y in drawn)  # k_l segment
    assert {"k_r (right leg)", "k_l (left leg)", "unstable"} <= set(_legend_texts(fig))
    assert "stable" not in _legend_texts(fig)  # no stable stretch, no entry for one
    lo, hi = offset_ax.get_ylim()
    assert lo <= -APEX_OFFSET_FLOOR and hi >= APEX_OFFSET_FLOOR
    assert offset_ax.get_xlabel() == "left leg stiffness scale k_l / k_r"
    assert k_ax.get_title() == ("SLIP_COP mu=1: switched branch in left leg stiffness "
                                "scale k_l / k_r\n(switched onto at "
                                "legs.left.stiffness_scale = 1)")
    plt.close(fig)


def test_overview_overlays_main_switched_and_period2_branches():
    main = _step_branch()
    p2 = _branch([_row(0.36, 45.0, status="switch", special="branch_point", k_left=45.0,
                       offset=0.0),
                  _row(0.35, 46.0, k_left=46.0, offset=0.02)])
    fig = overview_figure(main, [("period2", 4, p2)])
    k_ax, offset_ax = fig.axes
    ks = np.concatenate([line.get_ydata() for line in k_ax.get_lines()])
    for k in [r["stiffness"] for r in main.rows + p2.rows]:
        assert np.isclose(ks, k).any()
    assert np.isclose(np.concatenate([line.get_ydata() for line in offset_ax.get_lines()]),
                      0.02).any()
    texts = _legend_texts(fig)
    assert "main branch" in texts and "period-2 branch from row 4" in texts
    assert "period-2 branches" in k_ax.get_title()
    plt.close(fig)


def test_asymmetry_figure_legend_off_the_curves_and_no_overlapping_labels():
    rows = [_row(s, 30 - 10 * s, k_left=s * (30 - 10 * s), offset=0.0, stable=s < 0.8,
                 special="branch_point" if s == 0.8 else "", kind="+1")
            for s in (0.6, 0.7, 0.8, 0.9, 1.0)]
    fig = asymmetry_figure({"SLIP": SimpleNamespace(rows=rows)})
    assert len(fig.legends) == 1 and all(a.get_legend() is None for a in fig.axes)
    assert all(not a.texts for a in fig.axes)  # no annotations that could overlap
    styles = {line.get_linestyle() for line in fig.axes[0].get_lines()}
    assert {"-", "--"} <= styles and ":" not in styles
    # no marker on a curve: the only markers are the special points'
    assert {line.get_marker() for line in fig.axes[0].get_lines()} - {"None", "s"} == set()
    assert {"k_r (right leg)", "k_l (left leg)", "unstable strides",
            "branch point (+1)"} <= set(_legend_texts(fig))
    plt.close(fig)


def _pair(model, mu, speed, height, *, cop_travel):
    a, b = cop_travel
    return {"model": model, "mu": mu, "apex_speed": speed, "apex_height": height,
            "stiffness_a": 10.0, "stiffness_b": 10.0 + 1e-9, "d_stiffness": 1e-9,
            "cop_distance_m_a": a, "cop_distance_m_b": b, "d_cop_distance_m": b - a}


def test_relative_metric_difference_of_near_zero_values_is_floored():
    rows = [_pair("slip", None, 0.3, h, cop_travel=(4e-15, 3e-15)) for h in (0.98, 0.99)]
    rows.append(_pair("slip_cop", 1, 0.3, 0.98, cop_travel=(0.3, 0.3003)))
    comp = Comparison("a", "b", ("stiffness", "cop_distance_m"), rows)
    rel = relative_metric_differences(comp)
    # the SLIP pairs: 1e-15 over the floor RELATIVE_FLOOR * 0.3003, not over 4e-15
    assert rel[0] == pytest.approx(1e-15 / (RELATIVE_FLOOR * 0.3003))
    assert rel[2] == pytest.approx(0.0003 / 0.3003)
    assert math.isclose(rel[0], rel[1])


def test_compare_figure_names_no_quantity_it_does_not_draw():
    rows = [_pair("slip", None, 0.3, 0.98, cop_travel=(0.2, 0.2))]
    rows[0].update(stiffness_b=10.0, d_stiffness=0.0)  # all differences exactly 0
    fig = plot_comparison(Comparison("a", "b", ("stiffness", "cop_distance_m"), rows))
    assert _legend_texts(fig) == ["SLIP", "exactly 0 (x on the axis floor)"]
    plt.close(fig)


def test_compare_figure_markers_only_one_legend_and_a_title_naming_both_sources():
    rows = [_pair("slip", None, 0.3, h, cop_travel=(4e-15, 3e-15)) for h in (0.98, 0.99)]
    rows.append(_pair("slip_cop", 1, 0.31, 0.98, cop_travel=(0.3, 0.3003)))
    comp = Comparison("runs/a", "runs/b", ("stiffness", "cop_distance_m"), rows)
    fig = plot_comparison(comp)
    for ax in fig.axes:
        assert all(line.get_linestyle() == "None" for line in ax.get_lines())
        assert ax.get_legend() is None
    texts = _legend_texts(fig)
    assert texts == ["SLIP", "SLIP_COP mu=1", "k", "largest over the metrics"]
    assert "exactly 0" not in " ".join(texts)  # no zero difference, no entry for one
    assert "B = runs/b" in fig._suptitle.get_text() and "A = runs/a" in fig._suptitle.get_text()
    metric_ax = fig.axes[-1]
    assert max(max(line.get_ydata()) for line in metric_ax.get_lines()) < 1e-2
    plt.close(fig)
