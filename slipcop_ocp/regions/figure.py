"""The figure of a region map (``regions.png``): the plane of the two keys, where the
branch's gaits exist and where one is stable shaded (classified on a fine grid from the
curves and lines, no solve), the followed curves labelled by kind, the lines and their
located special points, the cells whose direct solve disagrees, and for an apex-speed
axis the paper's speed classes (in m/s, the non-dimensional speed on the top axis)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..branches.figure import PARAMETER_LABELS, SPECIAL_MARKERS, _model_text, marker_kind
from ..paper_figures import shade_speed_classes
from ..sweep.plan import speed_scale
from ..walking_domain import SPEED_CLASSES_MPS
from .cells import classify

SHADE_POINTS = (90, 60)  # the fine grid the shading is classified on
EXISTS_COLOR, STABLE_COLOR = "#9ecae1", "#31a354"
CURVE_STYLES = {"fold": ("tab:blue", "-", "curve of folds (existence boundary)"),
                "period_doubling": ("tab:purple", "--", "curve of period doublings (-1)"),
                "neimark_sacker": ("tab:brown", "-.", "curve of Neimark-Sacker points"),
                "branch_point": ("tab:olive", ":", "curve of +1 symmetry breakings")}


def _shading(region, xs, ys):
    lines, curves = region.paths()
    level = np.zeros((len(ys), len(xs)))
    for j, h in enumerate(ys):
        for i, v in enumerate(xs):
            c = classify(v, h, lines, curves)
            level[j, i] = 0 if c is None or not c.exists else (2 if c.stable else 1)
    return level


def region_figure(region):
    """The map's figure (module docstring); returns it."""
    (lo1, hi1), (lo2, hi2) = region.ranges
    speed = region.first == "apex.speed"
    scale = speed_scale(region.config) if speed else 1.0
    fig, ax = plt.subplots(figsize=(11, 6), layout="constrained")
    xs = np.linspace(lo1, hi1, SHADE_POINTS[0])
    ys = np.linspace(lo2, hi2, SHADE_POINTS[1])
    level = _shading(region, xs, ys)
    handles = []
    if speed:  # the classes in the plane's speeds (a label outside would upset the layout)
        shade_speed_classes(ax, [(name, max(lo, lo1 * scale), min(hi, hi1 * scale))
                                 for name, lo, hi in SPEED_CLASSES_MPS
                                 if hi > lo1 * scale and lo < hi1 * scale])
    ax.contourf(xs * scale, ys, level, levels=[0.5, 1.5, 2.5],
                colors=[EXISTS_COLOR, STABLE_COLOR], alpha=0.6, zorder=1)
    handles += [plt.Rectangle((0, 0), 1, 1, color=EXISTS_COLOR, alpha=0.6,
                              label="gaits exist (none known stable)"),
                plt.Rectangle((0, 0), 1, 1, color=STABLE_COLOR, alpha=0.6,
                              label="a stable gait exists")]
    for c in region.curves:
        if not c.ok:
            continue
        color, style, label = CURVE_STYLES.get(c.kind, ("black", "-.", f"curve of {c.kind}"))
        x = np.array([r["first_value"] for r in c.result.rows])
        y = np.array([r["second_value"] for r in c.result.rows])
        (h,) = ax.plot(x * scale, y, style, color=color, lw=2, zorder=3, label=label)
        if label not in [k.get_label() for k in handles]:
            handles.append(h)
    for line in region.lines:
        ax.axhline(line.second_value, color="0.4", ls=":", lw=0.8, zorder=2)
        for r, _ in line.specials():
            kind = marker_kind(r)
            marker, color, text = SPECIAL_MARKERS[kind]
            (h,) = ax.plot([r["parameter_value"] * scale], [line.second_value], marker,
                           color=color, ms=8, mew=1.5, ls="none", zorder=4, label=text)
            if text not in [k.get_label() for k in handles]:
                handles.append(h)
    handles.append(ax.plot([], [], ":", color="0.4", lw=0.8,
                           label="line (one-parameter branch)")[0])
    cells = [r for r in region.cells if r.get("agrees") in ("yes", "no")]
    for agrees, marker, color, text in (
            ("yes", ".", "black", "cell centre: direct solve agrees"),
            ("no", "x", "tab:red", "cell centre: direct solve disagrees")):
        at = [r for r in cells if r["agrees"] == agrees]
        if at:
            handles.append(ax.plot([r["first_value"] * scale for r in at],
                                   [r["second_value"] for r in at], marker, color=color,
                                   ms=4 if agrees == "yes" else 9, mew=2, ls="none",
                                   zorder=5, label=text)[0])
    ax.set_xlim(lo1 * scale, hi1 * scale)
    ax.set_ylim(lo2, hi2)
    ax.set_xlabel("walking speed at apex [m/s]" if speed
                  else PARAMETER_LABELS.get(region.first, region.first))
    ax.set_ylabel(PARAMETER_LABELS.get(region.second, region.second))
    if speed:
        top = ax.secondary_xaxis("top", functions=(lambda x: x / scale,
                                                   lambda x: x * scale))
        top.set_xlabel(PARAMETER_LABELS["apex.speed"])
    agree = sum(r["agrees"] == "yes" for r in cells)
    angle = region.config.touchdown_angle_deg
    fixed = "" if "touchdown_angle_deg" in (region.first, region.second) or \
        not isinstance(angle, float) else f", theta0 = {angle:g} deg"
    ax.set_title(f"{_model_text(region.config)}{fixed}: where the gaits of the config's "
                 f"branch exist and are stable\n({agree} of {len(cells)} cell centres "
                 "confirmed by a direct solve at the centre)", fontsize=10)
    fig.legend(handles=handles, loc="outside right center", fontsize=8)
    return fig
