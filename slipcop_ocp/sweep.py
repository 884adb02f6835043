"""The study of ``slipcop-ocp sweep``: continuation lines in parallel, one table.

A sweep (the ``sweep`` section of a config, ``docs/sweep.md``) is a set of
independent continuation lines (:mod:`slipcop_ocp.continuation`):

- **speed lines**, one per model entry x apex-height fraction: walking speeds
  ``walking_speed_min_mps .. walking_speed_max_mps`` (apex speed = v / sqrt(g L0)),
  theta0 and the COP bounds from Table 2 (or the config) at each speed;
- **height lines**, one per model entry x ``height_lines`` entry: apex heights
  across (sin(theta0), 1) at a fixed apex speed and touchdown angle (Fig. 5).

Lines run in separate processes (``jobs``) or as tasks on a Dask cluster
(``scheduler``); each line is sequential. Every grid point is streamed back to this
process as soon as it is solved and appended to ``DIR/sweep.csv`` (flushed and
fsynced), with each converged gait's ``solution.json`` and ``trajectory.csv`` under
``DIR/gaits/<row_id>/``; so an interrupted sweep loses no finished row, and
``resume`` solves only the points without a row. ``DIR/sweep_config.yaml`` (the
validated config) and ``DIR/sweep_meta.json`` (package and library versions) are
written next to the table; ``DIR/summary.txt`` holds the final summary.
"""

from __future__ import annotations

import csv
import io
import json
import math
import multiprocessing
import os
import queue as queue_module
import time
import uuid
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

from .config import TABLE2, Config, ConfigError, apply_overrides, from_dict, to_dict
from .continuation import ContinuationLine, LineSpec, PointOutcome
from .result import GaitResult, PhaseTrajectory, library_versions, package_version
from .walking_domain import SPEED_CLASSES_MPS, speed_class, touchdown_angle_rad

TABLE_NAME = "sweep.csv"
CONFIG_NAME = "sweep_config.yaml"
META_NAME = "sweep_meta.json"
SUMMARY_NAME = "summary.txt"
GAITS_DIR = "gaits"

#: Columns every table starts with; scalar fields of ``solution.json`` and metrics that
#: are not listed here are appended (sorted) the first time they occur.
COLUMNS = (
    "row_id", "line", "direction", "point", "model", "mu", "branch", "continuation",
    "height_fraction", "apex_speed", "apex_height", "apex_speed_mps", "speed_class",
    "touchdown_angle_rad", "status", "failure", "note", "method", "solver_status",
    "iterations", "solve_time_s", "attempts", "total_iterations", "total_solve_time_s",
    "stiffness", "cop_speed_apex", "cop_speed_touchdown", "cop_speed_lower_bound",
    "cop_speed_upper_bound", "t_single_1", "t_double", "t_single_2", "periodicity_residual",
    "stable", "walking_speed_mps", "gait_dir",
)
#: Values of a gait; left empty in the row of a point without a converged gait.
GAIT_VALUES = ("stiffness", "cop_speed_apex", "cop_speed_touchdown", "t_single_1", "t_double",
               "t_single_2", "periodicity_residual", "stable", "walking_speed_mps")
_NOT_COLUMNS = ("schema_version", "package_version", "config", "verification", "metrics",
                "phase_durations", "periodicity_error", "cop_bounds", "floquet_multipliers",
                "library_versions")


def model_label(model: str, mu) -> str:
    return "slip" if model == "slip" else f"slip_cop_mu{mu}"


def _fractions(spec) -> list:
    if isinstance(spec, int):
        return [i / (spec + 1) for i in range(1, spec + 1)]
    return [float(f) for f in spec]


def _nearest(values, target) -> int:
    return int(np.argmin(np.abs(np.asarray(values) - target)))


# -- the plan: config -> lines -------------------------------------------------------------

def entry_config(config: Config, index: int) -> Config:
    """The config of model entry ``index`` of ``sweep.models`` (validated)."""
    entry = config.sweep.models[index]
    raw = to_dict(config)
    raw["model"], raw["mu"] = entry["model"], entry.get("mu")
    if entry.get("stiffness_guess") is not None:
        raw["stiffness"]["guess"] = float(entry["stiffness_guess"])
    if entry.get("touchdown_speed_guess") is not None:
        raw["cop"]["touchdown_speed_guess"] = float(entry["touchdown_speed_guess"])
    source = f"{config.source} (sweep.models[{index}])"
    sets = [f"{k}={json.dumps(v)}" for k, v in (entry.get("set") or {}).items()]
    return from_dict(apply_overrides(raw, sets, source), source=source)


