"""`slipcop-ocp verify` on saved results (collocation and shooting), and wrong ones."""

import json
from dataclasses import replace

import asymmetric_step
import numpy as np
import pytest
from conftest import TABLE1, run_cli, run_main

from slipcop_ocp.config import VerificationConfig
from slipcop_ocp.problem import conditions_of
from slipcop_ocp.simulate import simulate_step
from slipcop_ocp.verify import resimulate, verify, verify_saved


@pytest.fixture
def saved(tmp_path, table1_gaits):
    from slipcop_ocp import load_config, shoot

    paths = {}
    for name in ("slip", "slipcop_mu1"):
        paths[f"collocation-{name}"] = table1_gaits[name].save(tmp_path / "c" / name)
    paths["shooting-slip"] = shoot(load_config(TABLE1["slip"])).save(tmp_path / "s" / "slip")
    return paths


def _tamper(path, factor):
    data = json.loads(path.read_text())
    data["stiffness"] *= factor
    path.write_text(json.dumps(data))


def test_cli_verify_passes_saved_collocation_and_shooting_results(saved, tmp_path):
    for key in ("collocation-slipcop_mu1", "shooting-slip"):
        r = run_cli("verify", saved[key].parent, cwd=tmp_path)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "passed: periodicity residual" in r.stdout
        assert "max state error" in r.stdout and "phase durations" in r.stdout


def test_stiffness_changed_by_one_percent_fails_with_a_clear_message(saved, tmp_path):
    path = saved["collocation-slip"]
    _tamper(path, 1.01)
    r = run_cli("verify", path, cwd=tmp_path)
    assert r.returncode == 1
    assert "failed: periodicity residual" in r.stdout
    assert "does not return to its apex" in r.stdout
    _, ver = verify_saved(path)
    # a 1 % stiffness error moves the next apex by ~1e-3 (d(x - f)/dk ~ 3e-3 per unit k)
    assert not ver["passed"] and ver["periodicity_residual"] > 1e-4


def test_verify_a_folder_reports_each_result(saved, tmp_path):
    _tamper(saved["shooting-slip"], 0.99)
    r = run_cli("verify", tmp_path, cwd=tmp_path)
    assert r.returncode == 1
    assert "2 of 3 passed" in r.stdout


def test_verify_missing_path_is_bad_input(tmp_path):
    r = run_main("verify", tmp_path / "nothing", cwd=tmp_path)
    assert r.returncode == 2
    assert "no solution.json" in r.stderr


# -- the CVODES re-simulation itself -------------------------------------------------------

NAMES = list(TABLE1)


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_table1_gaits_pass_the_independent_verification(table1_gaits, name):
    ver = verify(table1_gaits[name])
    assert ver["integrator"] == "cvodes"
    assert ver["passed"], ver["message"]
    # the collocation converges to ~1e-10; CVODES is run for a global error ~rtol = 1e-10
    assert ver["periodicity_residual"] <= 1e-9
    assert ver["duration_error"] <= 1e-9
    assert ver["max_state_error"] <= 1e-8  # collocation error at its own nodes


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_cvodes_step_agrees_with_the_dop853_step(table1_gaits, name):
    """Two different integrators (and event codes) on the same step: the CVODES
    re-simulation with Newton-located events against simulate_step (DOP853, events by
    solve_ivp) at rtol 1e-12."""
    g = table1_gaits[name]
    sim = resimulate(g, VerificationConfig())
    assert sim["status"] == "ok"
    ref = simulate_step(conditions_of(g), g.stiffness, g.cop_speed_apex, g.cop_speed_touchdown,
                        rtol=1e-12, atol=1e-14)
    assert ref.ok
    np.testing.assert_allclose(sim["final_state"], ref.final_state, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim["phase_durations"], ref.phase_durations, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["slipcop_mu0", "slipcop_mu1"], ids=["mu0", "mu1"])
