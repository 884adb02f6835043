"""A gait atlas: a branch, every branch leaving it, recursively (``slipcop-ocp atlas``).

:func:`atlas` traces the config's branch in one parameter both ways over [lo, hi]
(:func:`~slipcop_ocp.branches.trace`), then at every switch point of every branch
(:func:`~slipcop_ocp.switching.switch_points`: crossing branch points, period doublings,
+1 branch points of symmetric steps) follows the branch leaving it
(:func:`~slipcop_ocp.switching.follow_switch`), breadth first, to ``depth`` switches from
the first branch. No branch is traced twice:

- the row a branch was switched onto at is the switch point of its parent (one special
  point joining both);
- a switch point of branch ``b`` at parameter value ``lam`` whose new branch would have
  cycle ``C`` is **the same point** as a special point already found at ``lam`` (to
  :data:`SAME_POINT_TOL`) on another branch of cycle ``C``: it joins that point (and its
  branches) instead of being followed. E.g. where an asymmetric branch meets the
  symmetric one again, its crossing (the symmetric gaits are full steps too) is the +1
  point of the symmetric branch there.

The cycle of a branch: ``symmetric`` (the symmetric half step, apex above the stance
foot), ``asymmetric`` (the full step of equal legs, apex offset free) or ``period-N`` (N
steps: the period-2 strides of a period doubling). A crossing on a full step or stride
where the apex offset is 0 (to :data:`SYMMETRIC_OFFSET`) is where it meets symmetric
gaits: the branch through it is symmetric.

:class:`Atlas` holds the branches, the special points and the graph, and writes
``atlas.csv``, ``specials.csv``, ``atlas.json`` and ``atlas.png`` (docs/atlas.md).
"""

from __future__ import annotations

import json
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .arclength.state import trivial_mask
from .branches import BranchResult, branches_figure, duration_columns, trace, write_rows
from .branches.figure import PARAMETER_LABELS
from .config import Config, ConfigError
from .period_doubling import NotOffered
from .result import library_versions, write_provenance
from .switching import follow_switch, switch_points

#: two special points of different branches within this in the parameter are one (the
#: identity rule; the points are located to 1e-8, branch points by bisection to ~1e-7)
SAME_POINT_TOL = 1e-6
#: a full step or stride with |apex offset| below this is a symmetric gait (the corrector's
#: tolerance is 1e-8)
SYMMETRIC_OFFSET = 1e-6
SCHEMA_VERSION = 1
#: the columns of ``atlas.csv`` before the durations and after the multipliers
ATLAS_HEAD = ("branch_id", "parent_id", "cycle", "period", "row", "special_id",
              "parameter", "parameter_value", "status", "special", "kind", "stiffness",
              "stiffness_left", "cop_speed_apex", "cop_speed_touchdown",
              "cop_speed_touchdown_right", "apex_offset", "n_segments")
ATLAS_TAIL = ("max_floquet_modulus", "stable", "periodicity_residual", "gait_status", "note")
SPECIAL_COLUMNS = ("special_id", "special", "kind", "parameter", "parameter_value",
                   "stiffness", "apex_offset", "switch", "branch_ids", "rows")


def cycle_of(result: BranchResult) -> tuple[str, int]:
    """``(cycle, period)`` of a traced branch, from its solver's cycle."""
    cycle = result.problem.solver.cycle
    if cycle.name == "half_step":
        return "symmetric", 1
    if cycle.n_steps == 1:
        return "asymmetric", 1
    return f"period-{cycle.n_steps}", cycle.n_steps


@dataclass
class AtlasBranch:
    """One branch of an atlas.

    Attributes
    ----------
    branch_id : int
        Its place in :attr:`Atlas.branches` (0: the config's branch).
    parent_id : int or None
        The branch it was switched onto from (None for branch 0).
    origin : int or None
        The parent's row it leaves from.
    switch : str
        ``trace`` (branch 0) or the switch that found it (``switched``, ``period2``,
        ``asymmetric``).
    cycle : str
        ``symmetric``, ``asymmetric`` or ``period-N`` (the module docstring).
    period : int
        Steps until the gait repeats.
    depth : int
        Switches from branch 0.
    result : BranchResult
    """

    branch_id: int
    parent_id: int | None
    origin: int | None
    switch: str
    cycle: str
    period: int
    depth: int
    result: BranchResult


@dataclass
class SpecialPoint:
    """A special point of an atlas: one or more rows (``members``, ``(branch_id, row)``)
    of the branches it joins, the first the one it was found on."""

    members: list = field(default_factory=list)
    switch: str = ""  # the switch followed or joined there

    @property
    def branch_ids(self) -> list[int]:
        return sorted({b for b, _ in self.members})


