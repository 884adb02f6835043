"""The figures of a branch: :func:`branch_figure` (one branch) and
:func:`overview_figure` (a branch and the branches switched onto from it), with the axis
labels and special-point markers every branch figure shares."""

from __future__ import annotations

import numpy as np

from .parameters import SCALE_PARAMETER
from .table import BranchResult

#: axis labels of the continuation parameters: words and units (non-dimensional units:
#: lengths / L0, speeds / sqrt(g L0), stiffness / (m g / L0))
PARAMETER_LABELS = {
    "apex.speed": "apex speed [sqrt(g L0)]",
    "apex.height": "apex height [L0]",
    "touchdown_angle_deg": "touchdown angle [deg]",
    "cop.apex_speed": "apex COP speed [sqrt(g L0)]",
    SCALE_PARAMETER: "left leg stiffness scale k_l / k_r",
}
STIFFNESS_LABEL = "leg stiffness k [m g / L0]"
APEX_OFFSET_LABEL = "apex offset x - f_r [L0]"
#: the apex-offset axis spans at least +-this: the offset of a symmetric gait is 0 up to
#: the corrector's tolerance (1e-8), which must not look like a feature
APEX_OFFSET_FLOOR = 1e-3
#: the COP-speed axis spans at least this (a COP speed held fixed varies by rounding only)
COP_SPEED_SPAN = 0.02

#: marker, colour and legend text of each kind of marked row: the special points (a
#: branch point by how it is found: a multiplier through +1, or two branches crossing),
#: the start and the landed targets
SPECIAL_MARKERS = {
    "start": ("*", "black", "start (cold solve)"),
    "target": ("^", "tab:green", "landed target"),
    "fold": ("o", "tab:red", "fold"),
    "branch_point +1": ("s", "tab:purple", "branch point (+1)"),
    "period_doubling": ("v", "tab:purple", "period doubling (-1)"),
    "neimark_sacker": ("p", "tab:purple", "Neimark-Sacker (complex pair)"),
    "branch_point": ("D", "tab:orange", "branch point (branches cross)"),
    "bound": ("X", "black", "bound"),
    "failed": ("x", "tab:red", "failed"),
    "end": ("|", "gray", "end of range"),
    "cusp": ("P", "tab:brown", "cusp (three gaits meet)"),
    "fold_branch_point": ("h", "tab:olive", "fold meets a branch point"),
}
BRANCH_KINDS = {"branch": "branch", "switched": "switched branch",
                "period2": "period-2 branch (equal legs, unequal steps)",
                "asymmetric": "asymmetric branch (equal legs, apex offset free)"}


def marker_kind(row, switched: bool = False) -> str | None:
    """The :data:`SPECIAL_MARKERS` key of a branch row, or None for a plain point.

    ``switched``: the row is of a switched or period-2 branch, whose ``start`` rows are
    the first points of its halves next to the switch point, not a cold solve."""
    if row["special"] == "branch_point" and str(row["kind"]) == "+1":
        return "branch_point +1"
    if row["special"]:
        return row["special"]
    if row["status"] == "start" and not switched:
        return "start"
    if row["status"] == "target" or row.get("target") not in (None, ""):
        return "target"
    return None


def _is_stride(result) -> bool:
    return any(r.get("apex_offset") not in (None, "") for r in result.rows)


def _column(rows, name) -> np.ndarray:
    return np.array([np.nan if r.get(name) in (None, "") else r[name] for r in rows], float)


def _draw(ax, x, y, stable, color, label, *, lw=1.4) -> set:
    """A branch curve: solid where both ends of a segment are stable, else dashed.
    Returns the line styles drawn."""
    styles = set()
    for i in range(len(x) - 1):
        style = "-" if stable[i] and stable[i + 1] else "--"
        ax.plot(x[i:i + 2], y[i:i + 2], style, color=color, lw=lw)
        styles.add(style)
    ax.plot([], [], "-", color=color, lw=lw, label=label)
    return styles


def _mark(ax, rows, x, y, shown):
    """Mark the special points, the start and the targets of ``rows`` at (x, y); a kind
    gets its legend entry once per figure (``shown``)."""
    switched = any(r["status"] == "switch" for r in rows)
    for kind, (marker, color, text) in SPECIAL_MARKERS.items():
        idx = [i for i, r in enumerate(rows)
               if marker_kind(r, switched) == kind and np.isfinite(y[i])]
        if idx:
            ax.plot(x[idx], y[idx], marker, color=color, mfc="none" if marker in "osDvp^P"
                    else color, ls="none", ms=9 if kind == "start" else 7, mew=1.5,
                    label=None if kind in shown else text, zorder=5)
            shown.add(kind)


