"""The default stiffness guess (``stiffness.guess: null``) lands on the lowest root.

Independent source: a brute-force dense scan of ``x - f_l`` at the next apex by
simulation (uniform in k, step 0.1 over the whole bounds), which locates the lowest sign
change without the package's geometric scan and its refinement.
"""

import math

import numpy as np
import pytest

from slipcop_ocp import initial_guess
from slipcop_ocp.gait import GaitConditions
from slipcop_ocp.initial_guess import guess_parameters
from slipcop_ocp.simulate import simulate_step

BOUNDS = (5.0, 80.0)
CASES = {
    # the 69 deg SLIP gait of issue 9: roots at k ~ 17.84, 19.09, 27.57; one scan interval
    # of the geometric scan brackets the first two
    "slip-69deg": GaitConditions("slip", None, 0.3502389, 0.9708347, math.radians(69.0)),
    "slip-table1": GaitConditions("slip", None, 0.335, 0.986, math.radians(76.33)),
}


def lowest_sign_change(cond, step=0.1):
    """``(k_a, k_b)``: the first interval of a uniform scan where ``x - f_l`` changes sign."""
    prev = None
    for k in np.arange(BOUNDS[0], BOUNDS[1] + step / 2, step):
        sim = simulate_step(cond, float(k), 0.0, 0.0, rtol=1e-9, atol=1e-11)
        r = sim.periodicity_error[1] if sim.ok else np.nan
        if prev is not None and np.isfinite(r) and np.isfinite(prev[1]) \
                and np.sign(r) != np.sign(prev[1]):
            return prev[0], float(k)
        prev = (float(k), r)
    raise AssertionError("no sign change in the bounds")


@pytest.mark.parametrize("name", list(CASES), ids=list(CASES))
def test_null_stiffness_guess_is_the_lowest_root(name):
    cond = CASES[name]
    gp = guess_parameters(cond, None, BOUNDS, 0.0)
    k_a, k_b = lowest_sign_change(cond)
    assert k_a <= gp.stiffness <= k_b, (gp.stiffness, k_a, k_b)
    # and it is the root itself (to the guess simulation's accuracy), not an interpolation
    assert gp.simulation.ok
    assert abs(gp.simulation.periodicity_error[1]) < 1e-7


def test_scan_cost_is_bounded_for_wide_bounds(monkeypatch):
    """Wide finite bounds: at most SCAN_POINTS + REFINE_STEPS simulations of the step."""
    calls = []
    real = initial_guess.simulate_step

    def counting(*args, **kwargs):
        calls.append(args[1])
        return real(*args, **kwargs)

    monkeypatch.setattr(initial_guess, "simulate_step", counting)
    gp = guess_parameters(CASES["slip-69deg"], None, (0.01, 1.0e6), 0.0)
    assert len(calls) <= initial_guess.SCAN_POINTS + initial_guess.REFINE_STEPS
    assert 0.01 <= gp.stiffness <= 1.0e6


@pytest.mark.parametrize("bounds", [(5.0, math.inf), (0.0, 80.0), (80.0, 5.0)],
                         ids=["infinite", "zero", "reversed"])
def test_scan_refuses_bounds_it_cannot_scan(bounds):
    with pytest.raises(ValueError, match="stiffness bounds"):
        guess_parameters(CASES["slip-69deg"], None, bounds, 0.0)
