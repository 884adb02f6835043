"""The lines of one entry as branches: the work of one executor task.

An entry (:class:`~.plan.EntryPlan`) is run by :func:`run_entry` in one process, with one
solver per model structure and process (:func:`solver_for`: the NLP is built once and
reused by all the entry's branches, and by every later entry of the same structure):

1. **Seed**: the seed line's seed point is solved cold (the default guess, i.e. the
   entry's branch guesses). Every other line starts at its own seed point from this gait
   (a warm solve: Newton on the gait system, IPOPT if Newton fails; cold only if that
   fails too).
2. **Branch**: from its start, each line's branch is traced down and up by
   pseudo-arclength continuation (:mod:`slipcop_ocp.arclength`, the problem of
   :mod:`slipcop_ocp.branches`; a speed line's apex height follows the line's fraction
   of (sin(theta0), 1)) over the line's range, with the grid values as targets: every
   crossing of a grid value is landed on exactly and becomes a row. Between folds the
   branch is monotone in the parameter, so each side of a fold gives at most one row per
   grid point; sides are labelled ``a`` (the start's side), ``a-up1`` (beyond the first
   fold going up), ``a-down1``, ...
3. **Gaps**: a grid point no branch reaches gets one cold start if it is next to a
   reached point (like the grid walk's re-seed past a gap, :mod:`.walk`); if that converges, a new
   branch (``b``, ``c``, ...) is traced from it. No cold start is made where the
   branches around the point already end at a fold or a bound before it (the evidence
   that no gait of this line is there: such a cold start only costs a failed IPOPT
   solve); the row's note says so.
4. **Rows**: a reached point's rows are its landed gaits (status = the judge's verdict);
   an unreached point's row is ``no_gait`` when the branches around it end at a fold or
   at a bound (the evidence in ``note``), ``failed`` when one ended because the corrector
   did not converge (or another solver failure).

Special points of the branches (fold, branch_point, period_doubling, neimark_sacker,
bound, failed) are
``specials.csv`` rows; with ``families`` the entry then traces the SLIP_COP family at
each grid point (:mod:`.families`).
"""

from __future__ import annotations

import json
import string
from dataclasses import dataclass, field

import numpy as np

from .. import arclength
from ..branches import (
    SHOOTING_STEP_TOL,
    GaitBranchProblem,
    ShootingBranchProblem,
    StrideBranchProblem,
)
from ..config import Config, from_dict, to_dict
from ..problem import structure_of
from ..shooting import ShootingSolver
from ..solver import GaitSolver, transcription_structure
from ..walking_domain import speed_class
from .families import family_events, with_fixed_apex_cop_speed
from .plan import EntryPlan, LineSpec, row_id
from .table import COLUMNS, GAIT_VALUES, STRIDE_VALUES, gait_columns, gait_payload
from .walk import GridWalk

MAX_POINTS = 400  # per direction of a branch: far more than a line needs (~30)
# First and largest arclength step of a line's branch. `continue` starts at 0.01 with
# DS_MAX 0.1; a sweep line spans the whole speed range, and these halve its steps while
# every special point of the paper sweep's lines is still found (larger steps start to
# step over pairs of multiplier crossings).
DS0 = 0.05
LINE_DS_MAX = 0.3
SPECIALS = ("fold", "branch_point", "period_doubling", "neimark_sacker", "bound", "failed")
#: reasons a branch ends that say there is no gait further on (on this branch)
NO_GAIT_ENDS = ("fold", "bound")

_SOLVERS = {}  # one solver per structure and process: the NLP is built once, re-solved


def solver_for(method: str, config: Config):
    """The process's solver for ``config``'s structure (built on first use)."""
    raw = to_dict(config)
    options = json.dumps({k: raw.get(k) for k in ("solver", "shooting")}, sort_keys=True)
    if config.stride:  # unequal legs: the collocated stride (sweep() refuses shooting)
        method = "collocation"
    key = (method, transcription_structure(config), options)
    if key not in _SOLVERS:
        if method == "shooting":
            _SOLVERS[key] = ShootingSolver(config)
        else:
            _SOLVERS[key] = GaitSolver(config)
    return _SOLVERS[key]


