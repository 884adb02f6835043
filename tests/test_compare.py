"""`slipcop-ocp compare`: the shipped CSV of this package's shooting baseline against
collocation, sweep tables, coexisting gaits at one condition, bad input."""

import csv
import json
import math

import pytest
from conftest import ROOT, run_cli, run_main

from slipcop_ocp.compare import MINIMAL_COLUMNS, compare, format_table, load_records
from slipcop_ocp.config import ConfigError

# computed by this package's own shooting baseline (its header and method column say so)
EXAMPLE = ROOT / "examples" / "shooting_baseline_results.csv"




@pytest.fixture
def gaits_dir(tmp_path, table1_gaits):
    for name, g in table1_gaits.items():
        g.save(tmp_path / "gaits" / name)
    return tmp_path / "gaits"


def test_example_csv_has_the_documented_columns():
    with open(EXAMPLE) as fh:
        header = next(ln for ln in fh if not ln.startswith("#")).strip().split(",")
    assert tuple(header) == (*MINIMAL_COLUMNS, "method")
    recs = load_records(EXAMPLE)
    assert {(r["model"], r["mu"]) for r in recs} == {("slip", None), ("slip_cop", 0),
                                                     ("slip_cop", 1)}


def test_cli_compare_example_csv_against_collocation(gaits_dir, tmp_path):
    out = tmp_path / "cmp"
    r = run_cli("compare", EXAMPLE, gaits_dir, "--out", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "3 matched gaits" in r.stdout
    assert "6 gait(s) of A without a match" in r.stdout  # the CSV's other apex speeds
    with open(out / "compare.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3
    for row in rows:
        # the CSV came from this package's shooting baseline, the folder from the
        # collocation: the acceptance tolerance of the two methods, on the CSV's 10
        # printed decimals
        for q in ("stiffness", "cop_speed_apex", "cop_speed_touchdown"):
            assert abs(float(row[f"d_{q}"])) < 1e-6, (q, row)
        assert row["method_a"] == "shooting" and row["method_b"] == "collocation"
        assert row["solve_time_s_a"] == "" and float(row["solve_time_s_b"]) > 0
    assert (out / "compare.png").stat().st_size > 1000


def _write_sweep_csv(path, recs, k_shift=0.0, durations=("t_1", "t_2", "t_3")):
    cols = ["model", "mu", "apex_speed", "apex_height", "touchdown_angle_deg", "stiffness",
            "cop_speed_apex", "cop_speed_touchdown", "t_1", "t_2", "t_3",
            "solve_time_s", "iterations", "step_length_m"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([dict(zip(("t_1", "t_2", "t_3"), durations)).get(c, c) for c in cols])
        for r in recs:
            row = dict(r, stiffness=r["stiffness"] + k_shift)
            w.writerow(["" if row.get(c) is None else row[c] for c in cols])


def test_sweep_table_durations_and_metrics_are_compared(gaits_dir, tmp_path):
    recs = load_records(gaits_dir)
    assert all("step_length_m" in r for r in recs)  # converged gaits record metrics
    sweep = tmp_path / "sweep.csv"
    _write_sweep_csv(sweep, recs, k_shift=1e-3)
    comp = compare(gaits_dir, sweep)
    assert len(comp.rows) == 3
    assert {"t_1", "t_2", "t_3", "step_length_m"} <= set(comp.quantities)
    assert comp.max_abs_difference("stiffness") == pytest.approx(1e-3, rel=1e-6)
    assert comp.max_abs_difference("t_2") == 0.0
    assert "largest metric difference: " in format_table(comp)


def test_a_table_of_schema_version_1_has_its_durations_compared(gaits_dir, tmp_path):
    """sweep.csv of schema version 1 named a step's durations t_single_1, t_double,
    t_single_2: they are compared as t_1, t_2, t_3 (the same values, differences 0)."""
    sweep = tmp_path / "sweep.csv"
    _write_sweep_csv(sweep, load_records(gaits_dir),
                     durations=("t_single_1", "t_double", "t_single_2"))
    comp = compare(gaits_dir, sweep)
    assert len(comp.rows) == 3 and {"t_1", "t_2", "t_3"} <= set(comp.quantities)
    assert max(comp.max_abs_difference(q) for q in ("t_1", "t_2", "t_3")) == 0.0


def test_coexisting_gaits_pair_by_nearest_stiffness(tmp_path, table1_gaits):
    from conftest import TABLE1

    from slipcop_ocp import load_config, shoot

    low = table1_gaits["slip"]
    high = shoot(load_config(TABLE1["slip"], ["stiffness.guess=53"]))
    assert high.converged and abs(high.stiffness - 53.1182) < 1e-3
    low.save(tmp_path / "a" / "low")
    high.save(tmp_path / "a" / "high")
    ext = tmp_path / "ext.csv"
    with open(ext, "w") as fh:
        fh.write(",".join(MINIMAL_COLUMNS) + "\n")
        for g in (high, low):
            fh.write(f"slip,,0.3350000001,0.986,{math.degrees(g.touchdown_angle_rad)},"
                     f"{g.stiffness},0,0\n")
    comp = compare(tmp_path / "a", ext)
    assert len(comp.rows) == 2 and not comp.unmatched_a and not comp.unmatched_b
    assert comp.max_abs_difference("stiffness") == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("content,key", [
    ("model,mu,apex_speed\nslip,,0.3\n", "apex_height"),
    ("model,mu,apex_speed,apex_height,stiffness\nslop,,0.3,0.98,20\n", "model (row 1)"),
    ("model,mu,apex_speed,apex_height,stiffness\nslip_cop,2,0.3,0.98,20\n", "mu (row 1)"),
], ids=["missing-column", "bad-model", "bad-mu"])
def test_cli_compare_refuses_bad_tables(tmp_path, content, key):
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    r = run_main("compare", bad, EXAMPLE, "--out", tmp_path / "out", cwd=tmp_path)
    assert r.returncode == 2
    assert key in r.stderr
    assert not (tmp_path / "out").exists()


# -- issue 11: matching on method and COP rule; strict external rows ---------------------------

def test_collocation_and_shooting_at_one_condition_is_reported_as_ambiguous(tmp_path,
                                                                            table1_gaits):
    # the README's sequence: solve and shoot the same config into runs/, compare against
    # the external CSV: one gait of A, two of B at its condition
    from conftest import TABLE1

    from slipcop_ocp import load_config, shoot

    table1_gaits["slipcop_mu1"].save(tmp_path / "runs" / "t1")
    shoot(load_config(TABLE1["slipcop_mu1"])).save(tmp_path / "runs" / "t1_shoot")
    comp = compare(EXAMPLE, tmp_path / "runs")
    assert len(comp.rows) == 1 and len(comp.unmatched_b) == 1
    assert len(comp.warnings) == 1
    text = format_table(comp)
    assert "warning: ambiguous match at slip_cop mu=1 apex_speed=0.335" in text
    assert "collocation, shooting" in text and comp.unmatched_b[0] in text


def test_same_cop_rule_is_preferred_and_different_rules_warn(tmp_path, table1_gaits):
    from conftest import TABLE1

    from slipcop_ocp import load_config, solve

    fixed = table1_gaits["slipcop_mu1"]  # cop.selection fixed_apex_speed (0.087)
    assert fixed.config["cop"]["selection"] == "fixed_apex_speed"
    fraction = solve(load_config(TABLE1["slipcop_mu1"], [
        "cop.selection=apex_speed_fraction", "cop.apex_speed_fraction=0.06"]))
    assert fraction.converged
    fixed.save(tmp_path / "a" / "fixed")
    fraction.save(tmp_path / "b" / "fraction")
    comp = compare(tmp_path / "a", tmp_path / "b")
    assert len(comp.rows) == 1
    assert any("different COP rules matched" in w and "fixed_apex_speed" in w
               and "apex_speed_fraction" in w and "mu = 1" in w for w in comp.warnings)
    # with both rules in B, the gait of the same rule is the one paired, even when the
    # other is nearer in stiffness (B's same-rule gait made 5 further away)
    shifted = fixed.save(tmp_path / "b" / "fixed")
    data = json.loads(shifted.read_text())
    data["stiffness"] += 5.0
    shifted.write_text(json.dumps(data))
    assert abs(fraction.stiffness - fixed.stiffness) < 5.0
    comp = compare(tmp_path / "a", tmp_path / "b")
    assert len(comp.rows) == 1 and comp.unmatched_b == [str(tmp_path / "b" / "fraction" /
                                                             "solution.json")]
    assert not any("different COP rules" in w for w in comp.warnings)


@pytest.mark.parametrize("row,key", [
    ("slip,,0.335,0.986,76.33,28.56", "row 2"),  # short
    ("slip,,0.335,0.986,76.33,28.56,0,0,7", "row 2"),  # long
    ("slip,,0.335,0.986,76.33,nan,0,0", "stiffness (row 2)"),
    ("slip,,0.335,,76.33,28.56,0,0", "apex_height (row 2)"),
    ("slip_cop,1,0.335,0.986,76.33,11.6,NaN,0.18", "cop_speed_apex (row 2)"),
], ids=["short", "long", "nan", "empty", "NaN"])
def test_external_csv_short_rows_and_nan_are_errors_naming_the_row(tmp_path, row, key):
    bad = tmp_path / "ext.csv"
    bad.write_text(",".join(MINIMAL_COLUMNS) + "\n# a comment\nslip,,0.32,0.986,76.33,25.7,0,0\n"
                   + row + "\n")
    with pytest.raises(ConfigError) as err:
        load_records(bad)
    assert err.value.key == key and str(bad) in str(err.value)


def test_damaged_solution_in_a_compare_source_is_bad_input(tmp_path, table1_gaits):
    path = table1_gaits["slip"].save(tmp_path / "g" / "slip")
    path.write_text(path.read_text()[:50])
    r = run_cli("compare", EXAMPLE, tmp_path / "g", "--out", tmp_path / "out", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert str(path) in r.stderr and "not valid JSON" in r.stderr