def walking_speeds_mps(config: Config) -> list:
    sw = config.sweep
    return [float(v) for v in np.linspace(sw.walking_speed_min_mps, sw.walking_speed_max_mps,
                                          sw.walking_speed_points)]


def speed_scale(config: Config) -> float:
    """sqrt(g L0): apex speed -> m/s."""
    return math.sqrt(config.physical.gravity_mps2 * config.physical.leg_length_m)


def plan_lines(config: Config) -> list:
    """All continuation lines of the config's sweep, as :class:`LineSpec`."""
    sw = config.sweep
    scale = speed_scale(config)
    speeds = tuple(v / scale for v in walking_speeds_mps(config))
    speed_seed = _nearest(speeds, sw.seed_walking_speed_mps / scale)
    heights = tuple(_fractions(sw.height_line_heights))
    height_seed = _nearest(heights, sw.seed_height_fraction)
    lines = []
    for i, entry in enumerate(sw.models):
        base = entry_config(config, i)
        label = model_label(base.model, base.mu)
        branch = entry.get("branch", "default")
        seed_mps = entry.get("seed_walking_speed_mps")
        seed = speed_seed if seed_mps is None else _nearest(speeds, seed_mps / scale)
        for f in _fractions(sw.heights):
            lines.append(LineSpec(f"speed-{label}-{branch}-h{f:.3f}", "speed", label, branch,
                                  to_dict(base), speeds, f, seed, sw.step_halvings,
                                  sw.method))
        for hl in sw.height_lines if entry.get("height_lines", True) else ():
            angle = hl.get("touchdown_angle_deg", TABLE2)
            raw = to_dict(base)
            raw["touchdown_angle_deg"] = angle if angle == TABLE2 else float(angle)
            raw["apex"]["speed"] = float(hl["apex_speed"])
            cfg = _height_line_config(raw, config.source)
            tag = "table2" if angle == TABLE2 else f"{float(angle):g}"
            lines.append(LineSpec(f"height-{label}-{branch}-v{float(hl['apex_speed']):g}-"
                                  f"td{tag}", "height", label, branch, to_dict(cfg), heights,
                                  float(hl["apex_speed"]), height_seed, sw.step_halvings,
                                  sw.method))
    return lines


def _height_line_config(raw: dict, source) -> Config:
    """Validate a height line's base config, its apex height put in the middle of the
    line's interval (sin(theta0), 1) (the line sets the height at each point)."""
    angle = raw["touchdown_angle_deg"]
    theta0 = (math.radians(angle) if angle != TABLE2 else
              touchdown_angle_rad(raw["apex"]["speed"],
                                  raw["walking_domain"]["touchdown_angle_coeffs"]))
    raw = {**raw, "apex": {"speed": raw["apex"]["speed"],
                           "height": 0.5 * (math.sin(theta0) + 1)}}
    return from_dict(raw, source=source)


# -- one row -------------------------------------------------------------------------------

def row_id(line: LineSpec, index: int) -> str:
    return f"{line.line_id}-p{index:02d}"


def _scalar(v):
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    return v