def _floor_offset_axis(ax, *values):
    y = np.concatenate([v[np.isfinite(v)] for v in values] + [np.zeros(1)])
    lo, hi = min(y.min(), -APEX_OFFSET_FLOOR), max(y.max(), APEX_OFFSET_FLOOR)
    pad = 0.08 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)


def _floor_span(ax, span, *values):
    """Give ``ax`` a y range of at least ``span`` around its data: rounding-level
    variation of a quantity held fixed is drawn flat, not blown up to the axis height."""
    y = np.concatenate([v[np.isfinite(v)] for v in values])
    if y.size and y.max() - y.min() < span:
        mid = 0.5 * (y.max() + y.min())
        ax.set_ylim(mid - 0.5 * span, mid + 0.5 * span)


def _model_text(config) -> str:
    return config.model.upper() + ("" if config.mu is None else f" mu={config.mu}")


def _branch_title(result, kind) -> str:
    title = f"{_model_text(result.config)}: {BRANCH_KINDS[kind]} in " \
            f"{PARAMETER_LABELS.get(result.parameter, result.parameter).split(' [')[0]}"
    at = next((r for r in result.rows if r["status"] == "switch"), None)
    if at is not None:
        title += f"\n(switched onto at {result.parameter} = {at['parameter_value']:.6g})"
    return title


def _style_legend(fig, handles_from, styles):
    """One legend for the figure, below the axes: the series and marked rows of
    ``handles_from`` (each once) and the line styles drawn (``styles``: solid stable,
    dashed unstable)."""
    from matplotlib.lines import Line2D

    handles, labels = [], []
    for ax in handles_from:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    for style, lab in (("-", "stable"), ("--", "unstable")):
        if style in styles:
            handles.append(Line2D([], [], ls=style, color="0.3"))
            labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncols=min(4, len(labels)),
               fontsize=8, frameon=False)


