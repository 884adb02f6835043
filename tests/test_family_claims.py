"""The paper's COP claims against the whole family: ranges, containment, the rule's member,
on a families table with known values (the expected verdicts follow from the numbers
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
               status="family")
    row.update({k: str(x) for k, x in values.items()})
    return row


@pytest.fixture
def sweep_dir(tmp_path):
    rows = [
        # mu = 1 at 0.75 m/s: D_COP from 0.95 to 1.10 of the experiment: 4 % (either sign)
        # is inside; the rule's member at +2 %
        family(1, 0.75, d_cop_m_min=0.95 * D_EXP, d_cop_m_max=1.10 * D_EXP,
               rule_d_cop_m=1.02 * D_EXP, gamma_min=1.5, gamma_max=1.6,
               swing_stance_min=0.2, swing_stance_max=0.3),
        # mu = 0 at 1.4 m/s: D_COP only from 1.10 to 1.20: neither +7 % nor -7 %
        family(0, 1.4, d_cop_m_min=1.10 * D_EXP, d_cop_m_max=1.20 * D_EXP,
               gamma_min=1.3, gamma_max=1.5, swing_stance_min=0.1, swing_stance_max=0.15),
        # a far speed with an empty family: ignored by the speed claims
        family(0, 2.1, status="empty"),
    ]
    with open(tmp_path / "families.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, FAMILY_COLUMNS)
        w.writeheader()
        w.writerows(rows)
    return tmp_path


def test_claims_use_the_family_range_and_say_whether_the_paper_is_inside(sweep_dir):
    entries = {e["id"]: e for e in evaluate(read_families(sweep_dir), H)}
    d1 = entries["family_dcop_075"]
    assert d1["range"] == pytest.approx([-0.05, 0.10])
    assert d1["inside"] is True
    assert d1["rule"] == pytest.approx([0.02, 0.02])
    d0 = entries["family_dcop_14"]
    assert d0["range"] == pytest.approx([0.10, 0.20])
    assert d0["inside"] is False
    g0 = entries["family_gamma_mu0"]  # over all speeds: 1.3-1.5 contains 1.44
    assert g0["range"] == pytest.approx([1.3, 1.5]) and g0["inside"] is True
    g1 = entries["family_gamma_mu1"]  # 1.5-1.6 does not
    assert g1["inside"] is False
    # swing/stance 0.1-0.15 at 1.4 m/s: errors -75 % to -62.5 %; -55.17 % is outside
    s0 = entries["family_swing_stance_mu0"]
    assert s0["range"] == pytest.approx([-0.75, -0.625]) and s0["inside"] is False
    text = "\n".join(markdown(list(entries.values())))
    assert "## The paper's COP claims against the whole family" in text
    assert "| D_COP error 4 % at 0.75 m/s (mu = 1) |" in text


def test_a_speed_without_a_family_within_half_the_grid_spacing_is_said(tmp_path):
    rows = [family(1, 1.5, d_cop_m_min=0.1, d_cop_m_max=0.3),
            family(1, 1.6, d_cop_m_min=0.1, d_cop_m_max=0.3)]
    with open(tmp_path / "families.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, FAMILY_COLUMNS)
        w.writeheader()
        w.writerows(rows)
    e = {x["id"]: x for x in evaluate(read_families(tmp_path), H)}["family_dcop_075"]
    assert e["range"] is None and e["inside"] is None
    assert "half the grid spacing" in e["note"]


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
