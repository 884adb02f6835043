"""`slipcop-ocp report`: aggregation on a sweep table with known values, the figures, and
a small real sweep run end to end through the CLI (sweep, then report)."""

import csv
import json
import math

import matplotlib.figure
import numpy as np
import pytest
from conftest import CONFIGS, ROOT, run_cli, run_main

from slipcop_ocp.compare import compare, plot_comparison
from slipcop_ocp.config import ConfigError
from slipcop_ocp.metrics import ERROR_METRICS, METRIC_NAMES
from slipcop_ocp.paper_figures import fig4_gaits, fig5_apex_height, fig6_errors
from slipcop_ocp.report import (
    TOLERANCES,
    half_unit,
    height_lines,
    mean_errors_by_speed,
    paper_claims,
    read_sweep,
    write_report,
)

FIELDS = ["row_id", "status", "model", "mu", "apex_speed", "apex_height", "apex_speed_mps",
          "touchdown_angle_rad", "stiffness", "cop_speed_apex", "direction", "branch",
          "branch_side", *METRIC_NAMES]


def _row(model, mu, speed, height, status="converged", direction="speed", err=0.1, **kw):
    r = {k: "" for k in FIELDS}
    r.update(row_id=f"{model}{mu}-{speed}-{height}-{direction}", status=status, model=model,
             mu="" if mu is None else mu, apex_speed=speed, apex_height=height,
             apex_speed_mps=speed * math.sqrt(9.81), touchdown_angle_rad=1.33,
             stiffness=20.0, cop_speed_apex=0.1, direction=direction, branch="b")
    if status == "converged":
        for name in METRIC_NAMES:
            r[name] = 1.0
        r["walking_speed_mps"] = r["apex_speed_mps"] = speed * math.sqrt(9.81)
        for key, _ in ERROR_METRICS:
            r[key] = err
    r.update(kw)
    return r


def _write(folder, rows):
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "sweep.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    return folder


@pytest.fixture
def synthetic(tmp_path):
    """Two speeds x two heights per model; one failed point; a height line."""
    rows = [
        _row("slip", None, 0.3, 0.98, err=0.10), _row("slip", None, 0.3, 0.99, err=-0.30),
        _row("slip", None, 0.33, 0.98, err=0.50), _row("slip", None, 0.33, 0.99, status="failed"),
        _row("slip_cop", 1, 0.3, 0.98, err=0.02), _row("slip_cop", 1, 0.3, 0.99, err=0.04),
        # height line at 0.335 (not part of the Fig. 6 means when speed lines exist)
        _row("slip", None, 0.335, 0.985, direction="height", err=9.0, stiffness=25.0,
             swing_stance_ratio=0.3),
        _row("slip", None, 0.335, 0.975, direction="height", err=9.0, stiffness=23.0,
             swing_stance_ratio=0.2),
        _row("slip", None, 0.335, 0.995, direction="height", status="failed"),
    ]
    return _write(tmp_path / "sweep", rows)


def test_mean_errors_are_means_of_signed_errors_of_converged_speed_rows(synthetic):
    means = mean_errors_by_speed(read_sweep(synthetic))
    slip = means["SLIP [b branch]"]
    assert slip["apex_speed_mps"] == pytest.approx([0.3 * math.sqrt(9.81),
                                                    0.33 * math.sqrt(9.81)])
    assert list(slip["count"]) == [2, 1]  # the failed point is not averaged
    for key, _ in ERROR_METRICS:
        # mean(0.1, -0.3) = -0.1 (mean |error| 0.2, spread -0.3 to 0.1); the only
        # converged gait at 0.33: 0.5
        assert slip[key] == pytest.approx([-0.1, 0.5])
        assert slip[key + "_abs"] == pytest.approx([0.2, 0.5])
        assert slip[key + "_min"] == pytest.approx([-0.3, 0.5])
        assert slip[key + "_max"] == pytest.approx([0.1, 0.5])
    mu1 = means["SLIP_COP, mu = 1 [b branch; apex COP speed 0.100]"]
    assert mu1["cop_distance_rel_error"] == pytest.approx([0.03])
    assert {d["model"] for d in means.values()} == {"SLIP", "SLIP_COP, mu = 1"}


