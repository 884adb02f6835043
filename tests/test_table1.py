"""Paper Table 1 reproduced, checked against values computed independently of this package.

Where the numbers come from: ``EXPECTED`` and ``OTHER_GAITS`` are regression values,
copied (with the digits printed there) from the text of issue 2, which states them as the
results of an independent event-driven shooting code (rtol 1e-10) at apex speed 0.335,
apex height 0.986, theta0 = 76.33 deg. That code is not part of this repository, so the
tests cannot re-run it: they pin this package to those printed values. The paper's own
Table 1 values (28.67, 13.39, 11.48) are not used here; how far they lie from these is
reported by ``slipcop-ocp report`` under its declared tolerance. The tests' own
re-implementation (tests/reference_step.py, implicit Radau) re-simulates every collocated
gait.
"""

import pytest
import reference_step
from conftest import TABLE1

from slipcop_ocp import load_config, solve

# Regression values from issue 2's independent shooting code (see the module docstring):
# name -> (stiffness, touchdown COP speed or None) of the gait nearest the paper's.
# Tolerance on k 1e-3: wider than the rounding of the printed digits (5e-5), so that the
# test survives solver upgrades; on the touchdown COP speed 1e-5 (printed rounding 5e-6).
EXPECTED = {
    "slip": (28.5619, None),
    "slipcop_mu0": (13.4358, None),
    "slipcop_mu1": (11.6116, 0.18818),
}


@pytest.mark.parametrize("name", list(TABLE1), ids=list(TABLE1))
def test_table1_gait_is_the_papers(table1_gaits, name):
    gait = table1_gaits[name]
    assert gait.status == "converged", gait.failure
    assert gait.solver_status == "Solve_Succeeded"
    k, fd_td = EXPECTED[name]
    assert gait.stiffness == pytest.approx(k, abs=1e-3)
    if fd_td is not None:
        assert gait.cop_speed_touchdown == pytest.approx(fd_td, abs=1e-5)


@pytest.mark.parametrize("name", list(TABLE1), ids=list(TABLE1))
def test_table1_gait_closes_under_independent_resimulation(table1_gaits, name):
    g = table1_gaits[name]
    error, durations = reference_step.resimulate(g)
    assert max(abs(error)) < 1e-6, error
    assert max(abs(durations - g.phase_durations)) < 1e-5
    # the package's own record of the same check agrees
    assert g.verification["passed"]
    assert g.verification["periodicity_residual"] < 1e-6


# Regression values from issue 2's independent shooting code, the other coexisting gaits
# at the Table 1 conditions: config, overrides, k and touchdown COP speed as printed in
# the issue, tolerance on k (1e-3, or 2e-3 for the gaits printed with three decimals,
# whose rounding is 5e-4).
OTHER_GAITS = [
    ("slip", ["stiffness.guess=53"], 53.1182, None, 1e-3),
    ("slipcop_mu0", ["stiffness.guess=55"], 55.8081, None, 1e-3),
    ("slipcop_mu1", ["stiffness.guess=10", "cop.touchdown_speed_guess=0.42"], 10.1153, 0.42323,
     1e-3),
    ("slipcop_mu1", ["stiffness.guess=60", "cop.touchdown_speed_guess=0.17"], 60.887, 0.17675,
     2e-3),
    ("slipcop_mu1", ["stiffness.guess=65", "cop.touchdown_speed_guess=0.18"], 64.960, 0.17867,
     2e-3),
]


@pytest.mark.parametrize("name,overrides,k,fd_td,tol", OTHER_GAITS,
                         ids=[f"{c[0]}-k{c[2]}" for c in OTHER_GAITS])
def test_other_coexisting_gaits_are_found_when_asked_for(name, overrides, k, fd_td, tol):
    gait = solve(load_config(TABLE1[name], overrides))
    assert gait.status == "converged", gait.failure
    assert gait.stiffness == pytest.approx(k, abs=tol)
    if fd_td is not None:
        assert gait.cop_speed_touchdown == pytest.approx(fd_td, abs=1e-4)


def test_default_stiffness_guess_finds_the_low_stiffness_branch():
    # no stiffness guess: the bounds are scanned by simulation and the lowest branch taken
    gait = solve(load_config(TABLE1["slip"], ["stiffness.guess=null"]))
    assert gait.status == "converged"
    assert gait.stiffness == pytest.approx(EXPECTED["slip"][0], abs=1e-3)


def test_symmetric_gait(table1_gaits):
    # reversibility: the two single stances of a symmetric gait last equally long
    for g in table1_gaits.values():
        assert g.phase_durations[0] == pytest.approx(g.phase_durations[2], abs=1e-6)
