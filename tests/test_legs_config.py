"""The per-leg config keys (``legs.left.*``): defaults change nothing, values are checked."""

import pytest
from conftest import TABLE1

from slipcop_ocp.config import ConfigError, load_config


def test_default_legs_are_the_step_problem():
    cfg = load_config(TABLE1["slipcop_mu1"])
    assert not cfg.stride
    assert cfg.left_touchdown_angle_rad == cfg.touchdown_angle_rad
    assert cfg.left_mu == cfg.mu and cfg.left_cop_bounds == tuple(cfg.cop_bounds)


@pytest.mark.parametrize("override", ["legs.left.stiffness_scale=0.8",
                                      "legs.left.touchdown_angle_deg=75",
                                      "legs.left.mu=0", "legs.left.cop_upper_bound=0.5"],
                         ids=["scale", "angle", "mu", "cop_bound"])
def test_a_differing_leg_makes_a_stride(override):
    assert load_config(TABLE1["slipcop_mu1"], [override]).stride


def test_equal_values_given_explicitly_are_still_a_step():
    cfg = load_config(TABLE1["slipcop_mu1"], ["legs.left.stiffness_scale=1",
                                               "legs.left.mu=1",
                                               "legs.left.touchdown_angle_deg=76.33"])
    assert not cfg.stride


@pytest.mark.parametrize("override,key", [
    ("legs.left.stiffness_scale=0", "legs.left.stiffness_scale"),
    ("legs.left.stiffness_scale=-0.5", "legs.left.stiffness_scale"),
    ("legs.left.stiffness_scale=2.5", "legs.left.stiffness_scale"),
    ("legs.left.stiffness_scale=.nan", "legs.left.stiffness_scale"),
    ("legs.left.stiffness_scale=.inf", "legs.left.stiffness_scale"),
    ("legs.left.stiffness_scale=soft", "legs.left.stiffness_scale"),
    ("legs.left.mu=2", "legs.left.mu"),
    ("legs.left.touchdown_angle_deg=90", "legs.left.touchdown_angle_deg"),
    ("legs.left.touchdown_angle_deg=85", "legs.left.touchdown_angle_deg"),
    ("legs.left.cop_lower_bound=-1", "legs.left.cop_lower_bound"),
    ("legs.left.knee=1", "legs.left.knee"),
], ids=["zero", "negative", "above2", "nan", "inf", "string", "mu2", "angle90",
        "angle_above_apex", "cop_negative", "unknown"])
def test_bad_leg_values_are_refused_with_their_key(override, key):
    with pytest.raises(ConfigError) as err:
        load_config(TABLE1["slipcop_mu1"], [override])
    assert err.value.key == key


def test_slip_refuses_a_left_cop_mode():
    with pytest.raises(ConfigError, match="legs.left.mu"):
        load_config(TABLE1["slip"], ["legs.left.mu=0"])