@dataclass
class Landed:
    """A grid point reached by a branch."""

    index: int
    side: str
    point: arclength.Point
    gait: object
    how: str
    total_time_s: float = 0.0  # all spent on the row: its share of the branch, its judge
    # the start's own solve (cold or warm, before the branch), for the row of the start
    start_iterations: int = 0
    start_solve_time_s: float = 0.0


@dataclass
class Traced:
    """One branch of a line: its landed grid points, special points and ends."""

    label: str
    landed: list = field(default_factory=list)
    specials: list = field(default_factory=list)  # (side, run, Point, gait)
    ends: dict = field(default_factory=dict)  # "low"/"high" -> (lam, kind, text)


class LineProblem(GaitBranchProblem):
    """The gait branch problem of a line, judging only the points that become rows.

    The stability monitor takes the Floquet multipliers of the collocated full step
    (:meth:`~slipcop_ocp.solver.GaitSolver.multipliers_at`, the numbers the judge would
    report) at every corrected point; the judge itself (the independent re-simulation,
    the metrics) runs only for grid landings and special points, through :meth:`gait`.
    """

    def monitor(self, u, lam, Ju) -> np.ndarray:
        key = self._key(u, lam)
        gait = self.gaits.get(key)
        mu = gait.floquet_multipliers if gait is not None else None
        if mu is None:
            mu = self.solver.multipliers_at(self.config_at(lam), self.w(u, lam))
        if mu is None:
            mu = self._last_multipliers
            self.carried.add(key)
        self._last_multipliers = mu
        return np.array([complex(re, im) for re, im in mu])


def _parameter(line: LineSpec) -> str:
    return "apex.speed" if line.direction == "speed" else "apex.height"


def _lam(line: LineSpec, config: Config) -> float:
    return config.apex.speed if line.direction == "speed" else config.apex.height