def test_stiffness_perturbed_by_1e_4_fails(table1_gaits, name):
    g = table1_gaits[name]
    ver = verify(replace(g, stiffness=g.stiffness + 1e-4))
    # d(x - f_l)/dk ~ 1e-2 at these gaits: the apex error is ~1e-6 above the tolerance
    assert not ver["passed"]
    assert ver["periodicity_residual"] > ver["periodicity_tolerance"]
    assert "does not return to its apex" in ver["message"]


def test_slip_stiffness_perturbation_is_seen_at_its_sensitivity(table1_gaits):
    """SLIP's d(x - f_l)/dk is ~4e-3 at Table 1: k + 1e-4 moves the apex by ~4e-7 (below
    the default tolerance, so it passes), k + 1e-3 by ~4e-6 (fails)."""
    g = table1_gaits["slip"]
    small = verify(replace(g, stiffness=g.stiffness + 1e-4))
    large = verify(replace(g, stiffness=g.stiffness + 1e-3))
    assert 1e-7 < small["periodicity_residual"] < 1e-6 and small["passed"]
    assert large["periodicity_residual"] > 1e-6 and not large["passed"]
    # linear in the perturbation: tenfold step, about tenfold error
    ratio = large["periodicity_residual"] / small["periodicity_residual"]
    assert 9.0 < ratio < 11.0


def test_wrong_phase_duration_fails_on_the_duration_error(table1_gaits):
    g = table1_gaits["slipcop_mu1"]
    durations = list(g.phase_durations)
    durations[1] += 1e-4
    ver = verify(replace(g, phase_durations=durations))
    assert not ver["passed"]
    assert "phase durations differ" in ver["message"]
    # the lift-off is located by Newton on the event time: the error is the 1e-4 put in,
    # and the step from the located events still closes
    assert ver["duration_error"] == pytest.approx(1e-4, abs=1e-9)
    assert ver["periodicity_residual"] < 1e-9
    assert ver["phase_durations"][1] == pytest.approx(g.phase_durations[1], abs=1e-9)


# (phase whose duration is scaled, factor, other changes of the SLIP Table 1 gait, message)
EARLY = {
    "touchdown-inside-single-stance": (0, 1.3, {}, "single_stance_1: touchdown"),
    "liftoff-inside-double-stance": (1, 1.3, {}, "double_stance: liftoff"),
    "apex-inside-single-stance-2": (2, 1.3, {}, "single_stance_2: apex"),
    # k (1 - y0) = 1.4 > 1: the apex is a height minimum, the COM turns upward at once
    "no-touchdown": (0, 1.0, {"stiffness": 100.0}, "single_stance_1: no_touchdown at t = 0 "),
    # xd0 = 1.3 (Froude number > 1): the COM leaves the stance leg before touchdown
    "flight-before-touchdown": (0, 3.0, {"apex_speed": 1.3},
                                "single_stance_1: flight_before_touchdown"),
}


@pytest.mark.parametrize("case", list(EARLY), ids=list(EARLY))
def test_a_step_with_an_earlier_event_fails_naming_it(table1_gaits, case):
    ip, factor, changes, expected = EARLY[case]
    g = table1_gaits["slip"]
    durations = list(g.phase_durations)
    durations[ip] *= factor
    ver = verify(replace(g, phase_durations=durations, **changes))
    assert not ver["passed"]
    assert "not a walking step" in ver["message"] and expected in ver["message"]


def test_early_event_time_is_the_crossing(table1_gaits):
    """The touchdown crossing found on the grid is at the gait's own touchdown time
    (linear interpolation between grid points: within (dt)^2 |y''| ~ 1e-4)."""
    g = table1_gaits["slip"]
    durations = list(g.phase_durations)
    durations[0] *= 1.3
    ver = verify(replace(g, phase_durations=durations))
    t = float(ver["message"].split("touchdown at t = ")[1].split()[0])
    assert t == pytest.approx(g.phase_durations[0], abs=1e-3)


def test_verification_does_not_use_the_shooting_integrator(table1_gaits, monkeypatch):
    """With scipy's solve_ivp (the shooting and simulate_step integrator) made unusable,
    the verification runs unchanged."""
    import slipcop_ocp.simulate as simulate

    def broken(*args, **kwargs):
        raise AssertionError("verify must not call the shooting integrator")

    monkeypatch.setattr(simulate, "solve_ivp", broken)
    ver = verify(table1_gaits["slipcop_mu1"])
    assert ver["passed"] and ver["periodicity_residual"] <= 1e-9


