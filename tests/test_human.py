"""Human gait reference data (slipcop_ocp/data/human_gait.json) and slipcop_ocp.human."""

import numpy as np
import pytest
from conftest import ROOT

from slipcop_ocp import human
from slipcop_ocp.paper_figures import MODEL_LABELS

# Whittington & Thelen (2009), J Biomech Eng 131:011013, Table 1, rows "exp" (read at
# https://pmc.ncbi.nlm.nih.gov/articles/PMC2918273/table/T1): speed, step length, cadence
# and their SDs at 80 / 100 / 120 % of the preferred speed
WHITTINGTON_TABLE1 = [
    (80, 1.06, 0.11, 0.66, 0.05, 1.62, 0.16),
    (100, 1.35, 0.13, 0.74, 0.07, 1.83, 0.14),
    (120, 1.59, 0.14, 0.81, 0.06, 1.96, 0.16),
]


def test_shipped_values_are_the_published_ones():
    ref = human.load_reference()
    got = [(r["speed_percent_preferred"], r["walking_speed_mps"], r["walking_speed_sd_mps"],
            r["step_length_m"], r["step_length_sd_m"], r["cadence_steps_per_s"],
            r["cadence_sd_steps_per_s"]) for r in ref["spatiotemporal"]]
    assert got == WHITTINGTON_TABLE1
    # Keller et al. (1996), abstract: "F(z) increased linearly during walking and running
    # from 1.2 BW", walking from 1.5 m/s
    (grf,) = ref["vertical_grf"]
    assert (grf["value_bw"], grf["walking_speed_mps"]) == (1.2, 1.5)
    for row in ref["spatiotemporal"] + ref["vertical_grf"]:
        assert row["source"] in ref["sources"]
    for src in ref["sources"].values():
        assert src["citation"] and src["read_at"]
    assert ref["not_shipped"]  # what could not be confirmed is said, not dropped


def test_the_data_file_is_package_data():
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "data/*.json" in meta["tool"]["setuptools"]["package-data"]["slipcop_ocp"]
    assert (ROOT / "slipcop_ocp" / "data" / human.DATA_FILE).is_file()


def _row(label, speed_mps, step_m, cadence_spm):
    model, mu = ("slip", None) if label == "SLIP" else ("slip_cop", float(label[-1]))
    return {"status": "converged", "direction": "speed", "label": label, "model": model,
            "mu": mu, "apex_speed_mps": speed_mps, "step_length_m": step_m,
            "cadence_spm": cadence_spm, "walking_speed_mps": step_m * cadence_spm / 60}


def test_comparison_takes_the_nearest_grid_speed_and_can_fail():
    ref = human.load_reference()
    rows = [_row("SLIP", 1.0, 0.66, 97.2), _row("SLIP", 1.3, 0.40, 180.0),
            _row("SLIP_COP, mu = 1", 1.3, 0.74, 110.0)]
    comp = {(c["human_speed_mps"], c["model"]): c for c in human.spatiotemporal(rows, ref)}
    at_106 = comp[(1.06, "SLIP")]
    assert at_106["grid_apex_speed_mps"] == 1.0 and at_106["gaits"] == 1
    assert at_106["step_length_m_within_one_sd"] and at_106["cadence_steps_per_s_within_one_sd"]
    at_135 = comp[(1.35, "SLIP")]
    assert at_135["grid_apex_speed_mps"] == 1.3
    assert at_135["step_length_m_within_one_sd"] is False  # 0.40 m against 0.74 (0.07)
    assert at_135["cadence_steps_per_s_within_one_sd"] is False  # 3 against 1.83 (0.14)
    assert comp[(1.35, "SLIP_COP, mu = 0")]["gaits"] == 0
    assert comp[(1.35, "SLIP_COP, mu = 1")]["step_length_m_within_one_sd"] is True


@pytest.mark.parametrize("name", ["slip", "slipcop_mu0", "slipcop_mu1"])
def test_summed_vertical_grf_averages_one_body_weight(table1_gaits, name):
    """Over a periodic step the vertical impulse of both legs is the weight's: the mean
    of the summed vertical GRF is 1 BW. The trapezoidal rule on the refined trajectory
    errs by about 1e-5 here (measured), so 1e-4."""
    frac, fy = human.summed_vertical_grf(table1_gaits[name])
    assert np.trapezoid(fy, frac) == pytest.approx(1.0, abs=1e-4)


def test_grf_features_of_a_symmetric_stance(table1_gaits):
    """Each Table 1 gait's leg force is symmetric about the stance's apex (time
    reversal): two equal humps at mirrored times, the trough at mid-stance, where the
    COM is above the foot and the force is k (1 - y0)."""
    for g in table1_gaits.values():
        f = human.grf_features(g)
        assert len(f["humps_bw"]) == 2
        assert f["humps_bw"][0] == pytest.approx(f["humps_bw"][1], abs=1e-6)
        a, b = f["humps_at_stance_fraction"]
        assert a + b == pytest.approx(1.0, abs=5e-3)
        assert f["trough_bw"] == pytest.approx(f["midstance_bw"], abs=1e-9)
        assert f["midstance_bw"] == pytest.approx(g.stiffness * (1 - g.apex_height),
                                                  abs=1e-9)


def test_section_cites_its_sources_and_draws(table1_gaits):
    rows = [_row(label, 1.35, 0.5, 150.0) for label in MODEL_LABELS]
    gaits = dict(zip(MODEL_LABELS, table1_gaits.values()))
    md, fig, summary = human.section(rows, gaits, "fig.png")
    text = "\n".join(md)
    assert "Whittington" in text and "Keller" in text and "![Human walking](fig.png)" in text
    assert "Not shipped" in text
    assert len(fig.axes) == 4
    assert summary["table1_vertical_grf"].keys() == set(MODEL_LABELS)