class LineRun:
    """Trace one line (see the module docstring); :meth:`events` gives its output."""

    def __init__(self, line: LineSpec, solver, scale: float):
        self.line, self.solver, self.scale = line, solver, scale
        self.configs = [line.config_at(i) for i in range(len(line.values))]
        self.lams = [_lam(line, c) for c in self.configs]
        self.lo, self.hi = min(self.lams), max(self.lams)
        self.branches: list[Traced] = []
        self.cold: dict[int, str] = {}  # grid index -> failure of a cold start there
        self.skipped: set[int] = set()  # gaps not cold-started: a fold or bound says why
        self.notes: list[str] = []
        self._letters = iter(string.ascii_lowercase)

    # -- the problem ----------------------------------------------------------------
    def _problem(self, config: Config):
        if config.stride:
            # the monitor judges every corrected point: the judged stride (re-simulation,
            # metrics, multipliers of the collocated stride map) costs a few ms
            Problem = StrideBranchProblem
        elif self.line.method == "shooting":
            Problem = ShootingBranchProblem
        else:
            Problem = LineProblem
        fraction = self.line.fixed if self.line.direction == "speed" else None
        return Problem(config, _parameter(self.line), self.solver, height_fraction=fraction)

    def _index(self, lam: float) -> int | None:
        i = int(np.argmin(np.abs(np.asarray(self.lams) - lam)))
        return i if abs(self.lams[i] - lam) <= 1e-12 * max(1.0, abs(lam)) else None

    # -- one branch -----------------------------------------------------------------
    def trace(self, index: int, start, how: str) -> Traced:
        """The branch through the converged gait ``start`` at grid point ``index``."""
        line, cfg = self.line, self.configs[index]
        problem = self._problem(cfg)
        u0 = problem.adopt(start) if cfg.stride else problem.u_of(start.warm_start["x"])
        lam0 = self.lams[index]
        traced = Traced(next(self._letters))

        def judge_rows(p):
            # a point that becomes a row is judged as soon as it is made: its full step,
            # completed a moment ago for the monitor's multipliers, is still kept by the
            # solver (GaitSolver._full_step) and is not completed again
            if p.special in SPECIALS or p.target is not None:
                problem.gait(p.u, p.lam)

        kwargs = dict(lam_range=(self.lo, self.hi), targets=self.lams, ds=DS0,
                      ds_max=LINE_DS_MAX, max_points=MAX_POINTS,
                      lam_tol=cfg.sweep.location_tolerance,
                      progress=None if cfg.stride else judge_rows)
        if line.method == "shooting":
            kwargs.update(tol=cfg.shooting.tol, step_tol=SHOOTING_STEP_TOL)
        runs = [(name, d) for name, d in (("down", -1), ("up", +1))
                if (d < 0 and lam0 > self.lo) or (d > 0 and lam0 < self.hi)]
        first = True
        extreme = {"low": None, "high": None}
        start_cost = float(start.solve_time_s or 0.0) + float(start.judge_time_s or 0.0)
        for name, direction in runs or [("up", +1)]:
            branch = arclength.continuation(problem, u0, lam0, direction=direction, **kwargs)
            self.notes += branch.notes
            folds = 0
            spent = start_cost if first else 0.0  # time since the last row of this run
            for k, p in enumerate(branch.points):
                spent += float(p.data.get("time_s", 0.0))
                if p.special == "failed" and k == 0:  # the start did not correct
                    traced.ends = {"low": (lam0, "failed", p.data.get("note", "")),
                                   "high": (lam0, "failed", p.data.get("note", ""))}
                    return traced
                side = traced.label if folds == 0 else f"{traced.label}-{name}{folds}"
                judged = p.special in SPECIALS or p.target is not None
                gait = problem.gait(p.u, p.lam) if judged else None
                if p.special in SPECIALS:
                    traced.specials.append((side, name, p, gait))
                if p.special == "fold":
                    folds += 1
                if k == 0 and not first:
                    continue
                for end, better in (("low", lambda a, b: a < b), ("high", lambda a, b: a > b)):
                    if extreme[end] is None or better(p.lam, extreme[end].lam):
                        extreme[end] = p
                if p.target is not None:
                    i = self._index(p.target)
                    if i is not None:
                        total = spent + float(gait.judge_time_s or 0.0)
                        land = Landed(i, side, p, gait, how if k == 0 else "branch", total)
                        if k == 0:
                            land.start_iterations = int(start.iterations)
                            land.start_solve_time_s = float(start.solve_time_s or 0.0)
                        traced.landed.append(land)
                        spent = 0.0
            first = False
        for end, p in extreme.items():
            traced.ends[end] = self._end(p)
        self.branches.append(traced)
        return traced

    def _end(self, p) -> tuple:
        name = "apex speed" if self.line.direction == "speed" else "apex height"
        at = f"{name} {p.lam:.6g}"
        if p.special == "fold":
            return p.lam, "fold", f"the branch turns at a fold at {at}"
        if p.special == "bound":
            margin = p.data.get("margin", "")
            return p.lam, "bound", f"the branch ends at a bound ({margin}) at {at}"
        if p.special == "failed":
            return p.lam, "failed", (f"the corrector did not converge beyond {at} "
                                     f"({p.data.get('note', '')})")
        if p.special == "end":
            return p.lam, "end", f"the branch reaches the end of the line at {at}"
        return p.lam, "max_points", f"the branch stopped after {MAX_POINTS} points at {at}"

    # -- the line -------------------------------------------------------------------
    def run(self, start, how: str) -> None:
        """Trace from ``start`` (a gait at the line's seed point, or None), then re-seed
        cold next to every gap."""
        seed = self.line.seed_index
        if start is None or not start.converged:
            why = "no start gait" if start is None else start.failure
            start = self.solver.solve(self.configs[seed])
            how = "reseed"
            if not start.converged:
                self.cold[seed] = f"{why}; cold start: {start.failure}"
        if start.converged:
            self.trace(seed, start, how)
        tried = set(self.cold)
        while True:
            reached = self.reached()
            gaps = [i for i in range(len(self.lams)) if i not in reached and i not in tried
                    and (i - 1 in reached or i + 1 in reached)]
            if not gaps:
                return
            i = gaps[0]
            tried.add(i)
            if self.evidence(i)[0] == "no_gait":  # the branches end at a fold or bound
                self.skipped.add(i)
                continue
            result = self.solver.solve(self.configs[i])
            if result.converged:
                self.trace(i, result, "reseed")
            else:
                self.cold[i] = result.failure or result.solver_status

    def reached(self) -> set:
        return {land.index for b in self.branches for land in b.landed}

    def evidence(self, index: int) -> tuple[str, str]:
        """(status, note) of a grid point no branch reaches."""
        lam = self.lams[index]
        below = [b.ends["high"] for b in self.branches if b.ends["high"][0] < lam]
        above = [b.ends["low"] for b in self.branches if b.ends["low"][0] > lam]
        inside = [b for b in self.branches if b.ends["low"][0] <= lam <= b.ends["high"][0]]
        reasons = []
        if below:
            reasons.append(max(below, key=lambda e: e[0]))
        if above:
            reasons.append(min(above, key=lambda e: e[0]))
        texts = [r[2] for r in reasons]
        status = "no_gait" if reasons and all(r[1] in NO_GAIT_ENDS for r in reasons) \
            else "failed"
        if inside:
            status = "failed"
            texts.append("a branch crossed this point but was not landed on: "
                         + "; ".join(n for n in self.notes if "landed" in n)[:300])
        if not self.branches:
            texts.append("no branch: the line's start gait did not converge")
        if index in self.cold:
            texts.append(f"a cold start here did not converge ({self.cold[index]})")
        elif index in self.skipped:
            texts.append("no cold start here (next to a reached point, but the branch ends "
                         "before it at a fold or bound)")
        elif status == "no_gait":
            texts.append("no cold start here (not next to a reached point)")
        prefix = "no gait on the branches of this line: " if status == "no_gait" else \
            "did not converge: "
        return status, prefix + "; ".join(texts)

    # -- output ---------------------------------------------------------------------
    def _row(self, index: int, side: str, rid: str) -> dict:
        line, cfg = self.line, self.configs[index]
        speed = line.apex_speed(index)
        row = {c: None for c in COLUMNS}
        row.update(row_id=rid, line=line.line_id, direction=line.direction, point=index,
                   model=line.base["model"], mu=line.base.get("mu"), branch=line.branch,
                   height_fraction=line.height_fraction(index), apex_speed=speed,
                   apex_speed_mps=speed * self.scale,
                   speed_class=speed_class(speed * self.scale) or "", method=line.method,
                   branch_side=side, apex_height=cfg.apex.height,
                   touchdown_angle_rad=cfg.touchdown_angle_rad,
                   period="stride" if cfg.stride else "step")
        lo, hi = cfg.cop_bounds if cfg.model == "slip_cop" else (0.0, 0.0)
        row.update(cop_speed_lower_bound=lo, cop_speed_upper_bound=hi)
        return row

    def events(self) -> list:
        """Specials, then rows (further sides first, each point's first row last)."""
        line = self.line
        out = []
        for b in self.branches:
            for n, (side, run, p, gait) in enumerate(b.specials):
                out.append({"kind": "special", "gait": None,
                            "row": self._special_row(b, n, side, run, p, gait)})
        by_point = {}
        for b in self.branches:
            for land in b.landed:
                by_point.setdefault(land.index, []).append(land)
        primary, further = [], []
        for i in range(len(self.lams)):
            lands = sorted(by_point.get(i, []), key=lambda x: _side_order(x.side))
            if not lands:
                row = self._row(i, "", row_id(line, i))
                row["status"], row["note"] = self.evidence(i)
                row["failure"] = row["note"]
                row["continuation"] = "none"
                row["attempts"] = int(i in self.cold)
                primary.append({"kind": "row", "row": row, "gait": None})
                continue
            seen = set()
            for n, land in enumerate(lands):
                if land.side in seen:  # a piece lands once per grid value
                    continue
                seen.add(land.side)
                event = self._landed_event(land, "" if n == 0 else land.side)
                (primary if n == 0 else further).append(event)
        return out + further + primary

    def _landed_event(self, land: Landed, suffix: str) -> dict:
        rid = row_id(self.line, land.index, suffix)
        row = self._row(land.index, land.side, rid)
        gait, p = land.gait, land.point
        t = land.start_solve_time_s + float(p.data.get("solve_time_s", 0.0))
        iterations = land.start_iterations + p.iterations
        # the gait's record of its solve is the correction that landed on it (with the
        # start's own solve for a line's start; the judge saw a root, not a solve):
        # solution.json and the row say the same
        gait.iterations, gait.solve_time_s = iterations, t
        row.update(gait_columns(gait))
        row.update(continuation=land.how, iterations=iterations, attempts=1,
                   total_iterations=iterations, solve_time_s=t, total_solve_time_s=t,
                   judge_time_s=gait.judge_time_s, total_time_s=land.total_time_s,
                   max_floquet_modulus=p.data.get("max_multiplier_modulus"),
                   status=gait.status, branch=self.line.branch, method=self.line.method,
                   stable=p.data.get("stable"))
        row["note"] = f"special {p.special}" if p.special not in (None, "end") else None
        return _gait_event(row, gait, self.line.branch, "the branch's gait did not verify")

    def _special_row(self, b: Traced, n: int, side: str, run: str, p, gait) -> dict:
        line = self.line
        cfg = self.configs[line.seed_index]
        speed = p.lam if line.direction == "speed" else line.fixed
        return {"special_id": f"{line.line_id}-{b.label}-{run}-{n:02d}", "line": line.line_id,
                "direction": line.direction, "model": cfg.model, "mu": cfg.mu,
                "branch": line.branch, "branch_side": side, "special": p.special,
                "kind": p.data.get("kind", ""), "margin": p.data.get("margin", ""),
                "parameter": _parameter(line), "parameter_value": p.lam, "apex_speed": speed,
                "apex_height": gait.apex_height, "stiffness": float(gait.stiffness),
                "cop_speed_apex": float(gait.cop_speed_apex),
                "cop_speed_touchdown": float(gait.cop_speed_touchdown),
                "max_floquet_modulus": p.data.get("max_multiplier_modulus"),
                "stable": p.data.get("stable"), "sigma_min": p.data.get("sigma_min", ""),
                "note": p.data.get("note", "")}


