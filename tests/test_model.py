"""Model equations against analytic identities."""

import math

import numpy as np
import pytest

from slipcop_ocp.gait import GaitConditions
from slipcop_ocp.model import STEP_PHASES, leg_force, stance_dynamics
from slipcop_ocp.simulate import simulate_step

TH = math.radians(76.33)


def test_leg_force_zero_at_rest_length_and_linear():
    assert leg_force(20.0, 0.6, 0.8, 0.0) == pytest.approx(0.0, abs=1e-14)
    assert leg_force(20.0, 0.0, 0.9, 0.0) == pytest.approx(2.0)


def test_static_equilibrium_of_single_stance():
    # COM straight above the COP at y = 1 - 1/k: spring force equals weight
    k = 20.0
    rate = stance_dynamics(STEP_PHASES[0], [0, 0, 1 - 1 / k, 0, 0, 0], k, 0.0, False)
    np.testing.assert_allclose(rate, 0.0, atol=1e-14)


def test_slip_conserves_energy_along_a_step():
    k = 25.0
    sim = simulate_step(GaitConditions("slip", None, 0.335, 0.986, TH), k, 0, 0)
    assert sim.ok
    energies = []
    for ph in sim.phases:
        s = ph.states.T
        e = 0.5 * (s[1] ** 2 + s[3] ** 2) + s[2]
        for i in range(len(ph.phase.stance)):
            L = np.hypot(s[0] - s[4 + 2 * i], s[2])
            e = e + 0.5 * k * (1 - L) ** 2
        energies.append(e)
    e = np.concatenate(energies)
    assert np.ptp(e) < 1e-8


def test_constant_cop_speed_for_mu0_and_grf_weighted_for_mu1():
    s = [0.05, 0.3, 0.95, -0.1, 0.01, 0.1]
    ph = STEP_PHASES[0]
    r0 = stance_dynamics(ph, s, 15.0, 0.0, True)
    r1 = stance_dynamics(ph, s, 15.0, 1.0, True)
    assert r0[5] == 0.0
    assert r1[5] == pytest.approx(r1[1])  # fdd = mu F cos(alpha) = the COM's xdd in single stance
