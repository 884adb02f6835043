"""The study of ``slipcop-ocp sweep``: lines of gaits as branches, in parallel, one table.

A sweep (the ``sweep`` section of a config, ``docs/sweep.md``) is a set of model entries,
each a set of lines (:mod:`.plan`): speed lines (Fig. 6) and height lines (Fig. 5). An
entry's lines are traced as branches by pseudo-arclength continuation that lands on the
grid values (:mod:`.lines`), and for SLIP_COP the family in the apex COP speed is traced
at every grid point (:mod:`.families`, with ``sweep.families``). Entries run in this
process, in worker processes (``jobs``) or as Dask tasks (``scheduler``)
(:mod:`.executors`); every row is sent back to this process as soon as its line is traced
and appended to ``DIR/sweep.csv`` (and ``specials.csv``, ``families.csv``), flushed and
fsynced (:mod:`.table`), with each converged gait's files under ``DIR/gaits/<row_id>/``;
so an interrupted sweep loses no finished row, and ``resume`` runs only the entries
whose rows are not all there, writing only the rows that are missing.
``DIR/sweep_config.yaml`` (the validated config), ``DIR/sweep_meta.json`` (package and
library versions, the runs) and ``DIR/summary.txt`` (:mod:`.summary`) are written next to
the tables.
"""

from __future__ import annotations

import json
import os
import shlex
import time
from pathlib import Path

import yaml
from tqdm import tqdm

from ..asymmetry_study import asymmetry_study, check_study_out
from ..config import Config, ConfigError, from_dict, to_dict
from ..problem import structure_of
from ..result import library_versions, package_version, provenance
from .executors import WORKER_LOST, run_dask, run_inline, run_pool
from .lines import error_events, run_entry
from .plan import (
    EntryPlan,
    LineSpec,
    entry_config,
    family_id,
    plan_entries,
    plan_lines,
    row_id,
    speed_scale,
    walking_speeds_mps,
)
from .summary import SweepReport, summary_table
from .table import (
    COLUMNS,
    FAMILIES_NAME,
    FAMILY_COLUMNS,
    SPECIAL_COLUMNS,
    SPECIALS_NAME,
    TABLE_NAME,
    CsvStore,
    SweepTable,
    save_gait,
)

CONFIG_NAME = "sweep_config.yaml"
META_NAME = "sweep_meta.json"
ASYMMETRY_DIR = "asymmetry"
SUMMARY_NAME = "summary.txt"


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


def _check_strides(config: Config) -> None:
    """Refuse, before anything is solved or written, what a stride sweep (an entry with
    unequal legs, ``legs.left.*`` in the config or in the entry's ``set``) cannot do: the
    SLIP_COP families and the shooting lines are traced for step gaits only, and a stride
    needs a fixed apex COP speed (docs/sweep.md, "Unequal legs")."""
    sw = config.sweep
    for i in range(len(sw.models)):
        cfg = entry_config(config, i)
        if not cfg.stride:
            continue
        where = "legs.left.*" if config.stride else f"legs.left.* of sweep.models[{i}]"
        if sw.families:
            raise ConfigError(config.source, "sweep.families", f"true with unequal legs "
                              f"({where}): the families in the apex COP speed are traced "
                              "for step gaits only", "false (or omit it) for a stride sweep")
        if sw.method != "collocation":
            raise ConfigError(config.source, "sweep.method", f"{sw.method!r} with unequal "
                              f"legs ({where}): stride lines are traced by collocation",
                              "collocation for a stride sweep")
        if not structure_of(cfg).square:
            raise ConfigError(cfg.source, "cop.selection", f"{cfg.cop.selection!r} with "
                              f"unequal legs ({where}): a stride needs a fixed apex COP speed",
                              "fixed_apex_speed | apex_speed_fraction")


#: Seconds to reach a Dask scheduler before ``--scheduler`` is refused.
SCHEDULER_TIMEOUT_S = 20


def _dask_client(scheduler: str):
    """A client of the Dask scheduler at ``scheduler``; a ConfigError (nothing written)
    if dask.distributed is missing or the address is malformed or does not answer."""
    try:
        from distributed import Client
    except ImportError:
        raise ConfigError("--scheduler", "scheduler", "dask.distributed is not installed",
                          "pip install 'slipcop_ocp[dask]' (or 'dask[distributed]')") from None
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
    except (ValueError, OSError, TypeError) as exc:  # a bad address, no answer
        raise ConfigError("--scheduler", "scheduler", f"cannot connect to {scheduler!r}: "
                          f"{exc}", "the address of a running Dask scheduler, e.g. "
                          "tcp://host:8786") from None


def _complete(entry: EntryPlan, table, families) -> bool:
    """All grid points of the entry have their first row (and family, if traced)."""
    for line in entry.lines:
        for i in range(len(line.values)):
            if row_id(line, i) not in table:
                return False
            if entry.families and family_id(line, i) not in families:
                return False
    return True