def _gait_event(row: dict, gait, branch: str, unverified: str) -> dict:
    """The row event of a judged gait: its files if it converged, else a ``failed`` row
    without gait values (``unverified``: why, before the judge's reason)."""
    payload = None
    if gait.status == "converged":
        row["gait_dir"] = f"gaits/{row['row_id']}"
        payload = gait_payload(gait, branch)
    else:
        row["status"] = "failed"
        row["failure"] = f"{unverified}: {gait.failure}"
        for k in GAIT_VALUES + STRIDE_VALUES + tuple(gait.metrics or ()):
            row[k] = None
    return {"kind": "row", "row": row, "gait": payload}


class WalkedLine(LineRun):
    """A line of an objective COP rule (``min_stiffness``, ``target_mean_speed``,
    ``target_cop_distance``), walked grid point by grid point.

    An objective rule leaves the apex COP speed free, so its gaits are optima of the NLP,
    not roots of a square system, and the arclength engine cannot follow them; the line is
    run by the grid walk (:class:`~.walk.GridWalk`: IPOPT warm-started from the
    neighbour's primal and dual values, the step halved ``sweep.step_halvings`` times, a
    cold re-seed past a failure). It has one branch
    side, ``a``, no special points, and a point it does not reach is ``failed`` (the
    walker cannot tell a fold from a failed solve).
    """

    def run(self, start=None, how: str = "seed") -> None:
        self.outcomes = []
        GridWalk(self.line, self.solver).run(self.outcomes.append)
        self.outcomes.sort(key=lambda o: o.index)
        # the families start from the line's gaits (family_events reads the branches)
        traced = Traced("a", [Landed(o.index, "a", None, o.result, o.how)
                              for o in self.outcomes if o.converged])
        self.branches = [traced] if traced.landed else []

    def events(self) -> list:
        out = []
        for o in self.outcomes:
            rid = row_id(self.line, o.index)
            row = self._row(o.index, "a" if o.converged else "", rid)
            row.update(continuation=o.how, attempts=o.attempts,
                       total_iterations=o.total_iterations,
                       total_solve_time_s=o.total_solve_time_s)
            if o.result is None:
                row.update(status="failed", failure=o.note, note=o.note)
                out.append({"kind": "row", "row": row, "gait": None})
                continue
            gait = o.result
            row.update(gait_columns(gait))
            row.update(status=gait.status, branch=self.line.branch, method=self.line.method,
                       note=o.note, max_floquet_modulus=_max_modulus(gait))
            out.append(_gait_event(row, gait, self.line.branch,
                                   o.note or "the walked line's gait did not verify"))
        return out


