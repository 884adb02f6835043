"""``slipcop-ocp report``: a sweep folder -> the paper's figures, ``report.md`` and
``summary.json``.

Reads ``SWEEP_DIR/sweep.csv`` (:mod:`slipcop_ocp.sweep_rows`: rows, gait families and their
aggregates) and writes into the output folder, one section after another
(:data:`SECTIONS`):

- the sweep's counts by row status (converged, no gait, failed);
- the verdict policy (:mod:`slipcop_ocp.verdicts`) and the claims table
  (:mod:`slipcop_ocp.claims`: each value the paper states against one gait family; the
  speed range of each model from its existence region when ``SWEEP_DIR/speed_range.json``
  is there, :func:`read_speed_range`, else from the sweep's grid);
- the COP claims against the whole family (:mod:`slipcop_ocp.family_claims`);
- the paper's own inconsistencies, computed (:mod:`slipcop_ocp.paper_checks`);
- ``fig4_table1_gaits.{png,pdf}``: the three Table 1 gaits (:mod:`slipcop_ocp.table1`);
- ``fig5_apex_height.{png,pdf}``: gait variables against apex height, the Table 1 gaits'
  height branches continued to the ends of (sin theta0, 1) and the sweep's height lines;
- ``fig6_errors.{png,pdf}``: per gait family (model, branch with its COP rule, branch
  side; never pooled) and walking speed, the mean signed error and its spread;
- the stride sweep's section and the asymmetry study's, when present;
- ``summary.json``: the same numbers, machine-readable (``docs/generate.py`` writes the
  README's and docs' numbers from it); ``sweep_summary.txt``: the sweep's ``summary.txt``.

A figure without data is not drawn; the section says why.
"""

from __future__ import annotations

import json
import re
import shutil
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import yaml

from . import family_claims, human, invariance, paper_checks, verdicts
from .asymmetry_study import asymmetry_section
from .claims import Claim, paper_claims, table1_claims  # noqa: F401 (re-exported)
from .config import ConfigError, PhysicalConfig
from .gait_text import gait_summary
from .metrics import ERROR_METRICS
from .paper_figures import fig4_gaits, fig5_apex_height, fig6_errors, stride_legs_figure
from .sweep_rows import (  # noqa: F401 (re-exported)
    FIG5_APEX_SPEED,
    STATUS_WORDS,
    converged,
    curve_labels,
    curve_order,
    grid_spacing_mps,
    height_lines,
    line_counts,
    mean_errors_by_speed,
    read_sweep,
    status_counts,
    stiffness_bounds,
)
from .table1 import (  # noqa: F401 (re-exported)
    TABLE1_CONFIGS,
    TABLE1_INDEPENDENT,
    TABLE1_INDEPENDENT_SOURCE,
    TABLE1_PAPER_K,
    solve_table1,
    table1_configs_dir,
    table1_tolerances,
)
from .verdicts import TOLERANCES, Tolerance, half_unit  # noqa: F401 (re-exported)

#: the speed-range study's results in a sweep folder (:func:`read_speed_range`)
SPEED_RANGE_FILE = "speed_range.json"

# -- a partial sweep ----------------------------------------------------------------


class PartialSweepWarning(UserWarning):
    """The sweep folder has fewer rows than its sweep planned (interrupted?)."""


def missing_points(sweep_dir, rows) -> tuple:
    """``(missing, planned)``: planned points (``sweep_meta.json``) without a row;
    ``(0, None)`` when the folder does not record its plan."""
    try:
        planned = json.loads((Path(sweep_dir) / "sweep_meta.json").read_text())["points"]
    except (OSError, ValueError, KeyError, TypeError):
        return 0, None
    if isinstance(planned, bool) or not isinstance(planned, int):
        return 0, None
    have = len({r.get("row_id") for r in rows} - {None}) or len(rows)
    return max(planned - have, 0), planned


# -- writing ----------------------------------------------------------------------

