"""Curves of folds in two parameters (issue 19): the extended system and ``boundary``.

The SLIP symmetric branch of Table 1 (theta0 = 76.33 deg) folds in apex speed at
0.36988542698 (k = 41.98) at apex height 0.986 (``tests/test_continue.py``); the curve of
folds in (apex speed, apex height) must pass through it, and every point of it must be a
fold: the symmetric system's Jacobian singular there, the one-parameter branch at that
height turning there, and an independent integration (``asymmetric_step.step``,
scipy only) finding two symmetric gaits just below the fold speed and none just above.
"""

import json
import math
from importlib import resources

import numpy as np
import pytest
from asymmetric_step import periodicity
from conftest import csv_rows, run_cli
from scipy.optimize import fsolve, minimize_scalar

from slipcop_ocp.branches import GaitBranchProblem, trace
from slipcop_ocp.branches.parameters import ParameterMap
from slipcop_ocp.cli import main
from slipcop_ocp.codim2 import CurveProblem, ParameterPair
from slipcop_ocp.codim2.boundary import boundary
from slipcop_ocp.config import ConfigError, load_config
from slipcop_ocp.schema import typed_row, validate

CURVE_ROW = json.loads(resources.files("slipcop_ocp").joinpath(
    "schemas", "curve_row.schema.json").read_text())

SLIP = "configs/table1_slip.yaml"
THETA_DEG = 76.33
# the fold of the Table 1 branch in apex speed at apex height 0.986 (issue 19; the
# branch of tests/test_continue.py)
FOLD_SPEED, FOLD_HEIGHT, FOLD_K = 0.36988542698, 0.986, 41.98
# the curve points are located by Newton to ~1e-13 in the speed; the one-parameter fold
# to LAM_TOL = 1e-9 (bracketing), 1e-7 leaves room for both
FOLD_AGREEMENT = 1e-7
# sigma_min / sigma_max of Ju at a regular gait of this system is ~1e-3 (measured: at
# speed 0.335, 2e-3); at a fold it is at the rounding level
SINGULAR = 1e-8
# speed offset of the independent check: the reference's residual of the symmetric gait
# has a minimum of about -dv in k (measured: -9.9e-5 at dv = 1e-4), far above its
# integration error (rtol 1e-12)
DV = 1e-4


def symmetric_residual(k, speed, height):
    """``x - f_l`` at the next apex from an apex above the foot: 0 for a symmetric gait
    (the independent integration)."""
    return periodicity(k, 0.0, speed, height, THETA_DEG)[0]


def independent_gaits(speed, height, k_fold, locate=True):
    """The symmetric gaits near ``k_fold`` at ``speed`` by the independent integration:
    ``(stiffnesses, residual at k_fold or its minimum)``. A negative residual at
    ``k_fold`` and positive ones at ``k_fold -+ w`` (w = 0.7, 1.4 or 2.8: the gaits lie
    further apart where k is larger) bracket two gaits (the intermediate value theorem);
    ``locate``: each found by ``fsolve``. Without a negative residual at ``k_fold``, its
    minimum over ``k_fold -+ 1.5`` says whether it reaches zero."""
    f = lambda k: symmetric_residual(float(np.ravel(k)[0]), speed, height)  # noqa: E731
    r_mid = f(k_fold)
    if r_mid < 0:
        for w in (0.7, 1.4, 2.8):
            if f(k_fold - w) > 0 and f(k_fold + w) > 0:
                break
        else:
            return [], r_mid
        if not locate:
            return [(k_fold - w, k_fold), (k_fold, k_fold + w)], r_mid
        roots = []
        for k0 in (k_fold - w, k_fold + w):
            k, _, ier, msg = fsolve(f, [k0], xtol=1e-10, full_output=True)
            assert ier == 1, msg
            roots.append(float(k[0]))
        return sorted(roots), r_mid
    m = minimize_scalar(f, bounds=(k_fold - 1.5, k_fold + 1.5), method="bounded",
                        options={"xatol": 1e-3})  # its sign is what counts
    return [], m.fun