def _max_modulus(gait) -> float | None:
    mu = gait.floquet_multipliers
    return None if not mu else float(max(abs(complex(re, im)) for re, im in mu))


def _warm(solver, run: LineRun, gait):
    """The line's start gait, solved from ``gait`` (at a nearby point of the entry)."""
    x = gait.warm_start["x"]
    return solver.solve(run.configs[run.line.seed_index], warm_start={"x": x})


def error_events(entry: EntryPlan, scale: float, message: str, have) -> list:
    """``failed`` rows for the grid points of an entry whose ids are not in ``have``."""
    out = []
    for line in entry.lines:
        run = LineRun(line, None, scale)
        for i in range(len(line.values)):
            rid = row_id(line, i)
            if rid in have:
                continue
            row = run._row(i, "", rid)
            row.update(status="failed", failure=message, note=message, continuation="none")
            out.append({"kind": "row", "row": row, "gait": None, "entry": entry.entry_id})
    return out


def _side_order(side: str):
    label, _, rest = side.partition("-")
    return (label, len(rest), rest)


def _scalar_safe(event: dict) -> dict:
    """Plain JSON types (numpy scalars to Python), so Dask's msgpack can carry it."""
    return json.loads(json.dumps(event, default=lambda v: v.item() if hasattr(v, "item")
                                 else str(v)))


