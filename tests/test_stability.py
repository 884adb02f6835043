"""Floquet multipliers of the apex return map.

Checked against (i) a central finite-difference Jacobian of the return map computed
with a different integrator (implicit Radau through simulate_step) and (ii) analytic
identities: the conserved quantities of each model are left eigenvectors of the
Jacobian with eigenvalue 1 (see slipcop_ocp/stability.py).
"""

import asymmetric_step
import numpy as np
import pytest
from conftest import TABLE1

from slipcop_ocp.cycle import steps
from slipcop_ocp.judge import judge
from slipcop_ocp.problem import conditions_of
from slipcop_ocp.simulate import simulate_step
from slipcop_ocp.stability import return_map_jacobian, stability, trivial_multipliers

H = 1e-5  # central-difference step: truncation ~H^2 ~ 1e-10, integration noise ~1e-12/H


def finite_difference_return_map(g):
    """dP/dz by central differences of simulate_step (Radau, rtol 1e-12)."""
    cond = conditions_of(g)
    z0 = [0.0, g.apex_speed, g.apex_height] + ([g.cop_speed_apex] if g.mu is not None else [])

    def next_apex(z):
        fd = z[3] if len(z) == 4 else 0.0
        sim = simulate_step(cond, g.stiffness, fd, g.cop_speed_touchdown, method="Radau",
                            rtol=1e-12, atol=1e-14,
                            initial_state=[z[0], z[1], z[2], 0.0, 0.0, fd])
        x, xd, y, _, f, fdl = sim.final_state
        return np.array([x - f, xd, y, fdl][:len(z)])

    cols = []
    for j in range(len(z0)):
        zp, zm = np.array(z0, float), np.array(z0, float)
        zp[j] += H
        zm[j] -= H
        cols.append((next_apex(zp) - next_apex(zm)) / (2 * H))
    return np.array(cols).T


# 6-10 s each: slow; by default the multipliers are checked against the variational
# equations of another integrator (tests/test_engine.py) and, for an asymmetric step,
# against scipy's differences (test_judge_of_an_asymmetric_step_gives_the_scipy_map_...)
@pytest.mark.slow
@pytest.mark.parametrize("name", list(TABLE1), ids=list(TABLE1))
def test_multipliers_match_a_finite_difference_jacobian(table1_gaits, name):
    g = table1_gaits[name]
    M = return_map_jacobian(g)
    M_fd = finite_difference_return_map(g)
    np.testing.assert_allclose(M, M_fd, atol=1e-6)
    ours = sorted(np.linalg.eigvals(M), key=lambda e: (-abs(e), e.imag))
    theirs = sorted(np.linalg.eigvals(M_fd), key=lambda e: (-abs(e), e.imag))
    # eigenvalues of a well-separated spectrum move like the matrix entries
    np.testing.assert_allclose(ours, theirs, atol=1e-5)
    recorded = [complex(re, im) for re, im in g.floquet_multipliers]
    np.testing.assert_allclose(sorted(recorded, key=lambda e: (-abs(e), e.imag)), ours,
                               atol=1e-9)


def test_slip_has_the_energy_multiplier_one(table1_gaits):
    g = table1_gaits["slip"]
    eig = np.linalg.eigvals(return_map_jacobian(g))
    assert np.min(np.abs(eig - 1.0)) < 1e-6


def _invariant_gradient(g):
    """Gradient on the section (x - f, xd, y[, fd]) of the quantity each model conserves
    over one step, at the gait's apex (x = f, so L = y)."""
    k, xd, y = g.stiffness, g.apex_speed, g.apex_height
    spring = 1 - k * (1 - y)  # d/dy of y + k (1 - L)^2 / 2 at L = y
    if g.model == "slip":
        return np.array([0.0, xd, spring])
    b = g.cop_speed_touchdown
    if g.mu == 0:
        return np.array([0.0, xd - b, spring])  # fd column: see the test
    return np.array([0.0, xd - b, spring, -(g.cop_speed_apex - b)])