def _save(fig, out: Path, stem: str) -> str:
    import matplotlib.pyplot as plt

    fig.savefig(out / f"{stem}.png", dpi=110)
    fig.savefig(out / f"{stem}.pdf")
    plt.close(fig)
    return f"{stem}.png"


def _md_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _tol_text(c: Claim) -> str:
    if c.tolerance is None:
        return c.rule
    unit = " points" if c.paper.endswith("%") else ""
    scale = 100 if c.paper.endswith("%") else 1  # error claims hold fractions
    text = f"{c.rule}: {scale * c.tolerance:.3g}{unit}"
    if "speed_window_mps" in c.extra:
        text += f"; speed: {c.extra['speed_window_mps']:.3f} m/s"
    return text


def _wall_time(sweep_dir: Path):
    """The sweep's wall time [s] from the last line of its ``summary.txt``, or None.

    (``sweep_meta.json`` does not record it; ``summary.txt`` ends with the CLI's
    "wall time N s" line when the sweep ran from the command line.)
    """
    for name in ("summary.txt",):
        p = sweep_dir / name
        if p.is_file():
            m = re.findall(r"wall time ([0-9.]+) s", p.read_text())
            if m:
                return float(m[-1])
    return None


def _gait_record(label, g, tol):
    ver = g.verification or {}
    # multipliers are stored as [re, im] pairs (solution.json schema)
    mags = sorted((abs(complex(*m)) if isinstance(m, (list, tuple)) else abs(complex(m))
                   for m in (g.floquet_multipliers or [])), reverse=True)
    return {"label": label, "config": f"configs/{TABLE1_CONFIGS[label]}",
            "status": g.status, "stiffness": g.stiffness,
            "cop_speed_apex": g.cop_speed_apex, "cop_speed_touchdown": g.cop_speed_touchdown,
            "periodicity_residual": ver.get("periodicity_residual"),
            "largest_multiplier": mags[0] if mags else None, "stable": g.stable,
            "paper_stiffness": TABLE1_PAPER_K.get(label),
            "independent_stiffness": TABLE1_INDEPENDENT.get(label, (None, None))[0],
            "independent_cop_speed_touchdown": TABLE1_INDEPENDENT.get(label, (None, None))[1],
            "tolerance": tol.get(label), "tolerance_inputs": tol.get(f"{label} inputs"),
            "solve_line": gait_summary(g)}


def _iterations(rows):
    """IPOPT (or Newton) iterations of the final solve of the converged points."""
    it = [r["iterations"] for r in rows if isinstance(r.get("iterations"), float)]
    return {"max": max(it), "median": float(np.median(it))} if it else None


def _provenance(sweep_dir: Path) -> str:
    """When and with what the sweep ran, from its ``sweep_meta.json`` (or nothing)."""
    meta = sweep_dir / "sweep_meta.json"
    if not meta.is_file():
        return ""
    d = json.loads(meta.read_text())
    runs = d.get("runs") or [{}]
    libs = d.get("library_versions") or {}
    text = f" (sweep started {runs[0].get('started', '?')}"
    if libs.get("casadi"):
        text += f", casadi {libs['casadi']}"
    return text + f", slipcop_ocp {d.get('package_version', '?')})"


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, (np.floating, float)):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _body_height_m(sweep_dir) -> float:
    """Body height h of the sweep's config (for D_COP = 0.152 h); the default if absent."""
    try:
        raw = yaml.safe_load((Path(sweep_dir) / "sweep_config.yaml").read_text())
        return float(raw["physical"]["body_height_m"])
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        return PhysicalConfig().body_height_m