def run_entry(entry: EntryPlan, emit, scale: float, plain: bool = False) -> int:
    """Run one entry in this process; ``emit(event)`` per row. Returns the event count.

    ``plain``: events as plain JSON data (for Dask).
    """
    count = 0

    def send(event):
        nonlocal count
        event["entry"] = entry.entry_id
        emit(_scalar_safe(event) if plain else event)
        count += 1

    lines = entry.lines
    if not lines:
        return 0
    base = from_dict(entry.seed, source=f"seed of {entry.entry_id}")
    solver = solver_for(entry.method, base)
    if not structure_of(base).square:  # an objective COP rule: lines walked (WalkedLine)
        runs = [WalkedLine(line, solver, scale) for line in lines]
        for run in runs:
            run.run()
            for event in run.events():
                send(event)
        if entry.families:  # the families fix the apex COP speed: a square solver
            square = solver_for(entry.method,
                                with_fixed_apex_cop_speed(base, base.cop_bounds[0]))
            for event in family_events(entry, runs, square, scale):
                send(event)
        return count
    anchor = solver.solve(base)  # the entry's one cold start from the default guess
    order = list(range(len(lines)))  # the seed line (if any) comes first
    runs, deferred = {}, []
    for j in order:
        run = runs[j] = LineRun(lines[j], solver, scale)
        if j == entry.seed_line:
            run.run(anchor, "seed")
        elif anchor.converged:
            run.run(_warm(solver, run, anchor), "start")
        else:
            run.run(None, "reseed")
        if not anchor.converged:  # the first line start that converged anchors the rest
            anchor = next((land.gait for b in run.branches for land in b.landed
                           if land.index == run.line.seed_index and land.gait.converged),
                          anchor)
        if run.branches:
            for event in run.events():
                send(event)
        else:
            deferred.append(j)
    for j in deferred:  # lines without a branch before an anchor was found: warm from it
        if anchor.converged:
            runs[j] = LineRun(lines[j], solver, scale)
            runs[j].run(_warm(solver, runs[j], anchor), "start")
        for event in runs[j].events():
            send(event)
    runs = [runs[j] for j in range(len(lines))]
    if entry.families:
        for event in family_events(entry, runs, solver, scale):
            send(event)
    return count
