"""Issue 22 (hardening, second pass): what a new user still ran into.

Each test names the item of the issue it holds. Bad input is exit 2 with a message that
names the file, the key and what is allowed, and nothing written; worker processes end
with the sweep; no result is silently overwritten.
"""

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import CONFIGS, ROOT, TABLE1, csv_rows

import slipcop_ocp.solver
from slipcop_ocp import load_config, shoot, solve
from slipcop_ocp.asymmetry_study import main as stride_study_main
from slipcop_ocp.cli import main
from slipcop_ocp.config import ConfigError

README = (ROOT / "README.md").read_text()

# -- item 14: the README's fresh-machine section --------------------------------------------


def test_readme_quick_start_says_to_use_a_virtual_environment():
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    before_commands = section.split("```bash", 1)[0]
    assert "virtual environment" in before_commands and "venv" in before_commands


# -- item 5: tracebacks that became clean refusals -----------------------------------------


def test_bogus_ipopt_option_is_refused_before_out_is_created(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["solve", str(TABLE1["slip"]), "--set", "solver.ipopt={bogus_option: 1}",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "key 'solver.ipopt.bogus_option'" in err and "No such IPOPT option" in err
    assert not out.exists()


@pytest.mark.parametrize("value", ["{tol: abc}", "{max_iter: -3}"], ids=["type", "range"])
def test_ipopt_option_of_a_wrong_value_is_refused(value):
    with pytest.raises(ConfigError, match=r"solver\.ipopt\.(tol|max_iter)"):
        load_config(TABLE1["slip"], [f"solver.ipopt={value}"])


def test_a_valid_ipopt_option_passes():
    cfg = load_config(TABLE1["slip"], ["solver.ipopt={mu_strategy: adaptive}"])
    assert cfg.solver.ipopt == {"mu_strategy": "adaptive"}


@pytest.mark.parametrize("command", ["solve", "shoot"])
def test_unequal_legs_with_a_free_apex_cop_speed_is_bad_input(command, tmp_path, capsys):
    out = tmp_path / "out"
    code = main([command, str(TABLE1["slipcop_mu1"]), "--set", "legs.left.stiffness_scale=0.9",
                 "--set", "cop.selection=min_stiffness", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "key 'cop.selection'" in err and "fixed_apex_speed | apex_speed_fraction" in err
    assert not out.exists()


@pytest.mark.parametrize("bad", [None, {"model": "slip"}, 3], ids=["None", "dict", "int"])
@pytest.mark.parametrize("func", [solve, shoot], ids=["solve", "shoot"])
def test_solve_of_a_non_config_is_a_type_error_naming_what_it_takes(func, bad):
    with pytest.raises(TypeError, match=r"takes a Config .* or the path of a YAML config"):
        func(bad)


def test_solve_accepts_the_path_of_a_config(monkeypatch):
    class Recorder:  # the gait solver, recording the config it is given (no NLP built)
        def __init__(self, config):
            self.config = config

        def solve(self, config, warm_start=None):
            return config

    monkeypatch.setattr(slipcop_ocp.solver, "GaitSolver", Recorder)
    got = solve(str(TABLE1["slip"]))
    assert got == load_config(TABLE1["slip"]) and got.source == str(TABLE1["slip"])


def test_load_config_takes_one_override_as_a_string():
    assert load_config(TABLE1["slip"], "apex.height=0.99").apex.height == 0.99
    with pytest.raises(TypeError, match="dotted.key=value"):
        load_config(TABLE1["slip"], [3])
    with pytest.raises(TypeError, match="str or Path"):
        load_config(None)


def test_stride_study_to_an_unwritable_out_is_refused_before_the_work(tmp_path, capsys,
                                                                      monkeypatch):
    import slipcop_ocp.asymmetry_study as study

    def no_trace(*args, **kwargs):
        raise AssertionError("a branch was traced before --out was checked")

    monkeypatch.setattr(study, "trace_stride", no_trace)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert stride_study_main([str(CONFIGS / "asymmetry.yaml"), "--out",
                              str(blocker / "sub")]) == 2
    assert "key '--out'" in capsys.readouterr().err


# -- item 6: silent acceptance -------------------------------------------------------------


def test_duplicate_yaml_key_is_refused_with_file_key_and_lines(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("model: slip\napex:\n  speed: 0.3\n  height: 0.98\n  speed: 0.4\n")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    msg = str(info.value)
    assert str(path) in msg and "key 'speed'" in msg and "lines 3 and 5" in msg


# -- item 7 and 12: no silent overwrite, no header-only trajectory -------------------------


def test_save_refuses_an_existing_run_unless_asked(tmp_path, table1_gaits):
    gait = table1_gaits["slip"]
    gait.save(tmp_path)
    before = (tmp_path / "solution.json").read_text()
    with pytest.raises(FileExistsError, match="overwrite=True"):
        gait.save(tmp_path)
    assert (tmp_path / "solution.json").read_text() == before
    gait.save(tmp_path, overwrite=True)


def test_failed_gait_writes_no_header_only_trajectory_and_an_absurd_speed_has_a_hint(
        tmp_path, capsys):
    out = tmp_path / "fail"
    assert main(["solve", str(TABLE1["slip"]), "--set", "apex.speed=5", "--out",
                 str(out)]) == 1
    assert json.loads((out / "solution.json").read_text())["status"] == "failed"
    # item 12: the failed solve has no trajectory points, so no trajectory.csv
    assert not (out / "trajectory.csv").exists()
    std = capsys.readouterr()
    assert "trajectory.csv" not in std.out
    # item 6: 5 sqrt(g L0) = 15.7 m/s; the paper's walking speeds are 0.7-2.19 m/s
    assert "15.7 m/s" in std.err and "0.7-2.19 m/s" in std.err


def test_asymmetry_study_refuses_an_existing_study(tmp_path):
    from slipcop_ocp.asymmetry_study import asymmetry_study

    (tmp_path / "asymmetry.json").write_text("{}")
    with pytest.raises(ConfigError, match="--overwrite"):
        asymmetry_study(load_config(CONFIGS / "asymmetry.yaml"), tmp_path)
    assert (tmp_path / "asymmetry.json").read_text() == "{}"


# -- item 15: progress bars ----------------------------------------------------------------


def test_continue_bar_counts_the_parameter_range_and_hides_off_a_terminal():
    from slipcop_ocp.cli_branches import RangeBar

    bar = RangeBar(0.30, 0.40, "up", "apex.speed")
    assert bar.bar.disable  # pytest's stderr is no terminal
    bar.update(0.335)  # the start gait
    assert bar.bar.total == pytest.approx(0.40 - 0.335)
    bar.update(0.36)
    bar.update(0.35)  # back through a fold: the covered part does not shrink
    assert bar.bar.n == pytest.approx(0.36 - 0.335)
    bar.close()
    both = RangeBar(0.30, 0.40, "both", "apex.speed")
    for lam in (0.335, 0.39, 0.31):
        both.update(lam)
    assert both.bar.total == pytest.approx(0.1) and both.bar.n == pytest.approx(0.08)
    both.close()


# -- items 2, 3, 15: a sweep from a plain script, its processes, its bar, its resume -------

PLAIN_SCRIPT = """\
import sys
from slipcop_ocp import load_config, sweep
report = sweep(load_config(sys.argv[1]), sys.argv[2], jobs=2)
print(len(report.rows), report.converged)
"""


def tiny_sweep() -> dict:
    """Two entries of one grid point each (SLIP, SLIP_COP mu = 0 with Table 1's COP
    speed): two workers, one entry each."""
    return {"model": "slip", "solver": {"max_iter": 50},
            "sweep": {"models": [
                {"model": "slip", "branch": "low_stiffness"},
                {"model": "slip_cop", "mu": 0, "branch": "low_stiffness",
                 "set": {"cop.selection": "fixed_apex_speed", "cop.apex_speed": 0.105}}],
                "walking_speed_min_mps": 1.05, "walking_speed_max_mps": 1.05,
                "walking_speed_points": 1, "seed_walking_speed_mps": 1.05,
                "heights": [0.5], "height_lines": []}}


def _group_alive(pgid: int) -> list:
    """Pids of processes of group ``pgid`` that still run (zombies have ended)."""
    alive = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(int(entry.name))
    return alive


@pytest.fixture(scope="module")
def plain_script_sweep(tmp_path_factory):
    """The documented ``sweep(load_config(p), out, jobs=2)`` in a script without an
    ``if __name__ == "__main__":`` guard, run in its own process group."""
    tmp = tmp_path_factory.mktemp("plain")
    (tmp / "run.py").write_text(PLAIN_SCRIPT)
    (tmp / "tiny.yaml").write_text(yaml.safe_dump(tiny_sweep()))
    proc = subprocess.Popen([sys.executable, "run.py", "tiny.yaml", "out"], cwd=tmp,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    out, err = proc.communicate(timeout=300)
    return tmp, proc, out, err, _group_alive(proc.pid)


# the sweep from a plain script (11 s) and what is checked on it: slow
@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sweep_from_a_plain_script_works_and_leaves_no_process(plain_script_sweep):
    tmp, proc, out, err, alive = plain_script_sweep
    assert proc.returncode == 0, err
    rows = csv_rows(tmp / "out" / "sweep.csv")
    assert len(rows) == 2 and all(r["status"] == "converged" for r in rows), \
        [r["failure"] for r in rows]
    assert out.split() == ["2", "2"]
    assert alive == [], "processes of the sweep outlived it"  # item 3: none left
    assert "\r" not in err  # item 15: no progress bar off a terminal


@pytest.mark.slow
def test_resume_solves_again_the_rows_of_a_lost_worker(plain_script_sweep, tmp_path):
    from slipcop_ocp.sweep import plan_entries, row_id, speed_scale, sweep
    from slipcop_ocp.sweep.executors import WORKER_LOST
    from slipcop_ocp.sweep.lines import error_events

    src, *_ = plain_script_sweep
    out = tmp_path / "out"
    shutil.copytree(src / "out", out)
    config = load_config(src / "tiny.yaml")
    entry = plan_entries(config)[0]
    rows = csv_rows(out / "sweep.csv")
    ids = {row_id(line, i) for line in entry.lines for i in range(len(line.values))}
    # the entry's rows as run_pool writes them when its worker is killed
    kept = [r for r in rows if r["row_id"] not in ids]
    events = error_events(entry, speed_scale(config), f"{WORKER_LOST}worker died (exit code "
                          "-9)", {r["row_id"] for r in kept})
    with open(out / "sweep.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        for r in kept + [e["row"] for e in events]:
            writer.writerow({k: r.get(k, "") for k in rows[0]})
    report = sweep(config, out, jobs=1, resume=True, progress=False)
    assert report.retried_rows == len(events) >= 1
    after = csv_rows(out / "sweep.csv")
    assert len(after) == 2 and all(r["status"] == "converged" for r in after)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_of_a_sweep_leaves_no_orphan_worker(tmp_path):
    (tmp_path / "run.py").write_text(PLAIN_SCRIPT)
    proc = subprocess.Popen([sys.executable, "run.py", str(CONFIGS / "quick_sweep.yaml"),
                             "out"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while len(_group_alive(proc.pid)) < 3:  # the main process and its two workers
        assert time.monotonic() < deadline and proc.poll() is None, "no workers started"
        time.sleep(0.2)
    time.sleep(1.0)  # the workers are solving
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _group_alive(proc.pid) == [], "workers outlived the killed sweep"


# -- item 5, 6: the sweep, report, compare and continue inputs -----------------------------


def test_scheduler_that_is_not_an_address_is_bad_input(tmp_path, capsys):
    pytest.importorskip("distributed")
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(tiny_sweep()))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--scheduler", "notaurl"]) == 2
    err = capsys.readouterr().err
    assert "cannot connect to 'notaurl'" in err and "tcp://host:8786" in err
    assert not out.exists()


SWEEP_HEADER = "row_id,line,point,model,mu,branch,status,apex_speed,apex_height,stiffness\n"
SWEEP_ROW = "r1,l1,0,slip,,b,converged,0.335,0.986,28.56\n"


@pytest.mark.parametrize("body,where", [
    ("", "<rows>"),
    (SWEEP_ROW + "garbage\n", "line 3"),
    (SWEEP_ROW + "r2,l1,1,slip,,b,converged,abc,0.986,28.56\n", "line 3"),
    (SWEEP_ROW + "r2,l1,1,walker,,b,converged,0.3,0.986,28.56\n", "line 3"),
], ids=["empty", "garbage", "not-a-number", "unknown-model"])
def test_report_on_an_empty_or_damaged_table_is_bad_input(tmp_path, capsys, body, where):
    sweep_dir = tmp_path / "sweep"
    sweep_dir.mkdir()
    (sweep_dir / "sweep.csv").write_text(SWEEP_HEADER + body)
    rep = tmp_path / "rep"
    assert main(["report", str(sweep_dir), "--out", str(rep)]) == 2
    err = capsys.readouterr().err
    assert f"{sweep_dir / 'sweep.csv'}: key '{where}'" in err and "Traceback" not in err
    assert not rep.exists() and not (sweep_dir / "report").exists()


def test_compare_refuses_a_cut_last_row_and_negative_decimals(tmp_path, capsys):
    whole = tmp_path / "whole.csv"
    whole.write_text(SWEEP_HEADER + SWEEP_ROW)
    cut = tmp_path / "cut.csv"
    cut.write_text(SWEEP_HEADER + SWEEP_ROW + SWEEP_ROW.replace("r1", "r2")[:30])
    out = tmp_path / "cmp"
    assert main(["compare", str(whole), str(cut), "--out", str(out)]) == 2
    assert f"{cut}: key 'row 2'" in capsys.readouterr().err
    assert main(["compare", str(whole), str(whole), "--decimals", "-1", "--out",
                 str(out)]) == 2
    assert "key 'decimals'" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("extra,key", [
    (["--range", "0.3", "inf"], "range"),
    (["--range", "0.3", "0.4", "--target", "0.5"], "target"),
], ids=["inf", "target-outside"])
def test_continue_refuses_an_infinite_range_and_a_target_outside_it(tmp_path, capsys, extra,
                                                                    key):
    out = tmp_path / "out"
    assert main(["continue", str(TABLE1["slip"]), "--parameter", "apex.speed", *extra,
                 "--out", str(out)]) == 2
    assert f"key '{key}'" in capsys.readouterr().err
    assert not out.exists()


# -- item 4: shipped configs and docs, found from any folder --------------------------------


def test_a_bare_shipped_name_loads_the_shipped_config_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("table1_slip", "table1_slip.yaml"):
        assert load_config(name) == load_config(CONFIGS / "table1_slip.yaml")


def test_a_missing_config_path_names_the_shipped_one_and_the_configs_command(tmp_path,
                                                                           monkeypatch,
                                                                           capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["solve", "configs/table1_slip.yaml", "--out", "out"]) == 2
    err = capsys.readouterr().err
    assert "not found" in err and "`table1_slip`" in err
    assert "slipcop-ocp configs --copy table1_slip DIR" in err
    assert main(["solve", "no_such_config", "--out", "out"]) == 2
    assert "slipcop-ocp configs" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_configs_lists_and_copies_the_shipped_configs(tmp_path, capsys):
    assert main(["configs"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()
              if line.strip()][:-1]
    assert listed == sorted(p.stem for p in CONFIGS.glob("*.yaml"))
    assert main(["configs", "--copy", "table1_slip", str(tmp_path / "mine")]) == 0
    copy = tmp_path / "mine" / "table1_slip.yaml"
    assert copy.read_text() == (CONFIGS / "table1_slip.yaml").read_text()
    copy.write_text(copy.read_text() + "# edited\n")
    assert main(["configs", "--copy", "table1_slip", str(tmp_path / "mine")]) == 2
    assert copy.read_text().endswith("# edited\n")  # not overwritten
    assert main(["configs", "--copy", "nope", str(tmp_path / "mine")]) == 2


def test_help_config_prints_the_config_reference(capsys):
    from slipcop_ocp.config import config_reference

    assert main(["help", "config"]) == 0
    assert config_reference() in capsys.readouterr().out
    assert main(["help"]) == 0
    assert "outputs" in capsys.readouterr().out
    assert main(["help", "nonsense"]) == 2


def test_error_messages_cite_no_docs_file_a_wheel_lacks():
    """User-facing messages (errors, --help texts) point to `slipcop-ocp help TOPIC`,
    which an installed package has, not to docs/*.md of a checkout."""
    import re

    for module in ("cli.py", "result.py"):
        text = (ROOT / "slipcop_ocp" / module).read_text()
        code = re.sub(r'"""(.*?)"""', "", text, flags=re.S)  # docstrings may cite docs/
        assert not re.findall(r"docs/\w+\.md", code), module


# -- item 13: what produced every result -----------------------------------------------------


def _checkout_commit():
    """The commit of the checkout, asked of git here (independently of the package)."""
    if not (ROOT / ".git").exists():
        return None
    return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()


def _check_provenance(prov, command):
    from datetime import datetime, timezone

    from slipcop_ocp import __version__
    from slipcop_ocp.schema import provenance_schema, validate

    assert validate(prov, provenance_schema()) == []
    assert prov["command"] == command
    when = datetime.strptime(prov["time_utc"], "%Y-%m-%dT%H:%M:%SZ").replace(
        tzinfo=timezone.utc)
    assert abs((datetime.now(timezone.utc) - when).total_seconds()) < 3600
    assert prov["package_version"] == __version__
    assert prov["git_commit"] == _checkout_commit()


def test_solution_json_records_command_time_version_and_commit(tmp_path, table1_gaits):
    from slipcop_ocp.result import load_result, read_solution

    table1_gaits["slip"].save(tmp_path / "g")
    data = read_solution(tmp_path / "g" / "solution.json")  # checked against the schema
    _check_provenance(data["provenance"], sys.argv)
    assert data["package_version"] and data["library_versions"]  # the old fields stay
    old = dict(data)
    del old["provenance"]  # a file written before the field
    (tmp_path / "g" / "solution.json").write_text(json.dumps(old))
    assert load_result(tmp_path / "g").provenance is None  # not "made now"


@pytest.mark.slow
def test_sweep_records_its_run_in_meta_config_and_gaits(plain_script_sweep):
    tmp, *_ = plain_script_sweep
    out = tmp / "out"
    command = ["run.py", "tiny.yaml", "out"]
    meta = json.loads((out / "sweep_meta.json").read_text())
    _check_provenance(meta["runs"][-1]["provenance"], command)
    first = (out / "sweep_config.yaml").read_text().splitlines()[:2]
    assert first[0].startswith("# written by slipcop_ocp ") and "run.py tiny.yaml out" in first[1]
    for r in csv_rows(out / "sweep.csv"):
        gait = json.loads((out / r["gait_dir"] / "solution.json").read_text())
        # the main process's command, not the worker's
        assert gait["provenance"] == meta["runs"][-1]["provenance"]


def test_continue_writes_provenance_next_to_its_branch(tmp_path, capsys):
    out = tmp_path / "branch"
    assert main(["continue", str(TABLE1["slip"]), "--parameter", "apex.speed", "--range",
                 "0.33", "0.34", "--max-points", "2", "--out", str(out)]) == 0
    prov = json.loads((out / "provenance.json").read_text())
    _check_provenance(prov, sys.argv)
    assert (out / "branch.csv").exists()
