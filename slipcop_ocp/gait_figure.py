"""The figure of one gait: its COM path, leg forces and COP speeds (:func:`plot_gait`).

It takes a result and returns a matplotlib Figure; it never calls ``plt.show()``. The
paper's result figures over many gaits (Figs. 4-6) are :mod:`slipcop_ocp.paper_figures`.

Axes are labelled in the paper's non-dimensional units unless stated.
"""

from __future__ import annotations

import matplotlib

matplotlib.use(matplotlib.get_backend())  # respect MPLBACKEND; never force a GUI
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PHASE_LABELS = ("single stance 1", "double stance", "single stance 2")


def _label(result) -> str:
    return "SLIP" if result.model == "slip" else f"SLIP_COP, mu = {result.mu}"


def plot_gait(result, fig=None):
    """COM path, leg forces and COP speeds of one step.

    Parameters
    ----------
    result : GaitResult
    fig : matplotlib.figure.Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = fig or plt.figure(figsize=(10, 6.5), layout="constrained")
    ax_path, ax_force, ax_cop = fig.subplots(3, 1)
    table = result.trajectory_table()
    t, phase = table[:, 0], table[:, 1]
    cols = {n: i for i, n in enumerate(("t", "phase", "x", "xd", "y", "yd", "f_r", "fd_r",
                                        "f_l", "fd_l", "F_r", "F_l"))}
    colors = ("tab:blue", "tab:orange", "tab:green")
    for ip in range(3):
        m = phase == ip + 1
        ax_path.plot(table[m, cols["x"]], table[m, cols["y"]], color=colors[ip],
                     label=PHASE_LABELS[ip])
    for leg, name in (("r", "right"), ("l", "left")):
        ax_force.plot(t, table[:, cols[f"F_{leg}"]], label=f"{name} leg")
        ax_cop.plot(t, table[:, cols[f"fd_{leg}"]], label=f"{name} COP")
    ax_path.set(xlabel="COM x [L0]", ylabel="COM y [L0]",
                title=f"{_label(result)}: k = {result.stiffness:.3f}, apex speed "
                      f"{result.apex_speed:g}, apex height {result.apex_height:g} "
                      f"({result.status})")
    feet = [(0.0, "right COP at apex")]
    feet += [(float(np.nanmin(table[phase >= 2, cols["f_l"]])), "left COP at touchdown")]
    # the COP markers sit on the lower edge of the COM path's range (the ground, y = 0,
    # is far below it), all at one height
    y_marker = ax_path.get_ylim()[0]
    for xf, lab in feet:
        ax_path.plot([xf], [y_marker], marker="^", ls="none", ms=9, label=lab)
    ax_path.legend(loc="lower center", ncol=5, fontsize="small", bbox_to_anchor=(0.5, 1.12))
    ax_force.set(xlabel="time [sqrt(L0/g)]", ylabel="leg force [mg]")
    ax_force.legend(fontsize="small")
    ax_cop.set(xlabel="time [sqrt(L0/g)]", ylabel="COP speed [sqrt(g L0)]")
    ax_cop.legend(fontsize="small")
    for ax in (ax_force, ax_cop):
        for tb in np.cumsum(result.phase_durations)[:-1]:
            ax.axvline(tb, color="0.7", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
    ax_path.grid(alpha=0.3)
    return fig
