"""``slipcop-ocp report``: a sweep folder -> the paper's figures and ``report.md``.

Reads ``SWEEP_DIR/sweep.csv`` (one row per point, with ``status``, the scalar fields
of ``solution.json``, the metrics of :mod:`slipcop_ocp.metrics`, ``line``,
``direction`` and ``branch``) and writes into the output folder:

- ``fig4_table1_gaits.{png,pdf}``: GRF, COP speed and COM path of the three Table 1
  gaits (solved here from ``configs/table1_*.yaml``; a solve is ~0.1 s);
- ``fig5_apex_height.{png,pdf}``: gait variables against apex height, from the rows
  with ``direction == "height"`` at apex speed 0.335;
- ``fig6_errors.{png,pdf}``: per model and walking speed, the mean over the converged
  gaits of the absolute relative error of each Fig. 6 quantity (rows with
  ``direction == "speed"``, or all rows if the sweep has no speed lines);
- ``report.md`` embedding them, with the sweep's counts and a table of this package's
  numbers next to the values the paper states in its text.
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import ConfigError, load_config
from .figures import MODEL_LABELS, fig4_gaits, fig5_apex_height, fig6_errors, model_label
from .metrics import ERROR_METRICS
from .walking_domain import SPEED_CLASSES_MPS, speed_class

FIG5_APEX_SPEED = 0.335  # the paper's Fig. 5 study
TABLE1_CONFIGS = {"SLIP": "table1_slip.yaml", "SLIP_COP, mu = 0": "table1_slipcop_mu0.yaml",
                  "SLIP_COP, mu = 1": "table1_slipcop_mu1.yaml"}
TABLE1_PAPER_K = {"SLIP": 28.67, "SLIP_COP, mu = 0": 13.39, "SLIP_COP, mu = 1": 11.48}
SPEED_MATCH_MPS = 0.05  # a sweep speed this close to a speed the paper names stands for it


# -- reading ----------------------------------------------------------------------

def _value(text):
    if text is None:
        return None
    text = text.strip()
    if text in ("", "None", "null", "nan", "NaN"):
        return None
    try:
        return float(text)
    except ValueError:
        return text


def read_sweep(sweep_dir) -> list:
    """Rows of ``sweep.csv`` as dicts, numbers as floats, empty cells as None."""
    path = Path(sweep_dir) / "sweep.csv"
    if not Path(sweep_dir).is_dir():
        raise ConfigError(sweep_dir, "SWEEP_DIR", "not a folder", "a folder written by "
                          "slipcop-ocp sweep")
    if not path.exists():
        raise ConfigError(sweep_dir, "sweep.csv", "missing", "a folder written by "
                          "slipcop-ocp sweep")
    with open(path, newline="") as fh:
        rows = [{k: _value(v) for k, v in row.items() if k is not None}
                for row in csv.DictReader(fh)]
    missing = {"status", "model", "apex_speed"} - set(rows[0] if rows else {})
    if rows and missing:
        raise ConfigError(path, ", ".join(sorted(missing)), "column missing",
                          "the columns of slipcop-ocp sweep")
    for row in rows:
        row["label"] = model_label(row["model"], row.get("mu"))
    return rows


def converged(rows) -> list:
    return [r for r in rows if r.get("status") == "converged"
            and r.get("walking_speed_mps") is not None]


# -- aggregation ------------------------------------------------------------------

def _labels(rows):
    present = {r["label"] for r in rows}
    return [m for m in MODEL_LABELS if m in present] + sorted(present - set(MODEL_LABELS))


def fig6_rows(rows) -> list:
    """The rows Fig. 6 averages: the speed lines (Table 2 walking domain)."""
    speed = [r for r in rows if r.get("direction") == "speed"]
    return speed if speed else rows


def mean_errors_by_speed(rows) -> dict:
    """Per model and apex speed: mean |relative error| over the converged gaits.

    Returns
    -------
    dict
        ``{label: {"apex_speed_mps": array, "count": array, <error metric>: array}}``.
    """
    out = {}
    good = converged(fig6_rows(rows))
    for label in _labels(good):
        mine = [r for r in good if r["label"] == label]
        speeds = sorted({round(r["apex_speed_mps"], 9) for r in mine})
        d = {"apex_speed_mps": np.array(speeds), "count": np.zeros(len(speeds), int)}
        for key, _ in ERROR_METRICS:
            d[key] = np.full(len(speeds), np.nan)
        for i, v in enumerate(speeds):
            at = [r for r in mine if round(r["apex_speed_mps"], 9) == v]
            d["count"][i] = len(at)
            for key, _ in ERROR_METRICS:
                vals = [abs(r[key]) for r in at if r.get(key) is not None]
                d[key][i] = float(np.mean(vals)) if vals else np.nan
        out[label] = d
    return out


def height_lines(rows, apex_speed=FIG5_APEX_SPEED) -> dict:
    """Converged ``direction == "height"`` rows at ``apex_speed``, one curve per model
    (and per branch when a model has several), sorted by apex height."""
    good = [r for r in converged(rows) if r.get("direction") == "height"
            and abs(r["apex_speed"] - apex_speed) < 1e-9]
    out = {}
    for label in _labels(good):
        mine = [r for r in good if r["label"] == label]
        branches = sorted({str(r.get("branch")) for r in mine})
        for b in branches:
            part = sorted((r for r in mine if str(r.get("branch")) == b),
                          key=lambda r: r["apex_height"])
            name = label if len(branches) == 1 else f"{label} [{b}]"
            out[name] = {k: np.array([r.get(k) for r in part], float)
                         for k in part[0] if isinstance(part[0].get(k), float)}
            out[name]["rows"] = part
    return out


def status_counts(rows) -> list:
    """``(label, class, converged, failed)`` for every model and speed class."""
    table = []
    for label in _labels(rows):
        mine = [r for r in rows if r["label"] == label]
        for name, _, _ in SPEED_CLASSES_MPS + (("outside", 0, 0),):
            at = [r for r in mine if (speed_class(_apex_mps(r)) or "outside") == name]
            if at:
                ok = sum(r["status"] == "converged" for r in at)
                table.append((label, name, ok, len(at) - ok))
    return table


def _apex_mps(row) -> float:
    if row.get("apex_speed_mps") is not None:
        return row["apex_speed_mps"]
    g = 9.81 if row.get("gravity_mps2") is None else row["gravity_mps2"]
    L0 = 1.0 if row.get("leg_length_m") is None else row["leg_length_m"]
    return row["apex_speed"] * math.sqrt(g * L0)


# -- the paper's statements -----------------------------------------------------------

@dataclass
class Claim:
    """One value the paper states, this package's value, and the verdict."""

    statement: str
    paper: str
    ours: str
    difference: str
    agrees: bool | None  # None: not computable from this sweep
    why: str


