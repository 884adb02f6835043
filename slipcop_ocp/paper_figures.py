"""The paper's result figures (Figs. 4-6) for this package's gaits, and the stride sweep's.

The figure of a single gait is :mod:`slipcop_ocp.gait_figure`.

Each function takes data (gaits, or columns of ``sweep.csv`` as arrays) and returns
a matplotlib Figure; none calls ``plt.show()``. Model colours are the same in every
figure. :mod:`slipcop_ocp.report` gathers the data and saves the figures.
"""

from __future__ import annotations

import matplotlib

matplotlib.use(matplotlib.get_backend())  # respect MPLBACKEND; never force a GUI
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from .metrics import ERROR_METRICS, stride  # noqa: E402
from .walking_domain import SPEED_CLASSES_MPS  # noqa: E402

MODEL_LABELS = ("SLIP", "SLIP_COP, mu = 0", "SLIP_COP, mu = 1")
MODEL_COLORS = dict(zip(MODEL_LABELS, ("tab:blue", "tab:orange", "tab:green")))
MODEL_MARKERS = dict(zip(MODEL_LABELS, ("o", "s", "^")))
WIDTH_IN = 10.0  # page width at 100 dpi in the report


def model_label(model: str, mu) -> str:
    """``"SLIP"`` or ``"SLIP_COP, mu = <mu>"``."""
    return "SLIP" if model == "slip" else f"SLIP_COP, mu = {int(mu)}"


def _color(label):
    return MODEL_COLORS.get(label, "0.3")


def _shared_legend(fig, axes, ncol: int) -> dict:
    """One legend below all panels, each label once (the first panel's handle for it);
    returns ``{label: handle}`` (empty: no legend drawn)."""
    handles = {}
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    if handles:
        fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                   ncol=ncol, fontsize="x-small")
    return handles


def _conditions_title(gaits, what: str) -> str:
    """A title naming the conditions of the gaits passed in: one set if they share it,
    else one per gait."""
    conds = [(g.apex_speed, g.apex_height, np.degrees(g.touchdown_angle_rad)) for g in gaits]
    if not conds:
        return f"no gaits ({what})"
    texts = [f"apex speed {v:g}, apex height {y:g}, theta0 = {td:.2f} deg" for v, y, td in conds]
    if len(set(texts)) == 1:
        return f"Gaits at {texts[0]} (non-dimensional), {what}"
    return f"Gaits at {'; '.join(texts)}, {what}"


def fig4_gaits(gaits: dict):
    """Fig. 4 analogue: GRF per leg, COP speed and COM path over one stride.

    Parameters
    ----------
    gaits : dict
        ``{model label: GaitResult}`` (e.g. the Table 1 gaits).

    Returns
    -------
    matplotlib.figure.Figure
        (a) vertical and (b) fore-aft GRF of each leg, (c) COP speed of each leg,
        (d) COM path; non-dimensional units. Solid: the leg in stance at the first
        apex; dashed: the other leg.
    """
    fig, axes = plt.subplots(2, 2, figsize=(WIDTH_IN, 7.5), layout="constrained")
    ax_fy, ax_fx, ax_cop, ax_com = axes.ravel()
    for label, g in gaits.items():
        s = stride(g, refine=2)
        c = _color(label)
        for leg, ls in (("A", "-"), ("B", "--")):
            ax_fy.plot(s["t"], s[f"Fy_{leg}"], color=c, ls=ls)
            ax_fx.plot(s["t"], s[f"Fx_{leg}"], color=c, ls=ls)
            ax_cop.plot(s["t"], s[f"fd_{leg}"], color=c, ls=ls)
        ax_com.plot(s["x"], s["y"], color=c, label=f"{label} (k = {g.stiffness:.2f})")
    ax_fy.set(xlabel="time from apex [sqrt(L0/g)]", ylabel="vertical GRF [body weights]",
              title="(a) vertical GRF per leg")
    ax_fx.set(xlabel="time from apex [sqrt(L0/g)]", ylabel="fore-aft GRF [body weights]",
              title="(b) horizontal GRF per leg")
    ax_cop.set(xlabel="time from apex [sqrt(L0/g)]", ylabel="COP speed [sqrt(g L0)]",
               title="(c) COP speed per leg (SLIP: 0)")
    ax_com.set(xlabel="COM x [L0]", ylabel="COM y [L0]", title="(d) COM path over a stride")
    ax_fx.axhline(0.0, color="0.6", lw=0.8)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    handles, _ = ax_com.get_legend_handles_labels()
    handles += [Line2D([], [], color="0.3", ls="-", label="leg in stance at the first apex"),
                Line2D([], [], color="0.3", ls="--", label="other leg")]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize="small")
    fig.suptitle(_conditions_title(gaits.values(), "one stride"))
    return fig


