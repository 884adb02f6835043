"""The model's gaits beside published measurements of human walking.

The reference is package data, ``slipcop_ocp/data/human_gait.json``: facts and numbers
from published papers, each with its citation and where it was read (docs/metrics.md,
"Human gait data"):

- Whittington & Thelen (2009), J Biomech Eng 131:011013, Table 1 (measured): walking
  speed, step length and cadence at 80, 100 and 120 % of the preferred speed;
- Keller et al. (1996), Clin Biomech 11:253: the maximum vertical GRF of walking at
  1.5 m/s, 1.2 body weights.

The file also lists what was looked for and not shipped because it could not be
confirmed (the separate first peak, mid-stance trough and second peak of the vertical
GRF). :func:`section` compares the sweep's gaits at the reference speeds (per model, at
the grid speed nearest each) and draws the vertical GRF of the Table 1 gaits against the
human values; it returns markdown lines, a figure and summary data for the report.
"""

from __future__ import annotations

import json
from importlib import resources

import matplotlib

matplotlib.use(matplotlib.get_backend())  # respect MPLBACKEND; never force a GUI
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .metrics import leg_stance, peak, scales_of, step_phases, step_work  # noqa: E402
from .paper_figures import MODEL_COLORS, MODEL_LABELS, WIDTH_IN  # noqa: E402

DATA_FILE = "human_gait.json"


def load_reference() -> dict:
    """The shipped reference tables (``slipcop_ocp/data/human_gait.json``)."""
    text = resources.files("slipcop_ocp").joinpath("data", DATA_FILE).read_text()
    return json.loads(text)


def citation(reference: dict, key: str) -> str:
    return reference["sources"][key]["citation"]


# -- the sweep's gaits at the reference speeds -----------------------------------------

def _step_rows(rows):
    return [r for r in rows if r.get("status") == "converged"
            and r.get("direction") != "height" and r.get("period") != "stride"
            and r.get("step_length_m") is not None]


def nearest_grid_speed(rows, speed_mps: float):
    """The apex speed (m/s) of the sweep grid nearest to ``speed_mps``, and its distance;
    None if the sweep has no converged speed-line gaits."""
    speeds = sorted({round(float(r["apex_speed_mps"]), 9) for r in _step_rows(rows)})
    if not speeds:
        return None
    best = min(speeds, key=lambda v: abs(v - speed_mps))
    return best, abs(best - speed_mps)


def _span(values):
    return [float(min(values)), float(max(values))] if values else None


def spatiotemporal(rows, reference: dict) -> list:
    """Per reference speed and model: the sweep's gaits at the nearest grid apex speed
    (all heights and COP rules of the model's speed lines), their ranges of step length,
    cadence and mean walking speed, the human mean and SD, and whether the human mean
    lies in the model's range widened by one human SD (``within_one_sd``)."""
    out = []
    step = _step_rows(rows)
    for ref in reference["spatiotemporal"]:
        near = nearest_grid_speed(rows, ref["walking_speed_mps"])
        for label in MODEL_LABELS:
            rec = {"model": label, "human_speed_mps": ref["walking_speed_mps"],
                   "speed_percent_preferred": ref["speed_percent_preferred"],
                   "human_step_length_m": ref["step_length_m"],
                   "human_step_length_sd_m": ref["step_length_sd_m"],
                   "human_cadence_steps_per_s": ref["cadence_steps_per_s"],
                   "human_cadence_sd_steps_per_s": ref["cadence_sd_steps_per_s"],
                   "grid_apex_speed_mps": near[0] if near else None, "gaits": 0}
            at = [r for r in step if near and r["label"] == label
                  and abs(float(r["apex_speed_mps"]) - near[0]) < 1e-6]
            rec["gaits"] = len(at)
            rec["step_length_m"] = _span([float(r["step_length_m"]) for r in at])
            rec["cadence_steps_per_s"] = _span([float(r["cadence_spm"]) / 60 for r in at])
            rec["walking_speed_mps"] = _span([float(r["walking_speed_mps"]) for r in at])
            for q, h, sd in (("step_length_m", "human_step_length_m",
                              "human_step_length_sd_m"),
                             ("cadence_steps_per_s", "human_cadence_steps_per_s",
                              "human_cadence_sd_steps_per_s")):
                span = rec[q]
                rec[f"{q}_within_one_sd"] = (None if span is None else bool(
                    span[0] - rec[sd] <= rec[h] <= span[1] + rec[sd]))
                rec[f"{q}_ratio"] = (None if span is None
                                     else [span[0] / rec[h], span[1] / rec[h]])
            out.append(rec)
    return out


