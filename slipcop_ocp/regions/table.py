"""The files of a region map: ``regions.csv``, ``lines.csv``, ``curves.csv``,
``curve-NN.csv`` and ``regions.png`` (:func:`save_map`).

- ``regions.csv`` (:data:`REGION_COLUMNS`; schema ``schemas/region_row.schema.json``): one
  row per cell of the reference grid;
- ``lines.csv`` (:data:`LINE_COLUMNS`): one row per special point of every line, and one
  for a line without any (its status: a failed line is a row, never dropped);
- ``curves.csv`` (:data:`CURVE_SUMMARY_COLUMNS`): one row per curve followed, failed ones
  included, with the line points found on it;
- ``curve-NN.csv``: the points of curve NN in the format of ``slipcop-ocp boundary``'s
  ``curve.csv`` (``schemas/curve_row.schema.json``).
"""

from __future__ import annotations

from pathlib import Path

from ..branches import write_rows
from .figure import region_figure

REGION_COLUMNS = ("index", "cell_first", "cell_second", "first", "first_value", "second",
                  "second_value", "family", "line_second_value", "crossings", "gaits",
                  "stable_gaits", "exists", "stable", "stiffnesses", "guess_stiffness",
                  "solve_status", "solve_stiffness", "solve_stable", "agrees", "note")
LINE_COLUMNS = ("line", "second", "second_value", "status", "points", "stop_reasons",
                "row", "special", "kind", "first", "first_value", "stiffness", "stable",
                "curve", "time_s")
CURVE_SUMMARY_COLUMNS = ("curve", "kind", "line", "row", "first", "seed_first_value",
                         "second", "seed_second_value", "seed_stiffness", "status",
                         "points", "verified", "second_min", "second_max", "stop_reasons",
                         "on_it", "file", "time_s")


def curve_of(curves, line: int, row: int):
    """The index of the curve that started at or passes through a line's row, or ''."""
    for c in curves:
        if (c.line, c.row) == (line, row) or (line, row) in c.merged:
            return c.index
    return ""


def line_rows(region) -> list[dict]:
    """The rows of ``lines.csv``."""
    out = []
    for line in region.lines:
        head = {"line": line.index, "second": region.second,
                "second_value": line.second_value, "status": line.status,
                "time_s": line.time_s}
        if line.ok:
            head.update(points=len(line.result.rows),
                        stop_reasons=" ".join(line.result.branch.stop_reasons))
        specials = line.specials()
        if not specials:
            out.append(head)
        for r, _ in specials:
            out.append({**head, "row": r["index"], "special": r["special"],
                        "kind": r["kind"], "first": region.first,
                        "first_value": r["parameter_value"], "stiffness": r["stiffness"],
                        "stable": r["stable"],
                        "curve": curve_of(region.curves, line.index, r["index"])})
    return out


def curve_summary(region) -> list[dict]:
    """The rows of ``curves.csv``."""
    out = []
    for c in region.curves:
        row = {"curve": c.index, "kind": c.kind, "line": c.line, "row": c.row,
               "first": region.first, "seed_first_value": c.seed_first,
               "second": region.second,
               "seed_second_value": region.lines[c.line].second_value,
               "seed_stiffness": c.seed_stiffness, "status": c.status,
               "on_it": " ".join(f"{ln}:{r}" for ln, r in c.merged), "time_s": c.time_s}
        if c.ok:
            rows = c.result.rows
            values = [r["second_value"] for r in rows]
            row.update(points=len(rows),
                       verified=sum(r["gait_status"] == "converged" for r in rows),
                       second_min=min(values), second_max=max(values),
                       stop_reasons=" ".join(c.result.branch.stop_reasons),
                       file=f"curve-{c.index:02d}.csv")
        out.append(row)
    return out


def save_map(region, directory) -> dict:
    """Write the map's files into ``directory`` (created); ``{name: path}``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = {"regions.csv": write_rows(directory / "regions.csv", REGION_COLUMNS,
                                       region.cells),
             "lines.csv": write_rows(directory / "lines.csv", LINE_COLUMNS,
                                     line_rows(region)),
             "curves.csv": write_rows(directory / "curves.csv", CURVE_SUMMARY_COLUMNS,
                                      curve_summary(region))}
    for c in region.curves:
        if c.ok:
            name = f"curve-{c.index:02d}.csv"
            paths[name] = c.result.write_csv(directory / name)
    figure = region_figure(region)
    figure.savefig(directory / "regions.png", dpi=120)
    figure.clf()
    paths["regions.png"] = directory / "regions.png"
    return paths