def _pct(x):
    return f"{100 * x:.1f} %"


def _fmt(x, digits=3):
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def _value_claim(statement, paper, ours, rel_tol, why_differs, unit=""):
    if ours is None or not np.isfinite(ours):
        return Claim(statement, f"{paper}{unit}", "n/a", "n/a", None, why_differs)
    diff = ours - paper
    agrees = abs(diff) <= rel_tol * abs(paper)
    return Claim(statement, f"{paper:g}{unit}", f"{ours:.3f}{unit}",
                 f"{diff:+.3f} ({100 * diff / paper:+.1f} %)", agrees,
                 "" if agrees else why_differs)


def _error_claim(statement, paper_err, means, label, speed, abs_tol_pts, key, why):
    d = means.get(label)
    if d is None or not len(d["apex_speed_mps"]):
        return Claim(statement, _pct(paper_err), "n/a", "n/a", None,
                     f"no converged {label} gaits in this sweep")
    i = int(np.argmin(np.abs(d["apex_speed_mps"] - speed)))
    v_near = d["apex_speed_mps"][i]
    if abs(v_near - speed) > SPEED_MATCH_MPS:
        return Claim(statement, _pct(paper_err), "n/a", "n/a", None,
                     f"no converged {label} gait within {SPEED_MATCH_MPS} m/s of {speed} m/s "
                     f"(nearest {v_near:.3f} m/s)")
    ours = d[key][i]
    diff_pts = 100 * (ours - paper_err)
    agrees = abs(diff_pts) <= abs_tol_pts
    return Claim(statement, _pct(paper_err), f"{_pct(ours)} at {v_near:.3f} m/s "
                 f"(mean of {d['count'][i]})", f"{diff_pts:+.1f} points", agrees,
                 "" if agrees else why)


