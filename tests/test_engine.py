"""The gait engine: every root of the gait system is a gait; Newton on the square system;
Floquet multipliers from the collocation's own Jacobian."""

import numpy as np
import pytest
from conftest import TABLE1

from slipcop_ocp import load_config
from slipcop_ocp.judge import METHOD_ERROR_TOLERANCE
from slipcop_ocp.solver import NEWTON_SUCCESS, SUCCESS_STATUSES, GaitSolver
from slipcop_ocp.stability import return_map_jacobian

# The classic SLIP walking gait of Geyer et al. (2006): theta0 = 69 deg.
GEYER_2006 = ["model=slip", "mu=null", "touchdown_angle_deg=69", "apex.speed=0.3502389",
              "apex.height=0.9708347"]
CASES = {**{name: (path, []) for name, path in TABLE1.items()},
         "slip_69deg": (TABLE1["slip"], GEYER_2006)}
GUESSES = np.geomspace(5.0, 80.0, 12)


@pytest.fixture(scope="module", params=[
    pytest.param(n, id=n, marks=() if n in ("slip", "slipcop_mu1") else pytest.mark.slow)
    for n in sorted(CASES)])
def case(request):
    path, overrides = CASES[request.param]
    config = load_config(path, overrides)
    return config, GaitSolver(config), path, overrides


def test_every_solver_success_is_a_periodic_gait(case):
    """From 12 stiffness guesses over [5, 80]: each solve is a verified gait or a reported
    failure; none reports solver success with a collocated five-component apex error above
    1e-8 (the old formulation had such roots, e.g. k = 60.05 at the Table 1 conditions)."""
    _, solver, path, overrides = case
    converged = 0
    for k in GUESSES:
        config = load_config(path, [*overrides, f"stiffness.guess={k:.6g}"])
        g = solver.solve(config)
        if g.solver_status in SUCCESS_STATUSES:
            err = np.max(np.abs(g.periodicity_error))
            assert err <= METHOD_ERROR_TOLERANCE, (k, g.stiffness, g.periodicity_error)
        if g.converged:
            converged += 1
            assert g.verification["passed"]
            assert g.verification["periodicity_residual"] <= 1e-9
        else:
            assert g.failure
    assert converged >= 1


def test_newton_warm_step_equals_ipopt(case):
    """A warm step corrected by Newton lands on the gait IPOPT finds from a cold start at
    the same conditions (two algorithms, one system), and is judged converged."""
    config, solver, _, _ = case
    seed = solver.solve(config)
    assert seed.converged
    # downwards: the 69 deg gait of the default guess lies just below a fold in speed
    nxt = config.with_apex(speed=config.apex.speed - 0.001)
    warm = solver.solve(nxt, warm_start={"x": seed.warm_start["x"]})
    cold = solver.solve(nxt)
    assert warm.solver_status == NEWTON_SUCCESS
    assert warm.converged and cold.converged
    assert warm.stiffness == pytest.approx(cold.stiffness, abs=1e-9)
    assert warm.cop_speed_touchdown == pytest.approx(cold.cop_speed_touchdown, abs=1e-9)
    assert warm.judge_time_s is not None and warm.judge_time_s > 0


def test_newton_failure_falls_back_to_ipopt(monkeypatch):
    """When Newton does not converge, IPOPT starts from the same point and finds the gait
    that a cold start finds; the status says IPOPT answered."""
    from slipcop_ocp.newton import NewtonResult

    config = load_config(TABLE1["slipcop_mu1"])
    solver = GaitSolver(config)
    seed = solver.solve(config)
    nxt = config.with_apex(speed=config.apex.speed + 0.002)
    cold = solver.solve(nxt)
    system = solver.newton_system
    monkeypatch.setattr(system, "newton", lambda u, *a, **k: NewtonResult(
        u, False, 12, 1.0, 1, "max_iterations"))
    res = solver.solve(nxt, warm_start={"x": seed.warm_start["x"]})
    assert res.solver_status in SUCCESS_STATUSES
    assert res.converged
    assert res.stiffness == pytest.approx(cold.stiffness, abs=1e-7)


def test_floquet_multipliers_from_collocation_match_variational_equations(table1_gaits):
    """The implicit-function-theorem Jacobian of the collocated step map equals the
    Jacobian from the variational equations of an adaptive integration (DOP853) to the
    discretisation error (about 1e-9 at the default transcription)."""
    for name, g in table1_gaits.items():
        M_var = return_map_jacobian(g)
        eig_var = np.linalg.eigvals(M_var)
        eig = np.array([complex(*m) for m in g.floquet_multipliers])
        for e in eig_var:
            assert np.min(np.abs(eig - e)) <= 1e-7, name


@pytest.mark.parametrize("name", sorted(TABLE1), ids=sorted(TABLE1))
def test_table1_gaits_equal_the_shooting_baseline(table1_gaits, name):
    """Both methods solve the same gait system: k and the touchdown COP speed agree to
    1e-8 (the collocation's discretisation error and the shooting's integration error
    are each about 1e-10 here), and the re-simulated residual is at most 1e-9."""
    from slipcop_ocp import shoot

    g = table1_gaits[name]
    s = shoot(load_config(TABLE1[name]))
    assert g.converged and s.converged
    assert g.verification["periodicity_residual"] <= 1e-9
    assert g.stiffness == pytest.approx(s.stiffness, abs=1e-8)
    assert g.cop_speed_touchdown == pytest.approx(s.cop_speed_touchdown, abs=1e-8)
