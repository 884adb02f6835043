"""The family rows' cheap path: corrected points traced, not judged (issue 21, item 4).

A family member that the row does not write is not re-simulated; its quantities come
from its collocated full step (the half step and its mirror image). They must be the
judged gait's values: the judge completes the same half step to a collocated full step
by Newton's method, which differs from the mirror image only by the collocation's
discretisation error (about 1e-10 at the default transcription, docs/formulation.md).
"""

import pytest

from slipcop_ocp.config import from_dict
from slipcop_ocp.sweep.families import FamilyProblem, corrected_values, with_fixed_apex_cop_speed
from slipcop_ocp.sweep.table import FAMILY_QUANTITIES


@pytest.mark.parametrize("shift", [0.0, -0.05], ids=["table1", "faster"])
def test_corrected_values_are_the_judged_gaits(table1_gaits, table1_solvers, shift):
    lab = table1_gaits["slipcop_mu1"]
    solver = table1_solvers["slipcop_mu1"]
    cfg = from_dict(lab.config)
    fd = lab.cop_speed_apex - shift
    problem = FamilyProblem(with_fixed_apex_cop_speed(cfg, fd), "cop.apex_speed", solver)
    gait = solver.solve(problem.config_at(fd), warm_start=lab.warm_start) if shift else lab
    assert gait.converged
    u = problem.u_of(gait.warm_start["x"])
    cheap = corrected_values(problem, u, fd)
    judged = problem.gait(u, fd)
    assert judged.converged
    for _, name in FAMILY_QUANTITIES:
        if name in ("stiffness", "cop_speed_apex", "cop_speed_touchdown"):
            # the same point: equal to rounding
            assert cheap[name] == pytest.approx(getattr(judged, name), abs=1e-12), name
        else:
            # the metrics integrate and take peaks on samples of the trajectory, which
            # differ between the two (evenly spaced against the collocation points): the
            # metrics' stated accuracy for sampled peaks and integrals, 1e-5 relative
            # (docs/metrics.md), far below the differences between family members
            assert cheap[name] == pytest.approx(judged.metrics[name], rel=1e-5), name
