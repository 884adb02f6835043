"""The rows of a sweep folder as the report reads them: ``sweep.csv`` as dicts, each row's
model, curve (model, branch and its COP rule) and gait family (curve and branch side), and
the aggregates the claims and figures use (Fig. 6's per-speed means per gait family, the
Fig. 5 height lines, the status counts)."""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np
import yaml

from .branches.columns import upgrade_row
from .config import ConfigError, StiffnessConfig
from .metrics import ERROR_METRICS
from .paper_figures import MODEL_LABELS, model_label
from .sweep.table import row_problem
from .verdicts import on_bound
from .walking_domain import SPEED_CLASSES_MPS, speed_class

FIG5_APEX_SPEED = 0.335  # the paper's Fig. 5 study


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
    """Rows of ``sweep.csv`` as dicts, numbers as floats, empty cells as None; the
    durations of a table of schema version 1 under their version-2 names
    (:func:`~slipcop_ocp.branches.columns.upgrade_row`).

    Each row gets ``label`` (the model, e.g. ``"SLIP_COP, mu = 1"``), ``curve`` (the
    model and its branch with the branch's COP rule, see :func:`curve_labels`),
    ``family`` (the curve and the side of the branch's folds, :func:`family_label`: the
    gait family every claim and Fig. 6 are judged on) and ``bound`` (the bound the gait
    sits on, :func:`slipcop_ocp.verdicts.on_bound`, or "").
    """
    path = Path(sweep_dir) / "sweep.csv"
    if not Path(sweep_dir).is_dir():
        raise ConfigError(sweep_dir, "SWEEP_DIR", "not a folder", "a folder written by "
                          "slipcop-ocp sweep")
    if not path.exists():
        raise ConfigError(sweep_dir, "sweep.csv", "missing", "a folder written by "
                          "slipcop-ocp sweep")
    damaged = ("rows as slipcop-ocp sweep writes them (a damaged table: `slipcop-ocp sweep "
               "--resume` drops damaged rows and solves those points again)")
    try:
        with open(path, newline="") as fh:
            reader = csv.DictReader(fh)
            missing = {"status", "model", "apex_speed"} - set(reader.fieldnames or ())
            if missing:
                raise ConfigError(path, ", ".join(sorted(missing)), "column missing",
                                  "the columns of slipcop-ocp sweep")
            raw = []
            for row in reader:
                problem = row_problem(row)
                if problem:
                    raise ConfigError(path, f"line {reader.line_num}", problem, damaged)
                raw.append(row)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ConfigError(path, "<file>", f"not a CSV table: {exc}", damaged) from None
    if not raw:
        raise ConfigError(path, "<rows>", "no rows (the sweep stopped before its first "
                          "point?)", "a sweep.csv with rows: run the sweep, or continue it "
                          "with slipcop-ocp sweep --resume")
    # a table of schema version 1 has other duration names: read as version 2
    rows = [{k: _value(v) for k, v in upgrade_row(row).items()} for row in raw]
    k_bounds = stiffness_bounds(sweep_dir)
    for row in rows:
        row["label"] = model_label(row["model"], row.get("mu"))
        row["bound"] = on_bound(row, k_bounds) if row.get("status") == "converged" else ""
    names = curve_labels(rows)
    for row in rows:
        row["curve"] = names[(row["label"], branch_of(row))]
        row["family"] = family_label(row["curve"], row.get("branch_side"))
    return rows


def stiffness_bounds(sweep_dir) -> tuple:
    """Algorithm 1's stiffness bounds as the sweep's config sets them (default 5, 80)."""
    try:
        raw = yaml.safe_load((Path(sweep_dir) / "sweep_config.yaml").read_text())
        return float(raw["stiffness"]["lower"]), float(raw["stiffness"]["upper"])
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        return StiffnessConfig().lower, StiffnessConfig().upper


def converged(rows) -> list:
    return [r for r in rows if r.get("status") == "converged"
            and r.get("walking_speed_mps") is not None]


def judged(rows) -> list:
    """The converged rows a claim judges: those on no bound (rule "family")."""
    return [r for r in converged(rows) if not r.get("bound")]


def branch_of(row) -> str:
    b = row.get("branch")
    return "" if b is None else str(b)


def cop_fraction(row):
    """Where the apex COP speed lies in the Table 2 interval, or None."""
    fd, lo, hi = (row.get(k) for k in ("cop_speed_apex", "cop_speed_lower_bound",
                                       "cop_speed_upper_bound"))
    if None in (fd, lo, hi) or not isinstance(fd, float) or hi - lo <= 0:
        return None
    return (fd - lo) / (hi - lo)


