"""Compare two sets of gaits (e.g. collocation against shooting), matched by condition.

A source is any of

- a ``solution.json`` (or a run folder holding one);
- a folder of them, searched recursively (e.g. a sweep's ``gaits/``);
- a sweep table ``sweep.csv`` (one row per gait with the scalar fields of
  ``solution.json``, phase durations as ``t_1, t_2, t_3``, metrics by name; a table of
  schema version 1 names them ``t_single_1, t_double, t_single_2``);
- a minimal CSV from other shooting code, with the columns
  :data:`MINIMAL_COLUMNS` (``model, mu, apex_speed, apex_height, touchdown_angle_deg,
  stiffness, cop_speed_apex, cop_speed_touchdown``; ``mu`` empty for SLIP; lines
  starting with ``#`` are comments). Durations, metrics, times may be added as
  further columns and are then compared too.

An external CSV (one without the sweep table's ``row_id`` column) must be complete: a
row with fewer or more cells than the header, or an empty or NaN value, is an error that
names the row. It may have a ``cop_selection`` column (the ``cop.selection`` rule of the
config, see ``docs/config.md``).

Gaits are matched on ``(model, mu, apex_speed, apex_height)`` with speeds and heights
rounded to ``decimals`` (6), and on the COP selection rule where both sides record one
(a gait made with the same rule is preferred). When a condition holds several gaits
(coexisting branches), each gait of A is paired with the gait of B nearest in
stiffness. Two kinds of match are reported as warnings (:attr:`Comparison.warnings`):
candidates at one condition made by different methods (e.g. a collocation and a
shooting gait of the same config: only one of them is paired; compare one method per
source to choose), and a SLIP_COP pair whose COP selection rules differ (for mu = 1 they
select different members of a gait family). For every
pair the table has A's and B's values and the difference ``d_<q> = B - A`` of the
stiffness, COP speeds, phase durations, touchdown angle and every metric both sides
have, and solve times and iteration counts side by side.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .branches.columns import LEGACY_DURATIONS, duration_columns
from .config import ConfigError
from .gait import MODELS
from .metrics import METRICS
from .result import read_solution
from .verify import saved_results

MINIMAL_COLUMNS = ("model", "mu", "apex_speed", "apex_height", "touchdown_angle_deg",
                   "stiffness", "cop_speed_apex", "cop_speed_touchdown")
DURATIONS = duration_columns(3)  # a step's single, double and single stance
STEP_LEGACY = {k: v for k, v in LEGACY_DURATIONS.items() if k.startswith("t_single_")
               or k == "t_double"}
GAIT_QUANTITIES = ("stiffness", "cop_speed_apex", "cop_speed_touchdown") + DURATIONS
METRIC_NAMES = tuple(m.name for m in METRICS)
SIDE_BY_SIDE = ("method", "status", "solve_time_s", "iterations")
DECIMALS = 6
MAX_DECIMALS = 15  # a double has about 16 significant digits
SHORT = {"stiffness": "k", "cop_speed_apex": "fd_apex", "cop_speed_touchdown": "fd_td",
         "t_1": "T1", "t_2": "T2", "t_3": "T3"}


@dataclass
class Comparison:
    """Matched pairs of two sources and their differences."""

    source_a: str
    source_b: str
    quantities: tuple  # compared, in column order (gait quantities, touchdown angle, metrics)
    rows: list  # one dict per matched pair (see :meth:`columns`)
    unmatched_a: list = field(default_factory=list)
    unmatched_b: list = field(default_factory=list)
    warnings: list = field(default_factory=list)  # ambiguous or questionable matches

    def columns(self) -> list:
        cols = ["model", "mu", "apex_speed", "apex_height"]
        cols += [f"{c}_{s}" for c in SIDE_BY_SIDE for s in "ab"]
        for q in self.quantities:
            cols += [f"{q}_a", f"{q}_b", f"d_{q}"]
        return cols

    def max_abs_difference(self, quantity) -> float:
        vals = [abs(r[f"d_{quantity}"]) for r in self.rows if np.isfinite(r[f"d_{quantity}"])]
        return max(vals) if vals else math.nan


# -- reading ----------------------------------------------------------------------------

def _number(value, source, column, row):
    if value is None or (isinstance(value, str) and value.strip().lower() in
                         ("", "nan", "null", "none")):
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ConfigError(source, f"{column} (row {row})", f"not a number: {value!r}",
                          "a number") from None


def _mu(value, model, source, row):
    m = _number(value, source, "mu", row)
    if model == "slip":
        return None
    if m not in (0.0, 1.0):
        raise ConfigError(source, f"mu (row {row})", f"got {value!r} for slip_cop", "0 or 1")
    return int(m)


def _from_solution(path: Path) -> dict:
    d = read_solution(path)  # ResultFileError (exit 2) for a damaged file
    rec = {k: d.get(k) for k in ("model", "mu", "apex_speed", "apex_height", "stiffness",
                                 "cop_speed_apex", "cop_speed_touchdown") + SIDE_BY_SIDE}
    rec["cop_selection"] = (((d.get("config") or {}).get("cop") or {}).get("selection")
                            if d["model"] == "slip_cop" else None)
    rec["touchdown_angle_deg"] = math.degrees(d["touchdown_angle_rad"])
    for name, v in zip(DURATIONS, d.get("phase_durations") or []):
        rec[name] = v
    rec.update({k: v for k, v in (d.get("metrics") or {}).items() if k in METRIC_NAMES})
    rec["source"] = str(path)
    return {k: (math.nan if v is None and k not in ("mu", "method", "status", "cop_selection")
                else v) for k, v in rec.items()}


def _from_csv(path: Path) -> list:
    try:
        with open(path, newline="") as fh:
            lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    except UnicodeDecodeError:
        raise ConfigError(path, "<file>", "not a text file", "a CSV table") from None
    reader = csv.DictReader(lines)
    # a step's durations by their schema-version-1 names (the stride's are not compared)
    reader.fieldnames = [STEP_LEGACY.get(c, c) for c in reader.fieldnames or []]
    header = reader.fieldnames
    # the sweep writes whole lines: one without its line end was cut (a killed sweep)
    if "row_id" in header and len(lines) > 1 and not lines[-1].endswith("\n"):
        raise ConfigError(path, f"row {len(lines) - 1}", "the last line is cut (no line "
                          "end: an interrupted write?)", "whole rows (slipcop-ocp sweep "
                          "--resume drops a cut row and solves it again)")
    for col in ("model", "mu", "apex_speed", "apex_height", "stiffness"):
        if col not in header:
            raise ConfigError(path, col, "missing column",
                              "columns " + ", ".join(MINIMAL_COLUMNS))
    out = []
    # A sweep table also has text columns (row_id, line, branch, failure, ...): only the
    # quantities compare knows are read as numbers; rows without a gait are skipped.
    known = set(MINIMAL_COLUMNS) | set(DURATIONS) | set(METRIC_NAMES) | {
        "touchdown_angle_rad", "solve_time_s", "iterations"}
    numeric = [c for c in header if c not in ("model", "mu", "method", "status")
               and (c in known or c.removeprefix("metrics.") in known)]
    external = "row_id" not in header  # a sweep table has empty cells where no value
    for i, raw in enumerate(reader, start=1):
        if None in raw or any(v is None for v in raw.values()):  # cut or extra cells
            cells = len(header) + len(raw.get(None) or []) - sum(v is None for v in
                                                                 raw.values())
            raise ConfigError(path, f"row {i}", f"{cells} cells, the header has "
                              f"{len(header)}", "one value per column")
        if (raw.get("status") or "converged").strip() != "converged":
            continue
        model = (raw["model"] or "").strip().lower()
        if model not in MODELS:
            raise ConfigError(path, f"model (row {i})", f"got {raw['model']!r}",
                              " | ".join(MODELS))
        rec = {"model": model, "mu": _mu(raw["mu"], model, path, i),
               "method": (raw.get("method") or "external").strip(),
               "status": (raw.get("status") or "").strip() or None, "source": f"{path}:{i}"}
        rec["cop_selection"] = ((raw.get("cop_selection") or "").strip() or None
                                if model == "slip_cop" else None)
        for c in numeric:
            name = c[len("metrics."):] if c.startswith("metrics.") else c
            rec[name] = _number(raw[c], path, c, i)
            if external and not math.isfinite(rec[name]):
                raise ConfigError(path, f"{c} (row {i})", f"got {raw[c]!r}",
                                  "a finite number (an external CSV has no empty or NaN "
                                  "values)")
        if "touchdown_angle_deg" not in rec and "touchdown_angle_rad" in rec:
            rec["touchdown_angle_deg"] = math.degrees(rec.pop("touchdown_angle_rad"))
        out.append(rec)
    return out


def load_records(path) -> list:
    """Gaits of one source as flat dicts (see the module docstring for the sources).

    Raises
    ------
    ConfigError
        Path missing, no gaits, or a CSV with missing columns or bad values.
    """
    path = Path(path)
    if not path.exists():
        raise ConfigError(path, "<path>", "does not exist",
                          "a solution.json, a folder of them, or a CSV table")
    if path.is_file() and path.suffix.lower() == ".csv":
        recs = _from_csv(path)
    else:
        recs = [_from_solution(p) for p in saved_results(path)]
    if not recs:
        raise ConfigError(path, "<path>", "holds no gaits",
                          "a solution.json, a folder of them, or a CSV table")
    return recs


# -- matching -----------------------------------------------------------------------------

def condition_key(rec: dict, decimals: int = DECIMALS) -> tuple:
    """``(model, mu, apex_speed, apex_height)`` rounded to ``decimals``."""
    return (rec["model"], rec["mu"], round(float(rec["apex_speed"]), decimals),
            round(float(rec["apex_height"]), decimals))


def compare(a, b, decimals: int = DECIMALS) -> Comparison:
    """Match the gaits of two sources and tabulate their differences (``B - A``).

    Parameters
    ----------
    a, b : str or Path
        Sources (see the module docstring).
    decimals : int
        Apex speeds and heights are matched after rounding to this many decimals
        (0 to :data:`MAX_DECIMALS`).

    Raises
    ------
    ConfigError
        ``decimals`` out of its range, a source missing, empty or damaged.
    """
    if isinstance(decimals, bool) or not isinstance(decimals, int) \
            or not 0 <= decimals <= MAX_DECIMALS:
        raise ConfigError("--decimals", "decimals", f"got {decimals!r}",
                          f"an integer in [0, {MAX_DECIMALS}]")
    recs_a, recs_b = load_records(a), load_records(b)
    common = set.intersection(*(set(r) for r in recs_a + recs_b))
    quantities = [q for q in GAIT_QUANTITIES + ("touchdown_angle_deg",) if q in common]
    quantities += [m for m in METRIC_NAMES if m in common]
    by_key = {}
    for r in recs_b:
        by_key.setdefault(condition_key(r, decimals), []).append(r)
    used, rows, unmatched_a, warnings = set(), [], [], []
    def order(r):
        return (r["model"], -1 if r["mu"] is None else r["mu"], r["apex_speed"],
                r["apex_height"], r["stiffness"])

    for ra in sorted(recs_a, key=order):
        free = [rb for rb in by_key.get(condition_key(ra, decimals), []) if id(rb) not in used]
        if not free:
            unmatched_a.append(ra["source"])
            continue
        same_rule = [rb for rb in free if ra.get("cop_selection")
                     and rb.get("cop_selection") == ra["cop_selection"]]
        free = same_rule or free
        rb = min(free, key=lambda r: abs(r["stiffness"] - ra["stiffness"]))
        used.add(id(rb))
        where = _condition_text(ra)
        methods = sorted({str(r.get("method")) for r in free})
        if len(methods) > 1:
            others = [r["source"] for r in free if r is not rb]
            warnings.append(f"ambiguous match at {where}: B has gaits by {', '.join(methods)}; "
                            f"{ra['source']} is paired with {rb['source']} ({rb.get('method')}, "
                            f"nearest in stiffness), not with {', '.join(others)}; compare "
                            "one method per source to choose")
        rules = (ra.get("cop_selection"), rb.get("cop_selection"))
        if ra["model"] == "slip_cop" and None not in rules and rules[0] != rules[1]:
            family = " (for mu = 1 they select different gaits of a family)" if (
                ra["mu"] == 1) else ""
            warnings.append(f"different COP rules matched at {where}: A {rules[0]}, B "
                            f"{rules[1]}{family}")
        row = {"model": ra["model"], "mu": ra["mu"], "apex_speed": ra["apex_speed"],
               "apex_height": ra["apex_height"]}
        for c in SIDE_BY_SIDE:
            row[f"{c}_a"], row[f"{c}_b"] = ra.get(c), rb.get(c)
        for q in quantities:
            va, vb = float(ra[q]), float(rb[q])
            row[f"{q}_a"], row[f"{q}_b"], row[f"d_{q}"] = va, vb, vb - va
        rows.append(row)
    unmatched_b = [r["source"] for r in recs_b if id(r) not in used]
    return Comparison(str(a), str(b), tuple(quantities), rows, unmatched_a, unmatched_b,
                      warnings)


def _condition_text(rec) -> str:
    mu = "" if rec["mu"] is None else f" mu={rec['mu']}"
    return (f"{rec['model']}{mu} apex_speed={rec['apex_speed']:g} "
            f"apex_height={rec['apex_height']:g}")


# -- output -------------------------------------------------------------------------------

def _fmt(v, spec):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return format(v, spec)


def format_table(comp: Comparison) -> str:
    """The printed comparison: one line per pair, then the largest differences."""
    gait_q = [q for q in GAIT_QUANTITIES if q in comp.quantities]
    metric_q = [q for q in comp.quantities if q in METRIC_NAMES]
    head = ["model", "mu", "apex_speed", "apex_height"] + [f"d_{SHORT[q]}" for q in gait_q]
    if metric_q:
        head.append("max|d_metr|")
    head += ["time_a_s", "time_b_s", "it_a", "it_b"]
    lines = [f"A = {comp.source_a}", f"B = {comp.source_b}",
             f"{len(comp.rows)} matched gaits; d_X = X(B) - X(A); k stiffness, fd_apex / "
             "fd_td COP speed at apex / touchdown, T1 T2 T3 phase durations", "  ".join(
                 f"{h:>10s}" for h in head)]
    for r in comp.rows:
        cells = [r["model"], "-" if r["mu"] is None else str(r["mu"]),
                 _fmt(r["apex_speed"], ".6g"), _fmt(r["apex_height"], ".6g")]
        cells += [_fmt(r[f"d_{q}"], "+.3e") for q in gait_q]
        if metric_q:
            cells.append(_fmt(max(abs(r[f"d_{q}"]) for q in metric_q), ".3e"))
        cells += [_fmt(r["solve_time_s_a"], ".4f"), _fmt(r["solve_time_s_b"], ".4f"),
                  _fmt(r["iterations_a"], ".0f"), _fmt(r["iterations_b"], ".0f")]
        lines.append("  ".join(f"{c:>10s}" for c in cells))
    lines.append("largest |B - A|: " + ", ".join(
        f"{q} {_fmt(comp.max_abs_difference(q), '.2e')}" for q in comp.quantities
        if q in gait_q or q == "touchdown_angle_deg"))
    if metric_q:
        worst = max(metric_q, key=lambda q: np.nan_to_num(comp.max_abs_difference(q)))
        lines.append(f"largest metric difference: {worst} "
                     f"{_fmt(comp.max_abs_difference(worst), '.2e')}")
    angle = comp.max_abs_difference("touchdown_angle_deg") if (
        "touchdown_angle_deg" in comp.quantities) else math.nan
    if np.isfinite(angle) and angle > 1e-6:
        lines.append(f"warning: touchdown angles differ by up to {angle:.3g} deg; the pairs "
                     "are not the same conditions")
    for side, missing in (("A", comp.unmatched_a), ("B", comp.unmatched_b)):
        if missing:
            lines.append(f"{len(missing)} gait(s) of {side} without a match")
    lines += [f"warning: {w}" for w in comp.warnings]
    return "\n".join(lines)


#: the denominator of a relative metric difference is at least this fraction of the
#: metric's largest |value| in the comparison, and at least :data:`RELATIVE_FLOOR_ABS`:
#: a metric that is 0 up to rounding on both sides (SLIP's COP travel, 4e-15) would
#: otherwise turn a rounding difference into a relative difference of 1e4
RELATIVE_FLOOR = 1e-3
RELATIVE_FLOOR_ABS = 1e-9
#: one marker per compared quantity across the figure (the colour is the model)
QUANTITY_MARKERS = {"stiffness": "o", "cop_speed_apex": "s", "cop_speed_touchdown": "^",
                    "t_1": "v", "t_2": "D", "t_3": "P", "metrics": "*"}
QUANTITY_TEXT = {"stiffness": "k", "cop_speed_apex": "COP speed at apex",
                 "cop_speed_touchdown": "COP speed at touchdown",
                 "t_1": "T1 single stance", "t_2": "T2 double stance",
                 "t_3": "T3 single stance", "metrics": "largest over the metrics"}


def relative_metric_differences(comp: Comparison) -> np.ndarray:
    """Per matched pair, the largest relative metric difference
    ``|B - A| / max(|A|, |B|, RELATIVE_FLOOR * scale, RELATIVE_FLOOR_ABS)``, ``scale``
    the metric's largest |value| over both sources (NaN where no metric is finite)."""
    metrics = [q for q in comp.quantities if q in METRIC_NAMES]
    out = np.full(len(comp.rows), np.nan)
    for q in metrics:
        a = np.array([r[f"{q}_a"] for r in comp.rows], float)
        b = np.array([r[f"{q}_b"] for r in comp.rows], float)
        both = np.abs(np.concatenate([a, b]))
        scale = np.nanmax(both) if np.isfinite(both).any() else 0.0
        floor = max(RELATIVE_FLOOR * scale, RELATIVE_FLOOR_ABS)
        rel = np.abs(b - a) / np.maximum(np.maximum(np.abs(a), np.abs(b)), floor)
        out = np.fmax(out, rel)
    return out


