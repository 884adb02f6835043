"""The stride problem (unequal legs): independent properties of its roots.

- equal legs: the stride is two copies of the step gait (all three Table 1 configs);
- collocation and shooting agree on the stride with ``legs.left.stiffness_scale = 0.8``;
- SLIP conserves energy, so the un-imposed ``xd`` component of the stride error vanishes;
- the equations are square and regular (Jacobian rank = rows) at a solution;
- the symmetry indices vanish for equal legs and not for unequal ones.
"""

import dataclasses
import json

import numpy as np
import pytest
from conftest import ROOT, TABLE1, run_cli
from test_verify import RECORDED

from slipcop_ocp import cycle, load_config
from slipcop_ocp.leg_asymmetry import LEG_METRICS
from slipcop_ocp.shooting import shoot
from slipcop_ocp.simulate import cycle_return_map
from slipcop_ocp.solver import GaitSolver, solve, transcription_structure
from slipcop_ocp.verify import verification_report, verify, verify_saved

TWO_COPIES_TOL = 1e-8


SLOW = pytest.mark.slow
_SOLVERS = {}


def StrideSolver(cfg, xd_row=False):  # noqa: N802 - the one solver on the stride's cycle
    """The solver of the stride's cycle for ``cfg``'s structure, built once per structure
    and solver options in this module (as the sweep and the branches keep theirs): a
    periodic cycle's cold start is the same from a kept solver."""
    key = (transcription_structure(cfg, cycle.steps(2), xd_row), repr(cfg.solver))
    if key not in _SOLVERS:
        _SOLVERS[key] = GaitSolver(cfg, cycle.steps(2), xd_row=xd_row)
    return _SOLVERS[key]


def stride_unknowns(model):
    """The stride's free scalars (its imposed rows are as many)."""
    solver_scalars = ("stiffness", "apex_offset")
    return solver_scalars if model == "slip" else solver_scalars + (
        "cop_speed_touchdown_left", "cop_speed_touchdown_right")

METHODS_TOL = 1e-8


@pytest.fixture(scope="module")
def equal_leg_strides(table1_gaits):
    """``name -> (stride of equal legs, step gait)``, each stride solved when first asked."""
    class Strides(dict):
        def __missing__(self, name):
            cfg = load_config(TABLE1[name])
            assert not cfg.stride
            self[name] = (StrideSolver(cfg).solve(cfg), table1_gaits[name])
            return self[name]

    return Strides()


# the equal-legs checks run for SLIP by default, all three Table 1 configs with -m slow
EQUAL_LEGS = [pytest.param(n, id=n, marks=() if n == "slip" else SLOW) for n in TABLE1]


# The collocated stride map (implicit-function theorem) against the shooting baseline's
# variational equations of its DOP853 stride (exact to the integration tolerance, rtol
# 1e-10, amplified by the map's largest multipliers ~10 over a stride: ~1e-9) and the
# discretisation error of the collocation (~1e-9 at these gaits): 1e-6 leaves a factor 100.
RETURN_MAP_TOL = 1e-6


@pytest.mark.parametrize("name", [pytest.param(n, id=n, marks=() if n == "slip" else SLOW)
                                  for n in TABLE1])
def test_collocated_stride_map_matches_the_dop853_stride_map(name):
    cfg = load_config(TABLE1[name], ["legs.left.stiffness_scale=0.8"])
    solver = StrideSolver(cfg)
    res = solver.solve(cfg)
    assert res.converged, res.failure
    M = solver.return_map(cfg, res.warm_start["x"])
    M_fd = cycle_return_map(res)
    assert M.shape == M_fd.shape == ((3, 3) if cfg.model == "slip" else (4, 4))
    assert np.max(np.abs(M - M_fd)) < RETURN_MAP_TOL
    # and the judge reports the collocated map's multipliers
    mods = sorted(abs(complex(*m)) for m in res.floquet_multipliers)
    np.testing.assert_allclose(mods, sorted(np.abs(np.linalg.eigvals(M))), atol=1e-12)