# -- vertical GRF of one gait -------------------------------------------------------------

def stance_vertical_grf(gait) -> tuple[np.ndarray, np.ndarray]:
    """One leg's vertical GRF over its complete stance: (fraction of stance, body weights)."""
    s = leg_stance(gait)
    keep = np.r_[True, np.diff(s.t) > 0]  # phase ends and starts are the same instant
    frac = (s.t[keep] - s.t[0]) / (s.t[-1] - s.t[0])
    return frac, s.Fy[keep]


def summed_vertical_grf(gait) -> tuple[np.ndarray, np.ndarray]:
    """Both legs' vertical GRF summed over one step, apex to apex: (fraction of the step,
    body weights). Over a periodic step its mean is 1 body weight (``ydd`` integrates
    to zero)."""
    phases = step_phases(gait)
    k = gait.stiffness
    t, total = [], []
    for ph in phases:
        fy = np.zeros_like(ph["t"])
        for leg in ph["stance"]:
            L = np.hypot(ph["x"] - ph[f"f_{leg}"], ph["y"])
            fy += k * (1.0 - L) * ph["y"] / L
        t.append(ph["t"])
        total.append(fy)
    t, total = np.concatenate(t), np.concatenate(total)
    keep = np.r_[True, np.diff(t) > 0]  # phase ends and starts are the same instant
    return (t[keep] - t[0]) / (t[-1] - t[0]), total[keep]


def grf_features(gait) -> dict:
    """The shape of one leg's vertical GRF: its local maxima (``humps``, in stance
    order, body weights), the lowest value between the first and last hump
    (``trough_bw``, None with one hump), the value at the stance's apex
    (``midstance_bw``, the COM above the COP) and the largest value (``peak_bw``)."""
    frac, fy = stance_vertical_grf(gait)
    inner = (fy[1:-1] > fy[:-2]) & (fy[1:-1] >= fy[2:])
    humps = [int(i) + 1 for i in np.flatnonzero(inner)]
    trough = (float(np.min(fy[humps[0]:humps[-1] + 1])) if len(humps) >= 2 else None)
    stance = leg_stance(gait)
    apex_frac = (stance.t[stance.apex] - stance.t[0]) / (stance.t[-1] - stance.t[0])
    apex = int(np.argmin(np.abs(frac - apex_frac)))
    # each hump refined by a parabola through its sample and the neighbours (metrics.peak)
    return {"humps_bw": [peak(frac[i - 1:i + 2], fy[i - 1:i + 2]) for i in humps],
            "humps_at_stance_fraction": [float(frac[i]) for i in humps],
            "trough_bw": trough, "midstance_bw": float(fy[apex]),
            "peak_bw": float(np.max(fy))}


def energetics(gait) -> dict:
    """Work per step in J/kg (:func:`slipcop_ocp.metrics.step_work`, ``g L0`` per
    kg), from the gait's own ``physical`` scales."""
    sc = scales_of(gait)
    w = step_work(gait)
    return {k: v * sc.gravity_mps2 * sc.leg_length_m for k, v in w.items()}


# -- the report section ---------------------------------------------------------------------