def stride_section(strides, out: Path) -> list:
    """Markdown lines (and the figure ``stride_legs.{png,pdf}``) of the stride rows of a
    sweep (unequal legs); [] without stride rows."""
    if not strides:
        return []
    good = converged(strides)
    curves = {}
    for curve in curve_order(good):
        mine = sorted((r for r in good if r["curve"] == curve),
                      key=lambda r: r["walking_speed_mps"])
        curves[curve] = (mine[0]["label"], mine)
    png = _save(stride_legs_figure(curves), out, "stride_legs")
    table = [(curve, len(mine), f"{mine[0]['walking_speed_mps']:.3f}-"
              f"{mine[-1]['walking_speed_mps']:.3f}",
              f"{min(r['si_step_length_m'] for r in mine):.3f}-"
              f"{max(r['si_step_length_m'] for r in mine):.3f}",
              f"{min(r['si_stance_time_s'] for r in mine):.3f}-"
              f"{max(r['si_stance_time_s'] for r in mine):.3f}")
             for curve, (_, mine) in curves.items()]
    return ["## Unequal legs: the stride sweep", "",
            f"{len(strides)} stride rows (`period` = `stride`, `slipcop-ocp help asymmetry`), "
            f"{len(good)} converged. Per-leg step length and stance time (right solid, left "
            "dashed) and their symmetry indices against the walking speed (stride length "
            "over stride time); the other per-leg columns, ratios included, are in "
            "`sweep.csv` (`slipcop-ocp help outputs`).", "", f"![stride legs]({png})", "",
            _md_table(["model [branch]", "strides", "walking speed [m/s]",
                       "SI step length", "SI stance time"], table), "",
            "Not drawn for strides: Figs. 5 and 6 and the claims against the paper's text "
            "(the paper's relations and metrics are those of step gaits with equal legs; "
            "stride rows have no step metrics, so the sections above use the step rows "
            "only), the stability along the speed (see `stable` and `specials.csv`), and "
            "the families in the apex COP speed (traced for step gaits only).", ""]


@dataclass
class ReportContext:
    """What a report section reads and where it writes: the sweep's rows, the Table 1
    gaits, the output folder, and ``summary`` (the ``summary.json`` dict; a section adds
    its machine-readable numbers under its own key)."""

    sweep_dir: Path
    out: Path
    rows: list  # step rows (equal legs)
    strides: list  # stride rows (unequal legs)
    table1: dict
    summary: dict = field(default_factory=dict)
    data: dict = field(default_factory=dict)  # shared between sections (claims, means...)


def _section_sweep(ctx) -> list:
    ok = converged(ctx.rows + ctx.strides)
    missing, planned = missing_points(ctx.sweep_dir, ctx.rows + ctx.strides)
    partial = []
    if missing:
        text = (f"partial sweep: {missing} of the {planned} planned points have no row in "
                f"{ctx.sweep_dir / 'sweep.csv'} (interrupted? continue it with slipcop-ocp "
                "sweep --resume); the figures and claims use the rows present")
        warnings.warn(text, PartialSweepWarning, stacklevel=3)
        partial = [f"**Warning: {text}.**", ""]
    words = ", ".join(f"`{s}` = {w}" for s, w in STATUS_WORDS)
    return ["## The sweep", "", *partial,
            f"{len(ctx.rows) + len(ctx.strides)} rows, {len(ok)} converged "
            f"gaits{_provenance(ctx.sweep_dir)}. Per model and branch (the branch's COP "
            f"rule as its converged gaits show it), speed and height lines together; row "
            f"statuses: {words}:", "",
            _md_table(["model [branch]", "speed class", *(w for _, w in STATUS_WORDS)],
                      status_counts(ctx.rows + ctx.strides)), ""]


