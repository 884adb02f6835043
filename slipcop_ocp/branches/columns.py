"""The one column schema of a gait in a table row: ``branch.csv`` and ``sweep.csv``.

A gait is a cycle of ``n_segments`` phases (3 for a step: single stance, double stance,
single stance; 5 for a stride of two steps, docs/formulation.md); its phase durations
are the columns ``t_1 .. t_n`` (:func:`duration_columns`), the same names for any cycle.
A stride (unequal legs, or a period-2 gait of equal legs) adds the per-leg block
(:data:`LEG_COLUMNS`, :func:`leg_values`): the left stiffness, the apex offset, the right
leg's touchdown COP speed, the stride's length and time, and per metric of
:data:`~slipcop_ocp.leg_asymmetry.LEG_METRICS` both legs' values, the symmetry index and the
ratio left / right.

:data:`SCHEMA_VERSION` 2 is this layout. Version 1 (files written before it) named the
durations ``t_single_1, t_double, t_single_2`` (a step in either table), ``t1 .. t5`` (a
stride in ``branch.csv``) and ``t_stride_1 .. t_stride_5`` (a stride in ``sweep.csv``);
:func:`table_version` tells the two apart by the header and :func:`upgrade_row` renames
a version-1 row's cells (docs/outputs.md).
"""

from __future__ import annotations

from ..arclength.special import upgrade_special
from ..leg_asymmetry import LEG_METRICS

SCHEMA_VERSION = 2
N_SEGMENTS = "n_segments"
#: the durations written for every row of ``sweep.csv`` (a step's 3, a stride's 5); a
#: longer cycle appends its further ``t_<i>``
SWEEP_SEGMENTS = 5
#: the per-leg values of a stride (empty on a step's row), before the per-metric block
LEG_VALUES = ("stiffness_left", "apex_offset", "cop_speed_touchdown_right")
LEG_METRIC_COLUMNS = (
    *(f"{m}_{side}" for m in LEG_METRICS for side in ("right", "left")),
    *(f"{prefix}_{m}" for m in LEG_METRICS for prefix in ("si", "ratio")),
)
LEG_COLUMNS = (*LEG_VALUES, "stride_length_m", "stride_time_s", *LEG_METRIC_COLUMNS)
#: version-1 duration columns -> their version-2 names
LEGACY_DURATIONS = {
    "t_single_1": "t_1", "t_double": "t_2", "t_single_2": "t_3",
    **{f"t{i}": f"t_{i}" for i in range(1, 6)},
    **{f"t_stride_{i}": f"t_{i}" for i in range(1, 6)},
}


def duration_columns(n: int) -> tuple:
    """``("t_1", ..., "t_n")``: the phase durations of a cycle of ``n`` segments."""
    return tuple(f"t_{i}" for i in range(1, int(n) + 1))


def durations_row(durations) -> dict:
    """``n_segments`` and ``t_1 .. t_n`` of a gait's ``phase_durations``."""
    values = [float(v) for v in durations]
    return {N_SEGMENTS: len(values), **dict(zip(duration_columns(len(values)), values))}


def leg_values(legs: dict) -> dict:
    """The :data:`LEG_COLUMNS` of a stride's ``legs`` block (``solution.json``); a stride
    the judge did not verify has no per-leg metrics: those values are None."""
    right, left = legs.get("right", {}), legs.get("left", {})
    si, ratio = legs.get("symmetry_index", {}), legs.get("ratio", {})
    row = {"stiffness_left": left.get("stiffness"), "apex_offset": legs.get("apex_offset"),
           "cop_speed_touchdown_right": right.get("cop_speed_touchdown"),
           "stride_length_m": legs.get("stride_length_m"),
           "stride_time_s": legs.get("stride_time_s")}
    for m in LEG_METRICS:
        row.update({f"{m}_right": right.get(m), f"{m}_left": left.get(m),
                    f"si_{m}": si.get(m), f"ratio_{m}": ratio.get(m)})
    return row


def table_version(fieldnames) -> int:
    """The schema version of a table by its header: 1 if it has a version-1 duration
    column (and no ``n_segments``), else :data:`SCHEMA_VERSION`."""
    names = set(fieldnames or ())
    if N_SEGMENTS not in names and names & set(LEGACY_DURATIONS):
        return 1
    return SCHEMA_VERSION


def upgrade_row(row: dict) -> dict:
    """A row as today's schema names it: a version-1 row (cells as text, as
    :class:`csv.DictReader` reads them) with its durations renamed
    (:data:`LEGACY_DURATIONS`) and ``n_segments`` counted from the non-empty ones (empty
    if none); a special point written before issue 18 (``stability`` and its kind) by its
    name today (:func:`~slipcop_ocp.arclength.special.upgrade_special`)."""
    if row.get("special") and "kind" in row:
        special, _ = upgrade_special(row["special"], row["kind"])
        if special != row["special"]:
            row = {**row, "special": special}
    if N_SEGMENTS in row or not set(row) & set(LEGACY_DURATIONS):
        return row
    out = {}
    for key, value in row.items():
        new = LEGACY_DURATIONS.get(key, key)
        if new not in out or out[new] in (None, ""):
            out[new] = value
    filled = [c for c in duration_columns(SWEEP_SEGMENTS) if out.get(c) not in (None, "")]
    out[N_SEGMENTS] = str(len(filled)) if filled else ""
    return out


__all__ = ["LEGACY_DURATIONS", "LEG_COLUMNS", "LEG_METRIC_COLUMNS", "LEG_VALUES",
           "N_SEGMENTS", "SCHEMA_VERSION", "SWEEP_SEGMENTS", "duration_columns",
           "durations_row", "leg_values", "table_version", "upgrade_row"]