def _cop_rule_text(rows, label, speed=None):
    mine = [r for r in converged(fig6_rows(rows)) if r["label"] == label]
    if speed is not None:
        mine = [r for r in mine if abs(r["apex_speed_mps"] - speed) <= SPEED_MATCH_MPS]
    fd = [r["cop_speed_apex"] for r in mine if r.get("cop_speed_apex") is not None]
    if not fd:
        return ""
    travel = np.mean([r["cop_distance_m"] for r in mine])
    ref = np.mean([r["cop_distance_exp_m"] for r in mine])
    return (f"our {label} COP travels {travel:.3f} m per stance there (eq 10: {ref:.3f} m), "
            f"with apex COP speeds {min(fd):.3f}-{max(fd):.3f} set by the config's COP "
            "selection rule; the paper states its apex COP speed only at Table 1, and the "
            "COP travel grows with it")


def _ratio_text(rows, label, speed):
    mine = [r for r in converged(fig6_rows(rows)) if r["label"] == label
            and abs(r["apex_speed_mps"] - speed) <= SPEED_MATCH_MPS]
    if not mine:
        return ""
    mine.sort(key=lambda r: r["apex_height"])
    ratios = ", ".join(f"{r['swing_stance_ratio']:.3f} at y0 = {r['apex_height']:.4f}"
                       for r in mine)
    return (f"our ratios there: {ratios}; the ratio rises with the apex height, so the "
            "mean depends on the heights averaged over, which the paper does not state")


def paper_claims(rows, table1=None) -> list:
    """This package's numbers next to the values the paper states in its text."""
    claims = []
    means = mean_errors_by_speed(rows)
    lines = height_lines(rows)
    slip = next((d for n, d in lines.items() if n.startswith("SLIP") and "COP" not in n), None)
    mu1 = next((d for n, d in lines.items() if n.startswith("SLIP_COP, mu = 1")), None)

    if table1:
        for label, g in table1.items():
            claims.append(_value_claim(
                f"Table 1: stiffness of {label}", TABLE1_PAPER_K[label],
                g.stiffness if g.converged else None, 0.02,
                "the paper's optimiser stops at a looser tolerance (an independent shooting "
                "code gives this package's value, see README Table 1)"))
    if slip is not None:
        h = slip["apex_height"]
        sin_td = math.sin(slip["rows"][0]["touchdown_angle_rad"])
        grid = f"our height grid spans y0 = {h[0]:.4f}-{h[-1]:.4f} of ({sin_td:.4f}, 1)"
        why = (f"{grid}; k rises steeply near sin(theta0) (dk/dy0 = "
               f"{np.gradient(slip['stiffness'], h)[0]:.0f} at the low end), so the end "
               "values depend on how close to the interval ends the grid comes, which the "
               "paper does not state")
        claims.append(_value_claim("SLIP stiffness at the lowest apex height (Fig. 5a)",
                                   22.75, slip["stiffness"][0], 0.03, why))
        claims.append(_value_claim("SLIP stiffness at the highest apex height (Fig. 5a)",
                                   29.54, slip["stiffness"][-1], 0.03, why))
        claims.append(_value_claim(
            f"SLIP swing/stance ratio as y0 -> 1 (Fig. 5f; ours at y0 = {h[-1]:.4f})",
            0.4, slip["swing_stance_ratio"][-1], 0.10,
            f"our SLIP ratio rises from {slip['swing_stance_ratio'][0]:.3f} to "
            f"{slip['swing_stance_ratio'][-1]:.3f} over the grid; 'around 0.4' is read off "
            "the paper's figure"))
    else:
        claims.append(Claim("SLIP stiffness 22.75 -> 29.54 with apex height (Fig. 5a)",
                            "22.75 -> 29.54", "n/a", "n/a", None,
                            "the sweep has no SLIP height line at apex speed 0.335"))
    if mu1 is not None:
        h = mu1["apex_height"]
        ours = float(np.interp(0.99, h, mu1["step_length_m"])) if h[0] <= 0.99 <= h[-1] \
            else None
        fd = mu1["cop_speed_apex"]
        why = (f"our mu = 1 height line uses apex COP speeds {fd.min():.3f}-{fd.max():.3f} "
               "(the paper's Table 1 / Fig. 5: 0.087); the step length grows with the COP "
               "speed" if abs(fd.mean() - 0.087) > 1e-6 else
               "same apex COP speed as the paper (0.087): the gap is in the gait itself, "
               "e.g. another member of the coexisting gaits (branch)")
        if ours is None:
            why = f"our mu = 1 height line spans y0 = {h[0]:.4f}-{h[-1]:.4f}, not 0.99"
        claims.append(_value_claim("SLIP_COP mu = 1 step length at y0 = 0.99 (Fig. 5c)",
                                   0.46, ours, 0.05, why, unit=" m"))
    else:
        claims.append(Claim("SLIP_COP mu = 1 step length at y0 = 0.99 (Fig. 5c)", "0.46 m",
                            "n/a", "n/a", None, "no SLIP_COP mu = 1 height line at 0.335"))

    cop = [r for r in converged(fig6_rows(rows)) if r["model"] == "slip_cop"]
    gam = [r["vpp_factor"] for r in cop if r.get("vpp_factor") is not None]
    if gam:
        claims.append(_value_claim(
            f"SLIP_COP mean VPP factor gamma (ours over {len(gam)} gaits, range "
            f"{min(gam):.2f}-{max(gam):.2f}; paper's range 1.33-2.1)", 1.4,
            float(np.mean(gam)), 0.05,
            "gamma follows the COP travel per stance, set here by the COP selection rule"))
        err = [abs(r["vpp_factor_rel_error"]) for r in cop]
        claims.append(_value_claim("SLIP_COP mean VPP factor error (Fig. 6d)", 0.20,
                                   float(np.mean(err)), 0.25,
                                   "follows from the mean gamma above"))
    claims.append(_error_claim("D_COP error, SLIP_COP mu = 1 at 0.75 m/s (Fig. 6f)", 0.04,
                               means, "SLIP_COP, mu = 1", 0.75, 5, "cop_distance_rel_error",
                               _cop_rule_text(rows, "SLIP_COP, mu = 1", 0.75)))
    claims.append(_error_claim("D_COP error, SLIP_COP mu = 0 at 1.4 m/s (Fig. 6f)", 0.07,
                               means, "SLIP_COP, mu = 0", 1.4, 5, "cop_distance_rel_error",
                               _cop_rule_text(rows, "SLIP_COP, mu = 0", 1.4)))
    for label, paper_err in (("SLIP", 0.2572), ("SLIP_COP, mu = 0", 0.5517),
                             ("SLIP_COP, mu = 1", 0.6113)):
        claims.append(_error_claim(f"swing/stance error, {label} at 1.36 m/s (Fig. 6b)",
                                   paper_err, means, label, 1.36, 5, "swing_stance_rel_error",
                                   _ratio_text(rows, label, 1.36)))
    claims += speed_range_claims(rows)
    return claims