def branch_figure(result: BranchResult, fig=None, kind: str = "branch"):
    """The stiffness (for strides ``k_r`` and ``k_l``), for SLIP_COP the apex and
    touchdown COP speeds, and for strides the apex offset (which tells the halves of a
    switched branch apart) against the parameter.

    Stable stretches solid, unstable dashed (a segment is solid when both its ends are
    stable); the special points, the start and the landed targets marked, each kind with
    its own marker (:data:`SPECIAL_MARKERS`); one legend below the axes.

    Parameters
    ----------
    result : BranchResult
    fig : matplotlib.figure.Figure, optional
    kind : str
        ``branch``, ``switched`` or ``period2`` (:data:`BRANCH_KINDS`): the title says
        which, and where a switched or period-2 branch leaves its parent.

    Returns
    -------
    matplotlib.figure.Figure (never shown)
    """
    import matplotlib.pyplot as plt

    rows = result.rows
    cop = result.config.model == "slip_cop"
    stride = _is_stride(result)  # an apex-offset panel: strides and full steps
    legs = any(r.get("stiffness_left") not in (None, "") for r in rows)
    n = 1 + cop + stride
    fig = fig or plt.figure(figsize=(7.5, 1.2 + 2.6 * n), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    x = _column(rows, "parameter_value")
    stable = np.array([r["stable"] is True for r in rows])
    # k_r drawn wide and k_l thin on top: with equal legs (a period-2 branch) both show
    series = [(axes[0], "stiffness", "k_r (right leg)" if legs else "stiffness k",
               "tab:blue", 2.8 if legs else 1.4)]
    if legs:
        series.append((axes[0], "stiffness_left", "k_l (left leg)", "tab:cyan", 1.2))
    if cop:
        series += [(axes[1], "cop_speed_apex", "COP speed at apex", "tab:green", 1.4),
                   (axes[1], "cop_speed_touchdown", "COP speed at touchdown", "tab:olive",
                    1.4)]
    if stride:
        series.append((axes[-1], "apex_offset", "apex offset", "tab:brown", 1.4))
    shown, styles = set(), set()
    for ax, column, label, color, lw in series:
        y = _column(rows, column)
        styles |= _draw(ax, x, y, stable, color, label, lw=lw)
        _mark(ax, rows, x, y, shown)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(STIFFNESS_LABEL)
    if cop:
        axes[1].set_ylabel("COP speed [sqrt(g L0)]")
        _floor_span(axes[1], COP_SPEED_SPAN, _column(rows, "cop_speed_apex"),
                    _column(rows, "cop_speed_touchdown"))
    for ax in axes:
        ax.ticklabel_format(axis="y", useOffset=False)
    if stride:
        axes[-1].set_ylabel(APEX_OFFSET_LABEL)
        _floor_offset_axis(axes[-1], _column(rows, "apex_offset"))
    axes[-1].set_xlabel(PARAMETER_LABELS.get(result.parameter, result.parameter))
    axes[0].set_title(_branch_title(result, kind), fontsize=10)
    _style_legend(fig, list(axes), styles)
    return fig


def branches_figure(branches, title: str):
    """Branches of one parameter in one figure: the stiffness (strides: ``k_r``) and,
    when a branch has an apex offset, the apex offset (0 on a symmetric step branch)
    against the parameter.

    Parameters
    ----------
    branches : list of (label, BranchResult)
        The first gives the parameter; one colour each (the colour cycle repeats after
        ten).
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        Stable solid, unstable dashed, special points marked as in
        :func:`branch_figure`, one legend below the axes.
    """
    import matplotlib.pyplot as plt

    parameter = branches[0][1].parameter
    offsets = any(_is_stride(b) for _, b in branches)
    fig = plt.figure(figsize=(7.5, 1.2 + 2.8 * (1 + offsets)), layout="constrained")
    axes = fig.subplots(1 + offsets, 1, sharex=True, squeeze=False)[:, 0]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    shown, styles = set(), set()
    offset_values = []
    for n, (label, branch) in enumerate(branches):
        color = colors[n % len(colors)]
        rows = branch.rows
        x = _column(rows, "parameter_value")
        stable = np.array([r["stable"] is True for r in rows])
        k = _column(rows, "stiffness")
        styles |= _draw(axes[0], x, k, stable, color, label)
        _mark(axes[0], rows, x, k, shown)
        if offsets:
            a = _column(rows, "apex_offset") if _is_stride(branch) else np.zeros(len(rows))
            offset_values.append(a)
            _draw(axes[1], x, a, stable, color, label)
            _mark(axes[1], rows, x, a, shown)
    axes[0].set_ylabel(STIFFNESS_LABEL + (" (strides: k_r)" if offsets else ""))
    if offsets:
        axes[1].set_ylabel(APEX_OFFSET_LABEL)
        _floor_offset_axis(axes[1], *offset_values)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel(PARAMETER_LABELS.get(parameter, parameter))
    axes[0].set_title(title, fontsize=10)
    _style_legend(fig, list(axes), styles)
    return fig


def overview_figure(result: BranchResult, others):
    """The main branch and the branches switched onto from it in one figure
    (:func:`branches_figure`).

    Parameters
    ----------
    result : BranchResult
        The main branch.
    others : list of (kind, index, BranchResult)
        ``kind`` a key of :data:`BRANCH_KINDS` (``switched``, ``period2``,
        ``asymmetric``), ``index`` the main branch's row it leaves.

    Returns
    -------
    matplotlib.figure.Figure
    """
    branches = [("main branch", result)] + [
        (f"{BRANCH_KINDS[kind].split(' (')[0]} from row {i}", other)
        for kind, i, other in others]
    kinds = sorted({BRANCH_KINDS[kind].split(" (")[0] for kind, _, _ in others})
    title = (f"{_model_text(result.config)}: the branch in "
             f"{PARAMETER_LABELS.get(result.parameter, result.parameter).split(' [')[0]}"
             + (f" and its {' and '.join(k + 'es' for k in kinds)}" if kinds else ""))
    return branches_figure(branches, title)


__all__ = ["APEX_OFFSET_FLOOR", "APEX_OFFSET_LABEL", "BRANCH_KINDS", "COP_SPEED_SPAN",
           "PARAMETER_LABELS", "SPECIAL_MARKERS", "STIFFNESS_LABEL", "branch_figure",
           "branches_figure", "marker_kind", "overview_figure"]
