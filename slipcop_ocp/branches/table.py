"""A traced branch and its table: :class:`BranchResult`, the row of a point, ``branch.csv``.

Every branch, of steps or of strides, has the rows of :func:`branch_row` and the columns
of :func:`branch_columns`: :data:`BRANCH_COLUMNS`, with the phase durations ``t_1 ..
t_n`` of the gait's ``n_segments`` (:mod:`slipcop_ocp.branches.columns`, the schema
``sweep.csv`` shares) and, on a branch of strides, the per-leg block.
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .. import arclength
from ..config import Config
from ..result import GaitResult
from .columns import (
    LEG_METRIC_COLUMNS,
    LEG_VALUES,
    N_SEGMENTS,
    duration_columns,
    durations_row,
    leg_values,
)

#: the columns before and after the gait's durations; a branch of strides has the per-leg
#: values after ``cop_speed_touchdown`` and the per-metric block at the end
_HEAD = ("index", "parameter", "parameter_value", "status", "special", "kind", "target",
         "stiffness", "cop_speed_apex", "cop_speed_touchdown")
_TAIL = ("periodicity_residual", "max_floquet_modulus", "stable", "solve_time_s",
         "judge_time_s", "total_time_s", "iterations", "ds", "tangent_lam", "sigma_min",
         "margin", "gait_status", "note")
#: the per-metric leg columns a branch of strides writes (symmetry index and ratio)
BRANCH_LEG_METRICS = tuple(c for c in LEG_METRIC_COLUMNS if c.startswith(("si_", "ratio_")))


def branch_columns(n_segments: int = 3, legs: bool = False, apex_offset: bool = False) -> tuple:
    """The columns of ``branch.csv``: a branch of gaits of ``n_segments`` phases, with
    the per-leg block when ``legs`` (strides), else the ``apex_offset`` when the cycle
    has it free (the full step, ``gait.cycle: step``)."""
    extra = LEG_VALUES if legs else (("apex_offset",) if apex_offset else ())
    return (_HEAD + extra + (N_SEGMENTS,)
            + duration_columns(n_segments) + _TAIL + (BRANCH_LEG_METRICS if legs else ()))


#: the columns of every ``branch.csv`` (a branch of steps has exactly these)
BRANCH_COLUMNS = branch_columns()


@dataclass
class BranchResult:
    """A traced branch of gaits (steps or strides).

    Attributes
    ----------
    parameter : str
    start : GaitResult
        The cold-solved gait of the config the branch starts from.
    branch : arclength.Branch or None
        None if the start gait failed.
    rows : list of dict
        One per point (:func:`branch_row`).
    gaits : list of GaitResult
        The judged gait of each row.
    notes : list of str
    problem, options, row_builder
        The traced problem, the engine's options and the row function (kept for
        :func:`~slipcop_ocp.branches.trace.switch_branch`).
    """

    parameter: str
    start: GaitResult
    config: Config
    branch: arclength.Branch | None = None
    rows: list = field(default_factory=list)
    gaits: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    wall_time_s: float = 0.0
    # the traced problem, the engine's options and the row builder: for switch_branch
    problem: object = field(default=None, repr=False, compare=False)
    options: dict = field(default_factory=dict, repr=False, compare=False)
    row_builder: Callable | None = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        return self.branch is not None

    def specials(self, kind: str) -> list[dict]:
        return [r for r in self.rows if r["special"] == kind]

    def special_indices(self, special: str, kind: str | None = None) -> list[int]:
        """Rows whose ``special`` is ``special`` (and ``kind`` ``kind``, if given)."""
        return [i for i, r in enumerate(self.rows) if r["special"] == special
                and (kind is None or str(r["kind"]) == kind)]

    @property
    def columns(self) -> tuple:
        """The columns of this branch's ``branch.csv`` (:func:`branch_columns`)."""
        n = max((r.get(N_SEGMENTS) or 0 for r in self.rows), default=0)
        legs = any(r.get("stiffness_left") not in (None, "") for r in self.rows)
        offset = any(r.get("apex_offset") not in (None, "") for r in self.rows)
        return branch_columns(n or 3, legs, offset)

    def write_csv(self, path) -> Path:
        return write_rows(path, self.columns, self.rows)

    def save(self, directory) -> Path:
        """``branch.csv`` and ``gaits/NNNN/`` (one per row with a gait) in ``directory``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        for row, gait in zip(self.rows, self.gaits):
            gait.save(directory / "gaits" / f"{row['index']:04d}")
        return self.write_csv(directory / "branch.csv")


def _cell(value):
    return "" if value is None else value


def write_rows(path, columns, rows) -> Path:
    """A CSV table of ``rows`` (dicts) in ``columns``: a missing or None cell empty, keys
    outside ``columns`` left out; the one writer of the branch tables (``branch.csv``,
    ``curve.csv``, ``atlas.csv``, the atlas's ``specials.csv``)."""
    path = Path(path)
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _cell(row.get(k)) for k in columns})
    return path


def _number(value):
    return None if value is None else float(value)


def _note(problem, point, gait) -> str:
    note = point.data.get("note", "")
    if problem._key(point.u, point.lam) in problem.carried:
        note = (note + "; " if note else "") + "multipliers carried over from the last point"
    if not gait.converged:
        note = (note + "; " if note else "") + f"gait not verified: {gait.failure}"
    return note


def branch_row(problem, i: int, point, gait: GaitResult, judged_after: bool = False) -> dict:
    """The row of a point of a branch (:func:`branch_columns`), steps and strides alike.

    ``solve_time_s``: its correction; ``judge_time_s``: its gait's judging (with the
    completion to the full step); ``total_time_s``: all the engine spent on the point
    (with the monitor's judging), and the judging if it ran after the engine
    (``judged_after``). ``max_floquet_modulus`` and ``stable``: of the nontrivial
    multipliers the engine watched at the point. A stride adds its per-leg values.
    """
    data = point.data
    judge_time = gait.judge_time_s or 0.0
    ver = gait.verification or {}
    row = {
        "index": i, "parameter": problem.parameter, "parameter_value": point.lam,
        "status": point.status, "special": point.special or "", "kind": data.get("kind", ""),
        "target": "" if point.target is None else point.target,
        "stiffness": problem.stiffness(point.u),
        "cop_speed_apex": _number(gait.cop_speed_apex),
        "cop_speed_touchdown": _number(gait.cop_speed_touchdown),
        **durations_row(gait.phase_durations),
        "periodicity_residual": ver.get("periodicity_residual", ""),
        "max_floquet_modulus": data.get("max_multiplier_modulus", float("nan")),
        "stable": data.get("stable", ""),
        "solve_time_s": float(data.get("solve_time_s", 0.0)), "judge_time_s": judge_time,
        "total_time_s": float(data.get("time_s", 0.0)) + (judge_time if judged_after else 0.0),
        "iterations": point.iterations, "ds": point.ds,
        "tangent_lam": float(point.tangent[-1]), "sigma_min": data.get("sigma_min", ""),
        "margin": data.get("margin", ""), "gait_status": gait.status,
        "note": _note(problem, point, gait)}
    if gait.legs:
        row.update(leg_values(gait.legs))
    elif "apex_offset" in getattr(getattr(problem, "solver", None), "unknown_scalars", ()):
        row["apex_offset"] = _number(gait.apex_offset)  # the full step: its offset is free
    return row


__all__ = ["BRANCH_COLUMNS", "BRANCH_LEG_METRICS", "BranchResult", "branch_columns",
           "branch_row", "write_rows"]