@dataclass
class Atlas:
    """The branches of :func:`atlas`, their special points and the graph.

    Attributes
    ----------
    parameter : str
    lo, hi : float
    depth : int
    config : Config
    branches : list of AtlasBranch
        Empty when the start gait failed (:attr:`ok` False; :attr:`start` says why).
    specials : list of SpecialPoint
        Every special point once, in the order found.
    notes : list of str
    wall_time_s : float
    start : GaitResult or None
        The cold-solved start gait.
    """

    parameter: str
    lo: float
    hi: float
    depth: int
    config: Config
    branches: list = field(default_factory=list)
    specials: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    wall_time_s: float = 0.0
    start: object = None
    _at: dict = field(default_factory=dict, repr=False)  # (branch_id, row) -> SpecialPoint

    @property
    def ok(self) -> bool:
        return bool(self.branches)

    def row(self, member) -> dict:
        branch_id, row = member
        return self.branches[branch_id].result.rows[row]

    def lam(self, special: SpecialPoint) -> float:
        return float(self.row(special.members[0])["parameter_value"])

    def special_at(self, branch_id: int, row: int) -> SpecialPoint | None:
        return self._at.get((branch_id, row))

    # -- building ---------------------------------------------------------------------

    def _merge(self, into: SpecialPoint, other: SpecialPoint) -> None:
        if other is into:
            return
        into.members += [m for m in other.members if m not in into.members]
        into.switch = into.switch or other.switch
        for m in other.members:
            self._at[m] = into
        self.specials.remove(other)

    def _add(self, result, parent: AtlasBranch | None, origin, switch, cycle) -> AtlasBranch:
        """Register a traced branch and its special rows; the row it was switched onto at
        joins its parent's special point there."""
        branch = AtlasBranch(len(self.branches), parent and parent.branch_id, origin, switch,
                             cycle[0], cycle[1], 0 if parent is None else parent.depth + 1,
                             result)
        self.branches.append(branch)
        head = None
        for i, row in enumerate(result.rows):
            member = (branch.branch_id, i)
            if parent is not None and row["status"] == "switch" and head is None:
                head = self._at[(parent.branch_id, origin)]
                head.members.append(member)
                head.switch = switch
                self._at[member] = head
            elif row["special"]:
                self._at[member] = SpecialPoint([member])
                self.specials.append(self._at[member])
        if parent is not None and head is None:  # a switch without its switch row
            self._at[(parent.branch_id, origin)].switch = switch
        return branch

    def _joins(self, branch: AtlasBranch, row: int, cycle: str) -> bool:
        """Whether the switch point at ``row`` of ``branch`` toward ``cycle`` is a special
        point already found on another branch of that cycle (then it joins it)."""
        own = self._at[(branch.branch_id, row)]
        lam = self.lam(own)
        for special in list(self.specials):
            if abs(self.lam(special) - lam) > SAME_POINT_TOL:
                continue
            if any(b != branch.branch_id and self.branches[b].cycle == cycle
                   for b, _ in special.members):
                self._merge(special, own)
                return True
        return False

    def _target(self, branch: AtlasBranch, row: int, name: str) -> tuple[str, int]:
        """``(cycle, period)`` of the branch the switch ``name`` at ``row`` leads to."""
        if name == "asymmetric":
            return "asymmetric", 1
        if name == "period2":
            return f"period-{2 * branch.period}", 2 * branch.period
        offset = branch.result.rows[row].get("apex_offset")
        if branch.cycle != "symmetric" and offset not in (None, "") \
                and abs(float(offset)) < SYMMETRIC_OFFSET:
            return "symmetric", 1
        return branch.cycle, branch.period

    # -- outputs ----------------------------------------------------------------------

    def special_id(self, special: SpecialPoint) -> int:
        return self.specials.index(special)

    def multiplier_count(self) -> int:
        return max((len(p.data.get("multipliers", ())) for b in self.branches
                    for p in b.result.branch.points), default=0)

    def columns(self) -> tuple:
        n_seg = max((r.get("n_segments") or 0 for b in self.branches for r in b.result.rows),
                    default=3)
        mult = tuple(f"multiplier_{k}_{part}" for k in range(1, self.multiplier_count() + 1)
                     for part in ("re", "im", "trivial"))
        return ATLAS_HEAD + duration_columns(n_seg) + mult + ATLAS_TAIL

    def rows(self) -> list[dict]:
        """The rows of ``atlas.csv``: every row of every branch (docs/atlas.md)."""
        out = []
        for b in self.branches:
            trivial = b.result.problem.trivial_multipliers
            for i, (row, point) in enumerate(zip(b.result.rows, b.result.branch.points)):
                special = self.special_at(b.branch_id, i)
                offset = row.get("apex_offset")
                if offset in (None, ""):
                    offset = b.result.gaits[i].apex_offset
                new = {"branch_id": b.branch_id, "parent_id": b.parent_id, "cycle": b.cycle,
                       "period": b.period, "row": i,
                       "special_id": None if special is None else self.special_id(special),
                       **{k: row.get(k) for k in ATLAS_HEAD[6:] + ATLAS_TAIL
                          if k not in ("apex_offset",)},
                       "apex_offset": offset,
                       **{k: v for k, v in row.items() if k.startswith("t_")}}
                new.update(_multiplier_cells(point.data.get("multipliers"), trivial))
                out.append(new)
        return out

    def special_rows(self) -> list[dict]:
        """The rows of ``specials.csv``: every special point once."""
        out = []
        for k, special in enumerate(self.specials):
            row = self.row(special.members[0])
            offset = row.get("apex_offset")
            if offset in (None, ""):
                b, i = special.members[0]
                offset = self.branches[b].result.gaits[i].apex_offset
            out.append({"special_id": k, "special": row["special"], "kind": row["kind"],
                        "parameter": self.parameter,
                        "parameter_value": row["parameter_value"],
                        "stiffness": row["stiffness"], "apex_offset": offset,
                        "switch": special.switch,
                        "branch_ids": ";".join(map(str, special.branch_ids)),
                        "rows": ";".join(f"{b}:{i}" for b, i in special.members)})
        return out

    def graph(self) -> dict:
        """``atlas.json``: nodes (special points and branch ends), edges (the stretches
        of the branches between them), the branches (docs/atlas.md)."""
        nodes, edges, branches = [], [], []
        for k, row in enumerate(self.special_rows()):
            nodes.append({"id": f"special-{k}", "type": "special", "special": row["special"],
                          "kind": str(row["kind"]),
                          "parameter_value": float(row["parameter_value"]),
                          "stiffness": float(row["stiffness"]),
                          "branch_ids": self.specials[k].branch_ids})
        for b in self.branches:
            rows = b.result.rows
            along = []  # (row, node id) in the order of the branch's rows
            for i, row in enumerate(rows):
                special = self.special_at(b.branch_id, i)
                if special is not None:
                    along.append((i, f"special-{self.special_id(special)}"))
                elif i in (0, len(rows) - 1):
                    node = f"end-{b.branch_id}-{i}"
                    nodes.append({"id": node, "type": "branch_end",
                                  "parameter_value": float(row["parameter_value"]),
                                  "stiffness": float(row["stiffness"]),
                                  "branch_ids": [b.branch_id]})
                    along.append((i, node))
            edges += [{"branch_id": b.branch_id, "source": s, "target": t, "rows": [i, j]}
                      for (i, s), (j, t) in zip(along, along[1:])]
            branches.append({"branch_id": b.branch_id, "parent_id": b.parent_id,
                             "origin_row": b.origin, "switch": b.switch, "cycle": b.cycle,
                             "period": b.period, "depth": b.depth, "n_rows": len(rows),
                             "stop_reasons": list(b.result.branch.stop_reasons),
                             "wall_time_s": b.result.wall_time_s})
        return {"schema_version": SCHEMA_VERSION, "parameter": self.parameter,
                "range": [self.lo, self.hi], "depth": self.depth, "model": self.config.model,
                "wall_time_s": self.wall_time_s, "library_versions": library_versions(),
                "branches": branches, "nodes": nodes, "edges": edges,
                "notes": list(self.notes)}

    def figure(self):
        """All branches in one figure (:func:`~slipcop_ocp.branches.branches_figure`)."""
        labels = [(f"{b.branch_id} {b.cycle}" + ("" if b.parent_id is None else
                   f" (from {b.parent_id}:{b.origin})"), b.result) for b in self.branches]
        name = PARAMETER_LABELS.get(self.parameter, self.parameter).split(" [")[0]
        model = self.config.model.upper() + ("" if self.config.mu is None
                                             else f" mu={self.config.mu}")
        return branches_figure(labels, f"{model}: the gait atlas in {name}, "
                                       f"depth {self.depth} ({len(self.branches)} branches)")

    def save(self, directory) -> dict:
        """Write ``atlas.csv``, ``specials.csv``, ``atlas.json``, ``atlas.png`` and
        ``provenance.json`` into ``directory``; returns ``{name: path}``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        paths = {name: directory / name for name in
                 ("atlas.csv", "specials.csv", "atlas.json", "atlas.png")}
        write_rows(paths["atlas.csv"], self.columns(), self.rows())
        write_rows(paths["specials.csv"], SPECIAL_COLUMNS, self.special_rows())
        paths["atlas.json"].write_text(json.dumps(self.graph(), indent=1) + "\n")
        self.figure().savefig(paths["atlas.png"], dpi=120)
        paths["provenance.json"] = write_provenance(directory)
        return paths


def _multiplier_cells(mu, trivial) -> dict:
    """``multiplier_k_re``, ``_im``, ``_trivial`` of a point's multipliers, by decreasing
    modulus; the trivial ones by the rule the engine removes them with."""
    if mu is None:
        return {}
    mu = np.asarray(mu, dtype=complex)
    order = np.argsort(-np.abs(mu), kind="stable")
    flags = trivial_mask(mu, trivial) if len(trivial) else np.zeros(mu.size, bool)
    out = {}
    for k, j in enumerate(order, start=1):
        out.update({f"multiplier_{k}_re": float(mu[j].real),
                    f"multiplier_{k}_im": float(mu[j].imag),
                    f"multiplier_{k}_trivial": bool(flags[j])})
    return out


def atlas(config: Config, parameter: str, lo: float, hi: float, *, depth: int = 2,
          max_points: int = 100, progress: Callable | None = None) -> Atlas:
    """The atlas of ``config``'s branch in ``parameter`` over [lo, hi] (module docstring).

    Parameters
    ----------
    config : Config
    parameter : str
        A continuation parameter (:data:`~slipcop_ocp.branches.CONTINUATION_PARAMETERS`).
    lo, hi : float
        Every branch stops where it leaves [lo, hi]; the config's value must lie inside.
    depth : int
        Switches from the config's branch: 0 that branch only, 1 the branches leaving
        it, 2 (default) those leaving them too.
    max_points : int
        Points per direction of the config's branch and per half of a switched branch.
    progress : callable, optional
        ``progress(key, point)`` with every point of every branch; ``key`` is ``(parent
        branch_id, parent row, switch)`` of the branch the point belongs to (``(None,
        None, "trace")`` for the config's branch).

    Returns
    -------
    Atlas
        ``ok`` False (no branches) if the start gait failed.

    Raises
    ------
    ConfigError
        ``depth < 0``, and every bad argument :func:`~slipcop_ocp.branches.trace`
        refuses (unknown parameter, ``lo >= hi``, the start outside [lo, hi], ...).
    """
    if isinstance(depth, bool) or not isinstance(depth, int) or depth < 0:
        raise ConfigError(config.source, "--depth", f"got {depth!r}", "an integer >= 0")
    t0 = time.perf_counter()

    def reporter(key):
        return None if progress is None else (lambda point: progress(key, point))

    out = Atlas(parameter=parameter, lo=lo, hi=hi, depth=depth, config=config)
    root = trace(config, parameter, lo, hi, direction="both", max_points=max_points,
                 progress=reporter((None, None, "trace")))
    out.start, out.notes = root.start, list(root.notes)
    if not root.ok:
        out.wall_time_s = time.perf_counter() - t0
        return out
    queue = deque([out._add(root, None, None, "trace", cycle_of(root))])
    while queue:
        branch = queue.popleft()
        for i, name in switch_points(branch.result):
            target = out._target(branch, i, name)
            if out._joins(branch, i, target[0]) or branch.depth >= depth:
                continue
            where = f"branch {branch.branch_id} row {i}"
            try:
                other = follow_switch(branch.result, i, name, max_points=max_points,
                                      progress=reporter((branch.branch_id, i, name)))
            except NotOffered as exc:
                out.notes.append(f"{where}: no {name} branch: {exc}")
                continue
            out.notes += [f"{where}, {name}: {note}" for note in other.notes]
            if other.ok:
                queue.append(out._add(other, branch, i, name, target))
    out.wall_time_s = time.perf_counter() - t0
    return out


__all__ = ["ATLAS_HEAD", "ATLAS_TAIL", "SAME_POINT_TOL", "SCHEMA_VERSION", "SPECIAL_COLUMNS",
           "SYMMETRIC_OFFSET", "Atlas", "AtlasBranch", "SpecialPoint", "atlas", "cycle_of"]