@pytest.mark.parametrize("name", EQUAL_LEGS)
def test_equal_legs_stride_multipliers_are_the_squared_step_multipliers(
        equal_leg_strides, name):
    """With equal legs the stride map is the step map (on the stance leg's relative
    section) applied twice, so its multipliers are the squares of the step's: the stride
    collocation's map against the step's (another transcription, its own step map)."""
    stride, step = equal_leg_strides[name]
    step_mu = np.array([complex(*m) for m in step.floquet_multipliers])
    stride_mu = np.array([complex(*m) for m in stride.floquet_multipliers])
    assert stride_mu.size == step_mu.size
    np.testing.assert_allclose(sorted(np.abs(stride_mu)), sorted(np.abs(step_mu) ** 2),
                               rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("name", EQUAL_LEGS)
def test_equal_legs_stride_is_two_copies_of_the_step(equal_leg_strides, name):
    stride, step = equal_leg_strides[name]
    assert stride.converged, stride.failure
    assert stride.period == "stride" and len(stride.phase_durations) == 5
    T1, T2, T3 = step.phase_durations
    np.testing.assert_allclose(stride.phase_durations, [T1, T2, T3 + T1, T2, T3], rtol=0,
                               atol=TWO_COPIES_TOL)
    legs = stride.legs
    assert abs(legs["right"]["stiffness"] - step.stiffness) < TWO_COPIES_TOL
    assert abs(legs["left"]["stiffness"] - step.stiffness) < TWO_COPIES_TOL
    assert abs(legs["apex_offset"]) < TWO_COPIES_TOL
    for side in ("right", "left"):
        assert abs(legs[side]["cop_speed_touchdown"] - step.cop_speed_touchdown) < \
            TWO_COPIES_TOL
    assert abs(stride.cop_speed_apex - step.cop_speed_apex) < TWO_COPIES_TOL


@pytest.mark.parametrize("name", EQUAL_LEGS)
def test_equal_legs_have_zero_symmetry_indices(equal_leg_strides, name):
    stride, _ = equal_leg_strides[name]
    for metric in LEG_METRICS:
        assert stride.legs["symmetry_index"][metric] < 1e-7, metric


@pytest.fixture(scope="module")
def slip_08():
    cfg = load_config(TABLE1["slip"], ["legs.left.stiffness_scale=0.8"])
    return cfg, solve(cfg), shoot(cfg)


def test_unequal_slip_stride_is_verified_and_asymmetric(slip_08):
    cfg, col, _ = slip_08
    assert cfg.stride and col.converged, col.failure
    assert col.verification["passed"] and col.verification["periodicity_residual"] < 1e-8
    assert abs(col.legs["left"]["stiffness"] - 0.8 * col.stiffness) < 1e-12
    si = col.legs["symmetry_index"]
    assert si["step_length_m"] > 1e-3 and si["peak_vertical_grf_bw"] > 1e-2
    assert abs(col.legs["apex_offset"]) > 1e-6  # the COM is not above the COP at the apex


def test_the_stride_verification_records_every_field(slip_08):
    """The same fields as a step's (docs/outputs.md), max_state_error included: the
    collocation's and the shooting's trajectories against CVODES at their own nodes."""
    _, col, sh = slip_08
    for res in (col, sh):
        ver = res.verification
        assert set(RECORDED) <= set(ver), res.method
        assert len(ver["periodicity_error"]) == 5 and len(ver["phase_durations"]) == 5
        assert ver["max_state_error"] <= 1e-8, res.method
        assert ver["duration_error"] <= 1e-8, res.method


@pytest.mark.parametrize("leg", ["right", "left"])
def test_a_stride_with_one_leg_stiffness_perturbed_fails(slip_08, leg):
    """k + 1e-2 on one leg (the verification reads each leg's stiffness from ``legs``):
    the re-simulated stride does not return to its apex."""
    _, col, _ = slip_08
    legs = {**col.legs, leg: {**col.legs[leg], "stiffness": col.legs[leg]["stiffness"] + 1e-2}}
    ver = verify(dataclasses.replace(col, legs=legs))
    assert not ver["passed"]
    assert ver["periodicity_residual"] > ver["periodicity_tolerance"]
    assert "the re-simulated stride does not return to its apex" in ver["message"]


# (segment whose duration is scaled by 1.3, the earlier event the message names): the end
# event of each later segment of the stride lies inside the lengthened segment
STRIDE_EARLY = {"single_stance_l": "single_stance_l: touchdown at t = ",
                "double_stance_lr": "double_stance_lr: liftoff at t = ",
                "single_stance_r_end": "single_stance_r_end: apex at t = "}


@pytest.mark.parametrize("segment", list(STRIDE_EARLY))
def test_a_stride_with_an_earlier_event_fails_naming_it(slip_08, segment):
    _, col, _ = slip_08
    ip = [s.name for s in col.cycle.segments].index(segment)
    durations = list(col.phase_durations)
    durations[ip] *= 1.3
    ver = verify(dataclasses.replace(col, phase_durations=durations))
    assert not ver["passed"]
    assert "not a walking stride" in ver["message"] and STRIDE_EARLY[segment] in ver["message"]
    t = float(ver["message"].split(" at t = ")[1].split()[0])
    assert t == pytest.approx(col.phase_durations[ip], abs=1e-3)  # the crossing, interpolated


def test_unequal_slip_shooting_agrees_with_collocation(slip_08):
    _, col, sh = slip_08
    assert sh.method == "shooting" and sh.converged, sh.failure
    for side in ("right", "left"):
        assert abs(col.legs[side]["stiffness"] - sh.legs[side]["stiffness"]) < METHODS_TOL
    assert abs(col.legs["apex_offset"] - sh.legs["apex_offset"]) < METHODS_TOL
    np.testing.assert_allclose(col.phase_durations, sh.phase_durations, atol=1e-7)


def test_slip_energy_makes_the_speed_periodic(slip_08):
    """xd is not imposed for SLIP: it returns by energy conservation alone."""
    _, col, sh = slip_08
    assert abs(col.periodicity_error[0]) < 1e-9
    assert abs(sh.periodicity_error[0]) < 1e-9


def test_mu0_moving_frame_energy_makes_the_speed_periodic():
    """SLIP_COP mu = 0 imposes fd_td_l = fd_td_r instead of xd = xd0: with both COPs at one
    speed the energy in their frame is conserved and xd returns on its own."""
    cfg = load_config(TABLE1["slipcop_mu0"], ["legs.left.stiffness_scale=0.7"])
    col = solve(cfg)
    assert col.converged, col.failure
    assert "xd" not in StrideSolver(cfg).structure.imposed
    assert abs(col.periodicity_error[0]) < 1e-9
    assert abs(col.verification["periodicity_error"][0]) < 1e-8
    assert col.legs["symmetry_index"]["step_length_m"] > 1e-2


@pytest.mark.parametrize("name", [pytest.param("slipcop_mu0", id="mu0", marks=SLOW),
                                  pytest.param("slipcop_mu1", id="mu1")])
def test_unequal_slipcop_stride_collocation_and_shooting_agree(name):
    cfg = load_config(TABLE1[name], ["legs.left.stiffness_scale=0.8"])
    col, sh = solve(cfg), shoot(cfg)
    assert col.converged and sh.converged, (col.failure, sh.failure)
    for side in ("right", "left"):
        assert abs(col.legs[side]["stiffness"] - sh.legs[side]["stiffness"]) < METHODS_TOL
        assert abs(col.legs[side]["cop_speed_touchdown"] -
                   sh.legs[side]["cop_speed_touchdown"]) < METHODS_TOL
    assert col.legs["symmetry_index"]["stance_time_s"] > 1e-3


@pytest.mark.parametrize("name,scale", [
    pytest.param("slip", 0.8, id="slip-0.8"), pytest.param("slip", 1.0, id="slip-1", marks=SLOW),
    pytest.param("slipcop_mu0", 0.8, id="mu0-0.8", marks=SLOW),
    pytest.param("slipcop_mu0", 1.0, id="mu0-1", marks=SLOW),
    pytest.param("slipcop_mu1", 0.8, id="mu1-0.8"),
    pytest.param("slipcop_mu1", 1.0, id="mu1-1", marks=SLOW)])
def test_the_stride_system_is_square_and_regular(name, scale):
    cfg = load_config(TABLE1[name], [f"legs.left.stiffness_scale={scale}"])
    solver = StrideSolver(cfg)
    res = solver.solve(cfg)
    assert res.converged, res.failure
    rank, rows = solver.jacobian_rank(res.warm_start["x"], cfg)
    assert rank == rows == solver.transcription.free_index.size
    assert len(stride_unknowns(cfg.model)) == len(solver.structure.imposed)


def test_defaults_still_solve_the_step(table1_gaits):
    g = table1_gaits["slip"]
    assert g.period == "step" and g.legs is None and len(g.phase_durations) == 3


@SLOW  # 5 s; the stride sweep's test writes and reads stride files through the CLI
def test_cli_solve_writes_a_stride(tmp_path):
    out = tmp_path / "run"
    proc = run_cli("solve", TABLE1["slip"], "--set", "legs.left.stiffness_scale=0.8",
                   "--out", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    data = json.loads((out / "solution.json").read_text())
    assert data["period"] == "stride" and data["status"] == "converged"
    assert data["legs"]["symmetry_index"]["step_length_m"] > 1e-3
    table = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert sorted(set(table[:, 1].astype(int))) == [1, 2, 3, 4, 5]
    left = table[:, 11][np.isin(table[:, 1], [2, 3, 4])]
    assert left.max() > 0.5  # the left leg carries the body in its stance


@pytest.mark.parametrize("name", [pytest.param("slipcop_mu0", id="mu0", marks=SLOW),
                                  pytest.param("slipcop_mu1", id="mu1", marks=SLOW)])
def test_unequal_rows_are_singular_at_equal_legs(name):
    """docs/formulation.md: with equal legs the rows with xd = xd0 of SLIP_COP are dependent
    (the xd row degenerates), so the solver imposes fd_td_l = fd_td_r in its place."""
    cfg = load_config(TABLE1[name])
    root = StrideSolver(cfg).solve(cfg)
    assert root.converged
    general = StrideSolver(cfg, xd_row=True)
    sv = np.linalg.svd(general.equality_jacobian(cfg, root.warm_start["x"]), compute_uv=False)
    assert sv[-1] < 1e-10 * sv[0] and sv[-2] > 1e-5 * sv[0]  # rank deficient by one
    assert abs(root.periodicity_error[0]) < 1e-10  # xd returns though not imposed


def test_saved_stride_reverifies(slip_08, tmp_path):
    _, col, _ = slip_08
    col.save(tmp_path)
    loaded, ver = verify_saved(tmp_path)
    assert loaded.period == "stride" and len(loaded.trajectory) == 5
    assert ver["passed"] and abs(ver["periodicity_residual"]
                                 - col.verification["periodicity_residual"]) < 1e-12
    report = verification_report(loaded, ver)
    assert f"stride: apex_offset={col.legs['apex_offset']:.10g}" in report
    assert f"k_l={col.legs['left']['stiffness']:.10g}" in report


@SLOW  # the asymmetry study's test traces the same kind of branch in the default run
def test_stride_branch_in_the_stiffness_scale():
    from slipcop_ocp.branches import trace

    cfg = load_config(TABLE1["slip"])
    res = trace(cfg, "legs.left.stiffness_scale", 0.8, 1.0, direction="down", max_points=40)
    assert res.ok and res.rows[-1]["special"] == "end"
    assert abs(res.rows[-1]["parameter_value"] - 0.8) < 1e-9
    for row, gait in zip(res.rows, res.gaits):
        assert gait.converged, gait.failure
        assert abs(row["stiffness_left"] - row["parameter_value"] * row["stiffness"]) < 1e-9
    si = [r["si_step_length_m"] for r in res.rows]
    assert si[0] < 1e-9 and all(b > a for a, b in zip(si, si[1:]))
    # the unstable equal-legs gait becomes stable: one located crossing of a multiplier
    stab = [r for r in res.rows if r["special"] in ("branch_point", "period_doubling",
                                                     "neimark_sacker") and r["kind"] != "crossing"]
    assert len(stab) == 1 and 0.8 < stab[0]["parameter_value"] < 0.84
    lam_s = stab[0]["parameter_value"]
    for row in res.rows:  # the judge's flag (trivial multiplier 1 excluded) switches there
        if abs(row["parameter_value"] - lam_s) > 1e-3:
            assert row["stable"] is (row["parameter_value"] < lam_s), row["parameter_value"]
    # the branch's gait at 0.8 is the direct solve's
    direct = solve(load_config(TABLE1["slip"], ["legs.left.stiffness_scale=0.8"]))
    assert abs(res.rows[-1]["stiffness"] - direct.stiffness) < 1e-8


@pytest.mark.parametrize("override", [
    pytest.param("legs.left.mu=0", id="left_mu0", marks=SLOW),
    pytest.param("legs.left.touchdown_angle_deg=75", id="left_angle75", marks=SLOW)])
def test_other_left_leg_parameters_agree_between_methods(override):
    """Several mu = 1 stride branches coexist (docs/formulation.md), and the two methods'
    cold starts can pick different ones; started from the collocation's unknowns, the
    shooting (another integrator, its own Newton) must converge to the same stride."""
    from slipcop_ocp.shooting import ShootingSolver

    cfg = load_config(TABLE1["slipcop_mu1"], [override])
    # the stride system is ill-conditioned here (condition number of the shooting's exact
    # Jacobian 4.3e3 at left_angle75): the default integration error (rtol 1e-10) moves k
    # by 5e-8, rtol 1e-11 by 2e-9, rtol 1e-12 by < 1e-14; so the shooting integrates at
    # 1e-12 for the 1e-8 agreement (its default result is as accurate as its rtol allows)
    shooting_cfg = load_config(TABLE1["slipcop_mu1"], [override, "shooting.rtol=1e-12",
                                                       "shooting.atol=1e-14"])
    col = solve(cfg)
    assert col.converged, col.failure
    names = stride_unknowns(cfg.model)
    x0 = [col.stiffness, col.legs["apex_offset"], col.legs["left"]["cop_speed_touchdown"],
          col.legs["right"]["cop_speed_touchdown"]]
    assert len(x0) == len(names)
    sh = ShootingSolver(shooting_cfg).solve(shooting_cfg, x0=x0)
    assert sh.converged, sh.failure
    assert abs(col.legs["apex_offset"] - sh.legs["apex_offset"]) < METHODS_TOL
    assert abs(col.stiffness - sh.stiffness) < METHODS_TOL
    for side in ("right", "left"):
        assert abs(col.legs[side]["cop_speed_touchdown"]
                   - sh.legs[side]["cop_speed_touchdown"]) < METHODS_TOL


def test_the_step_solvers_refuse_a_stride_config():
    from slipcop_ocp.shooting import ShootingSolver
    from slipcop_ocp.solver import GaitSolver

    base = load_config(TABLE1["slip"])
    cfg = load_config(TABLE1["slip"], ["legs.left.stiffness_scale=0.9"])
    for solver in (GaitSolver(base), ShootingSolver(base)):
        with pytest.raises(ValueError, match="stride"):
            solver.solve(cfg)


@pytest.mark.parametrize("value,ok", [("[0.6, 1.0]", True), ("[]", True), ("[1.2, 1.5]", False),
                                      ("[0.6]", False), ("[0.6, .nan]", False),
                                      ("[0.9, 0.7]", False)],
                         ids=["study", "none", "above1", "one", "nan", "reversed"])
def test_sweep_asymmetry_range_is_validated(value, ok):
    from slipcop_ocp.config import ConfigError

    args = (ROOT / "configs" / "asymmetry.yaml", [f"sweep.asymmetry_range={value}"])
    if ok:
        assert load_config(*args).sweep.asymmetry_range == json.loads(value)
    else:
        with pytest.raises(ConfigError, match="sweep.asymmetry_range"):
            load_config(*args)


@SLOW  # a study (10 s): four stride branches and its report section
def test_asymmetry_study_and_its_report_section(tmp_path):
    from slipcop_ocp.asymmetry_study import asymmetry_section, asymmetry_study

    cfg = load_config(ROOT / "configs" / "asymmetry.yaml",
                      ["sweep.models=[{model: slip, branch: t, stiffness_guess: 28.67}]"])
    results = asymmetry_study(cfg, tmp_path / "asymmetry", scale_range=(0.9, 1.0),
                              max_points=20)
    (res,) = results.values()
    assert res.ok and abs(res.rows[-1]["parameter_value"] - 0.9) < 1e-9
    assert (tmp_path / "asymmetry" / "slip" / "branch.csv").exists()
    (tmp_path / "report").mkdir()
    md = "\n".join(asymmetry_section(tmp_path / "asymmetry", tmp_path / "report"))
    assert "asymmetry.png" in md and "| SLIP | 0.900000 | end |" in md
    assert (tmp_path / "report" / "asymmetry.png").stat().st_size > 10000
    assert asymmetry_section(tmp_path / "nothing", tmp_path / "report") == []