def _section_policy(ctx) -> list:
    md = ["## Verdict policy", "",
          "Every verdict below is decided by the rules of this table (`slipcop_ocp."
          "verdicts`); the claims table names the rules and their tolerance in each row. "
          "A row the sweep cannot decide says `not testable` and why.", "",
          _md_table(["rule", "applies to", "tolerance", "why this tolerance"],
                    verdicts.rule_table()), ""]
    tol1 = ctx.data.get("table1_tol") or {}
    if tol1:
        parts = []
        for label in ctx.table1:
            inputs = tol1.get(f"{label} inputs") or {}
            if tol1.get(label) is not None:
                parts.append(f"{label}: {tol1[label]:.3f} (" + ", ".join(
                    f"{k} {v:.3f}" for k, v in inputs.items()) + ", printed k 0.005)")
        md += ["Rule `table1` here: " + "; ".join(parts) + ".", ""]
    return md


def _section_claims(ctx) -> list:
    claims = ctx.data["claims"]
    ctx.summary["claims"] = [dict(asdict(c), verdict=c.verdict) for c in claims]
    return ["## This package against the paper's text", "",
            "Each row: a value the paper states, the same quantity computed from this "
            "sweep for one gait family (model, branch with its COP rule, side of its "
            "folds; never pooled), the difference, the verdict and its rules, and where "
            "they differ what the data show about it. Errors are signed: (model - "
            "experiment) / experiment, with their spread over the family's gaits.", "",
            _md_table(["statement", "paper", "this package", "difference", "rule",
                       "agrees", "what the data show"],
                      [(c.statement, c.paper, c.ours, c.difference, _tol_text(c),
                        c.verdict, c.why or "") for c in claims]), ""]


def _section_families(ctx) -> list:
    entries = family_claims.evaluate(family_claims.read_families(ctx.sweep_dir),
                                     _body_height_m(ctx.sweep_dir),
                                     family_claims.family_configs(ctx.sweep_dir),
                                     k_bounds=stiffness_bounds(ctx.sweep_dir))
    ctx.summary["family_claims"] = entries
    return family_claims.markdown(entries)


def _section_inconsistencies(ctx) -> list:
    items = paper_checks.inconsistencies(ctx.data.get("table1_paths") or {}, ctx.table1,
                                         ctx.data.get("table1_tol"))
    ctx.summary["inconsistencies"] = items
    return paper_checks.inconsistency_markdown(items)


def _section_fig4(ctx) -> list:
    if not ctx.table1:
        return ["## Fig. 4", "", "Not drawn: the Table 1 configs were not found.", ""]
    png = _save(fig4_gaits(ctx.table1), ctx.out, "fig4_table1_gaits")
    return ["## Fig. 4: the Table 1 gaits", "", f"![Fig. 4]({png})", ""]


def _section_fig5(ctx) -> list:
    lines = height_lines(ctx.rows)
    continued = ctx.data.get("fig5") or {}
    head = [f"## Fig. 5: against apex height at apex speed {FIG5_APEX_SPEED}", ""]
    if not lines and not continued:
        why = ("the sweep has no converged rows with direction == 'height' at apex speed "
               f"{FIG5_APEX_SPEED}" + (" (a stride sweep: its rows are strides)"
                                       if ctx.strides and not ctx.rows else "")
               + " and the Table 1 height branches were not traced")
        return head + [f"Not drawn: {why}.", ""]
    png = _save(fig5_apex_height(lines, FIG5_APEX_SPEED, continued=continued), ctx.out,
                "fig5_apex_height")
    md = head + [f"![Fig. 5]({png})", ""]
    if continued:
        md += ["Lines: the height branch through each Table 1 gait (`slipcop_ocp.branches."
               "trace` in `apex.height`), continued to the ends of (sin theta0, 1); markers: "
               "the sweep's height-line gaits. Branch ends: " + "; ".join(
                   f"{label}: y0 = {d['apex_height'][0]:.4f}-{d['apex_height'][-1]:.4f} "
                   f"({d['points']} verified gaits; ends {', '.join(d['ends'])})"
                   for label, d in continued.items()) + ".", ""]
    ctx.summary["fig5_continuation"] = {
        label: {k: v for k, v in d.items() if k != "rows"} for label, d in continued.items()}
    return md


