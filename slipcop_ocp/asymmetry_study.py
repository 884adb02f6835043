"""The asymmetry study: stride branches in ``legs.left.stiffness_scale`` (docs/asymmetry.md).

:func:`asymmetry_study` traces, for every ``sweep.models`` entry of a config, the stride
branch in the left stiffness scale from equal legs down
(:func:`~slipcop_ocp.branches.trace_stride`) and the other branch at every branch point
it finds (:func:`~slipcop_ocp.branches.switch_branch`); it writes ``asymmetry.png``
(:func:`asymmetry_figure`), ``asymmetry.md`` (the special points), ``asymmetry.json``
(:func:`study_summary`, read by ``docs/generate.py``) and a ``branch.csv`` per branch.
``sweep.asymmetry_range`` runs it after a sweep; :func:`asymmetry_section` gives the
report's section. Run on its own::

    python -m slipcop_ocp.asymmetry_study CONFIG [--out DIR] [--max-points N] [--overwrite]
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np

from .branches import (
    PARAMETER_LABELS,
    SCALE_PARAMETER,
    SPECIAL_MARKERS,
    STIFFNESS_LABEL,
    marker_kind,
    switch_branch,
    trace_stride,
)
from .config import Config, ConfigError, entry_config, load_config, writable_dir
from .result import write_provenance

STUDY_RANGE = (0.6, 1.0)  # the left stiffness scales traced (from equal legs down)
STUDY_FILES = ("asymmetry.json", "asymmetry.md", "asymmetry.png")
#: the row values of each special point in asymmetry.json
SUMMARY_KEYS = ("parameter_value", "special", "kind", "stiffness", "stiffness_left",
                "apex_offset", "stable", "max_floquet_modulus", "si_step_length_m",
                "si_stance_time_s", "si_peak_vertical_grf_bw", "note")


def asymmetry_figure(results: dict, fig=None):
    """Per-leg stiffness and symmetry indices against the left stiffness scale.

    ``results``: ``{label: BranchResult}`` (branches of strides), one per model. The colour is the
    branch; the line style the leg (k_r solid, k_l dashed); unstable strides lie under a
    light band of the branch's colour (no marker, so it clashes with neither line
    style); special points marked, each kind with its own marker (no text labels, so
    none overlaps a curve). One legend below the panels. Returns the Figure.
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    fig = fig or plt.figure(figsize=(11, 8.2), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    shown = (("step_length_m", "step length"), ("stance_time_s", "stance time"),
             ("peak_vertical_grf_bw", "peak vertical GRF"))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles, kinds, unstable_drawn = [], [], False
    for c, (label, res) in zip(colors, results.items()):
        rows = [r for r in res.rows if r["gait_status"] == "converged"]
        if not rows:
            continue
        handles.append(Line2D([], [], color=c, lw=2, label=label))
        x = np.array([r["parameter_value"] for r in rows])
        unstable = np.array([r["stable"] is not True for r in rows])
        curves = [(axes[0, 0], "stiffness", "-"), (axes[0, 0], "stiffness_left", "--")]
        curves += [(ax, f"si_{m}", "-") for ax, (m, _) in zip(axes.ravel()[1:], shown)]
        for ax, column, style in curves:
            y = np.array([r[column] for r in rows], float)
            ax.plot(x, y, style, color=c, lw=1.4)
            if unstable.any():
                ax.plot(x, np.where(unstable, y, np.nan), "-", color=c, lw=7, alpha=0.18,
                        solid_capstyle="butt")
                unstable_drawn = True
            for i, r in enumerate(rows):
                kind = marker_kind(r)
                if kind in SPECIAL_MARKERS and kind not in ("start", "target", "end"):
                    marker, mcolor, _ = SPECIAL_MARKERS[kind]
                    ax.plot(x[i], y[i], marker, color=mcolor, mfc="none", ms=8, mew=1.6,
                            zorder=5)
                    if kind not in kinds:
                        kinds.append(kind)
    handles += [Line2D([], [], color="0.3", ls="-", label="k_r (right leg)"),
                Line2D([], [], color="0.3", ls="--", label="k_l (left leg)")]
    if unstable_drawn:
        handles.append(Line2D([], [], color="0.3", lw=7, alpha=0.18, label="unstable strides"))
    handles += [Line2D([], [], ls="none", marker=SPECIAL_MARKERS[k][0], mfc="none", mew=1.6,
                       color=SPECIAL_MARKERS[k][1], label=SPECIAL_MARKERS[k][2]) for k in kinds]
    axes[0, 0].set_title("leg stiffness (k_r solid, k_l dashed)", fontsize=10)
    axes[0, 0].set_ylabel(STIFFNESS_LABEL)
    for ax, (_, title) in zip(axes.ravel()[1:], shown):
        ax.set_title(f"symmetry index of the {title}", fontsize=10)
        ax.set_ylabel("SI = 2 |R - L| / (R + L)")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(PARAMETER_LABELS[SCALE_PARAMETER])
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=9,
               frameon=False)
    return fig





def check_study_out(out, overwrite: bool = False) -> Path:
    """Refuse, before any work, a folder ``out`` that holds a study (unless ``overwrite``)
    or cannot be written; create it."""
    out = Path(out)
    held = [name for name in STUDY_FILES if (out / name).exists()]
    if held and not overwrite:
        raise ConfigError(out, "--out", f"holds {', '.join(held)} (an asymmetry study was "
                          "written here)", "another --out, or --overwrite to replace it")
    return writable_dir(out)