def curve_labels(rows) -> dict:
    """``{(model label, branch): curve label}``: the model, its branch and, for
    SLIP_COP, its COP rule as the converged rows show it, in words.

    ``"SLIP_COP, mu = 1 [paper branch; apex COP speed 5 % into the Table 2 range]"``: a
    branch whose converged gaits all have the apex COP speed at one fraction f of the
    Table 2 interval (to 1e-6) is labelled with f; otherwise with its apex COP speed or
    their range.
    """
    out = {}
    for key in sorted({(r["label"], branch_of(r)) for r in rows}):
        label, branch = key
        parts = [f"{branch.replace('_', ' ')} branch"] if branch else []
        good = [r for r in rows if (r["label"], branch_of(r)) == key
                and r.get("status") == "converged" and r.get("model") == "slip_cop"]
        fr = [f for f in map(cop_fraction, good) if f is not None]
        fd = [r["cop_speed_apex"] for r in good if isinstance(r.get("cop_speed_apex"), float)]
        if fr and max(fr) - min(fr) < 1e-6:
            parts.append(f"apex COP speed {100 * np.mean(fr):.0f} % into the Table 2 range")
        elif fd and max(fd) - min(fd) < 1e-9:
            parts.append(f"apex COP speed {fd[0]:.3f}")
        elif fd:
            parts.append(f"apex COP speeds {min(fd):.3f}-{max(fd):.3f}")
        out[key] = f"{label} [{'; '.join(parts)}]" if parts else label
    return out


def side_words(side) -> str:
    """A branch side (``branch_side`` of ``sweep.csv``: ``a``, ``a-up1``, ``b-down2``...)
    in words; "" for none."""
    side = "" if side is None else str(side)
    m = re.fullmatch(r"([a-z]+)((?:-(?:up|down)\d+)*)", side)
    if not m:
        return side
    letter, folds = m.group(1), re.findall(r"(up|down)(\d+)", m.group(2))
    parts = [] if letter == "a" else [f"re-seeded branch {letter}"]
    if folds:
        d, n = folds[-1]
        parts.append(f"past fold {n} (met going {d})")
    return ", ".join(parts) or "start side"


def family_label(curve: str, side) -> str:
    """The gait family of a row: its curve and, when it has one, its branch side."""
    words = side_words(side)
    if not words:
        return curve
    return f"{curve[:-1]}; {words}]" if curve.endswith("]") else f"{curve} [{words}]"


def model_order(rows):
    present = {r["label"] for r in rows}
    return [m for m in MODEL_LABELS if m in present] + sorted(present - set(MODEL_LABELS))


def _order(rows, key):
    """The values of ``row[key]`` in model order, then by the branch's apex COP speed
    fraction (the Table 1 fractions first), then by branch side (the start side first,
    then past fold 1, 2, ...), then by name."""
    out = []
    for label in model_order(rows):
        names = {r[key] for r in rows if r["label"] == label}

        def rank(name):
            mine = [r for r in rows if r[key] == name]
            fr = [f for f in map(cop_fraction, mine) if f is not None]
            sides = sorted((len(s), s) for s in (str(r.get("branch_side") or "")
                                                 for r in mine))
            return (round(min(fr), 6) if fr else 0.0, sides[0] if sides else (0, ""), name)

        out += sorted(names, key=rank)
    return out


def curve_order(rows):
    """Curve labels (model and branch) in model order."""
    return _order(rows, "curve")


def family_order(rows):
    """Gait family labels (model, branch, side) in model order."""
    return _order(rows, "family")


def fig6_rows(rows) -> list:
    """The rows Fig. 6 averages: the speed lines (Table 2 walking domain)."""
    speed = [r for r in rows if r.get("direction") == "speed"]
    return speed if speed else rows


