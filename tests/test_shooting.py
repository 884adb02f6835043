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
from conftest import TABLE1, run_cli

from slipcop_ocp import ShootingSolver, load_config, shoot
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
    r = run_cli("shoot", TABLE1["slip"], "--set", "shooting.rtol=-1", "--out", out, cwd=tmp_path)
    assert r.returncode == 2
    assert "shooting.rtol" in r.stderr
    assert not out.exists()