def test_fig6_means_never_pool_branches(tmp_path):
    """Two branches of one model at one speed: each keeps its own mean."""
    rows = [_row("slip_cop", 0, 0.3, 0.98, err=0.1, branch="low"),
            _row("slip_cop", 0, 0.3, 0.99, err=0.2, branch="low"),
            _row("slip_cop", 0, 0.3, 0.98, err=4.0, branch="high", cop_speed_apex=0.2)]
    means = mean_errors_by_speed(read_sweep(_write(tmp_path / "s", rows)))
    assert sorted(means) == ["SLIP_COP, mu = 0 [high branch; apex COP speed 0.200]",
                             "SLIP_COP, mu = 0 [low branch; apex COP speed 0.100]"]
    low = means["SLIP_COP, mu = 0 [low branch; apex COP speed 0.100]"]
    high = means["SLIP_COP, mu = 0 [high branch; apex COP speed 0.200]"]
    assert low["com_amplitude_rel_error"] == pytest.approx([0.15])
    assert high["com_amplitude_rel_error"] == pytest.approx([4.0])
    fig = fig6_errors(means)
    labels = {lab for ax in fig.axes for lab in ax.get_legend_handles_labels()[1]}
    assert labels == set(means)  # one curve per branch, no pooled "SLIP_COP, mu = 0"


def test_half_unit_is_the_printed_rounding():
    assert half_unit("28.67") == pytest.approx(0.005)
    assert half_unit("0.4") == pytest.approx(0.05)
    assert half_unit("25.72") == pytest.approx(0.005)
    assert half_unit("4") == pytest.approx(0.5)
    assert half_unit("20") == pytest.approx(5.0)  # "approximately 20 %": one significant digit


def test_height_lines_take_converged_rows_at_the_fig5_speed_sorted(synthetic):
    lines = height_lines(read_sweep(synthetic))
    assert list(lines) == ["SLIP"]
    assert lines["SLIP"]["apex_height"] == pytest.approx([0.975, 0.985])
    assert lines["SLIP"]["stiffness"] == pytest.approx([23.0, 25.0])


def test_claims_compare_with_the_papers_numbers(synthetic):
    claims = {c.statement: c for c in paper_claims(read_sweep(synthetic))}
    rules = {t.name for t in TOLERANCES}
    for c in claims.values():  # every verdict names a declared rule
        assert set(c.rule.split("+")) <= rules, c
    low = next(c for c in claims.values() if c.id == "fig5a_k_low")
    # rule reach: the height grid's k runs 23-25, so 22.75 is never reached
    assert low.paper == "22.75" and low.ours.startswith("not reached")
    assert low.tolerance == pytest.approx(0.005) and low.agrees is False
    assert "y0 = 0.9750-0.9850" in low.why and "height grid" in low.why
    ratio = next(c for s, c in claims.items() if s.startswith("SLIP swing/stance ratio"))
    # 'around 0.4' allows 0.05: 0.3 is 0.1 away
    assert ratio.ours == "0.300" and ratio.agrees is False
    d_cop = next(c for s, c in claims.items() if s.startswith("D_COP error at 0.75 m/s"))
    assert d_cop.agrees is None and "nearest 0.940 m/s" in d_cop.why
    assert d_cop.verdict == "not testable"
    rng = claims["SLIP: speeds with gaits (all branches)"]
    assert "very slow to very slow" in rng.ours and not rng.agrees