def _section_fig6(ctx) -> list:
    means = mean_errors_by_speed(ctx.rows)
    ctx.summary["fig6_means"] = {c: dict(d) for c, d in means.items()}
    head = ["## Fig. 6: mean error against walking speed", ""]
    if not means:
        why = ("no converged step gaits off the bounds in sweep.csv"
               + (" (a stride sweep: Fig. 6's metrics are those of step gaits)"
                  if ctx.strides and not ctx.rows else ""))
        return head + [f"Not drawn: {why}.", ""]
    png = _save(fig6_errors(means), ctx.out, "fig6_errors")
    md = head + [f"![Fig. 6]({png})", "",
                 "Per gait family (model, branch with its COP rule, side of the branch's "
                 "folds; never pooled): the mean of the signed errors over the family's "
                 "converged gaits at each walking speed (all apex heights, as the paper "
                 "averages all limit cycles per speed), the band their least to largest "
                 "value. Gaits on a stiffness or COP bound are excluded (counted in the "
                 "table). Paper speed classes shaded.", ""]
    table = []
    for fam, d in means.items():
        for i, v in enumerate(d["apex_speed_mps"]):
            table.append([fam, f"{v:.3f}", d["count"][i], d["on_bound"][i]]
                         + [f"{100 * d[k][i]:+.1f} % ({100 * d[k + '_min'][i]:+.1f} to "
                            f"{100 * d[k + '_max'][i]:+.1f})" if np.isfinite(d[k][i])
                            else "n/a" for k, _ in ERROR_METRICS])
    return md + [_md_table(["gait family", "speed [m/s]", "gaits", "on a bound (excluded)"]
                           + [t for _, t in ERROR_METRICS], table), ""]


def _section_strides(ctx) -> list:
    return stride_section(ctx.strides, ctx.out)


def _section_asymmetry(ctx) -> list:
    return asymmetry_section(ctx.sweep_dir / "asymmetry", ctx.out)  # when the sweep ran it


def _section_moving_frame(ctx) -> list:
    md, ctx.summary["moving_frame"] = invariance.section(ctx.rows, ctx.table1)
    return md


def _section_human(ctx) -> list:
    if not converged(ctx.rows) and not ctx.table1:
        return ["## Human walking: the model beside published measurements", "",
                "Not drawn: the sweep has no converged step gaits and no Table 1 gaits "
                "were solved, so there is no model gait to set beside the human data.", ""]
    md, fig, ctx.summary["human_walking"] = human.section(ctx.rows, ctx.table1,
                                                          "fig7_human_walking.png")
    _save(fig, ctx.out, "fig7_human_walking")
    return md


#: the built-in sections, in order
SECTIONS = (_section_sweep, _section_policy, _section_claims, _section_families,
            _section_inconsistencies, _section_fig4, _section_fig5, _section_fig6,
            _section_strides, _section_asymmetry, _section_moving_frame, _section_human)


def read_speed_range(sweep_dir) -> dict | None:
    """``{model label: existence region}`` of ``SWEEP_DIR/speed_range.json`` (written by
    ``python benchmarks/speed_range.py --out SWEEP_DIR/speed_range.json``, the study of
    :mod:`slipcop_ocp.speed_range`), or None without it: the speed-range claims then come
    from the sweep's grid alone.

    Raises
    ------
    ConfigError
        The file is there but is not such a results file.
    """
    path = Path(sweep_dir) / SPEED_RANGE_FILE
    if not path.is_file():
        return None
    try:
        models = json.loads(path.read_text())["models"]
        if not all({"covered", "lowest", "highest", "agrees"} <= set(m)
                   for m in models.values()):
            raise KeyError("covered, lowest, highest, agrees")
    except (json.JSONDecodeError, KeyError, TypeError, AttributeError) as exc:
        raise ConfigError(path, "models", f"not a speed-range results file ({exc})",
                          "the output of python benchmarks/speed_range.py") from None
    return models


