"""The gait cycle as data, and the full step with the apex offset free (issue 17).

The full step's gaits are checked against an independent event-driven integration
(``reference_step.full_step``: scipy ``solve_ivp`` with its own event functions and resets,
and ``fsolve`` on the apex offset and height): none of the package's simulation,
collocation or verification code is used for the reference.
"""

import numpy as np
import pytest
from conftest import csv_rows, run_cli
from reference_step import full_step, full_step_gait

from slipcop_ocp import cycle as cyc
from slipcop_ocp.config import ConfigError, load_config
from slipcop_ocp.result import load_result
from slipcop_ocp.shooting import ShootingSolver
from slipcop_ocp.solver import GaitSolver
from slipcop_ocp.verify import verify

SLIP = "configs/table1_slip.yaml"
# the conditions of issue 17: a SLIP speed past the branch point of the asymmetric gaits
CONDITIONS = ["apex.speed=0.366", "apex.height=0.986", "touchdown_angle_deg=76.33"]
# the reference integrates at rtol 1e-12; the collocation's discretisation error in k and
# a at the default transcription is below 1e-9 (measured: about 1e-11)
REFERENCE_TOL = 1e-8


def test_steps_have_two_segments_per_step_and_one_apex():
    for n in (1, 2, 3, 4):
        c = cyc.steps(n)
        assert c.n_segments == 2 * n + 1
        assert [s.end.kind for s in c.segments].count("apex") == 1
        assert [s.end.kind for s in c.segments].count("touchdown") == n
        assert c.relabelled == (n % 2 == 1)
        assert cyc.steps_of_period(c.period) == n
        # the stance legs alternate and every reset keeps the trailing leg first
        assert c.segments[0].stance == ("r",) and c.segments[-1].stance == (
            ("l",) if n % 2 else ("r",))
        for a, b in zip(c.segments, c.segments[1:]):
            if a.end.kind == "touchdown":
                assert b.stance == a.stance + (a.end.leg,)
            else:
                assert b.stance == a.stance[1:]
        assert c.segments[0].guard and not any(s.guard for s in c.segments[1:])
    assert cyc.half_step().closure == "symmetric_point"
    with pytest.raises(ValueError):
        cyc.steps_of_period("2_steps")