def sweep(config: Config, out, jobs: int | None = None, resume: bool = False,
          scheduler: str | None = None, progress: bool = True) -> SweepReport:
    """Run (or resume) the sweep of ``config`` into folder ``out``.

    Parameters
    ----------
    config : Config
        Its ``sweep`` section defines the entries and lines; the rest is the solve config
        of every gait (model entries may override keys).
    out : str or Path
        Output folder (``sweep.csv``, ``specials.csv``, ``families.csv``, ``gaits/``,
        ``sweep_config.yaml``, ``sweep_meta.json``, ``summary.txt``).
    jobs : int, optional
        Worker processes (default: all cores); 1 runs the entries in this process.
    resume : bool
        Continue the sweep in ``out``: entries with all their rows are not run again,
        and no row is written twice; rows that failed because their worker process was
        lost (``failure`` starting with ``worker lost:``) are solved again.
    scheduler : str, optional
        Address of a Dask distributed scheduler; the entries run there instead.
    progress : bool
        Show a tqdm progress bar (grid points done, converged / other counts) when
        standard error is a terminal (never in a log: tqdm's ``disable=None``).

    Raises
    ------
    ConfigError
        ``out`` holds another sweep (without ``resume``, or of another config) or an
        asymmetry study (without ``resume``), bad ``jobs``, Dask requested but not
        installed or its scheduler not reached, or unequal legs with
        ``sweep.families``, ``sweep.method: shooting`` or a free apex COP speed; nothing
        is written.
    KeyboardInterrupt
        After the rows finished so far are on disk.
    """
    out = Path(out)
    jobs = (os.cpu_count() or 1) if jobs is None else jobs
    if jobs < 1:
        raise ConfigError("--jobs", "jobs", f"got {jobs}", "an integer >= 1")
    _check_strides(config)
    entries = plan_entries(config)
    _check_out(out, config, resume)
    if config.sweep.asymmetry_range and not resume:
        check_study_out(out / ASYMMETRY_DIR)
    client = _dask_client(scheduler) if scheduler else None

    out.mkdir(parents=True, exist_ok=True)
    table = SweepTable(out / TABLE_NAME)
    specials = CsvStore(out / SPECIALS_NAME, SPECIAL_COLUMNS, "special_id")
    families = CsvStore(out / FAMILIES_NAME, FAMILY_COLUMNS, "family_id")
    retried = 0
    if resume:
        for store in (table, specials, families):
            store.load()
        # rows of an entry whose worker was lost are no result: solve them again
        retried = table.discard(lambda r: r["failure"].startswith(WORKER_LOST))
    run = provenance()  # this run: recorded in sweep_meta.json and in every gait it saves
    if not resume or not (out / CONFIG_NAME).exists():
        commit = run["git_commit"] or "not from a git checkout"
        header = (f"# written by slipcop_ocp {run['package_version']} (git {commit}"
                  f"{', with changes' if run['git_dirty'] else ''}) at {run['time_utc']}:\n"
                  f"#   {shlex.join(run['command'])}\n")
        (out / CONFIG_NAME).write_text(header + yaml.safe_dump(to_dict(config),
                                                               sort_keys=False))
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
                 "jobs": jobs if client is None else None, "scheduler": scheduler,
                 "provenance": run})
    lines = [line for e in entries for line in e.lines]
    meta.update(package_version=package_version(), library_versions=library_versions(),
                config=CONFIG_NAME, table=TABLE_NAME, specials=SPECIALS_NAME,
                families=FAMILIES_NAME, entries=len(entries), lines=len(lines),
                points=sum(len(x.values) for x in lines), runs=runs)
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")

    work = [e for e in entries if not _complete(e, table, families)]
    scale = speed_scale(config)
    planned = {row_id(line, i) for e in work for line in e.lines for i in range(len(line.values))}
    counts = {"converged": 0, "other": 0}
    bar = tqdm(total=len(planned - table.ids), desc="sweep", unit="point",
               disable=None if progress else True, dynamic_ncols=True)
    t0 = time.perf_counter()

    def record(event):
        row, kind = event["row"], event["kind"]
        if kind == "special":
            specials.append(row)
            return
        if kind == "family":
            families.append(row)
            return
        if row["row_id"] in table:
            return
        if event["gait"] is not None:
            # the gait was made by this run, whichever process solved it
            event["gait"]["solution"]["provenance"] = run
            save_gait(out, row, event["gait"])  # before its row: a row implies its files
        table.append(row)
        if row["row_id"] in planned:
            counts["converged" if row["status"] == "converged" else "other"] += 1
            bar.update(1)
            bar.set_postfix(counts)

    def fail(entry, message):
        for event in error_events(entry, scale, message, table.ids):
            record(event)

    errors = 0
    try:
        if client is not None:
            errors = run_dask(client, work, scale, record, fail)
        elif jobs == 1 or len(work) <= 1:
            errors = run_inline(work, scale, record, fail)
        else:
            errors = run_pool(min(jobs, len(work)), work, scale, record, fail)
    finally:
        bar.close()
        if client is not None:
            client.close()
    rows = list(table.rows)
    summary = summary_table(rows, families.rows)
    if config.sweep.asymmetry_range:  # the asymmetry study (docs/asymmetry.md)
        # a resumed sweep runs its study again; a new one found no study there (checked
        # before the lines)
        asymmetry_study(config, out / ASYMMETRY_DIR, scale_range=config.sweep.asymmetry_range,
                        overwrite=resume)
    wall = time.perf_counter() - t0
    (out / SUMMARY_NAME).write_text(summary + f"wall time {wall:.1f} s\n")
    return SweepReport(out, rows, wall, summary, errors, list(families.rows),
                       list(specials.rows), dropped_rows=table.dropped,
                       retried_rows=retried)


__all__ = ["sweep", "plan_entries", "plan_lines", "entry_config", "summary_table",
           "SweepReport", "SweepTable", "CsvStore", "run_entry", "row_id", "COLUMNS",
           "EntryPlan", "LineSpec", "walking_speeds_mps", "speed_scale"]