PAPER_SPEED_RANGE = {"SLIP": ("very slow", "slow"), "SLIP_COP, mu = 0": ("very slow", "very fast"),
                     "SLIP_COP, mu = 1": ("very slow", "very fast")}


def speed_range_claims(rows) -> list:
    out = []
    names = [c[0] for c in SPEED_CLASSES_MPS]
    good = converged(fig6_rows(rows))
    for label, (lo, hi) in PAPER_SPEED_RANGE.items():
        tried = [r for r in fig6_rows(rows) if r["label"] == label]
        if not tried:
            continue
        mine = sorted({_apex_mps(r) for r in good if r["label"] == label})
        paper = f"{lo} to {hi} ({_class_edge(lo, 1):.2f}-{_class_edge(hi, 2):.2f} m/s)"
        if not mine:
            out.append(Claim(f"{label}: speeds with gaits", paper, "none", "n/a", False,
                             f"none of the {len(tried)} points converged"))
            continue
        classes = [speed_class(v) for v in mine if speed_class(v)]
        c_lo = min(classes, key=names.index) if classes else "outside"
        c_hi = max(classes, key=names.index) if classes else "outside"
        agrees = (c_lo, c_hi) == (lo, hi)
        span = sorted({_apex_mps(r) for r in tried})
        why = ""
        if not agrees:
            why = (f"the sweep tried {span[0]:.2f}-{span[-1]:.2f} m/s; gaits converged at "
                   f"{mine[0]:.2f}-{mine[-1]:.2f} m/s")
            beyond = [r for r in tried if r.get("status") != "converged"
                      and _apex_mps(r) > mine[-1]]
            if beyond:
                first = min(beyond, key=_apex_mps)
                text = str(first.get("note") or first.get("failure") or first["status"])
                why += (f"; above, {len(beyond)} points fail, the first at "
                        f"{_apex_mps(first):.2f} m/s: {text[:160]}")
        out.append(Claim(f"{label}: speeds with gaits", paper,
                         f"{c_lo} to {c_hi} ({mine[0]:.2f}-{mine[-1]:.2f} m/s)",
                         "same classes" if agrees else "different classes", agrees, why))
    return out


def _class_edge(name, i):
    return next(c[i] for c in SPEED_CLASSES_MPS if c[0] == name)


# -- the Table 1 gaits ------------------------------------------------------------------

