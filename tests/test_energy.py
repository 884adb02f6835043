"""A fixed apex energy (``apex.energy``) and the Geyer et al. (2006) style map built on it
(issue 19, item 5).

The speed that follows the height is checked against the identity that defines it,
``xd^2/2 + y = E``; a fold of the map's curve and a stiffness maximum of one of its lines
against the independent integration of ``tests/asymmetric_step.py`` (scipy, none of the
package's code): two symmetric gaits on one side, none on the other.
"""

import math

import numpy as np
import pytest
from asymmetric_step import periodicity
from scipy.optimize import minimize_scalar

from slipcop_ocp.branches.parameters import ParameterMap
from slipcop_ocp.cli import main
from slipcop_ocp.codim2.boundary import boundary
from slipcop_ocp.codim2.energy_map import energy_map, map_line
from slipcop_ocp.config import ConfigError, load_config
from slipcop_ocp.result import load_result

CONFIG = "configs/geyer_energy.yaml"
ENERGY = 1.045  # the config's apex.energy: Geyer et al.'s 820 J / (80 kg 9.81 m/s^2 1 m)
THETA = 70.0  # the config's touchdown angle
# offsets of the independent checks: the reference's symmetric residual x - f_l changes by
# ~6e-4 per 1e-4 of height at the fold (measured), and by ~8e-5 per 1e-3 of stiffness at
# the stiffness maximum; both far above its integration error (rtol 1e-11)
DY, DK = 1e-4, 1e-3


def speed_of(height, energy=ENERGY):
    """The apex speed of the energy at the height: xd^2/2 + y = E."""
    return math.sqrt(2.0 * (energy - height))


def symmetric_residual(k, height, theta=THETA):
    """``x - f_l`` at the next apex from an apex above the foot at the fixed energy (the
    independent integration): 0 for a symmetric gait."""
    return periodicity(k, 0.0, speed_of(height), height, theta)[0]


def test_the_apex_speed_follows_the_height_at_a_fixed_energy():
    for y in (0.97, 0.98, 0.995):
        cfg = load_config(CONFIG, [f"apex.height={y}"])
        assert cfg.apex.energy == ENERGY
        assert abs(cfg.apex.speed ** 2 / 2 + cfg.apex.height - ENERGY) < 1e-15
        moved = load_config(CONFIG).with_apex(height=y)  # a copy at another height
        assert moved.apex.speed == pytest.approx(speed_of(y), abs=1e-15)
    cfg = load_config(CONFIG)
    v = cfg.apex.speed
    # d xd / d y = -1 / xd and d xd / d E = 1 / xd (from xd^2/2 = E - y), through the
    # continuation's parameter map; the touchdown angle leaves the speed
    for key, slope in (("apex.height", -1 / v), ("apex.energy", 1 / v),
                       ("touchdown_angle_deg", 0.0)):
        pm = ParameterMap(cfg, key)
        value, d = pm.values(pm.value())["apex_speed"]
        assert value == pytest.approx(v, abs=1e-15) and d == pytest.approx(slope, rel=1e-12)
        at = pm.config_at(pm.value() + 0.004)
        e = ENERGY + 0.004 * (key == "apex.energy")
        assert at.apex.speed ** 2 / 2 + at.apex.height == pytest.approx(e, abs=1e-14)
    # a config without apex.energy continued in it starts at its own xd^2/2 + y
    table1 = load_config("configs/table1_slip.yaml")
    assert ParameterMap(table1, "apex.energy").value() == 0.335 ** 2 / 2 + 0.986
    with pytest.raises(ConfigError, match="apex.speed with apex.energy"):
        ParameterMap(cfg, "apex.speed")


@pytest.mark.parametrize("argv, key", [
    (["solve", CONFIG, "--set", "apex.speed=0.3"], "apex.energy"),
    (["solve", CONFIG, "--set", "apex.energy=0.97"], "apex.energy"),
    (["solve", CONFIG, "--set", "apex.energy=fast"], "apex.energy"),
    (["continue", CONFIG, "--parameter", "apex.speed", "--range", "0.2", "0.4",
      "--no-progress"], "--parameter"),
], ids=["with-speed", "below-height", "not-a-number", "speed-branch"])
def test_bad_energy_input_exits_2_naming_the_key(tmp_path, capsys, argv, key):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"key '{key}'" in err and "Traceback" not in err
    assert not out.exists()