def assert_fold_confirmed(speed, height, k, locate=True):
    """Two symmetric gaits just below ``speed``, either side of ``k``, none just above."""
    below, _ = independent_gaits(speed - DV, height, k, locate)
    assert len(below) == 2, below
    if locate:
        assert below[0] < k < below[1] and below[1] - below[0] > 0.1, below
    above, r_min = independent_gaits(speed + DV, height, k)
    assert above == [] and r_min > 0.1 * DV, (above, r_min)


@pytest.fixture(scope="module")
def narrow_curve(tmp_path_factory):
    """The curve through the fold at height 0.986 over [0.9855, 0.9865], by the command."""
    out = tmp_path_factory.mktemp("boundary") / "curve"
    proc = run_cli("boundary", SLIP, "--parameters", "apex.speed", "apex.height",
                   "--range", "0.9855", "0.9865", "--out", out, "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return out, csv_rows(out / "curve.csv")


def test_boundary_command_writes_a_curve_of_verified_folds(narrow_curve):
    out, rows = narrow_curve
    assert (out / "curve.png").stat().st_size > 10_000 and (out / "provenance.json").exists()
    for r in rows:  # the documented row schema (schemas/curve_row.schema.json)
        assert validate(typed_row(r, CURVE_ROW), CURVE_ROW) == [], r["index"]
    heights = np.array([float(r["second_value"]) for r in rows])
    assert heights.min() == 0.9855 and heights.max() == 0.9865  # both ends landed on
    assert [r["special"] for r in rows if r["special"]] == ["end", "end"]
    for r in rows:
        assert r["first"] == "apex.speed" and r["second"] == "apex.height"
        assert r["gait_status"] == "converged", r
        assert abs(float(r["g"])) < 1e-10 and float(r["sigma_min_relative"]) < SINGULAR, r
        assert abs(float(r["tangent_first"])) < SINGULAR, r  # the base branch turns
    # through the known fold: at the seed height the curve's speed and stiffness
    (seed,) = [r for r in rows if float(r["second_value"]) == FOLD_HEIGHT]
    assert abs(float(seed["first_value"]) - FOLD_SPEED) < 1e-10
    assert abs(float(seed["stiffness"]) - FOLD_K) < 0.01


def test_a_curve_point_is_a_fold_of_the_independent_integration(narrow_curve):
    _, rows = narrow_curve
    r = max(rows, key=lambda r: float(r["second_value"]))  # the far end, height 0.9865
    # the gaits below bracketed, not located (the slow tests locate them by fsolve)
    assert_fold_confirmed(float(r["first_value"]), float(r["second_value"]),
                          float(r["stiffness"]), locate=False)


def assert_extended_jacobian_is_the_derivative(base, u, lam1, kind="fold", extra=()):
    """At a regular point ``(u, lam1[, extra])`` of ``base`` (the system and its AD
    Jacobian hold anywhere, not only on the curve): central differences of ``(G, g)`` in
    ``(u, lam1[, extra])`` and ``lam2`` against the Jacobian built from CasADi's second
    derivatives, for ``lam2`` the touchdown angle and the apex height (which enters the
    last rows only through the closure). Returns the curve problem in the apex height."""
    h = 1e-6  # central differences: error ~h^2 |F'''| ~ 1e-10 here, rounding ~1e-10
    x = np.concatenate([u, [lam1], extra])
    for key in ("touchdown_angle_deg", "apex.height"):
        curve = CurveProblem(base, key, u, lam1, kind, extra if len(extra) else None)
        lam2 = curve.value()
        J, F_lam = curve.jacobian(x, lam2)
        d = np.random.default_rng(3).standard_normal(x.size)
        fd = (curve.residual(x + h * d, lam2) - curve.residual(x - h * d, lam2)) / (2 * h)
        scale = np.abs(J @ d).max()
        assert np.abs(fd - J @ d).max() < 1e-7 * scale, key
        for i in range(curve.m, curve.n):  # the g rows
            assert abs(fd[i] - (J @ d)[i]) < 1e-6 * max(abs(fd[i]), 1e-3), (key, i)
        fd2 = (curve.residual(x, lam2 + h) - curve.residual(x, lam2 - h)) / (2 * h)
        assert np.abs(fd2 - F_lam).max() < 1e-7 * max(np.abs(F_lam).max(), 1.0), key
    return curve


def test_the_extended_jacobian_is_the_derivative_of_the_extended_system(table1_solvers,
                                                                       table1_gaits):
    cfg = load_config(SLIP)
    solver, start = table1_solvers["slip"], table1_gaits["slip"]
    base = GaitBranchProblem(cfg, "apex.speed", solver)
    u = base.u_of(start.warm_start["x"])
    curve = assert_extended_jacobian_is_the_derivative(base, u, cfg.apex.speed)
    regular = curve.point_data(np.append(u, cfg.apex.speed), cfg.apex.height)
    assert regular["sigma_min"] / regular["sigma_max"] > 1e-4  # a regular gait: Ju regular


def test_the_parameter_pair_moves_both_keys_like_one_key_maps():
    cfg = load_config(SLIP)
    pair = ParameterPair(cfg, "apex.speed", "touchdown_angle_deg")
    first, second = pair.values(0.36, 75.0)
    ref = ParameterMap(pair.config_at(0.36, 75.0), "apex.speed").values(0.36)
    for name, (value, _) in ref.items():
        assert first[name][0] == value == second[name][0], name
    assert first["apex_speed"][1] == 1.0 and second["apex_speed"][1] == 0.0
    assert first["touchdown_angle_rad"][1] == 0.0
    assert second["touchdown_angle_rad"][1] == pytest.approx(math.pi / 180)
    with pytest.raises(ConfigError, match="--parameters"):
        ParameterPair(cfg, "apex.speed", "apex.speed")
    with pytest.raises(ConfigError, match="--parameters"):
        ParameterPair(cfg, "apex.speed", "apex.width")


@pytest.mark.parametrize("argv, key", [
    (["--parameters", "apex.speed", "apex.speed", "--range", "0.98", "0.99"], "--parameters"),
    (["--parameters", "apex.speed", "apex.bogus", "--range", "0.98", "0.99"], "--parameters"),
    (["--parameters", "apex.speed", "--range", "0.98", "0.99"], "--parameters"),
    (["--parameters", "apex.speed", "apex.height", "--range", "0.99", "0.98"], "--range"),
    (["--parameters", "apex.speed", "apex.height", "--range", "0.99", "0.995"], "--range"),
    (["--parameters", "apex.speed", "apex.height", "--range", "0.98", "0.99",
      "--kind", "hopf"], "--kind"),
    (["--parameters", "apex.speed", "apex.height", "--range", "0.98", "0.99",
      "--direction", "left"], "--direction"),
], ids=["same-key", "unknown-key", "one-key", "range-order", "start-outside", "kind",
        "direction"])
def test_bad_boundary_input_exits_2_naming_the_key(tmp_path, capsys, argv, key):
    out = tmp_path / "out"
    assert main(["boundary", SLIP, *argv, "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"key '{key}'" in err and "Traceback" not in err
    assert not out.exists()


def test_bad_boundary_sources_exit_2(tmp_path, capsys):
    out = tmp_path / "out"
    cases = [(["boundary", SLIP, "--from", str(tmp_path), "--row", "3", "--parameters",
               "apex.height"], "<config> / --from"),
             (["boundary", "--from", str(tmp_path), "--row", "3", "--parameters",
               "apex.height"], "--from"),
             (["boundary", "--from", str(tmp_path), "--parameters", "apex.height"], "--row")]
    for argv, key in cases:
        assert main([*argv, "--range", "0.98", "0.99", "--out", str(out)]) == 2, argv
        assert f"key '{key}'" in capsys.readouterr().err
    (tmp_path / "branch.csv").write_text("index,parameter,parameter_value,special\n"
                                         "0,apex.speed,0.335,\n1,apex.speed,0.36,fold\n")
    assert main(["boundary", "--from", str(tmp_path), "--row", "0", "--parameters",
                 "apex.height", "--range", "0.98", "0.99", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "key '--row'" in err and "a fold row: 1" in err
    held = tmp_path / "held"
    held.mkdir()
    (held / "curve.csv").write_text("x\n")
    assert main(["boundary", SLIP, "--parameters", "apex.speed", "apex.height", "--range",
                 "0.98", "0.99", "--out", str(held)]) == 2
    assert "key '--out'" in capsys.readouterr().err
    assert (held / "curve.csv").read_text() == "x\n" and not out.exists()


@pytest.fixture(scope="module")
def wide_curve():
    return boundary(load_config(SLIP), "apex.speed", "apex.height", 0.975, 0.995)


@pytest.mark.slow
def test_every_point_of_the_wide_curve_is_a_singular_fold(wide_curve):
    assert wide_curve.branch.stop_reasons == ["range", "range"]
    assert len(wide_curve.rows) > 10
    for r in wide_curve.rows:
        assert r["gait_status"] == "converged", r
        assert r["sigma_min_relative"] < SINGULAR and abs(r["tangent_first"]) < SINGULAR, r


@pytest.mark.slow
@pytest.mark.parametrize("where", [0.0, 0.3, 0.6, 1.0], ids=lambda f: f"fraction-{f}")
def test_wide_curve_points_are_folds_of_the_branch_and_of_the_integration(wide_curve, where):
    """At a point of the curve: the branch in apex speed at that fixed height (traced
    from the config's gait at that height) folds at the curve's speed to 1e-7, and the
    independent integration finds two gaits just below that speed and none above."""
    rows = wide_curve.rows
    r = rows[round(where * (len(rows) - 1))]
    height, speed, k = r["second_value"], r["first_value"], r["stiffness"]
    cfg = load_config(SLIP, [f"apex.height={height!r}"])
    branch = trace(cfg, "apex.speed", 0.3, 0.45, max_points=60)
    folds = branch.specials("fold")
    assert folds, branch.notes
    assert abs(folds[0]["parameter_value"] - speed) < FOLD_AGREEMENT
    assert abs(folds[0]["stiffness"] - k) < 1e-5
    assert_fold_confirmed(speed, height, k)


@pytest.mark.slow
def test_boundary_from_a_continue_runs_fold_row(tmp_path):
    """``--from DIR --row N``: the curve starts at the run's fold (its neighbour's gait as
    the start) and passes through it."""
    run = tmp_path / "branch"
    proc = run_cli("continue", SLIP, "--parameter", "apex.speed", "--range", "0.33", "0.40",
                   "--out", run, "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (fold,) = [r for r in csv_rows(run / "branch.csv") if r["special"] == "fold"]
    proc = run_cli("boundary", "--from", run, "--row", fold["index"], "--parameters",
                   "apex.height", "--range", "0.9855", "0.9865", "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = csv_rows(run / f"boundary-{int(fold['index']):04d}" / "curve.csv")
    (seed,) = [r for r in rows if float(r["second_value"]) == FOLD_HEIGHT]
    assert abs(float(seed["first_value"]) - float(fold["parameter_value"])) < FOLD_AGREEMENT
    assert "not the row's" not in proc.stdout


@pytest.mark.slow
def test_the_full_steps_asymmetric_branch_has_a_curve_of_folds(tmp_path):
    """Another cycle: the full step with the apex offset free (issue 17). Its branch of
    asymmetric gaits (from apex speed 0.366 down) folds; along the curve of those folds
    the gaits keep a nonzero apex offset, Ju is singular, and at the curve's end the
    full-step branch in apex speed at that height (traced by ``trace``, no extended
    system) folds at the curve's speed to 1e-7."""
    sets = ["gait.cycle=step", "gait.apex_offset_guess=-0.04", "apex.speed=0.366"]
    out = tmp_path / "step"
    proc = run_cli("boundary", SLIP, *[a for s in sets for a in ("--set", s)],
                   "--parameters", "apex.speed", "apex.height", "--direction", "down",
                   "--range", "0.9855", "0.9865", "--out", out, "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = csv_rows(out / "curve.csv")
    for r in rows:
        assert r["gait_status"] == "converged" and abs(float(r["apex_offset"])) > 1e-2, r
        assert float(r["sigma_min_relative"]) < SINGULAR, r
    r = rows[-1]
    cfg = load_config(SLIP, sets + [f"apex.height={float(r['second_value'])!r}"])
    branch = trace(cfg, "apex.speed", 0.35, 0.37, direction="down", max_points=60)
    folds = branch.specials("fold")
    assert folds, branch.notes
    assert abs(folds[0]["parameter_value"] - float(r["first_value"])) < FOLD_AGREEMENT