@pytest.fixture(scope="module")
def full_step_gaits(tmp_path_factory):
    """The asymmetric gait through the command line (saved, loaded, re-verified), the
    symmetric one through the Python API."""
    base = load_config(SLIP, CONDITIONS + ["gait.cycle=step"])
    out = tmp_path_factory.mktemp("full_step") / "asymmetric"
    sets = [a for s in CONDITIONS + ["gait.cycle=step", "gait.apex_offset_guess=-0.04"]
            for a in ("--set", s)]
    proc = run_cli("solve", SLIP, *sets, "--out", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    gaits = {-0.04: load_result(out)}
    cfg = load_config(SLIP, CONDITIONS + ["gait.cycle=step", "gait.apex_offset_guess=0"])
    gaits[0.0] = GaitSolver(base).solve(cfg)
    return base, gaits


def test_full_step_from_an_offset_finds_the_asymmetric_gait(full_step_gaits):
    base, gaits = full_step_gaits
    g = gaits[-0.04]
    assert g.status == "converged", g.failure
    assert g.period == "step" and abs(g.apex_offset) > 0.01
    assert g.verification["passed"] and verify(g)["passed"]  # as saved, re-verified
    k, a = full_step_gait(g.stiffness, g.apex_offset, base.apex.speed, base.apex.height,
                           base.touchdown_angle_rad)
    assert abs(a) > 0.01
    assert g.stiffness == pytest.approx(k, abs=REFERENCE_TOL)
    assert g.apex_offset == pytest.approx(a, abs=REFERENCE_TOL)
    # an asymmetric gait: single stance 1 and 2 differ, the apex speed returns
    T = g.phase_durations
    assert abs(T[0] - T[2]) > 0.01
    assert abs(full_step(k, a, base.apex.speed, base.apex.height,
                               base.touchdown_angle_rad)[1] - base.apex.speed) < 1e-9


def test_the_shooting_baseline_finds_the_same_asymmetric_gait(full_step_gaits):
    """Another method (event-driven DOP853 and Newton on the exact variational Jacobian)
    on the same cycle from the same offset: the same gait to 1e-8. The full step is
    ill-conditioned near the speed fold (condition number ~2e3), so the shooting
    integrates at rtol 1e-12 for this comparison (docs/shooting.md)."""
    _, gaits = full_step_gaits
    cfg = load_config(SLIP, CONDITIONS + ["gait.cycle=step", "gait.apex_offset_guess=-0.04",
                                          "shooting.rtol=1.0e-12", "shooting.atol=1.0e-14"])
    shot = ShootingSolver(cfg).solve(cfg)
    assert shot.converged, shot.failure
    assert shot.stiffness == pytest.approx(gaits[-0.04].stiffness, abs=1e-8)
    assert shot.apex_offset == pytest.approx(gaits[-0.04].apex_offset, abs=1e-8)


def test_full_step_from_zero_offset_is_the_symmetric_gait(full_step_gaits):
    base, gaits = full_step_gaits
    g = gaits[0.0]
    assert g.status == "converged", g.failure
    assert abs(g.apex_offset) < 1e-10
    assert g.phase_durations[0] == pytest.approx(g.phase_durations[2], abs=1e-9)
    half = GaitSolver(load_config(SLIP, CONDITIONS))
    symmetric = half.solve(load_config(SLIP, CONDITIONS))
    assert g.stiffness == pytest.approx(symmetric.stiffness, abs=REFERENCE_TOL)
    k, a = full_step_gait(g.stiffness, 0.0, base.apex.speed, base.apex.height,
                           base.touchdown_angle_rad)
    assert g.stiffness == pytest.approx(k, abs=REFERENCE_TOL) and abs(a) < 1e-9


def test_full_step_is_refused_where_its_rows_are_not_square(tmp_path):
    with pytest.raises(ConfigError, match="gait.cycle"):
        load_config("configs/table1_slipcop_mu1.yaml", ["gait.cycle=step"])
    with pytest.raises(ConfigError, match="gait.cycle"):
        load_config(SLIP, ["gait.cycle=step", "legs.left.stiffness_scale=0.8"])
    with pytest.raises(ConfigError, match="gait.apex_offset_guess"):
        load_config(SLIP, ["gait.cycle=step", "gait.apex_offset_guess=0.7"])
    assert np.isfinite(load_config(SLIP, ["gait.cycle=step"]).apex.speed)


def test_continue_follows_the_asymmetric_gaits_in_apex_speed(tmp_path):
    """``slipcop-ocp continue`` on the full step: the branch of asymmetric gaits through
    the solve above, its rows with their apex offset; every row converged is a verified
    gait (the judge re-simulates each), and the offset stays away from 0 (the branch does
    not fall back onto the symmetric gaits)."""
    out = tmp_path / "branch"
    sets = [a for s in CONDITIONS + ["gait.cycle=step", "gait.apex_offset_guess=-0.04"]
            for a in ("--set", s)]
    proc = run_cli("continue", SLIP, *sets, "--parameter", "apex.speed", "--range", "0.365",
                   "0.367", "--out", out, "--no-progress")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = csv_rows(out / "branch.csv")
    assert len(rows) >= 3 and all(r["gait_status"] == "converged" for r in rows)
    offsets = [float(r["apex_offset"]) for r in rows]
    assert max(offsets) < -0.01
    assert "stiffness_left" not in rows[0]


def test_a_sweep_of_full_steps_refuses_the_families():
    with pytest.raises(ConfigError, match="sweep.families"):
        load_config("configs/quick_sweep.yaml", ["gait.cycle=step", "sweep.families=true",
                                                 "sweep.models=[{model: slip}]"])