def outcome_event(line: LineSpec, outcome: PointOutcome, scale: float) -> dict:
    """A point as plain data (msgpack-safe, so Dask can carry it): its table row and,
    if it converged, the gait to save."""
    cfg, res = outcome.config, outcome.result
    if line.direction == "speed":
        speed, fraction = outcome.value, line.fixed
    else:
        speed, fraction = line.fixed, outcome.value
    rid = row_id(line, outcome.index)
    mu = line.base.get("mu")
    row = {c: None for c in COLUMNS}
    row.update(row_id=rid, line=line.line_id, direction=line.direction, point=outcome.index,
               model=line.base["model"], mu=mu, branch=line.branch,
               continuation=outcome.how, height_fraction=fraction, apex_speed=speed,
               apex_speed_mps=speed * scale, speed_class=speed_class(speed * scale) or "",
               status="failed", note=outcome.note, attempts=outcome.attempts,
               total_iterations=outcome.total_iterations,
               total_solve_time_s=outcome.total_solve_time_s, method=line.method)
    if cfg is not None:
        row.update(apex_height=cfg.apex.height, touchdown_angle_rad=cfg.touchdown_angle_rad)
        lo, hi = cfg.cop_bounds if cfg.model == "slip_cop" else (0.0, 0.0)
        row.update(cop_speed_lower_bound=lo, cop_speed_upper_bound=hi)
    gait = None
    if res is not None:
        data = res.to_json()
        for k, v in data.items():
            if k not in _NOT_COLUMNS and not isinstance(v, (dict, list)):
                row[k] = _scalar(v)
        row["t_single_1"], row["t_double"], row["t_single_2"] = data["phase_durations"]
        row["periodicity_residual"] = (data.get("verification") or {}).get(
            "periodicity_residual")
        for k, v in (data.get("metrics") or {}).items():
            if not isinstance(v, (dict, list)) and k not in row or k in GAIT_VALUES:
                row[k] = _scalar(v)
        row["branch"] = line.branch
        if res.status == "converged":
            row["gait_dir"] = f"{GAITS_DIR}/{rid}"
            data["branch"] = line.branch
            gait = {"solution": data,
                    "phases": [[p.name, np.asarray(p.t, float).tolist(),
                                np.asarray(p.states, float).tolist()] for p in res.trajectory]}
        else:
            for k in GAIT_VALUES + tuple(k for k in (data.get("metrics") or {})):
                row[k] = None
    row["status"] = res.status if res is not None else "failed"
    if row["status"] != "converged":
        row["failure"] = outcome.note or (res.failure if res is not None else "no result")
    return {"row": row, "gait": gait}


# -- workers ---------------------------------------------------------------------------------

_SOLVERS = {}  # one solver per structure and process: the NLP is built once, re-solved


def _solver_for(line: LineSpec, config: Config):
    from .solver import transcription_structure as structure_of

    raw = to_dict(config)
    options = {k: raw.get(k) for k in ("solver", "shooting")}
    key = (line.method, structure_of(config), config.cop.selection,
           json.dumps(options, sort_keys=True))
    if key not in _SOLVERS:
        if line.method == "shooting":
            from .shooting import ShootingSolver

            _SOLVERS[key] = ShootingSolver(config)
        else:
            from .solver import GaitSolver

            _SOLVERS[key] = GaitSolver(config)
    return _SOLVERS[key]


def run_line(line: LineSpec, done: dict, emit, scale: float) -> int:
    """Run one line in this process; ``emit(event)`` per point. Returns the count."""
    runner = ContinuationLine(line, None, done)
    runner.solver = _solver_for(line, runner.base)
    return runner.run(lambda outcome: emit(outcome_event(line, outcome, scale)))


def _pool_worker(line, done, scale, events):
    return run_line(line, done, events.put, scale)


def _dask_worker(line, done, scale, queue_name):
    from distributed import Queue

    events = Queue(queue_name)
    return run_line(line, done, lambda e: events.put(json.loads(json.dumps(e))), scale)


# -- the table -------------------------------------------------------------------------------

def _format(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.12g}"
    return str(v)


def _number_or_empty(text) -> bool:
    if not text:
        return True
    try:
        float(text)
    except ValueError:
        return False
    return True