def test_the_map_needs_a_fixed_energy():
    with pytest.raises(ConfigError, match="apex.energy"):
        energy_map(load_config("configs/table1_slip.yaml"), (70.0, 72.0), (), seed_angle=76.33,
                   seed_height=0.986, seed_k=28.67)


def test_a_solved_gait_at_fixed_energy_records_and_reloads_its_energy(tmp_path):
    out = tmp_path / "gait"
    assert main(["solve", CONFIG, "--out", str(out)]) == 0
    gait = load_result(out)  # its config records both the energy and the speed it set
    assert gait.config["apex"]["energy"] == ENERGY
    assert gait.config["apex"]["speed"] == pytest.approx(speed_of(0.98), abs=1e-15)
    # the independent integration closes the gait at the solved stiffness
    assert abs(symmetric_residual(float(gait.stiffness), 0.98)) < 1e-6


def test_a_fold_at_fixed_energy_is_a_fold_of_the_independent_integration():
    curve = boundary(load_config(CONFIG), "apex.height", "touchdown_angle_deg", 69.95, 70.05,
                     direction="down", search=(0.95, 0.9999))
    assert {r["gait_status"] for r in curve.rows} == {"converged"}
    r = curve.rows[-1]  # the far end, theta0 = 70.05
    theta, y, k = r["second_value"], r["first_value"], r["stiffness"]
    assert theta == 70.05
    # above the fold height two symmetric gaits either side of k (the residual changes
    # sign twice), below it none near k
    above = [symmetric_residual(kk, y + DY, theta) for kk in (k - 1.5, k, k + 1.5)]
    assert above[0] > 0 and above[1] < 0 and above[2] > 0, above
    low = minimize_scalar(lambda kk: symmetric_residual(kk, y - DY, theta),
                          bounds=(k - 1.5, k + 1.5), method="bounded", options={"xatol": 1e-3})
    assert low.fun > 1e-4, low


def test_a_stiffness_maximum_is_where_the_family_folds_in_k():
    line = map_line(load_config(CONFIG), THETA, 0.98, 19.7, monitored=False)
    (top,) = line.extrema
    assert top.kind == "max" and top.residual_norm < 1e-9
    assert top.stiffness == pytest.approx(line.stiffness.max(), abs=0.05)
    y, k = top.lam, top.stiffness
    # the independent integration at fixed k, the height unknown: two symmetric gaits
    # just below the maximum stiffness (either side of its height), none just above
    below = [symmetric_residual(k - DK, yy) for yy in (y - 3e-4, y, y + 3e-4)]
    assert below[0] < 0 and below[1] > 0 and below[2] < 0, below
    high = minimize_scalar(lambda yy: -symmetric_residual(k + DK, yy),
                           bounds=(y - 5e-4, y + 5e-4), method="bounded",
                           options={"xatol": 1e-6})
    assert -high.fun < -2e-5, high


@pytest.mark.slow
def test_the_map_agrees_with_direct_solves():
    cfg = load_config(CONFIG)
    m = energy_map(cfg, (60.0, 80.0), (62.0, 66.0, 70.0, 74.0, 76.0), seed_angle=THETA,
                   seed_height=0.98, seed_k=19.7, probe_heights=(0.975, 0.985, 0.995))
    assert {r["gait_status"] for r in m.fold.rows} == {"converged"}
    assert min(r["second_value"] for r in m.fold.rows) == 60.0  # both arms reach 60 deg
    for line in m.lines:
        assert line.seed_status == "converged" and len(line.extrema) == 1, line.theta0_deg
        assert line.extrema[0].residual_norm < 1e-9
        # the line covers k from its highest apex height up to its maximum
        top = line.stiffness[np.argmax(line.heights)]
        assert top < line.extrema[0].stiffness
        # its stable stretch is bounded by located stability changes of the line
        lo, hi = line.stable_range()
        changes = [s["stiffness"] for s in line.specials if s["special"] != "fold"]
        assert min(changes) <= lo + 1e-9 and max(changes) >= hi - 1e-9, line.theta0_deg
    found = [p for p in m.probes if p["where"]]
    assert found and all(p["where"] in ("on_line", "below_lower_fold") for p in found)
    for p in found:  # each found gait closes in the independent integration
        assert abs(symmetric_residual(p["stiffness"], p["height"], p["theta0_deg"])) < 1e-6