def figure(rows, table1: dict, reference: dict):
    """(a) step length and (b) cadence against walking speed, the sweep's gaits and the
    human means (SD bars); (c) one leg's vertical GRF over its stance and (d) both legs'
    summed over a step, for the Table 1 gaits, with the human peak."""
    fig, axes = plt.subplots(2, 2, figsize=(WIDTH_IN, 7.5), layout="constrained")
    ax_sl, ax_c, ax_leg, ax_sum = axes.ravel()
    step = _step_rows(rows)
    for label in MODEL_LABELS:
        at = [r for r in step if r["label"] == label]
        if at:
            v = [float(r["walking_speed_mps"]) for r in at]
            ax_sl.scatter(v, [float(r["step_length_m"]) for r in at], s=10,
                          color=MODEL_COLORS[label], label=label)
            ax_c.scatter(v, [float(r["cadence_spm"]) / 60 for r in at], s=10,
                         color=MODEL_COLORS[label], label=label)
    hum = reference["spatiotemporal"]
    for ax, q in ((ax_sl, "step_length"), (ax_c, "cadence")):
        key, sd = ((f"{q}_m", f"{q}_sd_m") if q == "step_length"
                   else (f"{q}_steps_per_s", f"{q}_sd_steps_per_s"))
        ax.errorbar([h["walking_speed_mps"] for h in hum], [h[key] for h in hum],
                    xerr=[h["walking_speed_sd_mps"] for h in hum],
                    yerr=[h[sd] for h in hum], fmt="D", color="k", capsize=3,
                    label="human, Whittington & Thelen 2009 (mean, SD)")
    ax_sl.set(xlabel="mean walking speed [m/s]", ylabel="step length [m]",
              title="(a) step length")
    ax_c.set(xlabel="mean walking speed [m/s]", ylabel="cadence [steps/s]",
             title="(b) cadence")
    ax_sl.legend(fontsize="small")
    for label, g in (table1 or {}).items():
        color = MODEL_COLORS.get(label, "0.3")
        frac, fy = stance_vertical_grf(g)
        ax_leg.plot(100 * frac, fy, color=color, label=f"{label} (Table 1, k = "
                    f"{g.stiffness:.2f})")
        frac, fy = summed_vertical_grf(g)
        ax_sum.plot(100 * frac, fy, color=color, label=label)
    for ref in reference["vertical_grf"]:  # one foot's maximum: panel (c) only
        ax_leg.axhline(ref["value_bw"], color="k", ls=":",
                       label=f"human peak {ref['value_bw']:g} BW at "
                       f"{ref['walking_speed_mps']:g} m/s (Keller et al. 1996)")
    for ax in (ax_leg, ax_sum):
        ax.axhline(1.0, color="0.6", lw=0.8)
    ax_leg.set(xlabel="% of one leg's stance (touchdown to lift-off)",
               ylabel="vertical GRF [body weights]",
               title="(c) one leg's vertical GRF over its stance")
    ax_sum.set(xlabel="% of the step (apex to apex)", ylabel="vertical GRF [body weights]",
               title="(d) both legs summed over a step (mean 1 BW)")
    ax_leg.legend(fontsize="small")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    fig.suptitle("The model's gaits beside human walking (sources in the caption)")
    return fig


def _span_text(span, digits=2):
    return "none" if span is None else f"{span[0]:.{digits}f}-{span[1]:.{digits}f}"