FIG5_PANELS = (
    ("stiffness", "relative stiffness k L0/(m g) [-]", "(a) stiffness"),
    ("com_amplitude_m", "COM amplitude [m]", "(b) vertical COM excursion"),
    ("step_length_m", "step length [m]", "(c) step length"),
    ("cadence_spm", "cadence [steps/min]", "(d) cadence"),
    ("stride_length_m", "stride length [m]", "(e) stride length"),
    ("swing_stance_ratio", "swing / stance [-]", "(f) swing/stance ratio"),
)


def fig5_apex_height(lines: dict, apex_speed: float, note: str | None = None,
                     continued: dict | None = None):
    """Fig. 5 analogue: gait variables against apex height at one apex speed.

    Parameters
    ----------
    lines : dict
        ``{curve label: {"apex_height": array, <column>: array, ...}}`` with the
        columns of :data:`FIG5_PANELS` (converged gaits of the sweep's height lines,
        sorted by apex height): drawn as markers.
    apex_speed : float
        Non-dimensional apex speed of the lines (for the title).
    note : str, optional
        The title's note when there is no data (the report omits the figure then).
    continued : dict, optional
        ``{model label: {"apex_height": array, <column>: array, "interval": (lo, 1)}}``:
        the height branches continued to the ends of the interval, drawn as lines, the
        interval's ends as vertical dotted lines.
    """
    continued = continued or {}
    fig, axes = plt.subplots(2, 3, figsize=(WIDTH_IN, 6.5), layout="constrained")
    for ax, (col, ylabel, title) in zip(axes.ravel(), FIG5_PANELS):
        for label, d in continued.items():
            ax.plot(d["apex_height"], d[col], color=_color(label), lw=1.4,
                    label=f"{label}: height branch of its Table 1 gait")
            for end in d.get("interval", ()):
                ax.axvline(end, color="0.6", ls=":", lw=0.8)
        for label, d in lines.items():
            model = label.split(" [")[0]
            ax.plot(d["apex_height"], d[col], ls="none", color=_color(model),
                    marker=MODEL_MARKERS.get(model, "o"), ms=4, mfc="none",
                    label=f"{label}: sweep height line")
        if col == "swing_stance_ratio":
            ax.axhline(0.4, color="0.4", ls="--", lw=0.8, label="human walking, about 0.4")
        ax.set(xlabel="apex height y0 / L0 [-]", ylabel=ylabel, title=title)
        ax.grid(alpha=0.3)
    handles = _shared_legend(fig, axes, ncol=2)
    title = _fig5_title(lines or continued, apex_speed)
    if continued:
        lo = min(d["interval"][0] for d in continued.values() if "interval" in d)
        title += f"\ndotted: the ends of the paper's interval (sin theta0, 1) = ({lo:.4f}, 1)"
    fig.suptitle(title if handles or not note else f"{title}\n{note}")
    return fig