class SweepTable:
    """``sweep.csv``: rows appended, flushed and fsynced one by one.

    A column that appears later than the header (e.g. a new metric) makes the file be
    rewritten once, atomically, with the longer header.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.header = list(COLUMNS)
        self.rows = []
        self.dropped = 0

    def load(self) -> list:
        """Read the rows of an existing table, dropping damaged ones: a last line cut by a
        kill, rows with too few or too many cells, a status other than converged/failed,
        a stiffness that is not a number, repeated row ids. Their number is
        :attr:`dropped`; those points have no row and are solved again."""
        self.dropped = 0
        if not self.path.exists():
            return []
        text = self.path.read_text()
        if text and not text.endswith("\n"):
            text = text[:text.rfind("\n") + 1]
            self.dropped += 1
        reader = csv.DictReader(io.StringIO(text))
        self.header = list(reader.fieldnames or COLUMNS)
        seen, rows = set(), []
        for r in reader:
            if (None in r or any(v is None for v in r.values()) or r["row_id"] in seen
                    or r.get("status") not in ("converged", "failed")
                    or not _number_or_empty(r.get("stiffness"))
                    or not _number_or_empty(r.get("cop_speed_touchdown"))):
                self.dropped += 1
                continue
            seen.add(r["row_id"])
            rows.append(r)
        self.rows = rows
        self._rewrite()
        return rows

    def _line(self, row) -> str:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow([_format(row.get(c)) for c in
                                                       self.header])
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

    def append(self, row: dict):
        new = [c for c in row if c not in self.header]
        formatted = {k: _format(v) for k, v in row.items()}
        self.rows.append(formatted)
        if new or not self.path.exists():
            self.header += sorted(new)
            self._rewrite()
            return
        with open(self.path, "a") as fh:
            fh.write(self._line(formatted))
            fh.flush()
            os.fsync(fh.fileno())


def _save_gait(out: Path, row: dict, gait: dict):
    phases = [PhaseTrajectory(name, np.asarray(t, float), np.asarray(s, float).reshape(len(t),
                                                                                        -1))
              for name, t, s in gait["phases"]]
    result = GaitResult.from_json(gait["solution"], trajectory=phases)
    result.save(out / row["gait_dir"])


# -- summary ---------------------------------------------------------------------------------

@dataclass
class SweepReport:
    """What a sweep produced: its folder, the rows, the wall time and the summary text."""

    out: Path
    rows: list
    wall_time_s: float
    summary: str
    errors: int = 0
    dropped_rows: int = 0  # damaged rows of sweep.csv dropped by a resume (solved again)

    @property
    def converged(self) -> int:
        return sum(r["status"] == "converged" for r in self.rows)


def _model_name(r) -> str:
    return "slip" if r["model"] == "slip" else f"slip_cop mu={r['mu']}"


def summary_table(rows) -> str:
    """Converged / total per model and speed class (speed lines) and per model (height
    lines). A point's class is that of its grid speed (apex_speed_mps)."""
    classes = [c[0] for c in SPEED_CLASSES_MPS]
    groups = {}
    for r in rows:
        key = (r["direction"], _model_name(r), r.get("branch") or "")
        col = ((r.get("speed_class") or "outside") if r["direction"] == "speed"
               else "all heights")
        cell = groups.setdefault(key, {}).setdefault(col, [0, 0])
        cell[0] += r["status"] == "converged"
        cell[1] += 1
    out = []
    for direction, cols in (("speed", classes), ("height", ["all heights"])):
        keys = sorted(k for k in groups if k[0] == direction)
        if not keys:
            continue
        title = ("speed lines: converged/points per speed class (m/s: " + ", ".join(
            f"{n} {lo}-{hi}" for n, lo, hi in SPEED_CLASSES_MPS) + ")"
            if direction == "speed" else "height lines (Fig. 5): converged/points")
        out.append(title)
        width = max(len(f"{k[1]} [{k[2]}]") for k in keys) + 2
        out.append("model".ljust(width) + "".join(c.rjust(12) for c in cols) + "total".rjust(10))
        for k in keys:
            cells = groups[k]
            conv = sum(v[0] for v in cells.values())
            tot = sum(v[1] for v in cells.values())
            out.append(f"{k[1]} [{k[2]}]".ljust(width) + "".join(
                (f"{cells[c][0]}/{cells[c][1]}" if c in cells else "-").rjust(12) for c in cols)
                + f"{conv}/{tot}".rjust(10))
        out.append("")
    total = len(rows)
    conv = sum(r["status"] == "converged" for r in rows)
    out.append(f"{conv} of {total} gaits converged")
    return "\n".join(out) + "\n"


# -- running ---------------------------------------------------------------------------------

def _check_out(out: Path, config: Config, resume: bool):
    table = out / TABLE_NAME
    snapshot = out / CONFIG_NAME
    if not resume:
        if table.exists():
            raise ConfigError(out, "--out", f"{table} exists (a sweep was run here)",
                              "--resume to continue it, or another --out")
        return
    if snapshot.exists():
        try:
            before = to_dict(from_dict(yaml.safe_load(snapshot.read_text()), source=snapshot))
        except ConfigError as exc:
            raise ConfigError(snapshot, exc.key, exc.problem, exc.allowed) from None
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            raise ConfigError(snapshot, "<file>", f"damaged: {exc}", "the sweep_config.yaml "
                              "written by the sweep (or another --out)") from None
        now = to_dict(config)
        if before != now:
            diff = sorted(k for k in set(before) | set(now) if before.get(k) != now.get(k))
            raise ConfigError(snapshot, ", ".join(diff), "the sweep in this folder was run "
                              "with another config", "--resume with the same config, or "
                              "another --out")


def _dask_client(scheduler: str):
    try:
        from distributed import Client
    except ImportError:
        raise ConfigError("--scheduler", "scheduler", "dask.distributed is not installed",
                          "pip install 'slipcop_ocp[dask]' (or 'dask[distributed]')") from None
    return Client(scheduler)


