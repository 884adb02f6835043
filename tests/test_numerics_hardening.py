"""Issue 22, second hardening pass: objective COP rules in sweeps, stale results files,
the grid cap, one rule for event-timing ties, and the lowest-stiffness default guess."""

import functools
import importlib.util
import json
import math
import shutil
from dataclasses import replace

import numpy as np
import pytest
from conftest import CONFIGS, ROOT

from slipcop_ocp import load_config, solve, sweep
from slipcop_ocp.config import MAX_COLLOCATION_POINTS, ConfigError
from slipcop_ocp.result import PhaseTrajectory
from slipcop_ocp.solver import GaitSolver
from slipcop_ocp.verify import first_crossing, verify


@functools.cache
def _generate():
    """docs/generate.py as a module, loaded once (its parse cache is kept)."""
    spec = importlib.util.spec_from_file_location("docs_generate",
                                                  ROOT / "docs" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# -- item 1: objective COP rules in sweeps ---------------------------------------------

def _member_config(row: dict, **cop):
    """The SLIP_COP mu = 1 config of a sweep row's point with the apex COP speed fixed
    (``cop.*`` keys), its default guess at the row's stiffness."""
    k = max(float(row["stiffness"]), 5.0 + 1e-9)
    return load_config(CONFIGS / "table1_slipcop_mu1.yaml", [
        f"apex.speed={row['apex_speed']}", f"apex.height={row['apex_height']}",
        f"touchdown_angle_deg={math.degrees(float(row['touchdown_angle_rad']))}",
        f"stiffness.guess={k}", *(f"cop.{key}={v}" for key, v in cop.items())])


def test_min_stiffness_sweep_walks_its_line_to_verified_optima(tmp_path):
    """A ``min_stiffness`` line (before: every row failed, "the gait system is not square")
    gives verified gaits with the apex COP speed in the bounds; each is a member of the
    family at its point (a square solve at its apex COP speed, another structure than the
    objective's NLP, finds the same stiffness), and the members at fixed fractions of the
    bounds are not less stiff."""
    model = ("[{model: slip_cop, mu: 1, branch: m, stiffness_guess: 11.48, "
             "set: {cop.selection: min_stiffness}}]")
    config = load_config(CONFIGS / "paper_sweep.yaml", [
        f"sweep.models={model}", "sweep.heights=[0.5]", "sweep.height_lines=[]",
        "sweep.families=false", "sweep.walking_speed_min_mps=0.7",
        "sweep.walking_speed_max_mps=0.8", "sweep.walking_speed_points=2",
        "sweep.seed_walking_speed_mps=0.7"])
    report = sweep(config, tmp_path / "s", jobs=1, progress=False)
    rows = sorted(report.rows, key=lambda r: int(r["point"]))
    assert [r["status"] for r in rows] == ["converged", "converged"], \
        [r["failure"] for r in rows]
    assert [r["continuation"] for r in rows] == ["seed", "warm"]
    square = None
    for r in rows:
        k, fd = float(r["stiffness"]), float(r["cop_speed_apex"])
        lo, hi = float(r["cop_speed_lower_bound"]), float(r["cop_speed_upper_bound"])
        assert lo - 1e-9 <= fd <= hi + 1e-9
        assert config.stiffness.lower - 1e-7 <= k <= config.stiffness.upper
        assert (tmp_path / "s" / r["gait_dir"] / "solution.json").is_file()
        same = _member_config(r, selection="fixed_apex_speed", apex_speed=fd)
        square = square or GaitSolver(same)
        member = square.solve(same)
        assert member.converged and abs(float(member.stiffness) - k) < 1e-6
        for fraction in (0.05, 0.3):
            member = square.solve(_member_config(r, selection="apex_speed_fraction",
                                                 apex_speed_fraction=fraction))
            if member.converged:
                assert k <= float(member.stiffness) + 1e-7, (fraction, k, member.stiffness)


# -- item 1: the fingerprint of the code behind a results file --------------------------

@pytest.fixture
def tree(tmp_path):
    """The code, configs and the fingerprinted results file, copied to a temporary root,
    the results file stamped with the fingerprint of this copy."""
    shutil.copytree(ROOT / "slipcop_ocp", tmp_path / "slipcop_ocp",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "configs", tmp_path / "configs")
    (tmp_path / "benchmarks").mkdir()
    shutil.copy(ROOT / "benchmarks" / "cop_fractions.py", tmp_path / "benchmarks")
    gen = _generate()
    results = tmp_path / gen.FRACTIONS
    data = json.loads((ROOT / gen.FRACTIONS).read_text())
    data["fingerprint"] = gen.fingerprint(gen.FRACTIONS, tmp_path)
    results.write_text(json.dumps(data))
    return tmp_path, gen


def test_a_results_file_older_than_its_code_is_stale(tree):
    root, gen = tree
    assert gen.stale_results(root) == []
    judge = root / "slipcop_ocp" / "judge.py"
    text = judge.read_text()
    # comments, docstrings and an unrelated module do not make it stale
    judge.write_text("# a comment\n" + text.replace('"""', '"""Reworded. ', 1))
    (root / "slipcop_ocp" / "cli.py").write_text("x = 1\n")  # the study does not import it
    sweep_yaml = root / "configs" / "paper_sweep.yaml"
    sweep_yaml.write_text("# a comment\n" + sweep_yaml.read_text())
    assert gen.stale_results(root) == []
    # a change of code the study runs does, naming the file and the producer
    judge.write_text(text + "\nSOMETHING = 1\n")
    (message,) = gen.stale_results(root)
    assert "slipcop_ocp/judge.py" in message and "python benchmarks/cop_fractions.py" in message
    judge.write_text(text)
    # so does an input's value
    sweep_yaml.write_text(sweep_yaml.read_text().replace("max_iter: 15", "max_iter: 16"))
    (message,) = gen.stale_results(root)
    assert "configs/paper_sweep.yaml" in message


def test_a_results_file_without_fingerprint_is_stale(tree):
    root, gen = tree
    results = root / gen.FRACTIONS
    data = json.loads(results.read_text())
    del data["fingerprint"]
    results.write_text(json.dumps(data))
    (message,) = gen.stale_results(root)
    assert "records no fingerprint" in message


def test_the_fingerprint_follows_the_imports_of_the_producer():
    gen = _generate()
    files = gen.code_files(ROOT, "benchmarks/cop_fractions.py")
    # through the package's __init__, the sweep's lazy imports and relative imports
    for rel in ("slipcop_ocp/__init__.py", "slipcop_ocp/sweep/lines.py",
                "slipcop_ocp/sweep/families.py", "slipcop_ocp/sweep/walk.py",
                "slipcop_ocp/arclength/engine.py", "slipcop_ocp/solver.py"):
        assert rel in files
    assert "slipcop_ocp/cli.py" not in files and "slipcop_ocp/report.py" not in files


def test_the_fingerprint_follows_a_public_name_of_the_lazy_package(tmp_path):
    """``from slipcop_ocp import name`` names no module: the fingerprint follows the lazy
    package's ``_PUBLIC`` table to the module the name comes from."""
    gen = _generate()
    (tmp_path / "slipcop_ocp").mkdir()
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "slipcop_ocp" / "__init__.py").write_text('_PUBLIC = {"thing": "leaf"}\n')
    (tmp_path / "slipcop_ocp" / "leaf.py").write_text("thing = 1\n")
    (tmp_path / "slipcop_ocp" / "other.py").write_text("other = 1\n")
    (tmp_path / "benchmarks" / "p.py").write_text("from slipcop_ocp import thing\n")
    assert gen.code_files(tmp_path, "benchmarks/p.py") == [
        "benchmarks/p.py", "slipcop_ocp/__init__.py", "slipcop_ocp/leaf.py"]