def _fig5_title(lines, apex_speed):
    """The conditions of the height lines as their rows give them (speed in both units,
    theta0), lengths in m, times in s."""
    mps = [float(d["apex_speed_mps"][0]) for d in lines.values()
           if len(d.get("apex_speed_mps", ())) and np.isfinite(d["apex_speed_mps"][0])]
    td = sorted({round(float(np.degrees(x)), 2) for d in lines.values()
                 for x in d.get("touchdown_angle_rad", ()) if np.isfinite(x)})
    text = f"Gait variables against apex height\nat apex speed {apex_speed:g} sqrt(g L0)"
    if mps:
        text += f" = {mps[0]:.2f} m/s"
    if td:
        text += ", theta0 = " + ", ".join(f"{t:.2f}" for t in td) + " deg"
    return text + " (lengths in m, L0 = 1 m as in the paper)"


def shade_speed_classes(ax, classes=SPEED_CLASSES_MPS):
    """Shade the paper's walking-speed classes (m/s) on an axis with speed on x."""
    for i, (name, lo, hi) in enumerate(classes):
        ax.axvspan(lo, hi, color="0.88" if i % 2 == 0 else "0.95", zorder=0, lw=0)
        ax.text((lo + hi) / 2, 0.98, name, transform=ax.get_xaxis_transform(),
                ha="center", va="top", fontsize=7, color="0.35")


# SLIP's errors that follow from its fixed pivot, whatever the gait: no COP travel or
# speed (error -100 %) and gamma = 1 (error 1/1.8 - 1). Shown as a label, not as a curve,
# when the data are constant as the construction says.
SLIP_BY_CONSTRUCTION = {
    "cop_mean_speed_rel_error": "SLIP: {:.0f} % by construction (fixed COP)",
    "cop_distance_rel_error": "SLIP: {:.0f} % by construction (fixed COP)",
    "vpp_factor_rel_error": "SLIP: {:.0f} % by construction (gamma = 1)",
}
BRANCH_STYLES = ("-", "--", ":", "-.")


def fig6_errors(means: dict):
    """Fig. 6 analogue: the mean signed model-experiment error against walking speed, one
    curve per gait family (model, branch and side of its folds; never pooled), the band
    the least to largest error of the family's gaits at each speed.

    Parameters
    ----------
    means : dict
        ``{family label: {"model": model label, "apex_speed_mps": array, <error metric>:
        array of mean signed relative errors (fractions), <metric>_min, <metric>_max:
        arrays}}`` for the metrics of :data:`~slipcop_ocp.metrics.ERROR_METRICS` (from
        :func:`slipcop_ocp.report.mean_errors_by_speed`).
    """
    fig, axes = plt.subplots(2, 3, figsize=(WIDTH_IN, 8.4), layout="constrained")
    lo = min(c[1] for c in SPEED_CLASSES_MPS)
    hi = max(c[2] for c in SPEED_CLASSES_MPS)
    styles, seen = {}, {}
    for curve, d in means.items():
        model = d.get("model", curve.split(" [")[0])
        styles[curve] = BRANCH_STYLES[seen.get(model, 0) % len(BRANCH_STYLES)]
        seen[model] = seen.get(model, 0) + 1
    for ax, (key, title) in zip(axes.ravel(), ERROR_METRICS):
        notes, ys = [], [0.0]
        for curve, d in means.items():
            model = d.get("model", curve.split(" [")[0])
            v = 100 * np.asarray(d[key], float)
            x = np.asarray(d["apex_speed_mps"], float)
            if (model == "SLIP" and key in SLIP_BY_CONSTRUCTION and np.isfinite(v).all()
                    and len(v) and np.ptp(v) < 1e-6):
                notes.append(SLIP_BY_CONSTRUCTION[key].format(v[0]))
                ax.plot(x, v, color=_color(model), lw=0.8, ls=":", alpha=0.6)
                ys.append(float(v[0]))
                continue
            ax.plot(x, v, color=_color(model), ls=styles[curve],
                    marker=MODEL_MARKERS.get(model, "o"), ms=3.5, label=curve)
            if key + "_min" in d:
                vmin = 100 * np.asarray(d[key + "_min"], float)
                vmax = 100 * np.asarray(d[key + "_max"], float)
                ax.fill_between(x, vmin, vmax, color=_color(model), alpha=0.15, lw=0)
                ys += [float(np.nanmin(vmin)), float(np.nanmax(vmax))] \
                    if np.isfinite(vmin).any() else []
            if np.isfinite(v).any():
                ys += [float(np.nanmin(v)), float(np.nanmax(v))]
        bottom, top = min(ys), max(ys)
        pad = 0.18 * (top - bottom if top > bottom else 1.0)
        ax.set_ylim(bottom - 0.05 * pad, top + pad)  # headroom for the class names
        ax.axhline(0.0, color="0.3", lw=0.8)
        shade_speed_classes(ax)
        for i, text in enumerate(dict.fromkeys(notes)):  # once per text (SLIP's families)
            ax.text(0.03, 0.84 - 0.07 * i, text, transform=ax.transAxes, fontsize=7,
                    color=_color("SLIP"), bbox={"fc": "white", "ec": "none", "alpha": 0.8})
        ax.set(title=f"({'abcdef'[ERROR_METRICS.index((key, title))]}) {title}",
               ylabel="mean signed error [%]", xlim=(lo - 0.05, hi + 0.05),
               xlabel="apex speed [m/s]")
        ax.grid(alpha=0.3)
    _shared_legend(fig, axes, ncol=1)
    fig.suptitle("Mean signed error (model - human) / human (eqs 7-10) per apex speed and "
                 "gait family;\nband: least to largest error of the family's gaits at the "
                 "speed (all apex heights)")
    return fig