def table1_configs_dir() -> Path:
    from .config import shipped_configs_dir

    return shipped_configs_dir()


def solve_table1(configs_dir=None) -> dict:
    """The three Table 1 gaits, solved from the shipped configs."""
    from .solver import solve

    folder = Path(configs_dir) if configs_dir else table1_configs_dir()
    return {label: solve(load_config(folder / name)) for label, name in TABLE1_CONFIGS.items()
            if (folder / name).exists()}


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


def write_report(sweep_dir, out_dir=None, table1=None) -> Path:
    """Write the figures and ``report.md`` of a sweep folder; return the report path.

    Parameters
    ----------
    sweep_dir : path
        Folder with ``sweep.csv`` (from ``slipcop-ocp sweep``).
    out_dir : path, optional
        Default ``SWEEP_DIR/report``.
    table1 : dict, optional
        ``{label: GaitResult}`` for Fig. 4; default: solved from the shipped configs.
    """
    sweep_dir = Path(sweep_dir)
    rows = read_sweep(sweep_dir)
    out = Path(out_dir) if out_dir else sweep_dir / "report"
    out.mkdir(parents=True, exist_ok=True)
    table1 = solve_table1() if table1 is None else table1

    md = [f"# Gait study report: `{sweep_dir}`", "",
          "Generated by `slipcop-ocp report`. Metric definitions and the experimental "
          "references: `docs/metrics.md`. Errors are relative: (model - experiment) / "
          "experiment; the figures show the mean of their absolute values.", ""]
    ok = converged(rows)
    missing, planned = missing_points(sweep_dir, rows)
    partial = []
    if missing:
        text = (f"partial sweep: {missing} of the {planned} planned points have no row in "
                f"{sweep_dir / 'sweep.csv'} (interrupted? continue it with slipcop-ocp sweep "
                "--resume); the figures and claims use the rows present")
        warnings.warn(text, PartialSweepWarning, stacklevel=2)
        partial = [f"**Warning: {text}.**", ""]
    md += ["## The sweep", "", *partial,
           f"{len(rows)} points, {len(ok)} converged gaits.", "",
           _md_table(["model", "speed class", "converged", "failed"], status_counts(rows)), ""]

    claims = paper_claims(rows, table1)
    md += ["## This package against the paper's text", "",
           "Each row: a value the paper states, the same quantity computed from this "
           "sweep, the difference, and where they differ the reason as far as the data "
           "show.", "",
           _md_table(["statement", "paper", "this package", "difference", "agrees", "why"],
                     [(c.statement, c.paper, c.ours, c.difference,
                       {True: "yes", False: "no", None: "n/a"}[c.agrees], c.why or "")
                      for c in claims]), ""]

    if table1:
        png = _save(fig4_gaits(table1), out, "fig4_table1_gaits")
        md += ["## Fig. 4: the Table 1 gaits", "", f"![Fig. 4]({png})", ""]
    else:
        md += ["## Fig. 4", "", "Not drawn: the Table 1 configs were not found.", ""]

    lines = height_lines(rows)
    note = None if lines else ("no converged rows with direction == 'height' at apex speed "
                               f"{FIG5_APEX_SPEED} in sweep.csv")
    png = _save(fig5_apex_height(lines, FIG5_APEX_SPEED, note), out, "fig5_apex_height")
    md += ["## Fig. 5: against apex height at apex speed 0.335", "", f"![Fig. 5]({png})", ""]
    if note:
        md += [f"Note: {note}; the panels are empty.", ""]

    means = mean_errors_by_speed(rows)
    png = _save(fig6_errors(means), out, "fig6_errors")
    md += ["## Fig. 6: mean error against walking speed", "", f"![Fig. 6]({png})", "",
           "Mean over the converged gaits at each walking speed (the speed the apex speed "
           "stands for). Paper speed classes shaded.", ""]
    table = []
    for label, d in means.items():
        for i, v in enumerate(d["apex_speed_mps"]):
            table.append([label, f"{v:.3f}", d["count"][i]]
                         + [_pct(d[k][i]) if np.isfinite(d[k][i]) else "n/a"
                            for k, _ in ERROR_METRICS])
    md += [_md_table(["model", "speed [m/s]", "gaits"] + [t for _, t in ERROR_METRICS], table),
           ""]
    path = out / "report.md"
    path.write_text("\n".join(md))
    return path


__all__ = ["read_sweep", "mean_errors_by_speed", "height_lines", "paper_claims",
           "write_report", "solve_table1", "status_counts"]