@pytest.mark.parametrize("name", list(TABLE1), ids=list(TABLE1))
def test_conserved_quantity_is_a_left_eigenvector(table1_gaits, name):
    g = table1_gaits[name]
    M = return_map_jacobian(g)
    w = _invariant_gradient(g)
    # for mu = 0 only the block of the COM states conserves the co-moving energy
    lhs = (w @ M[:3, :3]) if (g.model == "slip_cop" and g.mu == 0) else w @ M
    np.testing.assert_allclose(lhs, w, atol=1e-8)


def test_mu0_forgets_the_apex_cop_speed(table1_gaits):
    # constant COP speed in stance, reset at touchdown: the next apex COP speed is fd_td
    M = return_map_jacobian(table1_gaits["slipcop_mu0"])
    np.testing.assert_allclose(M[3], 0.0, atol=1e-12)


@pytest.mark.parametrize("name", list(TABLE1), ids=list(TABLE1))
def test_stable_flag_follows_the_non_trivial_multipliers(table1_gaits, name):
    g = table1_gaits[name]
    mult, stable = stability(g)
    assert g.stable == stable and len(mult) == (3 if g.model == "slip" else 4)
    rest = [complex(*m) for m in mult]
    for value in trivial_multipliers(g.model, g.mu):
        nearest = min(rest, key=lambda e: abs(e - value))
        assert abs(nearest - value) < 1e-6  # the trivial ones are there, to 1e-6
        rest.remove(nearest)
    assert stable == all(abs(e) < 1 for e in rest)


# -- any cycle ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", list(TABLE1), ids=list(TABLE1))
def test_trivial_multipliers_of_n_equal_steps_are_the_powers_of_the_step_ones(
        table1_gaits, name):
    """With equal legs the map of n steps is the step map n times: its multipliers are
    the n-th powers of the step's, so its trivial ones are those of the step (1 and 0
    are their own powers) for every period."""
    g = table1_gaits[name]
    step = trivial_multipliers(g.model, g.mu)
    for period in ("step", "stride", "3_steps", steps(4)):
        assert trivial_multipliers(g.model, g.mu, period) == step
    with pytest.raises(ValueError, match="unknown period"):
        trivial_multipliers(g.model, g.mu, "2_steps")


# this map's third derivative is ~2e4 (a step of 1e-5 is off by 2e-6 in d(x - f)/dy):
# 1e-6 makes the truncation ~2e-8; the integration error, smooth in the start state,
# stays below its bound 1e-12 / H_OFFSET = 1e-6
H_OFFSET = 1e-6


def test_judge_of_an_asymmetric_step_gives_the_scipy_map_multipliers():
    """The one judge on a step whose apex is off the stance foot (tests/asymmetric_step.py,
    found by scipy): its variational map, started at the apex offset, against central
    differences of scipy's own step map (DOP853 at rtol 1e-12, its events) with step
    ``H_OFFSET``; and SLIP's energy multiplier 1 is there and excluded from ``stable``."""
    _, g = asymmetric_step.gait_result_of()
    k, a, xd0, y0 = g.stiffness, g.apex_offset, g.apex_speed, g.apex_height

    def next_apex(z):
        end, f_l, _, _ = asymmetric_step.step(k, z[0], z[1], z[2])
        return np.array([end[0] - f_l, end[1], end[2]])

    z0 = np.array([a, xd0, y0])
    M_fd = np.column_stack([(next_apex(z0 + H_OFFSET * e) - next_apex(z0 - H_OFFSET * e))
                            / (2 * H_OFFSET) for e in np.eye(3)])
    g = judge(g, success=True)
    assert g.converged, g.failure
    M = return_map_jacobian(g)
    np.testing.assert_allclose(M, M_fd, atol=1e-6)
    recorded = sorted((complex(*m) for m in g.floquet_multipliers), key=abs)
    np.testing.assert_allclose(recorded, sorted(np.linalg.eigvals(M_fd), key=abs), atol=1e-5)
    rest = [e for e in recorded if abs(e - 1.0) > 1e-6]
    assert len(rest) == 2  # the energy multiplier, to 1e-6
    assert g.stable == all(abs(e) < 1 for e in rest)