# -- item 9a: one rule for event-timing ties -------------------------------------------

def test_first_crossing_an_end_event_at_the_end_is_the_end_on_any_grid():
    """The rule on constructed values: the end event crossing 1e-9 before the end, on a
    grid with a point between the crossing and the end (the tie) and without it, is the
    end; the same crossing at mid-phase, or another event's crossing at the end, is an
    earlier event at its interpolated time."""
    tau_plain = np.linspace(0.0, 1.0, 41)
    tau_tied = np.union1d(tau_plain, [1.0 - 5e-10])
    for tau in (tau_plain, tau_tied):
        g = tau - (1.0 - 1e-9)  # crosses upward 1e-9 before the end
        assert first_crossing([("apex", 1, g, True, -1)], tau, 2.0) is None
        name, t = first_crossing([("apex", 1, g, False, -1)], tau, 2.0)
        assert name == "apex" and t == pytest.approx(2.0 * (1.0 - 1e-9), abs=1e-12)
        name, t = first_crossing([("apex", 1, tau - 0.5, True, -1)], tau, 2.0)
        assert name == "apex" and t == pytest.approx(1.0, abs=1e-12)
        # crossings up to the `after` index do not count
        assert first_crossing([("x", 1, tau - 0.5, False, 30)], tau, 2.0) is None