def mean_errors_by_speed(rows) -> dict:
    """Per gait family (model, branch and branch side: rule "family") and apex speed: the
    mean, least and largest *signed* relative error over the family's converged gaits at
    that speed (all apex heights, as the paper's Fig. 6 averages "all limit cycle
    solutions" per speed), and the mean |error|. Families are never pooled; gaits on a
    bound are excluded and counted.

    Returns
    -------
    dict
        ``{family label: {"model": model label, "curve": curve label, "apex_speed_mps":
        array, "count": array, "on_bound": array, <error metric>: mean signed error,
        <metric>_min, <metric>_max, <metric>_abs: arrays}}``.
    """
    out = {}
    speed_rows = converged(fig6_rows(rows))
    for family in family_order(speed_rows):
        all_mine = [r for r in speed_rows if r["family"] == family]
        mine = [r for r in all_mine if not r.get("bound")]
        if not mine:
            continue
        speeds = sorted({round(r["apex_speed_mps"], 9) for r in mine})
        n = len(speeds)
        d = {"model": mine[0]["label"], "curve": mine[0]["curve"],
             "side": mine[0].get("branch_side"), "apex_speed_mps": np.array(speeds),
             "count": np.zeros(n, int), "on_bound": np.zeros(n, int)}
        for key, _ in ERROR_METRICS:
            for suffix in ("", "_min", "_max", "_abs"):
                d[key + suffix] = np.full(n, np.nan)
        for i, v in enumerate(speeds):
            at = [r for r in mine if round(r["apex_speed_mps"], 9) == v]
            d["count"][i] = len(at)
            d["on_bound"][i] = sum(1 for r in all_mine if r.get("bound")
                                   and round(r["apex_speed_mps"], 9) == v)
            for key, _ in ERROR_METRICS:
                vals = [r[key] for r in at if isinstance(r.get(key), float)]
                if vals:
                    d[key][i], d[key + "_abs"][i] = np.mean(vals), np.mean(np.abs(vals))
                    d[key + "_min"][i], d[key + "_max"][i] = min(vals), max(vals)
        out[family] = d
    return out


def height_lines(rows, apex_speed=FIG5_APEX_SPEED) -> dict:
    """Converged ``direction == "height"`` rows at ``apex_speed``, one curve per gait
    family (model, branch and side), sorted by apex height."""
    good = [r for r in converged(rows) if r.get("direction") == "height"
            and abs(r["apex_speed"] - apex_speed) < 1e-9]
    out = {}
    for label in model_order(good):
        mine = [r for r in good if r["label"] == label]
        families = family_order(mine)
        for fam in families:
            part = sorted((r for r in mine if r["family"] == fam),
                          key=lambda r: r["apex_height"])
            name = label if len(families) == 1 else fam
            out[name] = {k: np.array([r.get(k) for r in part], float)
                         for k in part[0] if isinstance(part[0].get(k), float)}
            out[name]["rows"] = part
    return out


#: the row statuses the sweep writes, as the report's tables name them (docs/outputs.md)
STATUS_WORDS = (("converged", "converged"), ("no_gait", "no gait (branch ended before)"),
                ("failed", "failed (solver)"))


def status_counts(rows) -> list:
    """``(curve, class, converged, no gait, failed)`` for every model, branch and speed
    class (all directions): ``no_gait`` rows are points the line's branches end before (a
    fold or a bound), not solver failures."""
    table = []
    for curve in curve_order(rows):
        mine = [r for r in rows if r["curve"] == curve]
        for name, _, _ in SPEED_CLASSES_MPS + (("outside", 0, 0),):
            at = [r for r in mine if (speed_class(apex_mps(r)) or "outside") == name]
            if at:
                table.append((curve, name, *(sum(r["status"] == s for r in at)
                                             for s, _ in STATUS_WORDS)))
    return table


def line_counts(rows) -> list:
    """Converged / points per direction, model, branch and speed class, as dicts."""
    out = []
    for direction in ("speed", "height"):
        part = [r for r in rows if r.get("direction") == direction]
        for curve in curve_order(part):
            mine = [r for r in part if r["curve"] == curve]
            d = {"direction": direction, "model": mine[0]["model"], "mu": mine[0].get("mu"),
                 "branch": branch_of(mine[0]), "label": mine[0]["label"], "curve": curve,
                 "points": len(mine), "converged": sum(r["status"] == "converged" for r in mine),
                 "classes": {}}
            if direction == "speed":
                for name, _, _ in SPEED_CLASSES_MPS:
                    at = [r for r in mine if speed_class(apex_mps(r)) == name]
                    d["classes"][name] = {"points": len(at), "converged": sum(
                        r["status"] == "converged" for r in at)}
            out.append(d)
    return out


def apex_mps(row) -> float:
    if row.get("apex_speed_mps") is not None:
        return row["apex_speed_mps"]
    g = 9.81 if row.get("gravity_mps2") is None else row["gravity_mps2"]
    L0 = 1.0 if row.get("leg_length_m") is None else row["leg_length_m"]
    return row["apex_speed"] * math.sqrt(g * L0)


def grid_spacing_mps(rows):
    """Median spacing of the speed lines' grid speeds [m/s], or None."""
    v = sorted({round(apex_mps(r), 9) for r in fig6_rows(rows)
                if r.get("direction", "speed") == "speed"})
    return float(np.median(np.diff(v))) if len(v) > 1 else None


__all__ = ["read_sweep", "converged", "judged", "curve_labels", "family_label", "side_words",
           "fig6_rows", "mean_errors_by_speed", "height_lines", "status_counts",
           "line_counts", "grid_spacing_mps", "apex_mps", "stiffness_bounds",
           "STATUS_WORDS", "FIG5_APEX_SPEED"]