def test_a_value_within_the_printed_rounding_is_reached(tmp_path):
    # k 22.7549-29.530 on the grid: 22.75 is inside its printed rounding at the lowest
    # height; 29.54 is 0.01 beyond the highest k, outside the rounding (0.005)
    rows = [_row("slip", None, 0.335, h, direction="height", stiffness=k)
            for h, k in ((0.975, 22.7549), (0.985, 29.530))]
    claims = {c.id: c for c in paper_claims(read_sweep(_write(tmp_path / "s", rows)))}
    assert claims["fig5a_k_low"].agrees is True and claims["fig5a_k_low"].why == ""
    assert claims["fig5a_k_low"].extra["heights_reached"] == pytest.approx([0.975])
    assert claims["fig5a_k_high"].agrees is False and claims["fig5a_k_high"].why


@pytest.mark.slow  # a sweep and its report (8 s); the partial-sweep report runs by default
def test_report_without_height_rows_omits_fig5_and_says_why(tmp_path):
    folder = _write(tmp_path / "s", [_row("slip", None, 0.3, 0.98)])
    text = write_report(folder, tmp_path / "r", table1={}).read_text()
    assert "Not drawn: the sweep has no converged rows with direction == 'height'" in text
    assert not (tmp_path / "r" / "fig5_apex_height.png").exists()
    for stem in ("fig6_errors",):
        assert (tmp_path / "r" / f"{stem}.png").stat().st_size > 0
        assert (tmp_path / "r" / f"{stem}.pdf").stat().st_size > 0


def test_report_on_an_empty_sweep_is_bad_input(tmp_path):
    # an empty table is refused (slipcop-ocp report exits 2, tests/test_hardening.py)
    folder = _write(tmp_path / "s", [])
    with pytest.raises(ConfigError, match="no rows"):
        write_report(folder, tmp_path / "r", table1={})
    assert not (tmp_path / "r").exists()


def test_report_without_converged_rows_draws_no_empty_figure_and_says_why(tmp_path):
    folder = _write(tmp_path / "s", [_row("slip", None, 0.3, 0.98, status="failed"),
                                     _row("slip", None, 0.3, 0.99, status="no_gait")])
    text = write_report(folder, tmp_path / "r", table1={}).read_text()
    assert "Fig. 5" in text and "Fig. 6" in text
    assert text.count("Not drawn:") >= 3  # Figs. 4, 5 and 6
    assert not list((tmp_path / "r").glob("*.png"))


