"""The shooting baseline: its sensitivities, and agreement with the collocation.

Independent sources: CasADi's automatic differentiation (for the hand-written
variational equations), central finite differences of a different integrator
(implicit Radau) for the step sensitivities, tests/reference_step.py for the
gaits, and the collocation (a different method) for the Table 1 acceptance.
"""

import json
import math

import casadi as ca
import numpy as np
import pytest
import reference_step
from conftest import TABLE1, run_cli, run_main
from scipy.integrate import solve_ivp

from slipcop_ocp import ShootingSolver, load_config, shoot
from slipcop_ocp import cycle as cycles
from slipcop_ocp.gait import GaitConditions
from slipcop_ocp.model import STEP_PHASES, stance_dynamics
from slipcop_ocp.simulate import (
    B_COLUMNS,
    K_COLUMNS,
    N_Q,
    simulate_step,
    simulate_step_sensitivity,
    variational_rhs,
)

THETA0 = math.radians(76.33)
# gaits of the Table 1 conditions (tests/test_table1.py), for sensitivities at a gait
MU1_GAIT = (GaitConditions("slip_cop", 1, 0.335, 0.986, THETA0), 11.6116, 0.087, 0.18818)


@pytest.fixture(scope="module")
def table1_shot():
    return {name: shoot(load_config(path)) for name, path in TABLE1.items()}


CASES = [(ip, mu, moves) for ip in range(3) for mu, moves in ((0.0, False), (0.0, True),
                                                               (1.0, True))]


@pytest.mark.parametrize("ip,mu,cop_moves", CASES,
                         ids=[f"{STEP_PHASES[c[0]].name}-mu{c[1]:g}-{'cop' if c[2] else 'slip'}"
                              for c in CASES])