def test_a_tie_at_the_phase_end_gets_the_verdict_of_the_gait_without_it(table1_gaits):
    """The paper sweep's speed-slip_cop_mu1-paper-h0.250-p01 case, constructed: the given
    end of single stance 2 lies 2e-9 after the re-simulated apex and a trajectory node lies
    between them (a saved trajectory's last node falls 1e-10 before the end). Before, the
    apex was "an earlier event" and `verify` failed the gait the judge had passed; now both
    grids give the same located durations and the step closes."""
    g = table1_gaits["slipcop_mu1"]
    ref = verify(g)
    assert ref["passed"]
    T = g.phase_durations[2]
    pt = g.trajectory[2]
    t0 = float(pt.t[0])
    durations = [*g.phase_durations[:2], T + 2e-9]
    nodes = t0 + (np.asarray(pt.t, float) - t0) * (T + 1e-9) / T
    tied = replace(g, phase_durations=durations, trajectory=[
        *g.trajectory[:2], PhaseTrajectory(pt.name, nodes, pt.states)])
    ver = verify(tied)
    assert ver["passed"], ver["message"]
    assert ver["phase_durations"] == pytest.approx(ref["phase_durations"], abs=1e-12)
    assert ver["duration_error"] == pytest.approx(2e-9, abs=5e-10)
    assert ver["periodicity_residual"] == pytest.approx(ref["periodicity_residual"], abs=1e-13)


# -- item 9b: stiffness.guess null takes the least stiff gait ---------------------------
# tests/test_gaits.py::test_stiffness_scan_for_slip_cop[mu1]: the solve with both guesses
# null returns issue 2's least stiff gait (k 10.1153; the k-only scan found 11.6116),
# inside the COP bounds, and the tests' implicit Radau integration closes its step.


# -- item 8: the grid cap --------------------------------------------------------------

def test_a_grid_finer_than_the_cap_is_refused():
    """1000 intervals per phase at degree 9 (27000 points: minutes, gigabytes, no
    convergence) is bad input naming the key; the cap is not above the largest grid
    measured to converge (benchmarks/grid_limit.json), and a measured grid at the cap is
    allowed."""
    with pytest.raises(ConfigError) as err:
        load_config(CONFIGS / "table1_slip.yaml",
                    ["transcription.degree=9", "transcription.intervals=1000"])
    assert err.value.key == "transcription.intervals"
    assert "27000 collocation points" in str(err.value)
    assert f"at most {MAX_COLLOCATION_POINTS} points" in str(err.value)
    measured = json.loads((ROOT / "benchmarks" / "grid_limit.json").read_text())["sizes"]
    converged = [r for r in measured if r["status"] == "converged"]
    assert MAX_COLLOCATION_POINTS <= max(r["collocation_points"] for r in converged)
    at_cap = max((r for r in converged if r["collocation_points"] <= MAX_COLLOCATION_POINTS),
                 key=lambda r: r["collocation_points"])
    load_config(CONFIGS / "table1_slip.yaml", [
        f"transcription.degree={at_cap['degree']}",
        f"transcription.intervals={at_cap['intervals_per_phase']}"])
    # a list of three is counted in all (the CLI turns a ConfigError into exit 2 before
    # anything is written: tests/test_config.py)
    n = MAX_COLLOCATION_POINTS // 27
    with pytest.raises(ConfigError) as err:
        load_config(CONFIGS / "table1_slip.yaml",
                    ["transcription.degree=9", f"transcription.intervals=[{n}, {n + 3}, {n}]"])
    assert err.value.key == "transcription.intervals"
    assert f"{9 * (3 * n + 3)} collocation points" in str(err.value)


@pytest.mark.slow
def test_the_largest_grid_allowed_converges():
    """At the cap (degree 9, MAX_COLLOCATION_POINTS / 27 intervals per phase) the Table 1
    mu = 1 gait converges to issue 2's independent value (minutes of build)."""
    n = MAX_COLLOCATION_POINTS // 27
    gait = solve(load_config(CONFIGS / "table1_slipcop_mu1.yaml",
                             ["transcription.degree=9", f"transcription.intervals={n}"]))
    assert gait.converged, gait.failure
    assert gait.stiffness == pytest.approx(11.6116, abs=1e-3)
