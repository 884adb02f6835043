"""The sweep's tables: row schemas and the CSV store (rows appended, flushed, fsynced).

- ``sweep.csv`` (:data:`COLUMNS`): one row per grid point and branch side;
- ``specials.csv`` (:data:`SPECIAL_COLUMNS`): the special points of the lines' branches;
- ``families.csv`` (:data:`FAMILY_COLUMNS`): the SLIP_COP family at each grid point.

Every row has an id (``row_id``, ``special_id``, ``family_id``); :class:`CsvStore` keeps
one row per id, and :meth:`CsvStore.load` (``--resume``) drops a last line cut by a kill.
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

import numpy as np

from ..branches.columns import (
    LEG_COLUMNS,
    LEGACY_DURATIONS,
    N_SEGMENTS,
    SWEEP_SEGMENTS,
    duration_columns,
    durations_row,
    leg_values,
    table_version,
    upgrade_row,
)
from ..result import GaitResult, PhaseTrajectory

TABLE_NAME = "sweep.csv"
SPECIALS_NAME = "specials.csv"
FAMILIES_NAME = "families.csv"
GAITS_DIR = "gaits"

#: The values of a stride (unequal legs), empty on step rows: the left stiffness, the apex
#: offset, the right touchdown COP speed (``cop_speed_touchdown`` is the left one, as in
#: ``solution.json``), stride length and time, and per metric of
#: :data:`~slipcop_ocp.leg_asymmetry.LEG_METRICS` both legs' values, the symmetry index and the
#: ratio left / right (docs/outputs.md). Columns of :data:`COLUMNS`, after ``period``.
STRIDE_VALUES = LEG_COLUMNS
#: the phase durations of any cycle (a step's 3, a stride's 5; branches.columns)
DURATIONS = (N_SEGMENTS, *duration_columns(SWEEP_SEGMENTS))
#: Columns every ``sweep.csv`` starts with; scalar fields of ``solution.json`` and metrics
#: not listed here are appended (sorted) the first time they occur.
COLUMNS = (
    "row_id", "line", "direction", "point", "model", "mu", "branch", "continuation",
    "height_fraction", "apex_speed", "apex_height", "apex_speed_mps", "speed_class",
    "touchdown_angle_rad", "status", "failure", "note", "method", "solver_status",
    "iterations", "solve_time_s", "attempts", "total_iterations", "total_solve_time_s",
    "judge_time_s", "total_time_s", "stiffness", "cop_speed_apex", "cop_speed_touchdown",
    "cop_speed_lower_bound", "cop_speed_upper_bound", *DURATIONS, "periodicity_residual",
    "stable", "walking_speed_mps", "gait_dir", "branch_side", "max_floquet_modulus", "period",
    *STRIDE_VALUES,
)
#: Values of a gait; left empty in the row of a point without a converged gait.
GAIT_VALUES = ("stiffness", "cop_speed_apex", "cop_speed_touchdown", *DURATIONS,
               "periodicity_residual", "stable", "walking_speed_mps",
               "max_floquet_modulus")

NOT_COLUMNS = ("schema_version", "package_version", "config", "verification", "metrics",
               "phase_durations", "periodicity_error", "cop_bounds", "floquet_multipliers",
               "library_versions")
#: Row statuses: a verified gait; no gait on the line's branches there (the evidence in
#: ``note``: a fold or a bound ends the branch before the point); the solver did not
#: converge (the corrector failed, a landing failed, a gait did not verify, a line error).
STATUSES = ("converged", "no_gait", "failed")

SPECIAL_COLUMNS = (
    "special_id", "line", "direction", "model", "mu", "branch", "branch_side", "special",
    "kind", "margin", "parameter", "parameter_value", "apex_speed", "apex_height",
    "stiffness", "cop_speed_apex", "cop_speed_touchdown", "max_floquet_modulus", "stable",
    "sigma_min", "note",
)

#: family quantities: (column stem, GaitResult attribute or metric name)
FAMILY_QUANTITIES = (("k", "stiffness"), ("fd_r", "cop_speed_apex"),
                     ("fd_l", "cop_speed_touchdown"), ("d_cop_m", "cop_distance_m"),
                     ("gamma", "vpp_factor"), ("swing_stance", "swing_stance_ratio"),
                     ("com_amplitude_error", "com_amplitude_rel_error"))
FAMILY_COLUMNS = (
    "family_id", "model", "mu", "branch", "line", "direction", "point", "height_fraction",
    "apex_speed", "apex_speed_mps", "speed_class", "apex_height", "touchdown_angle_rad",
    "cop_speed_lower_bound", "cop_speed_upper_bound", "status", "members", "start",
    "end_low", "end_high", "note",
    *(f"{stem}_{end}" for stem, _ in FAMILY_QUANTITIES for end in ("min", "max")),
    "relative_speed_min", "relative_speed_max",
    "rule", *(f"rule_{stem}" for stem, _ in FAMILY_QUANTITIES), "family_time_s",
)


def scalar(v):
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    return v


def format_value(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.12g}"
    return str(v)


class CsvStore:
    """A CSV table of rows with a unique ``key``: appended, flushed and fsynced one by one.

    A column that appears later than the header (e.g. a new metric) makes the file be
    rewritten once, atomically, with the longer header.
    """

    def __init__(self, path, columns, key):
        self.path = Path(path)
        self.columns = tuple(columns)
        self.header = list(columns)
        self.key = key
        self.rows = []
        self.ids = set()
        self.dropped = 0

    def valid(self, row: dict) -> bool:
        """Whether a row read back is whole (a subclass checks its own columns too)."""
        return not (None in row or any(v is None for v in row.values())
                    or row[self.key] in self.ids)

    def load(self) -> list:
        """Read the rows of an existing table, dropping damaged ones: a last line cut by a
        kill, rows with too few or too many cells, repeated keys and what :meth:`valid`
        refuses. Their number is :attr:`dropped`; those points are solved again."""
        self.dropped = 0
        if not self.path.exists():
            return []
        text = self.path.read_text()
        if text and not text.endswith("\n"):
            text = text[:text.rfind("\n") + 1]
            self.dropped += 1
        reader = csv.DictReader(io.StringIO(text))
        self.header = list(reader.fieldnames or self.columns)
        # a table of schema version 1 (other duration names): its rows renamed
        legacy = table_version(self.header) == 1
        if legacy:
            self.header = list(self.columns) + [c for c in self.header if c not in
                                                self.columns and c not in LEGACY_DURATIONS]
        self.header += [c for c in self.columns if c not in self.header]
        rows = []
        for r in reader:
            if not self.valid(r):
                self.dropped += 1
                continue
            self.ids.add(r[self.key])
            r = upgrade_row(r) if legacy else r
            rows.append({c: r.get(c, "") for c in self.header})
        self.rows = rows
        self._rewrite()
        return rows

    def discard(self, drop) -> int:
        """Remove the rows for which ``drop(row)`` is true (rewriting the file); their
        number."""
        kept = [r for r in self.rows if not drop(r)]
        gone = len(self.rows) - len(kept)
        if gone:
            self.rows = kept
            self.ids = {r[self.key] for r in kept}
            self._rewrite()
        return gone

    def __contains__(self, key) -> bool:
        return key in self.ids

    def _line(self, row) -> str:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow([row.get(c, "") for c in self.header])
        return buf.getvalue()

    def _rewrite(self):
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        with open(tmp, "w") as fh:
            fh.write(",".join(self.header) + "\n")
            for r in self.rows:
                fh.write(self._line(r))
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)

    def append(self, row: dict) -> bool:
        """Append ``row`` unless its key is there; True if appended."""
        if row[self.key] in self.ids:
            return False
        new = [c for c in row if c not in self.header]
        formatted = {k: format_value(v) for k, v in row.items()}
        self.rows.append(formatted)
        self.ids.add(row[self.key])
        if new or not self.path.exists():
            self.header += sorted(new)
            self._rewrite()
            return True
        with open(self.path, "a") as fh:
            fh.write(self._line(formatted))
            fh.flush()
            os.fsync(fh.fileno())
        return True


def _number_or_empty(text) -> bool:
    if not text:
        return True
    try:
        float(text)
    except ValueError:
        return False
    return True


def row_problem(row: dict) -> str | None:
    """What makes a ``sweep.csv`` row read back (strings, as :class:`csv.DictReader`
    gives them) unusable, or None: cells missing or extra, an unknown status or model, a
    number that is not one."""
    if None in row:
        return "more cells than the header has columns"
    missing = [k for k, v in row.items() if v is None]
    if missing:
        return f"too few cells (no {missing[0]})"
    if row.get("status") not in STATUSES:
        return f"status {row.get('status')!r} (allowed: {', '.join(STATUSES)})"
    if row.get("model") not in ("slip", "slip_cop"):
        return f"model {row.get('model')!r} (allowed: slip, slip_cop)"
    for name in ("apex_speed", "stiffness", "cop_speed_touchdown"):
        if not _number_or_empty(row.get(name)) or (name == "apex_speed"
                                                   and not row.get(name)):
            return f"{name} {row.get(name)!r} is not a number"
    if row["model"] == "slip_cop" and row.get("mu") not in ("0", "1", "0.0", "1.0"):
        return f"mu {row.get('mu')!r} for slip_cop (allowed: 0, 1)"
    return None


class SweepTable(CsvStore):
    """``sweep.csv``."""

    def valid(self, row: dict) -> bool:
        """Whole, with a known status and model and numbers where numbers belong."""
        return (not (row.get(self.key) in self.ids or None in row)
                and row_problem(row) is None)

    def __init__(self, path):
        super().__init__(path, COLUMNS, "row_id")


def gait_payload(result: GaitResult, branch: str) -> dict:
    """A converged gait as plain data (msgpack-safe, so Dask can carry it)."""
    data = result.to_json()
    data["branch"] = branch
    return {"solution": data,
            "phases": [[p.name, np.asarray(p.t, float).tolist(),
                        np.asarray(p.states, float).tolist()] for p in result.trajectory]}


def gait_columns(result: GaitResult) -> dict:
    """The row values of a gait: scalar ``solution.json`` fields, durations, the
    re-simulated periodicity residual, scalar metrics."""
    data = result.to_json()
    row = {}
    for k, v in data.items():
        if k not in NOT_COLUMNS and not isinstance(v, (dict, list)):
            row[k] = scalar(v)
    row.update(durations_row(data["phase_durations"]))
    if data.get("period") == "stride":
        row.update(stride_columns(data["legs"]))
    row["periodicity_residual"] = (data.get("verification") or {}).get("periodicity_residual")
    for k, v in (data.get("metrics") or {}).items():
        if not isinstance(v, (dict, list)):
            row[k] = scalar(v)
    return row


def stride_columns(legs: dict) -> dict:
    """The :data:`STRIDE_VALUES` of a stride from its ``legs`` block
    (:func:`~slipcop_ocp.branches.columns.leg_values`); ``walking_speed_mps`` is the stride
    length over the stride time (a stride has no step metrics; the same mean forward
    speed as the step's Eq. 8). A stride the judge did not verify has no per-leg metrics:
    those cells stay empty."""
    row = leg_values(legs)
    if row["stride_length_m"] is not None and row["stride_time_s"]:
        row["walking_speed_mps"] = row["stride_length_m"] / row["stride_time_s"]
    return {k: scalar(v) for k, v in row.items()}


def save_gait(out: Path, row: dict, gait: dict):
    """Write a :func:`gait_payload` (a step or a stride) under ``out / row["gait_dir"]``."""
    phases = [PhaseTrajectory(name, np.asarray(t, float), np.asarray(s, float).reshape(len(t), -1))
              for name, t, s in gait["phases"]]
    result = GaitResult.from_json(gait["solution"], trajectory=phases)
    # overwrite: files without their row are a killed run's leftovers, solved again
    result.save(out / row["gait_dir"], overwrite=True)