def test_variational_rhs_is_the_jacobian_of_the_dynamics(ip, mu, cop_moves):
    """Unequal legs (k_r = 17, k_l = 13, mu_l = mu / 2): each leg's stiffness column is
    the derivative in that leg's stiffness alone."""
    phase = STEP_PHASES[ip]
    n = phase.n_states
    rng = np.random.default_rng(ip)
    state = np.array([0.1, 0.3, 0.95, -0.05, 0.0, 0.1, 0.4, 0.2][:n])
    S = rng.normal(size=(n, N_Q))
    k, mus = {"r": 17.0, "l": 13.0}, {"r": mu, "l": mu / 2}
    ds, dS = variational_rhs(phase, state, S, k, mus, cop_moves)
    s_sym, k_sym = ca.SX.sym("s", n), ca.SX.sym("k", 2)
    f = ca.vertcat(*stance_dynamics(phase, [s_sym[i] for i in range(n)],
                                    {"r": k_sym[0], "l": k_sym[1]}, mus, cop_moves))
    jac = ca.Function("j", [s_sym, k_sym], [f, ca.jacobian(f, s_sym), ca.jacobian(f, k_sym)])
    f0, A, B = (np.asarray(v, float) for v in jac(state, [k["r"], k["l"]]))
    expected = A @ S
    expected[:, K_COLUMNS["r"]] += B[:, 0]
    expected[:, K_COLUMNS["l"]] += B[:, 1]
    # both are exact expressions of the same derivative: agreement to rounding
    np.testing.assert_allclose(ds, f0.ravel(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(dS, expected, rtol=0, atol=1e-11)


def test_step_sensitivities_match_finite_differences_of_another_integrator():
    cond, k, fd_apex, fd_td = MU1_GAIT
    sens = simulate_step_sensitivity(cond, k, fd_apex, fd_td)
    assert sens.ok
    # the step's stiffness moves both legs' columns, its touchdown COP speed the left's
    d_k = sens.final_jacobian[:, K_COLUMNS["r"]] + sens.final_jacobian[:, K_COLUMNS["l"]]
    d_b = sens.final_jacobian[:, B_COLUMNS["l"]]
    dT = sens.duration_jacobians
    exact = {"k": (d_k, dT[:, K_COLUMNS["r"]] + dT[:, K_COLUMNS["l"]]),
             "b": (d_b, dT[:, B_COLUMNS["l"]])}
    q0 = {"k": k, "b": fd_td}

    def final(q):
        sim = simulate_step(cond, q["k"], fd_apex, q["b"], method="Radau", rtol=1e-12,
                            atol=1e-14)
        return sim.final_state, np.array(sim.phase_durations)

    # the parameters k and fd_td; the apex-state columns are checked in test_stability.py
    for name in ("k", "b"):
        h = 1e-5 * max(1.0, abs(q0[name]))
        (sp, dp), (sm, dm) = final({**q0, name: q0[name] + h}), final({**q0, name: q0[name] - h})
        # central difference: truncation ~h^2 ~ 1e-10, integration noise ~1e-12 / h ~ 1e-7
        np.testing.assert_allclose(exact[name][0], (sp - sm) / (2 * h), atol=2e-6,
                                   err_msg=f"column {name}")
        np.testing.assert_allclose(exact[name][1], (dp - dm) / (2 * h), atol=2e-6,
                                   err_msg=f"durations, column {name}")


# the residual's exact Jacobian (variational equations) on two cycles: the symmetric half
# step of SLIP_COP mu = 1 near its gait, and the stride of SLIP at left scale 0.8
JACOBIAN_CASES = {"step": (TABLE1["slipcop_mu1"], [], [11.6116, 0.18818]),
                  "stride": (TABLE1["slip"], ["legs.left.stiffness_scale=0.8"],
                             [32.1247, -0.0002])}
FD_STEP = 1e-3  # relative; the differences' error is then far above the integration noise


@pytest.mark.parametrize("case", list(JACOBIAN_CASES), ids=list(JACOBIAN_CASES))
def test_exact_jacobian_agrees_with_central_differences_to_their_error(case):
    """Central differences ``D(h)`` of the residual have the error ``c h^2`` (plus the
    integration noise over ``h``, ~1e-10 / 1e-3 here); ``D(2h)`` has ``4 c h^2``, so the
    Richardson extrapolation ``R = (4 D(h) - D(2h)) / 3`` removes it and ``D(h) - R`` is
    the differences' own error (1.5e-7 on the step, 3.6e-5 on the stride). The exact
    Jacobian must agree with ``R`` to 1 % of that error (measured: 1e-4 and 5e-4 of it,
    the rest of ``R``'s higher-order error): a Jacobian wrong in any entry by more than
    the differences can resolve fails, whatever the size of the entries."""
    path, sets, x = JACOBIAN_CASES[case]
    cfg = load_config(path, sets)
    solver = ShootingSolver(cfg)
    x = np.array(x, float)
    J = solver.evaluate(cfg, x).jacobian

    def differences(h):
        cols = []
        for j in range(len(x)):
            e = np.zeros(len(x))
            e[j] = h * max(1.0, abs(x[j]))
            rp = solver.evaluate(cfg, x + e, jacobian=False).residual
            rm = solver.evaluate(cfg, x - e, jacobian=False).residual
            cols.append((rp - rm) / (2 * e[j]))
        return np.array(cols).T

    D1, D2 = differences(FD_STEP), differences(2 * FD_STEP)
    R = (4 * D1 - D2) / 3
    fd_error = np.max(np.abs(D1 - R))
    assert fd_error > 0
    assert np.max(np.abs(J - R)) <= 0.01 * fd_error, (J, R, fd_error)


# -- the full step of equal legs with the apex offset free ----------------------------

FULL_STEP_SPEED = 0.366  # SLIP, apex height 0.986, theta0 76.33 deg (Table 1's SLIP config)


def independent_slip_step(k, a, apex_speed, apex_height, theta0, rtol=1e-12):
    """The full SLIP step from an apex with the COM at ``x = a`` from the stance foot at
    0, by scipy's LSODA (a multistep method, not the shooting's DOP853) and events written
    here: touchdown ``y = sin theta0`` falling, lift-off of the rear leg, apex ``yd = 0``
    falling. The first event of each phase must be its end (not the stance leg's flight,
    the COM rising before touchdown, the front leg lifting off first). Returns the apex
    error ``[xd - xd0, (x - f) - a, y - y0]`` and the phase durations."""
    def rhs(t, s):
        return reference_step._rhs(t, s, k, 0.0, (len(s) - 4) // 2)

    def event(fun, direction):
        fun.terminal, fun.direction = True, direction
        return fun

    def leg(i):
        return event(lambda t, s: math.hypot(s[0] - s[4 + 2 * i], s[2]) - 1.0, 1)

    phases = [[event(lambda t, s: s[2] - math.sin(theta0), -1), leg(0),
               event(lambda t, s: s[3], 1)],
              [leg(0), leg(1)],
              [event(lambda t, s: s[3], -1), leg(0)]]
    s, durations = [a, apex_speed, apex_height, 0.0, 0.0, 0.0], []
    for ip, events in enumerate(phases):
        r = solve_ivp(rhs, (0, 10), s, method="LSODA", rtol=rtol, atol=rtol * 1e-2,
                      events=events)
        first = min((i for i, te in enumerate(r.t_events) if len(te)),
                    key=lambda i: r.t_events[i][0])
        assert first == 0, f"phase {ip} ended by event {first}"
        durations.append(r.t_events[0][0])
        e = list(r.y_events[0][0])
        s = e + [e[0] + math.cos(theta0), 0.0] if ip == 0 else e[:4] + e[6:8]
    x, xd, y, _, f, _ = e
    return np.array([xd - apex_speed, x - f - a, y - apex_height]), np.array(durations)


@pytest.fixture(scope="module")
def full_steps():
    """The full step of equal legs (``cycle.steps(1)``, apex offset free) shot from the
    apex offsets -0.04 and 0, each with its independent re-integration, and the symmetric
    step gait (half step) at the same conditions.

    The full step's system is ill-conditioned here (0.366 is near the speed fold
    0.369885; condition number of the exact Jacobian 1.8e3 at the symmetric gait): at the
    default rtol 1e-10 / atol 1e-12 its k is 4e-8 from the half step's, at rtol 1e-12 /
    atol 1e-14 both agree to rounding; so these solves integrate at the tighter
    tolerances for the 1e-8 comparisons."""
    cfg = load_config(TABLE1["slip"], [f"apex.speed={FULL_STEP_SPEED}", "shooting.rtol=1.0e-12",
                                       "shooting.atol=1.0e-14"])
    out = {}
    for a in (-0.04, 0.0):
        g = ShootingSolver(cfg, cycle=cycles.steps(1), apex_offset_guess=a).solve(cfg)
        out[a] = (g, *independent_slip_step(g.stiffness, g.apex_offset, cfg.apex.speed,
                                            cfg.apex.height, cfg.touchdown_angle_rad))
    return out, shoot(cfg)


@pytest.mark.parametrize("offset", [-0.04, 0.0], ids=["from-0.04", "from-0"])
def test_full_step_closes_under_an_independent_integration(full_steps, offset):
    """Newton stops at max |imposed row| <= 1e-11 with a step below 1e-10; LSODA at rtol
    1e-12 re-integrates the step of the result's (k, a) to ~1e-11 (the energy makes xd
    return): the step closes to 1e-8, and the phase durations agree to 1e-8."""
    g, error, durations = full_steps[0][offset]
    assert g.solver_status == "Converged", g.failure
    assert g.period == "step" and g.warm_start["x"][1] == g.apex_offset
    assert np.max(np.abs(error)) < 1e-8, error
    np.testing.assert_allclose(g.phase_durations, durations, rtol=0, atol=1e-8)


def test_full_step_from_offset_minus_004_is_an_asymmetric_gait(full_steps):
    """The root from -0.04 is not the symmetric gait: its apex is behind the stance foot
    and its first and last single stances differ (by the independent integration)."""
    g, _, durations = full_steps[0][-0.04]
    assert g.apex_offset < -1e-2
    assert abs(durations[0] - durations[2]) > 1e-2
    assert abs(g.stiffness - full_steps[1].stiffness) > 1.0


def test_full_step_from_offset_zero_is_the_symmetric_gait(full_steps):
    """From 0 the full step returns the symmetric gait: apex above the foot, equal single
    stances (the independent integration), the symmetric step's k (half-step shooting,
    another system of equations) to 1e-8; and it passes the verification."""
    (g, _, durations), symmetric = full_steps[0][0.0], full_steps[1]
    assert g.converged, g.failure
    assert abs(g.apex_offset) < 1e-8
    assert abs(durations[0] - durations[2]) < 1e-8
    assert symmetric.converged and abs(g.stiffness - symmetric.stiffness) < 1e-8


@pytest.mark.parametrize("offset", [-0.04, 0.0], ids=["from-0.04", "from-0"])
def test_full_step_gaits_pass_the_independent_verification(full_steps, offset):
    g = full_steps[0][offset][0]
    assert g.converged, g.failure
    assert g.verification["passed"] and g.verification["periodicity_residual"] < 1e-9


@pytest.mark.parametrize("name", list(TABLE1), ids=list(TABLE1))
def test_shoot_and_solve_return_the_same_table1_gait(table1_gaits, table1_shot, name):
    c, s = table1_gaits[name], table1_shot[name]
    assert s.method == "shooting" and c.method == "collocation"
    assert s.status == "converged", s.failure
    assert c.status == "converged", c.failure
    assert s.verification["passed"] and c.verification["passed"]
    # the acceptance tolerances; both methods are ~1e-9 from the exact gait
    assert abs(s.stiffness - c.stiffness) < 1e-6
    assert abs(s.cop_speed_apex - c.cop_speed_apex) < 1e-6
    assert abs(s.cop_speed_touchdown - c.cop_speed_touchdown) < 1e-6
    assert max(abs(a - b) for a, b in zip(s.phase_durations, c.phase_durations)) < 1e-5


@pytest.mark.parametrize("name", list(TABLE1), ids=list(TABLE1))
def test_shooting_gait_closes_under_the_reference_integrator(table1_shot, name):
    g = table1_shot[name]
    error, durations = reference_step.resimulate(g)
    assert max(abs(error)) < 1e-8, error  # Newton to 1e-11; Radau at rtol 1e-11
    assert max(abs(durations - g.phase_durations)) < 1e-8


def test_shooting_result_has_the_solution_schema(table1_shot):
    g = table1_shot["slipcop_mu1"]
    d = g.to_json()
    assert d["method"] == "shooting" and d["solver_status"] == "Converged"
    assert d["iterations"] >= 1 and d["solve_time_s"] > 0
    assert len(d["periodicity_error"]) == 5 and len(d["phase_durations"]) == 3
    assert [p.name for p in g.trajectory] == [p.name for p in STEP_PHASES]
    # the trajectory is the simulation: it ends at the apex after the step's duration
    assert g.trajectory[-1].t[-1] == pytest.approx(sum(g.phase_durations), abs=1e-12)
    assert g.trajectory[-1].states[-1][3] == pytest.approx(0.0, abs=1e-9)


def test_warm_start_from_the_gait_itself_needs_no_iteration(table1_shot):
    cfg = load_config(TABLE1["slipcop_mu1"])
    g = table1_shot["slipcop_mu1"]
    again = ShootingSolver(cfg).solve(cfg, warm_start=g.warm_start)
    assert again.converged and again.iterations <= 1
    assert again.stiffness == pytest.approx(g.stiffness, abs=1e-9)


def test_warm_start_follows_the_branch_to_a_neighbouring_speed(table1_shot):
    cfg = load_config(TABLE1["slip"])
    solver = ShootingSolver(cfg)
    near = solver.solve(cfg.with_apex(speed=0.34), warm_start=table1_shot["slip"].warm_start)
    assert near.converged
    # the low-stiffness branch continued, checked by the independent integrator
    error, _, _ = reference_step.step(0.34, 0.986, 76.33, near.stiffness)
    assert max(abs(error)) < 1e-8
    assert abs(near.stiffness - 28.5619) < 3.0


@pytest.mark.parametrize("overrides", [
    ["cop.selection=target_mean_speed", "cop.target_mean_speed=0.2"],
    ["cop.selection=min_stiffness"]], ids=["target_mean_speed", "min_stiffness"])
def test_free_apex_cop_speed_selections_match_the_collocation(overrides):
    from slipcop_ocp import solve

    cfg = load_config(TABLE1["slipcop_mu1"], overrides)
    s, c = shoot(cfg), solve(cfg)
    assert s.converged, s.failure
    assert c.converged, c.failure
    # the same optimum of the same objective; IPOPT stops ~1e-8 inside a bound (k >= 5)
    assert s.stiffness == pytest.approx(c.stiffness, abs=1e-6)
    assert s.cop_speed_apex == pytest.approx(c.cop_speed_apex, abs=1e-6)
    assert s.cop_speed_touchdown == pytest.approx(c.cop_speed_touchdown, abs=1e-6)



def _shoot_from(cfg, k):
    return ShootingSolver(cfg).solve(cfg, warm_start={"x": [k]})


def test_newton_needs_a_small_step_as_well_as_a_small_residual(table1_shot):
    """From k* + 0.05 the SLIP residual is ~2e-4 (d(x - f_l)/dk ~ 4e-3): below a loose
    ``shooting.tol = 1e-3``. With the default ``step_tol`` the first Newton step (~0.05)
    is not small, so Newton must go on to the gait; with ``step_tol = 1`` it stops at
    once, which shows that the step criterion is what made it go on."""
    k_star = table1_shot["slip"].stiffness
    start = k_star + 0.05
    loose = load_config(TABLE1["slip"], ["shooting.tol=0.001"])
    first = ShootingSolver(loose).evaluate(loose, [start])
    assert 1e-5 < np.max(np.abs(first.residual)) < 1e-3  # the residual test alone passes
    g = _shoot_from(loose, start)
    assert g.solver_status == "Converged" and g.iterations >= 2
    assert g.stiffness == pytest.approx(k_star, abs=1e-8)
    both_loose = load_config(TABLE1["slip"], ["shooting.tol=0.001", "shooting.step_tol=1.0"])
    stopped = _shoot_from(both_loose, start)
    assert stopped.solver_status == "Converged" and stopped.iterations == 0
    assert stopped.stiffness == start


def test_newton_needs_a_small_residual_as_well_as_a_small_step(table1_shot):
    """A huge ``step_tol`` does not let Newton stop before ``max |r| <= tol``."""
    k_star = table1_shot["slip"].stiffness
    cfg = load_config(TABLE1["slip"], ["shooting.step_tol=1000000.0"])
    g = _shoot_from(cfg, k_star + 0.05)
    assert g.solver_status == "Converged" and g.iterations >= 1
    assert g.stiffness == pytest.approx(k_star, abs=1e-8)


@pytest.mark.parametrize("setting", ["shooting.tol=1.0e-30", "shooting.step_tol=1.0e-30"],
                         ids=["tol-unreachable", "step_tol-unreachable"])
def test_noise_floor_is_not_reported_as_success(table1_shot, setting):
    """A criterion below the integration noise (~1e-13 here): Newton reaches the noise
    floor, where no step decreases the residual. With an unreachable ``step_tol`` the
    residual is then below ``tol``; the solve still fails, as the step criterion says."""
    k_star = table1_shot["slip"].stiffness
    cfg = load_config(TABLE1["slip"], [setting])
    g = _shoot_from(cfg, k_star + 0.05)
    assert g.solver_status in ("Line_Search_Failed", "Maximum_Iterations_Exceeded")
    assert not g.converged
    assert g.stiffness == pytest.approx(k_star, abs=1e-8)  # it did get there


def test_cli_shoot_writes_the_same_files(tmp_path):
    out = tmp_path / "shot"
    r = run_cli("shoot", TABLE1["slip"], "--out", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "shooting slip" in r.stdout and "converged" in r.stdout
    sol = json.loads((out / "solution.json").read_text())
    assert sol["method"] == "shooting" and sol["status"] == "converged"
    assert abs(sol["stiffness"] - 28.5619) < 1e-4  # the independent value of the issue
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    assert header == "t,phase,x,xd,y,yd,f_r,fd_r,f_l,fd_l,F_r,F_l"


def test_cli_shoot_refuses_bad_input_and_writes_nothing(tmp_path):
    out = tmp_path / "bad"
    r = run_main("shoot", TABLE1["slip"], "--set", "shooting.rtol=-1", "--out", out, cwd=tmp_path)
    assert r.returncode == 2
    assert "shooting.rtol" in r.stderr
    assert not out.exists()
