"""The sweep: lines as branches (grid landings, folds, no-gait
evidence), SLIP_COP families, the CLI end to end, resume after a kill, Dask.

Number checks use the independent shooting values of the Table 1 gaits (brief of the
core issue): SLIP k = 28.5619; SLIP_COP mu = 0 with apex COP speed 0.105, k = 13.4358;
mu = 1 with 0.087, k = 11.6116. The sweep reaches them by warm continuation along the
apex height (the Table 1 point is not the seed of its line).
"""

from __future__ import annotations

import csv
import io
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from slipcop_ocp.config import ConfigError, from_dict, load_config, to_dict
from slipcop_ocp.result import load_result
from slipcop_ocp.schema import solution_schema, sweep_row_schema, typed_row, validate
from slipcop_ocp.sweep import plan_lines, row_id

# the apex height 0.986 of Table 1 as a fraction of (sin(76.33 deg), 1)
_LOW = math.sin(math.radians(76.33))
TABLE1_FRACTION = (0.986 - _LOW) / (1 - _LOW)
# independent shooting values (see the module docstring); 1e-3 as in the core's
# acceptance (the collocation agrees to ~1e-8, the tolerance leaves room for CasADi)
TABLE1_STIFFNESS = {"slip": 28.5619, "slip_cop_mu0": 13.4358, "slip_cop_mu1": 11.6116}


def small_sweep(walking_speeds=(1.0, 1.1), heights=(0.5,)) -> dict:
    """All three models with Table 1's COP rule, two speeds, and a height line through
    the Table 1 point (its second point: reached warm from the seed below it)."""
    return {
        "model": "slip",
        "solver": {"max_iter": 50},
        "sweep": {
            "models": [
                {"model": "slip", "branch": "low_stiffness"},
                {"model": "slip_cop", "mu": 0, "branch": "low_stiffness",
                 "set": {"cop.selection": "fixed_apex_speed", "cop.apex_speed": 0.105}},
                {"model": "slip_cop", "mu": 1, "branch": "paper", "stiffness_guess": 11.48,
                 "set": {"cop.selection": "fixed_apex_speed", "cop.apex_speed": 0.087}},
            ],
            "walking_speed_min_mps": walking_speeds[0],
            "walking_speed_max_mps": walking_speeds[-1],
            "walking_speed_points": len(walking_speeds),
            "seed_walking_speed_mps": walking_speeds[0],
            "heights": list(heights),
            "height_lines": [{"apex_speed": 0.335, "touchdown_angle_deg": 76.33}],
            "height_line_heights": [TABLE1_FRACTION - 0.1, TABLE1_FRACTION],
            "seed_height_fraction": TABLE1_FRACTION - 0.1,
        },
    }


def write_config(path: Path, raw: dict) -> Path:
    path.write_text(yaml.safe_dump(raw))
    return path


def run_cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "slipcop_ocp", "sweep", *map(str, args),
                           "--no-progress"], capture_output=True, text=True, **kw)