def section(rows, table1: dict, figure_file: str) -> tuple[list, object, dict]:
    """The report's section "Human walking": markdown lines (embedding ``figure_file``),
    the figure to save there, and the summary data."""
    ref = load_reference()
    comp = spatiotemporal(rows, ref)
    fig = figure(rows, table1, ref)
    feats = {label: grf_features(g) for label, g in (table1 or {}).items()}
    work = {label: energetics(g) for label, g in (table1 or {}).items()}
    src = ref["sources"]
    md = ["## Human walking: the model beside published measurements", "",
          f"References (package data `slipcop_ocp/data/{DATA_FILE}`, `slipcop-ocp help metrics`): "
          f"[W&T] {src['whittington2009']['citation']}, Table 1, measured values; [K] "
          f"{src['keller1996']['citation']}. Not shipped (not confirmed): "
          + "; ".join(n["what"] for n in ref["not_shipped"]) + ".", "",
          f"![Human walking]({figure_file})", "",
          "Figure: (a) step length and (b) cadence of the sweep's converged speed-line "
          "gaits against their mean walking speed, with the human means and SDs of [W&T]; "
          "(c) one leg's vertical GRF over its stance and (d) both legs' summed over a "
          "step for the Table 1 gaits; in (c) the human walking peak of one foot [K] "
          "(1.2 BW at 1.5 m/s).", "",
          "At the human speeds (the sweep's grid apex speed nearest each; all apex "
          "heights and COP rules of the model's speed lines):", "",
          "| human speed [m/s] | model | grid apex speed [m/s] | gaits | step length "
          "model [m] | human [m] | cadence model [steps/s] | human [steps/s] | within "
          "one human SD |", "|---|---|---|---|---|---|---|---|---|"]
    for c in comp:
        ok = [c["step_length_m_within_one_sd"], c["cadence_steps_per_s_within_one_sd"]]
        verdict = ("no gaits" if c["gaits"] == 0 else
                   f"step length {'yes' if ok[0] else 'no'}, cadence "
                   f"{'yes' if ok[1] else 'no'}")
        md.append(f"| {c['human_speed_mps']:.2f} | {c['model']} | "
                  f"{c['grid_apex_speed_mps'] or float('nan'):.3f} | {c['gaits']} | "
                  f"{_span_text(c['step_length_m'])} | {c['human_step_length_m']:.2f} "
                  f"({c['human_step_length_sd_m']:.2f}) | "
                  f"{_span_text(c['cadence_steps_per_s'])} | "
                  f"{c['human_cadence_steps_per_s']:.2f} "
                  f"({c['human_cadence_sd_steps_per_s']:.2f}) | {verdict} |")
    md += [""]
    with_gaits = [c for c in comp if c["gaits"]]
    texts = []
    for q, what in (("step_length_m", "step length"), ("cadence_steps_per_s", "cadence")):
        h, sd = (("human_step_length_m", "human_step_length_sd_m") if q == "step_length_m"
                 else ("human_cadence_steps_per_s", "human_cadence_sd_steps_per_s"))
        below = [c for c in with_gaits if c[q][1] < c[h] - c[sd]]
        above = [c for c in with_gaits if c[q][0] > c[h] + c[sd]]
        texts.append(f"{what}: in {len(below)} of the {len(with_gaits)} rows with gaits "
                     f"every gait's {what} is below the human mean minus one SD, in "
                     f"{len(above)} above the mean plus one SD")
    if with_gaits:
        md += ["Where the model differs (the table above): " + "; ".join(texts)
               + ". v = c s_l holds for both, so shorter steps at a speed come with a "
               "higher cadence.", ""]
    if feats:
        human = ref["vertical_grf"][0]
        human_peak, human_speed = human["value_bw"], human["walking_speed_mps"]
        md += ["Vertical GRF of one leg over its stance, Table 1 gaits (human walking: one "
               f"foot's maximum {human_peak:g} BW at {human_speed:g} m/s [K]; the "
               "separate human peak and trough values are not shipped, see above):", "",
               "| gait | humps [BW] | at % of stance | trough [BW] | at mid-stance [BW] | "
               "largest [BW] | largest / human peak |", "|---|---|---|---|---|---|---|"]
        for label, f in feats.items():
            md.append(f"| {label} | " + ", ".join(f"{h:.3f}" for h in f["humps_bw"])
                      + " | " + ", ".join(f"{100 * a:.0f}" for a in
                                          f["humps_at_stance_fraction"])
                      + f" | {'-' if f['trough_bw'] is None else format(f['trough_bw'], '.3f')}"
                      f" | {f['midstance_bw']:.3f} | {f['peak_bw']:.3f} | "
                      f"{f['peak_bw'] / human_peak:.2f} |")
        peaks = [f["peak_bw"] for f in feats.values()]
        mids = [f["midstance_bw"] for f in feats.values()]
        speeds = sorted({g.apex_speed * scales_of(g).speed_mps for g in table1.values()})
        md += ["", f"Where the model differs: its leg force peaks at {min(peaks):.2f}-"
               f"{max(peaks):.2f} BW, {100 * (1 - max(peaks) / human_peak):.0f}-"
               f"{100 * (1 - min(peaks) / human_peak):.0f} % below the human walking peak "
               f"(measured at {human_speed:g} m/s; these gaits are at "
               + ", ".join(f"{v:.2f}" for v in speeds) + " m/s, below the speeds of [K], "
               f"whose peak rises with speed from there), and falls to {min(mids):.2f}-"
               f"{max(mids):.2f} BW at mid-stance, where the COM passes over the foot."]
        md += ["", "Energetics of the Table 1 gaits (per step, J/kg; `slipcop-ocp help metrics`, "
               "\"Energetics\"): the work of each leg on the COM and of the translating "
               "COPs.", "",
               "| gait | trailing leg + | trailing leg - | leading leg + | leading leg - | "
               "COP + | COP - | COP net |", "|---|---|---|---|---|---|---|---|"]
        for label, w in work.items():
            md.append(f"| {label} | {w['trailing_positive']:.4f} | "
                      f"{w['trailing_negative']:.4f} | {w['leading_positive']:.4f} | "
                      f"{w['leading_negative']:.4f} | {w['cop_positive']:.4f} | "
                      f"{w['cop_negative']:.4f} | {w['cop_net']:.1e} |")
        md += ["", "The translating COP supplies no net energy over a step: it absorbs "
               "during the leading leg's braking what it returns in the trailing leg's "
               "push-off.", ""]
    summary = {"sources": {k: v["citation"] for k, v in src.items()},
               "not_shipped": ref["not_shipped"], "spatiotemporal": comp,
               "table1_vertical_grf": feats, "table1_work_jpkg": work}
    return md, fig, summary


__all__ = ["load_reference", "citation", "nearest_grid_speed", "spatiotemporal",
           "stance_vertical_grf", "summed_vertical_grf", "grf_features", "energetics",
           "figure", "section", "DATA_FILE"]