def write_report(sweep_dir, out_dir=None, table1=None, continuation=True) -> Path:
    """Write the figures, ``report.md`` and ``summary.json`` of a sweep folder; return
    the report path.

    Parameters
    ----------
    sweep_dir : path
        Folder with ``sweep.csv`` (from ``slipcop-ocp sweep``).
    out_dir : path, optional
        Default ``SWEEP_DIR/report``.
    table1 : dict, optional
        ``{label: GaitResult}`` for Fig. 4, the Table 1 claims and the inconsistencies;
        default: solved from the shipped configs (with the re-solves of rule "table1").
    continuation : bool
        Trace the Fig. 5 height branches of the Table 1 gaits to the ends of
        (sin theta0, 1) (:func:`slipcop_ocp.paper_checks.fig5_continuation`; needs the
        Table 1 gaits); False: Fig. 5 and its claims from the sweep's height grid only.
    """
    sweep_dir = Path(sweep_dir)
    rows = read_sweep(sweep_dir)
    out = Path(out_dir) if out_dir else sweep_dir / "report"
    out.mkdir(parents=True, exist_ok=True)
    table1 = solve_table1() if table1 is None else table1
    tol1 = table1_tolerances(table1) if table1 else {}
    folder = table1_configs_dir()
    paths = {label: folder / name for label, name in TABLE1_CONFIGS.items()
             if label in table1 and (folder / name).is_file()}
    # the claims, Fig. 5 and Fig. 6 are about step gaits (equal legs); stride rows
    # (unequal legs) go to their own section
    strides = [r for r in rows if r.get("period") == "stride"]
    steps = [r for r in rows if r.get("period") != "stride"]
    ctx = ReportContext(sweep_dir, out, steps, strides, table1)
    fig5 = (paper_checks.fig5_continuation(paths)
            if continuation and paths and height_lines(steps) else {})
    ctx.data.update(table1_tol=tol1, table1_paths=paths, fig5=fig5,
                    claims=paper_claims(steps, table1, tol1, continued=fig5,
                                        boundary=read_speed_range(sweep_dir)))
    md = [f"# Gait study report: `{sweep_dir}`", "",
          "Generated by `slipcop-ocp report`. Metric definitions and the experimental "
          "references: `slipcop-ocp help metrics`. Errors are relative and signed: (model - "
          "experiment) / experiment. The numbers are also in `summary.json`.", ""]
    for section in SECTIONS:
        md += section(ctx)
    path = out / "report.md"
    path.write_text("\n".join(md))

    if (sweep_dir / "summary.txt").is_file():
        shutil.copyfile(sweep_dir / "summary.txt", out / "sweep_summary.txt")
    meta = sweep_dir / "sweep_meta.json"
    ok = converged(rows)
    summary = {
        "sweep_dir": str(sweep_dir), "points": len(rows), "converged": len(ok),
        "stride_points": len(strides),
        "wall_time_s": _wall_time(sweep_dir),
        "sweep_meta": json.loads(meta.read_text()) if meta.is_file() else None,
        "grid_spacing_mps": grid_spacing_mps(steps),
        "iterations_converged": _iterations(ok),
        "lines": line_counts(steps),
        "tolerances": [asdict(t) for t in TOLERANCES],
        "table1": [_gait_record(label, g, tol1) for label, g in table1.items()
                   if label in TABLE1_CONFIGS],
        "table1_independent_source": TABLE1_INDEPENDENT_SOURCE,
        **ctx.summary,
    }
    (out / "summary.json").write_text(json.dumps(_jsonable(summary), indent=1) + "\n")
    return path


__all__ = ["read_speed_range", "SPEED_RANGE_FILE", "read_sweep", "mean_errors_by_speed",
           "height_lines", "paper_claims",
           "write_report", "ReportContext", "solve_table1",
           "status_counts", "table1_tolerances", "TOLERANCES", "half_unit", "curve_labels",
           "line_counts"]
