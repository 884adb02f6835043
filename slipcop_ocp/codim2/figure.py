"""The figure of a curve of special points (``curve.png``): the curve in the plane of its
two keys, and the stiffness along it."""

from __future__ import annotations

import numpy as np

from ..branches.figure import PARAMETER_LABELS, SPECIAL_MARKERS, STIFFNESS_LABEL, _model_text

#: {kind: (one, many)}: how the figure names a curve's special points
KIND_NAMES = {"fold": ("fold", "folds"), "period_doubling": ("period doubling",
                                                             "period doublings"),
              "neimark_sacker": ("Neimark-Sacker point", "Neimark-Sacker points")}


def curve_figure(result):
    """Two panels: the curve in (first key, second key), verified points (the judge
    re-simulated the gait) as dots, others as crosses, the seed fold as a star and the
    curve's special points (range ends, bounds, cusps, folds meeting a branch point) with
    the markers of ``branch.png``; and the stiffness of the special gait against the
    second key. Returns the figure."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    rows = result.rows
    what, whats = KIND_NAMES.get(result.kind, (result.kind, result.kind + "s"))
    x, y = result.column("first_value"), result.column("second_value")
    k = result.column("stiffness")
    ok = np.array([r["gait_status"] == "converged" for r in rows], bool)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.4), constrained_layout=True)
    for axis, (a, b) in ((ax, (x, y)), (bx, (y, k))):
        axis.plot(a, b, "-", color="tab:blue", lw=1.4, label=f"curve of {whats}")
        axis.plot(a[ok], b[ok], ".", color="tab:blue", ms=4, label="verified gait")
        if (~ok).any():
            axis.plot(a[~ok], b[~ok], "x", color="tab:red", ms=6, label="not verified")
        for kind in ("bound", "end", "cusp", "fold_branch_point"):
            idx = [i for i, r in enumerate(rows) if r["special"] == kind]
            if idx:
                marker, color, text = SPECIAL_MARKERS[kind]
                axis.plot(a[idx], b[idx], marker, color=color, ms=9, mew=1.5, ls="none",
                          label=text)
        axis.grid(alpha=0.3)
        axis.xaxis.set_major_locator(MaxNLocator(6))
    seed = result.seed
    ax.plot([seed["first_value"]], [seed["second_value"]], "*", color="black", ms=11,
            label=f"seed {what} (one-parameter branch)")
    bx.plot([seed["second_value"]], [seed["stiffness"]], "*", color="black", ms=11)
    ax.set_xlabel(PARAMETER_LABELS.get(result.first, result.first))
    ax.set_ylabel(PARAMETER_LABELS.get(result.second, result.second))
    bx.set_xlabel(PARAMETER_LABELS.get(result.second, result.second))
    bx.set_ylabel(STIFFNESS_LABEL + f" at the {what}")
    model = _model_text(result.problem.base.config)
    ax.set_title(f"{model}: curve of {whats} of the {result.first} branch",
                 fontsize=10)
    bx.set_title("stiffness along the curve", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    return fig


__all__ = ["KIND_NAMES", "curve_figure"]