def asymmetry_study(config: Config, out, *, scale_range=STUDY_RANGE, max_points: int = 80,
                    progress=None, overwrite: bool = False) -> dict:
    """Trace the stride branch in the left stiffness scale for every ``sweep.models``
    entry of ``config`` over ``scale_range`` (from the config's scale, equal legs by
    default, down), and the other branch at every branch point it finds
    (:func:`~slipcop_ocp.branches.switch_branch`, label ``"<model> (switched)"``); write
    ``asymmetry.png``,
    ``asymmetry.md`` (the special points), ``<model>/branch.csv`` and
    ``<model>/switched/branch.csv`` into ``out``.

    Raises
    ------
    ConfigError
        ``out`` holds a study and ``overwrite`` is false, or cannot be written; checked
        before anything is traced.
    """
    out = check_study_out(out, overwrite)
    results = {}
    for i in range(len(config.sweep.models)):
        cfg = entry_config(config, i)
        label = cfg.model.upper() + ("" if cfg.mu is None else f" mu={cfg.mu}")
        res = trace_stride(cfg, *scale_range, direction="down", max_points=max_points,
                           progress=progress)
        folder = out / (cfg.model + ("" if cfg.mu is None else f"_mu{cfg.mu}"))
        found = {label: res}
        if res.ok and any(r["kind"] == "crossing" for r in res.specials("branch_point")):
            # the other branch through it
            found[f"{label} (switched)"] = switch_branch(res)
        for name, r in found.items():
            results[name] = r
            sub = folder if r is res else folder / "switched"
            sub.mkdir(parents=True, exist_ok=True)
            r.write_csv(sub / "branch.csv")
    fig = asymmetry_figure(results)
    fig.savefig(out / "asymmetry.png", dpi=120)
    lines = ["# Asymmetry study: stride branches in legs.left.stiffness_scale", "",
             "| model | scale | special | k_r | k_l | apex offset | stable | note |",
             "|---|---|---|---|---|---|---|---|"]
    for label, res in results.items():
        for r in res.rows:
            if r["special"]:
                lines.append(f"| {label} | {r['parameter_value']:.6f} | {r['special']} | "
                             f"{r['stiffness']:.6f} | {r['stiffness_left'] or float('nan'):.6f}"
                             f" | {r['apex_offset'] or 0:.3e} | {r['stable']} | {r['note']} |")
    lines += ["", "Notes:", ""] + [f"- {label}: {n}" for label, res in results.items()
                                   for n in res.notes]
    (out / "asymmetry.md").write_text("\n".join(lines) + "\n")
    (out / "asymmetry.json").write_text(json.dumps(study_summary(results), indent=1) + "\n")
    write_provenance(out)
    return results




def study_summary(results) -> dict:
    """The numbers the docs quote, per model: first and last point, special points, and
    the range of the largest Floquet modulus (``asymmetry.json``, read by
    ``docs/generate.py``)."""
    def row(r):
        return {k: _plain(r.get(k)) for k in SUMMARY_KEYS}

    out = {}
    for label, res in results.items():
        regular = [r for r in res.rows if r.get("max_floquet_modulus") not in (None, "")]
        mods = [float(r["max_floquet_modulus"]) for r in regular]
        # a switch that found no other branch has no rows: reported with its notes
        out[label] = {"first": row(res.rows[0]) if res.rows else None,
                      "last": row(res.rows[-1]) if res.rows else None,
                      "ok": bool(res.ok),
                      "specials": [row(r) for r in res.rows if r["special"]],
                      "points": len(res.rows),
                      "max_floquet_modulus_range": [min(mods), max(mods)] if mods else None,
                      "notes": list(res.notes)}
    return out


def _plain(v):
    if isinstance(v, (bool, str)) or v is None:
        return v
    try:
        v = float(v)
    except (TypeError, ValueError):
        return str(v)
    return v if math.isfinite(v) else None


def asymmetry_section(study_dir, out) -> list:
    """Markdown lines of the report's asymmetry section from a study folder (its figure is
    copied into ``out``); [] if the folder holds no study."""
    study_dir, out = Path(study_dir), Path(out)
    table = study_dir / "asymmetry.md"
    if not table.exists():
        return []
    shutil.copyfile(study_dir / "asymmetry.png", out / "asymmetry.png")
    body = table.read_text().split("\n", 2)[2]
    return ["## Unequal legs: the asymmetry study", "",
            "Stride gaits (docs/asymmetry.md) along `legs.left.stiffness_scale` "
            "(k_l / k_r) from equal legs, one branch per model; special points below.", "",
            "![asymmetry](asymmetry.png)", "", body]


def main(argv=None) -> int:
    """``python -m slipcop_ocp.asymmetry_study CONFIG``: the study of every
    ``sweep.models`` entry of CONFIG; exit code 2 on bad input (nothing written)."""
    parser = argparse.ArgumentParser(prog="python -m slipcop_ocp.asymmetry_study",
                                     description=asymmetry_study.__doc__)
    parser.add_argument("config")
    parser.add_argument("--out", default=None)
    parser.add_argument("--max-points", type=int, default=80)
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the study in an existing --out")
    args = parser.parse_args(argv)
    try:
        config = load_config(args.config)
        out = args.out or config.output.dir or "runs/asymmetry"
        results = asymmetry_study(config, out, max_points=args.max_points,
                                  overwrite=args.overwrite)
    except ConfigError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    for label, res in results.items():
        specials = [(r["special"], round(r["parameter_value"], 6)) for r in res.rows
                    if r["special"]]
        print(f"{label}: {len(res.rows)} points, special points {specials}")
    print(f"wrote {out}/asymmetry.png, {out}/asymmetry.md and {out}/asymmetry.json")
    return 0


__all__ = ["STUDY_FILES", "STUDY_RANGE", "asymmetry_figure", "asymmetry_section",
           "asymmetry_study", "check_study_out", "main", "study_summary"]


if __name__ == "__main__":
    raise SystemExit(main())