def read_table(out: Path) -> list:
    with open(out / "sweep.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def planned_ids(config) -> set:
    return {row_id(line, i) for line in plan_lines(config) for i in range(len(line.values))}


def grid_value(config, r) -> float:
    """The grid value of a row's point, from the config's plan (not from the row)."""
    line = next(x for x in plan_lines(config) if x.line_id == r["line"])
    return line.values[int(r["point"])]


def check_table(out: Path, config) -> list:
    """Every planned point has exactly one first row, further rows only for other branch
    sides; every row lies exactly on its grid value; converged rows have their verified
    gait files."""
    rows = read_table(out)
    ids = [r["row_id"] for r in rows]
    assert len(ids) == len(set(ids)), "duplicate rows"
    planned = planned_ids(config)
    assert planned <= set(ids)
    lines = {x.line_id: x for x in plan_lines(config)}
    for r in rows:
        assert r["status"] in ("converged", "no_gait", "failed")
        assert r["direction"] in ("speed", "height") and r["line"] in r["row_id"]
        first = row_id(lines[r["line"]], int(r["point"]))
        if r["row_id"] != first:  # another side of a fold, or another branch
            # (a landed gait: verified, or failed with the judge's reason)
            assert r["row_id"] == f"{first}-{r['branch_side']}"
            assert r["status"] in ("converged", "failed") and r["continuation"] == "branch"
        # landed exactly on the grid value (speed lines: apex speed; height lines: the
        # height fraction), to the last digit the table keeps
        column = "apex_speed" if r["direction"] == "speed" else "height_fraction"
        assert float(r[column]) == pytest.approx(grid_value(config, r), rel=1e-11, abs=0)
        if r["status"] == "converged":
            gait = load_result(out / r["gait_dir"])
            assert gait.converged and gait.branch == r["branch"]
            assert float(r["stiffness"]) == pytest.approx(gait.stiffness, rel=1e-9)
            # re-simulated periodicity (independent integration, verify.py) within the
            # verification tolerance
            assert float(r["periodicity_residual"]) <= 1e-6
            assert int(r["n_segments"]) == 3 and r["t_4"] == r["t_5"] == ""  # a step
            durations = [float(r[c]) for c in ("t_1", "t_2", "t_3")]
            assert durations == pytest.approx(gait.phase_durations, rel=1e-9)
            if r["walking_speed_mps"]:  # metrics present (issue 3)
                assert float(r["walking_speed_mps"]) > 0
        else:
            assert r["failure"] and not r["stiffness"] and not r["gait_dir"]
        # apex speed in m/s = apex speed * sqrt(g L0), g = 9.81, L0 = 1
        assert float(r["apex_speed_mps"]) == pytest.approx(float(r["apex_speed"])
                                                           * math.sqrt(9.81), rel=1e-9)
    return rows


def table1_rows(rows) -> dict:
    out = {}
    for r in rows:
        if r["direction"] == "height" and float(r["height_fraction"]) == pytest.approx(
                TABLE1_FRACTION, abs=1e-12):
            label = "slip" if r["model"] == "slip" else f"slip_cop_mu{r['mu']}"
            out[label] = r
    return out


# -- the command line, end to end -------------------------------------------------------------

@pytest.fixture(scope="module")
def small_sweep_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep")
    path = write_config(tmp / "small_sweep.yaml", small_sweep())
    out = tmp / "out"
    proc = run_cli(path, "--out", out, "--jobs", "2")
    return path, out, proc


def test_cli_sweep_writes_a_complete_table(small_sweep_run):
    path, out, proc = small_sweep_run
    assert proc.returncode == 0, proc.stderr
    config = load_config(path)
    rows = check_table(out, config)
    # models x (speeds + heights of the height line) grid points
    assert len({(r["line"], r["point"]) for r in rows}) == 3 * (2 + 2)
    for name in ("sweep_config.yaml", "sweep_meta.json", "summary.txt"):
        assert (out / name).exists()
    gaits = sorted((out / "gaits").rglob("solution.json"))
    assert len(gaits) == sum(r["status"] == "converged" for r in rows) > 0
    for g in gaits:  # the shipped schema (docs/outputs.md)
        assert validate(json.loads(g.read_text()), solution_schema()) == [], g
    row_schema = sweep_row_schema()
    with open(out / "sweep.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            assert validate(typed_row(r, row_schema), row_schema) == [], r["row_id"]
            assert r["period"] == "step" and r["stiffness_left"] == "" == r["si_step_length_m"]
    assert to_dict(from_dict(yaml.safe_load((out / "sweep_config.yaml").read_text()))) \
        == to_dict(config)
    assert "very slow" in proc.stdout and "gaits converged" in proc.stdout
    t1 = table1_rows(rows)
    assert set(t1) == set(TABLE1_STIFFNESS)
    for label, k in TABLE1_STIFFNESS.items():
        assert t1[label]["status"] == "converged"
        assert t1[label]["continuation"] == "branch"  # reached along the height branch
        assert float(t1[label]["stiffness"]) == pytest.approx(k, abs=1e-3), label


def test_cli_sweep_refuses_to_overwrite_and_bad_keys(small_sweep_run, tmp_path):
    path, out, _ = small_sweep_run
    before = (out / "sweep.csv").read_text()
    proc = run_cli(path, "--out", out)
    assert proc.returncode == 2 and "--resume" in proc.stderr
    assert (out / "sweep.csv").read_text() == before
    bad = small_sweep()
    bad["sweep"]["models"][0]["stifness_guess"] = 20
    proc = run_cli(write_config(tmp_path / "bad.yaml", bad), "--out", tmp_path / "o")
    assert proc.returncode == 2
    assert "sweep.models[0].stifness_guess" in proc.stderr and "unknown key" in proc.stderr
    assert not (tmp_path / "o").exists()


def test_resume_of_a_damaged_table_keeps_good_rows_and_resolves_the_rest(small_sweep_run,
                                                                        tmp_path):
    # what a kill leaves, written deterministically: the first rows of a finished sweep,
    # then a row with too few cells and a last line cut in the middle
    import shutil

    path, done_out, _ = small_sweep_run
    out = tmp_path / "out"
    shutil.copytree(done_out, out)
    lines = (done_out / "sweep.csv").read_text().splitlines(keepends=True)
    header, rows = lines[0], lines[1:]
    # damage two points that are not the first of their line
    warm = [i for i, r in enumerate(csv.DictReader(io.StringIO("".join(lines))))
            if r["point"] not in ("0", "")][:2]
    assert len(warm) == 2
    kept = [r for i, r in enumerate(rows) if i not in warm]
    short = ",".join(rows[warm[0]].split(",")[:5]) + "\n"
    cut = rows[warm[1]][: len(rows[warm[1]]) // 2]
    (out / "sweep.csv").write_text(header + "".join(kept) + short + cut)
    meta = (out / "sweep_meta.json").read_text()
    (out / "sweep_meta.json").write_text(meta[: len(meta) // 2])  # cut by the kill too
    before = {r["row_id"]: r for r in csv.DictReader(io.StringIO(header + "".join(kept)))}
    config = load_config(path)
    resumed = run_cli(path, "--out", out, "--resume", "--jobs", "1")
    assert resumed.returncode == 0, resumed.stderr
    assert "dropped 2 damaged row(s)" in resumed.stderr
    rows_after = check_table(out, config)  # complete, no duplicates, files verified
    after = {r["row_id"]: r for r in rows_after}
    for rid, r in before.items():
        assert after[rid] == r  # kept as they were: not solved again
    assert len(after) == len(rows)
    # the damaged meta file was rewritten: its earlier runs are lost, this one is recorded
    assert json.loads((out / "sweep_meta.json").read_text())["runs"][-1]["resume"] is True


def test_resume_with_a_damaged_config_snapshot_is_bad_input(small_sweep_run, tmp_path):
    import shutil

    path, done_out, _ = small_sweep_run
    out = tmp_path / "out"
    shutil.copytree(done_out, out)
    (out / "sweep_config.yaml").write_text("model: [slip\n")
    before = (out / "sweep.csv").read_text()
    proc = run_cli(path, "--out", out, "--resume")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert "sweep_config.yaml" in proc.stderr and "damaged" in proc.stderr
    assert (out / "sweep.csv").read_text() == before


@pytest.mark.slow  # an optional dependency's local cluster (7 s); --scheduler's bad input runs
def test_dask_local_cluster(tmp_path):
    import distributed  # in the test extra: the Dask path is always tested
    raw = small_sweep(walking_speeds=(1.0, 1.1), heights=(0.4, 0.6))
    raw["sweep"]["height_lines"] = []
    raw["sweep"]["models"] = raw["sweep"]["models"][1:2]  # SLIP_COP mu = 0: 2 lines
    path = write_config(tmp_path / "sweep.yaml", raw)
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        proc = run_cli(path, "--out", out, "--scheduler", cluster.scheduler_address)
    assert proc.returncode == 0, proc.stderr
    rows = check_table(out, load_config(path))
    # both lines lie in mu = 0's existence range at this COP speed (0.7-1.6 m/s)
    assert len(rows) == 2 * 2 and all(r["status"] == "converged" for r in rows)
    assert {r["branch_side"] for r in rows} == {"a"}
    meta = yaml.safe_load((out / "sweep_meta.json").read_text())
    assert meta["runs"][-1]["scheduler"] == cluster.scheduler_address


def test_missing_dask_is_a_clear_error(tmp_path, monkeypatch):
    from slipcop_ocp.sweep import sweep

    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails
    config = from_dict(small_sweep(), source="small")
    with pytest.raises(ConfigError, match=r"pip install 'slipcop_ocp\[dask\]'"):
        sweep(config, tmp_path / "out", scheduler="tcp://127.0.0.1:1")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow  # 7 s; the shooting and the collocation agree in tests/test_shooting.py
def test_shooting_continuation_agrees_with_collocation(small_sweep_run, tmp_path):
    path, out, _ = small_sweep_run
    raw = small_sweep()
    raw["sweep"]["method"] = "shooting"
    raw["sweep"]["models"] = raw["sweep"]["models"][1:2]  # SLIP_COP mu = 0
    shoot_path = write_config(tmp_path / "shoot.yaml", raw)
    proc = run_cli(shoot_path, "--out", tmp_path / "s", "--jobs", "1")
    assert proc.returncode == 0, proc.stderr
    shot = {r["row_id"]: r for r in read_table(tmp_path / "s")}
    colloc = {r["row_id"]: r for r in read_table(out)}
    assert shot and all(r["method"] == "shooting" for r in shot.values())
    assert set(shot) == {rid for rid in colloc if "slip_cop_mu0" in rid}
    for rid, r in shot.items():
        assert r["status"] == colloc[rid]["status"] == "converged"
        # two independent methods on the same gait: collocation error ~1e-8 in k
        assert float(r["stiffness"]) == pytest.approx(float(colloc[rid]["stiffness"]),
                                                      abs=1e-5)


@pytest.mark.slow  # 8 s; compare's end-to-end tests are in tests/test_compare.py
def test_compare_reads_a_sweep_table_against_its_gait_files(small_sweep_run, tmp_path):
    # the table and the saved solution.json files are two records of the same gaits: every
    # converged row is matched, and they differ only by the table's number formatting
    _, out, _ = small_sweep_run
    proc = subprocess.run([sys.executable, "-m", "slipcop_ocp", "compare", out / "sweep.csv",
                           out / "gaits", "--out", tmp_path / "cmp"], capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr
    with open(out / "sweep.csv") as fh:
        converged = [r for r in csv.DictReader(fh) if r["status"] == "converged"]
    with open(tmp_path / "cmp" / "compare.csv") as fh:
        pairs = list(csv.DictReader(fh))
    assert len(pairs) == len(converged) > 0
    for p in pairs:
        assert abs(float(p["d_stiffness"])) < 1e-8
        assert abs(float(p["d_t_2"])) < 1e-8


# -- lines as branches: folds, evidence, families ---------------------------------------------

def read_csv(path: Path) -> list:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def slip_fold_run(tmp_path_factory):
    """SLIP speed line at 0.3 of the height interval over 0.95-1.15 m/s: its
    low-stiffness branch folds between the second and third speed and comes back on the
    high-stiffness branch."""
    tmp = tmp_path_factory.mktemp("fold")
    raw = {"model": "slip", "solver": {"max_iter": 30},
           "sweep": {"models": [{"model": "slip", "branch": "low_stiffness"}],
                     "walking_speed_min_mps": 0.95, "walking_speed_max_mps": 1.15,
                     "walking_speed_points": 3, "seed_walking_speed_mps": 1.05,
                     "heights": [0.3], "height_lines": []}}
    path = write_config(tmp / "fold.yaml", raw)
    out = tmp / "out"
    proc = run_cli(path, "--out", out, "--jobs", "1")
    assert proc.returncode == 0, proc.stderr
    return load_config(path), out


def test_a_fold_inside_a_line_gives_rows_on_both_sides(slip_fold_run):
    config, out = slip_fold_run
    rows = check_table(out, config)
    (fold,) = [s for s in read_csv(out / "specials.csv") if s["special"] == "fold"]
    v_fold = float(fold["parameter_value"])
    speeds = plan_lines(config)[0].values
    assert speeds[1] < v_fold < speeds[2]
    for i in (0, 1):  # below the fold: a low- and a high-stiffness gait, both verified
        sides = {r["branch_side"]: r for r in rows if int(r["point"]) == i}
        assert set(sides) == {"a", "a-up1"}
        assert all(r["status"] == "converged" for r in sides.values())
        assert float(sides["a-up1"]["stiffness"]) > float(sides["a"]["stiffness"]) + 5
        for r in sides.values():
            gait = load_result(out / r["gait_dir"])
            assert gait.apex_speed == pytest.approx(speeds[i], rel=1e-12)
            assert float(r["periodicity_residual"]) <= 1e-6
    # the fold lies between the two sides' stiffnesses at the last speed below it
    k_fold = float(fold["stiffness"])
    k1 = sorted(float(r["stiffness"]) for r in rows if int(r["point"]) == 1)
    assert k1[0] < k_fold < k1[1]


def test_no_gait_rows_carry_the_branch_evidence(slip_fold_run):
    config, out = slip_fold_run
    rows = read_table(out)
    (beyond,) = [r for r in rows if int(r["point"]) == 2]
    assert beyond["status"] == "no_gait" and not beyond["stiffness"]
    (fold,) = [s for s in read_csv(out / "specials.csv") if s["special"] == "fold"]
    assert f"fold at apex speed {float(fold['parameter_value']):.6g}" in beyond["note"]
    assert "did not converge" not in beyond["note"].split(";")[0]
    assert beyond["continuation"] == "none"


def test_no_cold_start_where_the_branch_ends_at_a_fold_before_the_point(slip_fold_run):
    """Issue 21: the point beyond the fold is next to a reached point, but the branch
    already turned at the fold before it: no cold start there, and the note says why."""
    _, out = slip_fold_run
    (beyond,) = [r for r in read_table(out) if int(r["point"]) == 2]
    assert beyond["status"] == "no_gait" and beyond["attempts"] == "0"
    assert "no cold start here (next to a reached point, but the branch ends before it at " \
           "a fold or bound)" in beyond["note"]
    assert "a cold start here did not converge" not in beyond["note"]


def test_rows_and_gait_files_record_one_solve_and_the_row_total(slip_fold_run):
    """Issue 21/22: a gait file records the correction its row records (iterations, solve
    time), and ``total_time_s`` holds at least the row's solve and its judging."""
    _, out = slip_fold_run
    rows = [r for r in read_table(out) if r["status"] == "converged"]
    assert rows
    for r in rows:
        gait = json.loads((out / r["gait_dir"] / "solution.json").read_text())
        assert gait["iterations"] == int(r["iterations"]) >= 1, r["row_id"]
        assert gait["solve_time_s"] == pytest.approx(float(r["solve_time_s"]), rel=1e-9)
        assert gait["judge_time_s"] == pytest.approx(float(r["judge_time_s"]), rel=1e-9)
        assert float(r["total_time_s"]) >= float(r["solve_time_s"]) + float(
            r["judge_time_s"]) - 1e-9, r["row_id"]


def test_families_contain_the_rule_member_and_the_lines_gait(tmp_path):
    raw = {"model": "slip_cop", "mu": 0, "touchdown_angle_deg": "table2",
           "cop": {"selection": "apex_speed_fraction", "apex_speed_fraction": 0.1,
                   "lower_bound": "table2", "upper_bound": "table2"},
           "solver": {"max_iter": 30},
           "sweep": {"models": [{"model": "slip_cop", "mu": 0, "branch": "low_stiffness"}],
                     "walking_speed_min_mps": 1.0, "walking_speed_max_mps": 1.1,
                     "walking_speed_points": 2, "seed_walking_speed_mps": 1.0,
                     "heights": [0.5], "height_lines": [], "families": True}}
    path = write_config(tmp_path / "fam.yaml", raw)
    out = tmp_path / "out"
    proc = run_cli(path, "--out", out, "--jobs", "1")
    assert proc.returncode == 0, proc.stderr
    rows = {int(r["point"]): r for r in read_table(out) if r["branch_side"] == "a"}
    families = read_csv(out / "families.csv")
    assert len(families) == 2 and all(f["status"] == "family" for f in families)
    for f in families:
        lo, hi = float(f["cop_speed_lower_bound"]), float(f["cop_speed_upper_bound"])
        fd_rule = lo + 0.1 * (hi - lo)  # the configured rule, from the bounds of the row
        assert float(f["rule_fd_r"]) == pytest.approx(fd_rule, abs=1e-12)
        assert lo - 1e-9 <= float(f["fd_r_min"]) < float(f["fd_r_max"]) <= hi + 1e-9
        for stem in ("k", "fd_r", "fd_l", "d_cop_m", "gamma", "swing_stance"):
            assert float(f[f"{stem}_min"]) <= float(f[f"rule_{stem}"]) \
                <= float(f[f"{stem}_max"]), stem
        assert int(f["members"]) >= 3 and float(f["family_time_s"]) > 0
        # only the written members are judged (tests/test_families.py)
        assert "judged" in f["note"] and float(f["relative_speed_max"]) == pytest.approx(
            float(f["apex_speed"]) - float(f["fd_r_min"]), abs=1e-12)
        # the rule's member is the speed line's gait at the point, reached along another
        # parameter (apex COP speed, not apex speed)
        line_row = rows[int(f["point"])]
        assert float(f["rule_k"]) == pytest.approx(float(line_row["stiffness"]), abs=1e-6)
    assert "SLIP_COP families: 2 of 2" in (out / "summary.txt").read_text()