def _pool_context():
    # forkserver: workers start from a clean process (no tqdm or Manager threads copied
    # by fork), with the package imported once in the server
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["slipcop_ocp.sweep"])
    return ctx


def sweep(config: Config, out, jobs: int | None = None, resume: bool = False,
          scheduler: str | None = None, progress: bool = True) -> SweepReport:
    """Run (or resume) the sweep of ``config`` into folder ``out``.

    Parameters
    ----------
    config : Config
        Its ``sweep`` section defines the lines; the rest is the solve config of every
        gait (model entries may override keys).
    out : str or Path
        Output folder (``sweep.csv``, ``gaits/``, ``sweep_config.yaml``,
        ``sweep_meta.json``, ``summary.txt``).
    jobs : int, optional
        Worker processes (default: all cores); 1 runs the lines in this process.
    resume : bool
        Continue the sweep in ``out``: points with a row are not solved again.
    scheduler : str, optional
        Address of a Dask distributed scheduler; the lines run there instead.
    progress : bool
        Show a tqdm progress bar (ETA, converged / failed counts).

    Raises
    ------
    ConfigError
        ``out`` holds another sweep (without ``resume``, or of another config), bad
        ``jobs``, or Dask requested but not installed; nothing is written.
    KeyboardInterrupt
        After the rows finished so far are on disk.
    """
    out = Path(out)
    jobs = (os.cpu_count() or 1) if jobs is None else jobs
    if jobs < 1:
        raise ConfigError("--jobs", "jobs", f"got {jobs}", "an integer >= 1")
    if config.stride:  # the lines continue step gaits; strides go by the asymmetry study
        raise ConfigError(config.source, "legs.left", "a sweep of stride gaits (unequal legs) "
                          "is not offered", "equal legs (the legs section at its defaults); "
                          "see docs/asymmetry.md for the stride study")
    lines = plan_lines(config)
    _check_out(out, config, resume)
    client = _dask_client(scheduler) if scheduler else None

    out.mkdir(parents=True, exist_ok=True)
    table = SweepTable(out / TABLE_NAME)
    finished = {r["row_id"]: r for r in (table.load() if resume else [])}
    if not resume or not (out / CONFIG_NAME).exists():
        (out / CONFIG_NAME).write_text(yaml.safe_dump(to_dict(config), sort_keys=False))
    meta_path = out / META_NAME
    meta = {}
    if resume and meta_path.exists():
        try:
            meta = json.loads(meta_path.read_text())
        except (ValueError, UnicodeDecodeError):
            meta = {}  # damaged by a kill: its runs are lost, the rest is written anew
        meta = meta if isinstance(meta, dict) else {}
    runs = meta.get("runs", [])
    runs.append({"started": time.strftime("%Y-%m-%dT%H:%M:%S"), "resume": resume,
                 "jobs": jobs if client is None else None, "scheduler": scheduler})
    meta.update(package_version=package_version(), library_versions=library_versions(),
                config=CONFIG_NAME, table=TABLE_NAME, lines=len(lines),
                points=sum(len(x.values) for x in lines), runs=runs)
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")

    work = []
    for line in lines:
        done = {}
        for i in range(len(line.values)):
            r = finished.get(row_id(line, i))
            if r is not None:
                k = float(r["stiffness"]) if r.get("stiffness") else math.nan
                td = float(r["cop_speed_touchdown"]) if r.get("cop_speed_touchdown") else None
                done[i] = (r["status"] == "converged", k, td)
        if len(done) < len(line.values):
            work.append((line, done))
    scale = speed_scale(config)
    total = sum(len(line.values) - len(done) for line, done in work)
    counts = {"converged": sum(r["status"] == "converged" for r in finished.values())}
    counts["failed"] = len(finished) - counts["converged"]
    bar = tqdm(total=total, desc="sweep", unit="gait", disable=not progress, dynamic_ncols=True)
    bar.set_postfix(counts)
    t0 = time.perf_counter()

    def record(event):
        row = event["row"]
        if row["row_id"] in finished:
            return
        if event["gait"] is not None:
            _save_gait(out, row, event["gait"])  # before its row: a row implies its files
        table.append(row)
        finished[row["row_id"]] = row
        counts["converged" if row["status"] == "converged" else "failed"] += 1
        bar.update(1)
        bar.set_postfix(counts)

    errors = 0
    try:
        if client is not None:
            errors = _run_dask(client, work, scale, record)
        elif jobs == 1 or len(work) <= 1:
            for line, done in work:
                errors += _run_guarded(line, done, scale, record)
        else:
            errors = _run_pool(min(jobs, len(work)), work, scale, record)
    finally:
        bar.close()
        if client is not None:
            client.close()
    rows = [r for r in table.rows]
    summary = summary_table(rows)
    if config.sweep.asymmetry_range:  # the asymmetry study (docs/asymmetry.md)
        from .stride_branches import asymmetry_study

        asymmetry_study(config, out / "asymmetry", scale_range=config.sweep.asymmetry_range)
    wall = time.perf_counter() - t0
    (out / SUMMARY_NAME).write_text(summary + f"wall time {wall:.1f} s\n")
    return SweepReport(out, rows, wall, summary, errors, dropped_rows=table.dropped)


