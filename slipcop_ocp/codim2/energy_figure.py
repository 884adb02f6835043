"""The figure of a fixed-energy map (:func:`~slipcop_ocp.codim2.energy_map.energy_map`):
where the gaits are in (touchdown angle, apex height) and in (touchdown angle, stiffness)."""

from __future__ import annotations

import numpy as np

from ..branches.figure import SPECIAL_MARKERS, STIFFNESS_LABEL


def _edges(result):
    """Per line with an extremum: ``(theta0, k at the highest apex height, k max)``."""
    out = []
    for line in result.lines:
        if line.extrema and len(line.heights):
            top = int(np.argmax(line.heights))
            out.append((line.theta0_deg, line.stiffness[top],
                        max(e.stiffness for e in line.extrema)))
    return np.array(out).reshape(-1, 3)


def _stable_band(result):
    """Per line with stable points: ``(theta0, lowest, highest stable k)``."""
    out = [(ln.theta0_deg, *ln.stable_range()) for ln in result.lines if ln.stable_range()]
    return np.array(out).reshape(-1, 3)


def _line_key(special: dict) -> str:
    """The :data:`SPECIAL_MARKERS` key of a line's special point."""
    if special["special"] == "branch_point" and special["kind"] == "+1":
        return "branch_point +1"
    return special["special"]


def energy_map_figure(result):
    """Two panels. Left, (theta0, apex height): the curve of folds (the boundary of the
    region where the gaits exist in this plane), the lines of fixed theta0 (the branches
    in the apex height; their stable stretches thick) and the direct solves. Right,
    (theta0, k): the same lines and solves, the band the lines cover (between the
    stiffness at the highest apex height and the stiffness maximum of each line, joined
    between the lines), the band of their stable stretches, the maxima, the lines' special
    points (the stability changes) and the fold curve's image (interior to the band: the
    family passes its fold in height smoothly in k). Returns the figure."""
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13.5, 4.8), constrained_layout=True)
    fold = result.fold
    th, y, k = (fold.column(n) for n in ("second_value", "first_value", "stiffness"))
    ax.plot(th, y, "-", color="tab:blue", lw=1.6, label="curve of folds in apex height")
    bx.plot(th, k, "--", color="tab:blue", lw=1.2, label="fold gaits (image of the curve)")
    edges = _edges(result)
    if len(edges):
        bx.fill_between(edges[:, 0], edges[:, 1], edges[:, 2], color="0.88",
                        label="band covered by the lines")
        bx.plot(edges[:, 0], edges[:, 2], "^", color="tab:green", ms=7,
                label="stiffness maximum of a line")
    band = _stable_band(result)
    if len(band):
        bx.fill_between(band[:, 0], band[:, 1], band[:, 2], color="tab:green", alpha=0.35,
                        label="band of the stable stretches")
    for i, line in enumerate(result.lines):
        label = "line of fixed theta0 (branch in apex height)" if i == 0 else None
        x = np.full(len(line.heights), line.theta0_deg)
        ax.plot(x, line.heights, "-", color="0.35", lw=1.0, label=label)
        bx.plot(x, line.stiffness, "-", color="0.35", lw=1.0, label=label)
        stable = np.where(line.stable, 1.0, np.nan)  # breaks the line where unstable
        label = "stable stretch (Floquet multipliers)" if i == 0 else None
        ax.plot(x, line.heights * stable, "-", color="tab:green", lw=3.0, label=label)
        bx.plot(x, line.stiffness * stable, "-", color="tab:green", lw=3.0, label=label)
    shown = set()
    for line in result.lines:
        for sp in line.specials:
            key = _line_key(sp)
            if key == "fold":  # the fold curve's image marks them
                continue
            marker, color, text = SPECIAL_MARKERS[key]
            bx.plot([line.theta0_deg], [sp["stiffness"]], marker, color=color, ms=6,
                    ls="none", label=None if key in shown else text)
            shown.add(key)
    styles = {"on_line": ("o", "black", "direct solve, on the line"),
              "below_lower_fold": ("s", "tab:orange", "direct solve, lower family"),
              "off_line": ("D", "tab:red", "direct solve, off the line")}
    for where, (marker, color, text) in styles.items():
        pts = [p for p in result.probes if p["where"] == where]
        if pts:
            ax.plot([p["theta0_deg"] for p in pts], [p["height"] for p in pts], marker,
                    color=color, ms=4, ls="none", label=text, mfc="none")
            bx.plot([p["theta0_deg"] for p in pts], [p["stiffness"] for p in pts], marker,
                    color=color, ms=4, ls="none", label=text, mfc="none")
    none = [p for p in result.probes if not p["where"]]
    if none:
        ax.plot([p["theta0_deg"] for p in none], [p["height"] for p in none], "x",
                color="0.6", ms=4, ls="none", label="direct solve, no gait")
    grid = np.linspace(th.min(), th.max(), 50)
    ax.plot(grid, np.sin(np.radians(grid)), ":", color="0.4", lw=1.0,
            label="touchdown height sin(theta0)")
    for axis in (ax, bx):
        axis.set_xlabel("touchdown angle theta0 (deg)")
        axis.grid(alpha=0.3)
    ax.set_ylabel("apex height y / L0")
    bx.set_ylabel(STIFFNESS_LABEL)
    e = result.energy
    ax.set_title(f"SLIP at apex energy E = {e:g} m g L0: where gaits exist", fontsize=10)
    bx.set_title("the same gaits in (theta0, k) (Geyer et al. 2006 style)", fontsize=10)
    ax.legend(fontsize=7, loc="lower left")
    bx.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


__all__ = ["energy_map_figure"]