def test_a_bug_in_the_shooting_event_code_is_caught(monkeypatch):
    """A touchdown event 1e-3 too high in the shooting's event code: the shooting solver
    converges on its own (wrong) step map; the judge rejects the gait, and the independent
    verification, with its own event location, rejects it on its own as well."""
    import slipcop_ocp.simulate as simulate
    from slipcop_ocp import load_config
    from slipcop_ocp.shooting import ShootingSolver

    real = simulate.segment_events

    def shifted(segment, legs):
        return real(segment, replace(legs, sin={g: v + 1e-3
                                              for g, v in legs.sin.items()}))

    monkeypatch.setattr(simulate, "segment_events", shifted)
    cfg = load_config(TABLE1["slip"])
    g = ShootingSolver(cfg).solve(cfg)
    assert g.solver_status == "Converged"  # Newton solved the buggy equations
    assert g.status == "failed"
    ver = verify(g)  # whatever the judge rejected it on first
    assert not ver["passed"]
    assert ver["periodicity_residual"] > 1e-6


# -- issue 11: damaged files are bad input (exit 2), reported one by one ----------------------

DAMAGED = {
    "truncated": lambda text: text[: len(text) // 2],
    "empty": lambda text: "",
    "list": lambda text: "[1, 2, 3]\n",
    "version": lambda text: text.replace('"schema_version": 1', '"schema_version": 99'),
    "no-stiffness": lambda text: json.dumps({k: v for k, v in json.loads(text).items()
                                             if k != "stiffness"}),
}


@pytest.mark.parametrize("damage", list(DAMAGED), ids=list(DAMAGED))
def test_damaged_solution_is_a_clear_load_error(saved, damage):
    from slipcop_ocp.result import ResultFileError, load_result

    path = saved["collocation-slip"]
    path.write_text(DAMAGED[damage](path.read_text()))
    with pytest.raises(ResultFileError) as err:
        load_result(path)
    assert str(path) in str(err.value)
    expected = {"truncated": "not valid JSON", "empty": "empty file",
                "list": "expected a JSON object", "version": "unknown schema version 99",
                "no-stiffness": "missing required field 'stiffness'"}[damage]
    assert expected in str(err.value)


def test_verify_tree_reports_every_file_and_lists_the_unreadable(saved, tmp_path, capsys):
    from slipcop_ocp.cli import EXIT_BAD_INPUT, main

    bad = {}
    for name in ("truncated", "empty", "list"):
        folder = tmp_path / "bad" / name
        folder.mkdir(parents=True)
        text = saved["collocation-slip"].read_text()
        bad[name] = folder / "solution.json"
        bad[name].write_text(DAMAGED[name](text))
    code = main(["verify", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == EXIT_BAD_INPUT
    for path in list(saved.values()) + list(bad.values()):
        assert f"{path}:" in out  # every file reported, the good ones verified
    assert out.count("passed: periodicity residual") == 3
    assert "3 of 6 passed, 0 failed, 3 unreadable" in out
    assert "3 of 6 file(s) could not be read" in err
    for path in bad.values():
        assert str(path) in err


def test_cli_verify_truncated_file_exits_2_without_traceback(saved, tmp_path):
    path = saved["shooting-slip"]
    path.write_text(path.read_text()[:100])
    r = run_cli("verify", path, cwd=tmp_path)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and "not valid JSON" in r.stderr


# -- any cycle: the fields, n steps, a step whose apex is off the stance foot -------------

RECORDED = ("passed", "message", "periodicity_error", "periodicity_residual",
            "max_state_error", "phase_durations", "duration_error", "integrator", "rtol",
            "periodicity_tolerance", "duration_tolerance")


def test_every_recorded_field_is_present_passed_or_failed(table1_gaits):
    g = table1_gaits["slipcop_mu1"]
    assert set(RECORDED) <= set(g.verification)  # the judge's record of a step
    assert len(g.verification["periodicity_error"]) == 5
    for wrong in (replace(g, phase_durations=g.phase_durations[:2]),  # not 3 numbers
                  replace(g, stiffness=100.0)):  # not a walking step
        ver = verify(wrong)
        assert set(RECORDED) <= set(ver) and not ver["passed"], ver["message"]


@pytest.mark.parametrize("period,n", [("stride", 2), ("3_steps", 3)])
@pytest.mark.parametrize("name", ["slip", "slipcop_mu1"])
def test_n_copies_of_a_step_gait_verify_as_a_cycle_of_n_steps(table1_gaits, name, period, n):
    """A periodic step is periodic over n steps (an identity): its durations repeated
    (``T1, T2, T3 + T1, T2, ..., T3``) verify as a cycle of n steps, legs relabelled at
    each step, to the accuracy of the step's own verification."""
    g = table1_gaits[name]
    T1, T2, T3 = g.phase_durations
    durations = [T1, T2] + [T3 + T1, T2] * (n - 1) + [T3]
    ver = verify(replace(g, period=period, phase_durations=durations, trajectory=[]))
    assert ver["passed"], ver["message"]
    assert ver["periodicity_residual"] <= 1e-9 and ver["duration_error"] <= 1e-9
    assert len(ver["phase_durations"]) == 2 * n + 1


@pytest.fixture(scope="module")
def asymmetric():
    """``(config, result)`` of the scipy gait of tests/asymmetric_step.py."""
    return asymmetric_step.gait_result_of()


# the scipy step (DOP853 at rtol 1e-12, its own events) against CVODES at a global error
# of ~rtol = 1e-10 (module docstring of slipcop_ocp.verify): 1e-9 leaves a factor 10
AGREE = 1e-9


def test_an_asymmetric_step_found_by_scipy_is_verified(asymmetric):
    _, g = asymmetric
    assert g.apex_offset < -0.03  # the apex is behind the stance foot
    assert abs(g.periodicity_error[0]) < 1e-10  # SLIP: xd returns by energy, not imposed
    ver = verify(g)
    assert ver["passed"], ver["message"]
    assert ver["periodicity_residual"] <= AGREE and ver["duration_error"] <= AGREE
    assert ver["max_state_error"] <= AGREE
    np.testing.assert_allclose(ver["phase_durations"], g.phase_durations, rtol=0, atol=AGREE)


def test_the_asymmetric_step_is_started_at_its_apex_offset(asymmetric):
    """The same step started above the stance foot (offset 0) touches down early."""
    _, g = asymmetric
    ver = verify(replace(g, apex_offset=0.0))
    assert not ver["passed"]
    assert "not a walking step: single_stance_1: touchdown at t = " in ver["message"]


def test_a_perturbed_stiffness_fails_with_the_error_scipy_predicts(asymmetric):
    """k + 1e-2 with the gait's durations: the verification's apex error (events located
    by Newton from the given ends) is scipy's apex error of the step at k + 1e-2 (its
    d(x - f)/dk is ~2e-3)."""
    cfg, g = asymmetric
    k = g.stiffness + 1e-2
    z, f_l, _, _ = asymmetric_step.step(k, g.apex_offset)
    expected = [z[1] - cfg.apex.speed, z[0] - f_l - g.apex_offset, z[2] - cfg.apex.height,
                0.0, 0.0]
    assert max(abs(e) for e in expected) > 1e-5  # well above the tolerance 1e-6
    ver = verify(replace(g, stiffness=k))
    assert not ver["passed"] and "does not return to its apex" in ver["message"]
    np.testing.assert_allclose(ver["periodicity_error"], expected, rtol=0, atol=AGREE)


def test_a_saved_asymmetric_step_reverifies(asymmetric, tmp_path):
    _, g = asymmetric
    g.verification = verify(g)
    g.save(tmp_path)
    loaded, ver = verify_saved(tmp_path)
    assert loaded.apex_offset == g.apex_offset and loaded.period == "step"
    assert ver["passed"], ver["message"]
    assert abs(ver["periodicity_residual"] - g.verification["periodicity_residual"]) < 1e-12
