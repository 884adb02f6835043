"""The paper's COP claims against the whole family: rule reach on re-traced members (a
stand-in tracer with known members) (the expected verdicts follow from the numbers
written here, not from the code under test)."""

import csv

import pytest

from slipcop_ocp import experiment
from slipcop_ocp.family_claims import evaluate, markdown, read_families
from slipcop_ocp.sweep.table import FAMILY_COLUMNS

H = 1.7
D_EXP = experiment.cop_distance_m(H)  # 0.2584 m


def family(mu, v, **values):
    row = {c: "" for c in FAMILY_COLUMNS}
    row.update(model="slip_cop", mu=str(mu), direction="speed", apex_speed_mps=str(v),
               apex_speed=str(v / 9.81 ** 0.5), touchdown_angle_rad="1.33",
               cop_speed_lower_bound="0.0", cop_speed_upper_bound="1.0", status="family")
    row.update({k: str(x) for k, x in values.items()})
    return row


def _members(errors, ref, quantity="cop_distance_m", fd0=0.1, k0=12.0):
    """Family members with the given signed errors of ``quantity`` (D_COP within the foot
    unless the quantity is D_COP itself)."""
    out = []
    for i, e in enumerate(errors):
        m = dict(stiffness=k0 - 0.5 * i, cop_speed_apex=fd0 + 0.01 * i,
                 cop_speed_touchdown=fd0 + 0.01 * i, cop_speed_lower_bound=0.0,
                 cop_speed_upper_bound=1.0, cop_distance_m=0.9 * D_EXP)
        m[quantity] = ref * (1 + e)
        out.append(m)
    return out


@pytest.fixture
def sweep_dir(tmp_path):
    rows = [
        # mu = 1 at 0.75 m/s and mu = 0 at 1.4 m/s, one height each
        family(1, 0.75, family_id="m1", apex_height="0.99", rule_fd_r="0.1", rule_k="12"),
        family(0, 1.4, family_id="m0", apex_height="0.98", rule_fd_r="0.1", rule_k="12"),
        # a far speed with an empty family: ignored by the speed claims
        family(0, 2.1, family_id="e", status="empty"),
    ]
    with open(tmp_path / "families.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, FAMILY_COLUMNS)
        w.writeheader()
        w.writerows(rows)
    return tmp_path


def test_claims_trace_each_family_and_give_the_members_with_the_papers_value(sweep_dir):
    """The tracer stands in for the re-traced families: mu = 1 reaches -4 % D_COP between
    its members 0 and 1, mu = 0 never reaches 7 % (its members at -30 % to -20 %) and its
    swing/stance at 1.4 m/s is the paper's -55.17 %."""
    traced = []

    def tracer(config):
        traced.append((config.mu, config.apex.height))
        if config.mu == 1:
            return _members([-0.10, 0.0], D_EXP)
        return [dict(m, swing_stance_ratio=0.4 * (1 - 0.5517)) for m in
                _members([-0.30, -0.20], D_EXP)]

    base = {"raw": {"model": "slip"}, "source": "sweep_config.yaml"}
    entries = {e["id"]: e for e in evaluate(read_families(sweep_dir), H, base, tracer)}
    # one trace per family, shared by the claims at its grid point
    assert sorted(traced) == [(0, 0.98), (1, 0.99)]
    (d1,) = entries["family_dcop_075"]["per_family"]
    assert d1["reached"] is True
    (fd, k, target, lo, hi), = d1["crossings"]
    # within 0.5 points of -4 %: errors -4.5 % to -3.5 %, at 0.55-0.65 of the interval
    assert (lo, hi) == pytest.approx((0.1 + 0.01 * 0.55, 0.1 + 0.01 * 0.65))
    assert target == -0.04 and fd == pytest.approx(0.1 + 0.01 * 0.6)
    assert k == pytest.approx(12.0 - 0.5 * 0.6)
    (d0,) = entries["family_dcop_14"]["per_family"]
    assert d0["reached"] is False and d0["range"] == pytest.approx([-0.30, -0.20])
    (s0,) = entries["family_swing_stance_mu0"]["per_family"]
    assert s0["reached"] is True  # exactly the paper's -55.17 %
    # the claims a family cannot decide are there, marked
    assert entries["family_gamma_mean"]["reached"] is None
    assert entries["family_gamma_mean"]["note"].startswith("not testable")
    text = "\n".join(markdown(list(entries.values())))
    assert "## The paper's COP claims against the whole family" in text
    assert "| D_COP error 4 % at 0.75 m/s (mu = 1) | 0.750 m/s, y0 = 0.9900 |" in text
    assert "fd_r 0.1060 (within the rounding over 0.1055-0.1065), k 11.70 (-4.0 %)" in text


def test_a_speed_without_a_family_within_half_the_grid_spacing_is_said(tmp_path):
    rows = [family(1, 1.5, family_id="a"), family(1, 1.6, family_id="b")]
    with open(tmp_path / "families.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, FAMILY_COLUMNS)
        w.writeheader()
        w.writerows(rows)
    e = {x["id"]: x for x in evaluate(read_families(tmp_path), H)}["family_dcop_075"]
    assert e["per_family"] == [] and e["reached"] is None
    assert "half the grid spacing" in e["note"]


@pytest.mark.slow  # 6 s of solves; the family claims' own tests run by default
def test_a_config_reproduces_a_family_member_by_its_cop_distance():
    """cop.selection target_cop_distance: aimed at the D_COP of the Table 1 mu = 1 gait
    (apex COP speed 0.087, selected by fixed_apex_speed), both methods return that member,
    i.e. its apex COP speed 0.087 (an independent selection of the same gait); aimed at the
    paper's 0.152 h, both methods agree on the member that has it."""
    from conftest import TABLE1

    from slipcop_ocp import load_config, shoot, solve

    base = solve(load_config(TABLE1["slipcop_mu1"]))
    d = base.metrics["cop_distance_m"]
    for target, fd in ((d, 0.087), (D_EXP, None)):
        cfg = load_config(TABLE1["slipcop_mu1"], ["cop.selection=target_cop_distance",
                                                  f"cop.target_cop_distance_m={target!r}"])
        a, b = solve(cfg), shoot(cfg)
        assert a.converged and b.converged
        # IPOPT stops about 1e-9 from the optimum in D_COP (tol 1e-10 on a scaled error)
        assert a.metrics["cop_distance_m"] == pytest.approx(target, abs=1e-7)
        assert b.metrics["cop_distance_m"] == pytest.approx(target, abs=1e-7)
        assert a.cop_speed_apex == pytest.approx(b.cop_speed_apex, abs=1e-6)
        if fd is not None:
            assert a.cop_speed_apex == pytest.approx(fd, abs=1e-6)