__all__ = ["fig4_gaits", "fig5_apex_height", "fig6_errors", "model_label",
           "shade_speed_classes", "MODEL_LABELS", "MODEL_COLORS", "FIG5_PANELS",
           "SLIP_BY_CONSTRUCTION"]


#: the per-leg quantities and symmetry indices of the stride-sweep figure (sweep.csv columns)
STRIDE_PANELS = (("step_length_m", "step length [m]"), ("stance_time_s", "stance time [s]"))


def stride_legs_figure(curves: dict):
    """Stride sweeps (unequal legs): per-leg step length and stance time (right solid,
    left dashed) and their symmetry indices against walking speed, one colour per model.

    Parameters
    ----------
    curves : dict
        ``{curve label: (model label, rows)}``: converged stride rows of ``sweep.csv``
        (numbers as floats) sorted by walking speed.

    Returns the Figure (never shows it).
    """
    fig = plt.figure(figsize=(WIDTH_IN, 7), layout="constrained")
    axes = fig.subplots(2, len(STRIDE_PANELS), squeeze=False)
    handles = []
    for curve, (label, rows) in curves.items():
        v = np.array([r["walking_speed_mps"] for r in rows], float)
        color, marker = _color(label), MODEL_MARKERS.get(label, "o")
        for j, (m, title) in enumerate(STRIDE_PANELS):
            for side, style in (("right", "-"), ("left", "--")):
                y = np.array([r.get(f"{m}_{side}") for r in rows], float)
                axes[0, j].plot(v, y, style, color=color, marker=marker, ms=4)
            si = np.array([r.get(f"si_{m}") for r in rows], float)
            axes[1, j].plot(v, si, "-", color=color, marker=marker, ms=4)
            axes[0, j].set_title(f"per leg: {title}")
            axes[1, j].set_title(f"symmetry index 2|R - L|/(R + L): {title.split(' [')[0]}")
        handles.append(Line2D([], [], color=color, marker=marker, ms=4, label=curve))
    handles += [Line2D([], [], color="k", ls="-", label="right leg"),
                Line2D([], [], color="k", ls="--", label="left leg")]
    for ax in axes.ravel():
        ax.set_xlabel("walking speed [m/s]")
        ax.grid(alpha=0.3)
    if not curves:
        axes[0, 0].set_title("no converged stride rows in sweep.csv")
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    return fig