def _missing_rows(line, done, emitted_ids, scale, message) -> list:
    """Rows for the points of a line whose worker died: failed, with the reason."""
    events = []
    for i, value in enumerate(line.values):
        if i in done or row_id(line, i) in emitted_ids:
            continue
        outcome = PointOutcome(i, float(value), None, None, "error", note=message)
        events.append(outcome_event(line, outcome, scale))
    return events


def _run_guarded(line, done, scale, record) -> int:
    emitted = set()

    def emit(event):
        emitted.add(event["row"]["row_id"])
        record(event)

    try:
        run_line(line, done, emit, scale)
        return 0
    except Exception as exc:
        for event in _missing_rows(line, done, emitted, scale, f"line error: {exc!r}"):
            record(event)
        return 1


def _drain(get, record, emitted):
    n = 0
    while True:
        try:
            event = get()
        except queue_module.Empty:
            return n
        emitted.setdefault(event["row"]["line"], set()).add(event["row"]["row_id"])
        record(event)
        n += 1


def _run_pool(jobs, work, scale, record) -> int:
    ctx = _pool_context()
    errors = 0
    with ctx.Manager() as manager:
        events = manager.Queue()
        emitted = {}
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx)
        try:
            futures = {pool.submit(_pool_worker, line, done, scale, events): (line, done)
                       for line, done in work}
            pending = set(futures)
            while pending:
                try:
                    event = events.get(timeout=0.2)
                except queue_module.Empty:
                    event = None
                if event is not None:
                    emitted.setdefault(event["row"]["line"], set()).add(event["row"]["row_id"])
                    record(event)
                for f in [f for f in pending if f.done()]:
                    pending.discard(f)
                    _drain(lambda: events.get(timeout=0.05), record, emitted)
                    if f.exception() is not None:
                        line, done = futures[f]
                        errors += 1
                        for ev in _missing_rows(line, done, emitted.get(line.line_id, set()),
                                                scale, f"line error: {f.exception()!r}"):
                            record(ev)
            _drain(lambda: events.get(timeout=0.05), record, emitted)
        except BaseException:
            # Ctrl-C: stop the workers now; finished rows are already on disk
            for p in list(getattr(pool, "_processes", {}).values()):
                p.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
    return errors


def _run_dask(client, work, scale, record) -> int:
    """Lines as Dask tasks; their points come back through a distributed Queue as they
    finish (a task's return value is its point count, to know when all arrived)."""
    from distributed import Queue

    name = f"slipcop-sweep-{uuid.uuid4().hex}"
    events = Queue(name, client=client)
    futures = {client.submit(_dask_worker, line, done, scale, name, pure=False,
                             key=f"{name}-{line.line_id}"): (line, done) for line, done in work}
    emitted, errors, settled = {}, 0, set()

    def receive():
        got = events.get(batch=True)
        for event in got:
            emitted.setdefault(event["row"]["line"], set()).add(event["row"]["row_id"])
            record(event)
        return len(got)

    try:
        while len(settled) < len(futures):
            received = receive()
            for f, (line, done) in futures.items():
                if f in settled or not f.done():
                    continue
                if f.status == "error":
                    receive()
                    errors += 1
                    settled.add(f)
                    for ev in _missing_rows(line, done, emitted.get(line.line_id, set()), scale,
                                            f"line error: {f.exception()!r}"):
                        record(ev)
                elif len(emitted.get(line.line_id, ())) >= f.result():
                    settled.add(f)
            if not received:
                time.sleep(0.1)
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    return errors


__all__ = ["sweep", "plan_lines", "entry_config", "summary_table", "SweepReport", "SweepTable",
           "run_line", "COLUMNS"]