def test_report_on_a_stride_sweep_omits_the_step_figures_and_says_why(tmp_path):
    rows = [_row("slip", None, 0.3, 0.98, period="stride")]
    fields = [*FIELDS, "period", "si_step_length_m", "si_stance_time_s", "step_length_m_right",
              "step_length_m_left", "stance_time_s_right", "stance_time_s_left"]
    folder = tmp_path / "s"
    folder.mkdir()
    with open(folder / "sweep.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields, restval="0.1")
        w.writeheader()
        w.writerows(rows)
    text = write_report(folder, tmp_path / "r", table1={}).read_text()
    assert "(a stride sweep: its rows are strides)" in text
    assert "(a stride sweep: Fig. 6's metrics are those of step gaits)" in text
    assert sorted(p.name for p in (tmp_path / "r").glob("*.png")) == ["stride_legs.png"]


def _labelled(fig):
    assert isinstance(fig, matplotlib.figure.Figure)
    for ax in fig.axes:
        assert ax.get_xlabel() and ax.get_ylabel(), ax.get_title()
    assert fig.legends or any(ax.get_legend() for ax in fig.axes)


def test_figures_have_labelled_axes_and_legends(table1_gaits, synthetic):
    rows = read_sweep(synthetic)
    labels = {"slip": "SLIP", "slipcop_mu0": "SLIP_COP, mu = 0",
              "slipcop_mu1": "SLIP_COP, mu = 1"}
    _labelled(fig4_gaits({labels[k]: g for k, g in table1_gaits.items()}))
    _labelled(fig5_apex_height(height_lines(rows), 0.335))
    fig5 = fig5_apex_height(height_lines(rows), 0.335)
    assert fig5.axes[0].get_ylabel() == "relative stiffness k L0/(m g) [-]"
    assert "apex speed 0.335 sqrt(g L0) = 1.05 m/s" in fig5._suptitle.get_text()
    fig6 = fig6_errors(mean_errors_by_speed(rows))
    _labelled(fig6)
    assert {ax.get_xlabel() for ax in fig6.axes if ax.get_title()} == {"apex speed [m/s]"}




def test_fig4_title_names_the_conditions_of_the_gaits_passed_in(table1_gaits):
    from dataclasses import replace

    g = table1_gaits["slip"]
    same = fig4_gaits({"SLIP": g})
    assert "apex speed 0.335, apex height 0.986, theta0 = 76.33 deg" in same._suptitle.get_text()
    other = replace(g, apex_speed=0.35, apex_height=0.99)
    title = fig4_gaits({"SLIP": other})._suptitle.get_text()
    assert "apex speed 0.35, apex height 0.99" in title and "0.335" not in title


def test_fig6_labels_slip_cop_errors_as_by_construction(tmp_path):
    rows = [_row("slip", None, v, 0.98, err=0.3, cop_distance_rel_error=-1.0,
                 cop_mean_speed_rel_error=-1.0) for v in (0.3, 0.33)]
    fig = fig6_errors(mean_errors_by_speed(read_sweep(_write(tmp_path / "s", rows))))
    titles = {ax.get_title().split(") ")[-1]: ax for ax in fig.axes}
    for name in ("COP distance", "COP speed"):
        texts = [t.get_text() for t in titles[name].texts]
        assert "SLIP: -100 % by construction (fixed COP)" in texts  # signed
        assert not titles[name].get_legend_handles_labels()[1]  # not drawn as a data curve
    # a SLIP error that varies is a curve, not a label
    assert titles["COM amplitude"].get_legend_handles_labels()[1] == ["SLIP [b branch]"]


def test_compare_figure_marks_exact_zeros_instead_of_plotting_them(table1_gaits, tmp_path):
    g = table1_gaits["slip"]
    g.save(tmp_path / "a" / "slip")
    g.save(tmp_path / "b" / "slip")
    fig = plot_comparison(compare(tmp_path / "a", tmp_path / "b"))
    assert "exactly 0 (x on the axis floor)" in [t.get_text() for t in fig.legends[0].texts]
    for ax in fig.axes:
        for line in ax.get_lines():  # no made-up value stands in for the zeros
            assert not np.any(np.isclose(line.get_ydata(), 1e-16, rtol=0, atol=1e-17))


def test_report_of_a_missing_folder_is_bad_input(tmp_path):
    out = tmp_path / "rep"
    run = run_main("report", str(tmp_path / "nope"), "--out", str(out), cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert "SWEEP_DIR" in run.stderr
    assert not out.exists()


SMALL_SWEEP = ["--set", "sweep.walking_speed_points=2", "--set", "sweep.heights=[0.5]",
               "--set", "sweep.height_line_heights=[0.45,0.55]"]


def check_report(sweep_dir, rep):
    """The report of a small real sweep (:data:`SMALL_SWEEP` on configs/quick_sweep.yaml):
    figures, the paper's statements, the Fig. 6 table against the sweep table read
    independently, the Table 1 row. Also run by tests/test_examples.py, whose example
    runs that sweep and this report in the default test run."""
    text = (rep / "report.md").read_text()
    for stem in ("fig4_table1_gaits", "fig5_apex_height", "fig6_errors"):
        assert f"]({stem}.png)" in text
        assert (rep / f"{stem}.png").stat().st_size > 10_000
        assert (rep / f"{stem}.pdf").stat().st_size > 0
    for statement in ("SLIP stiffness 22.75 at the lowest apex height",
                      "Table 1: stiffness of SLIP", "## The paper's own inconsistencies",
                      "mean VPP factor gamma", "D_COP error at 0.75 m/s",
                      "SLIP: speeds with gaits", "## Verdict policy"):
        assert statement in text
    for t in TOLERANCES:  # the declared policy is shown in full
        assert f"| {t.name} | {t.applies_to} | {t.tolerance} | {t.why} |" in text
    # the Fig. 6 table of the report against the sweep table read independently
    # (the gait family of the start side: mean signed error and its spread)
    with open(sweep_dir / "sweep.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["status"] == "converged"
                and r["direction"] == "speed" and r["model"] == "slip_cop" and r["mu"] == "0"
                and r["branch_side"] == "a"]
    assert rows
    v = float(rows[0]["apex_speed_mps"])
    at = [float(r["cop_distance_rel_error"]) for r in rows
          if abs(float(r["apex_speed_mps"]) - v) < 1e-9]
    line = next(s for s in text.splitlines() if s.startswith("| SLIP_COP, mu = 0 [")
                and "start side]" in s and f"| {v:.3f} |" in s)
    assert line.split("|")[-2].strip() == (f"{100 * np.mean(at):+.1f} % ({100 * min(at):+.1f} "
                                           f"to {100 * max(at):+.1f})")
    # the Table 1 stiffness row: the solved gait, next to the paper's 28.67
    row = next(s for s in text.splitlines() if s.startswith("| Table 1: stiffness of SLIP |"))
    assert "| 28.67 | 28.56" in row
    assert "| table1: " in row  # judged by the declared Table 1 rule
    # rule table1: the printed rounding of k plus the propagated rounding of every input
    summary = json.loads((rep / "summary.json").read_text())
    claims = {c["id"]: c for c in summary["claims"]}
    for g in summary["table1"]:
        parts = g["tolerance_inputs"]
        assert set(parts) >= {"apex.speed", "apex.height", "touchdown_angle_deg"}
        assert g["tolerance"] == pytest.approx(0.005 + sum(parts.values()))
        c = next(c for c in claims.values() if c["statement"] == f"Table 1: stiffness of "
                 f"{g['label']}")
        assert c["agrees"] == (abs(g["stiffness"] - g["paper_stiffness"]) <= g["tolerance"])
    assert summary["points"] == len(list(csv.DictReader(open(sweep_dir / "sweep.csv"))))


@pytest.mark.slow  # the same sweep and report run by the example's test in the default run
def test_sweep_then_report_end_to_end(tmp_path):
    """A small real sweep (2 speeds x 1 height + a 2-point height line, 3 models)."""
    sweep_dir, rep = tmp_path / "sweep", tmp_path / "rep"
    run = run_cli("sweep", str(CONFIGS / "quick_sweep.yaml"), "--out", str(sweep_dir),
                  "--jobs", "2", "--no-progress", *SMALL_SWEEP, cwd=ROOT)
    assert run.returncode in (0, 1), run.stderr  # 1: some points of the grid have no gait
    run = run_cli("report", str(sweep_dir), "--out", str(rep), cwd=ROOT)
    assert run.returncode == 0, run.stderr
    assert "partial sweep" not in run.stderr  # every planned point has its row
    check_report(sweep_dir, rep)


@pytest.mark.slow  # a sweep and its report (13 s); the stride sweep's report runs by default
def test_report_on_a_partial_sweep_warns_how_many_points_are_missing(synthetic, capsys,
                                                                     monkeypatch):
    import json

    import slipcop_ocp.report
    from slipcop_ocp.cli import EXIT_OK, main

    monkeypatch.setattr(slipcop_ocp.report, "solve_table1", lambda: {})  # no Fig. 4 here
    rows = read_sweep(synthetic)
    meta = synthetic / "sweep_meta.json"
    meta.write_text(json.dumps({"points": len(rows)}))  # complete: nothing missing
    assert slipcop_ocp.report.missing_points(synthetic, rows) == (0, len(rows))
    meta.write_text(json.dumps({"points": len(rows) + 5}))
    assert main(["report", str(synthetic), "--out", str(synthetic / "rep")]) == EXIT_OK
    err = capsys.readouterr().err
    assert f"slipcop-ocp: warning: partial sweep: 5 of the {len(rows) + 5} planned" in err
    assert "--resume" in err
    assert "**Warning: partial sweep: 5 of the" in (synthetic / "rep" / "report.md").read_text()