def _model_label(model, mu) -> str:
    return "SLIP" if model == "slip" else f"SLIP_COP mu={mu}"


def plot_comparison(comp: Comparison, fig=None):
    """|B - A| of the compared quantities against apex speed (log scale).

    One panel per group (stiffness, COP speeds, phase durations: absolute differences;
    metrics: the largest relative difference of a pair, :func:`relative_metric_differences`).
    Each pair is a marker, not joined by lines (a speed holds pairs at several apex
    heights); colour the model, marker the quantity. Differences that are exactly zero
    have no place on a log axis: they are drawn as crosses on the axis floor instead of
    at a made-up value. One legend below the panels, naming only what is drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    groups = [("stiffness k", ["stiffness"]),
              ("COP speeds", ["cop_speed_apex", "cop_speed_touchdown"]),
              ("phase durations", list(DURATIONS))]
    groups = [(t, [q for q in qs if q in comp.quantities]) for t, qs in groups]
    groups = [(t, qs) for t, qs in groups if qs]
    if any(q in METRIC_NAMES for q in comp.quantities):
        groups.append(("metrics", ["metrics"]))
    fig = fig or plt.figure(figsize=(max(4.2 * len(groups), 7), 4.6), layout="constrained")
    axes = fig.subplots(1, len(groups), squeeze=False)[0]
    models = sorted({(r["model"], r["mu"]) for r in comp.rows}, key=str)
    colors = dict(zip(models, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    speed = np.array([r["apex_speed"] for r in comp.rows], float)
    model_of = [(r["model"], r["mu"]) for r in comp.rows]
    drawn_models, drawn_q, zeros_drawn = set(), [], False
    for ax, (title, qs) in zip(axes, groups):
        floor = []  # (speeds, colour) of exact zeros
        for q in qs:
            d = (relative_metric_differences(comp) if q == "metrics" else
                 np.abs(np.array([r[f"d_{q}"] for r in comp.rows], float)))
            for m in models:
                sel = np.array([mo == m for mo in model_of])
                pos, zero = sel & (d > 0), sel & (d == 0)
                if pos.any():
                    ax.semilogy(speed[pos], d[pos], QUANTITY_MARKERS[q], color=colors[m],
                                ls="none", ms=5, mfc="none", mew=1.2)
                if zero.any():
                    floor.append((speed[zero], colors[m]))
                if pos.any() or zero.any():
                    drawn_models.add(m)
                if pos.any() and q not in drawn_q:  # a zero is a cross, not q's marker
                    drawn_q.append(q)
        if not ax.get_lines():
            ax.set_yscale("log")
            ax.set_ylim(1e-16, 1.0)  # nothing positive: a plain decade range for the floor
        elif floor:
            lo, hi = ax.get_ylim()
            ax.set_ylim(lo / 10, hi)  # a decade of room so the floor is not a data point
        for x, color in floor:
            # y in axes coordinates: the floor of whatever range the non-zero data set
            ax.plot(x, np.zeros(len(x)), "x", color=color, ms=7, mew=1.5,
                    transform=ax.get_xaxis_transform(), clip_on=False)
        zeros_drawn |= bool(floor)
        ax.set_title(f"|B - A| / max(|A|, |B|, floor): {title}" if title == "metrics"
                     else f"|B - A|: {title}", fontsize=9)
        ax.set_xlabel("apex speed [sqrt(g L0)]")
        ax.set_ylabel("relative difference" if title == "metrics"
                      else "absolute difference (non-dimensional)")
        ax.grid(True, which="both", alpha=0.3)
    handles = [Line2D([], [], ls="none", marker="o", color=colors[m], label=_model_label(*m))
               for m in models if m in drawn_models]
    handles += [Line2D([], [], ls="none", marker=QUANTITY_MARKERS[q], color="0.3", mfc="none",
                       label=QUANTITY_TEXT[q]) for q in drawn_q]
    if zeros_drawn:
        handles.append(Line2D([], [], ls="none", marker="x", color="0.3", mew=1.5,
                              label="exactly 0 (x on the axis floor)"))
    fig.legend(handles=handles, loc="outside lower center", ncols=min(5, len(handles)),
               fontsize=8, frameon=False)
    fig.suptitle(f"{len(comp.rows)} matched gaits, B - A with B = {comp.source_b}, "
                 f"A = {comp.source_a}", fontsize=9)
    return fig


def write_comparison(comp: Comparison, out_dir) -> tuple:
    """Write ``compare.csv`` (all columns) and ``compare.png``; return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = out_dir / "compare.csv"
    cols = comp.columns()
    with open(table, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in comp.rows:
            w.writerow(["" if r.get(c) is None else r.get(c) for c in cols])
    figure = out_dir / "compare.png"
    if comp.rows:
        import matplotlib.pyplot as plt

        fig = plot_comparison(comp)
        fig.savefig(figure, dpi=120)
        plt.close(fig)
    return table, figure


__all__ = ["Comparison", "MINIMAL_COLUMNS", "compare", "format_table", "load_records",
           "plot_comparison", "relative_metric_differences", "write_comparison"]
