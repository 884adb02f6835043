"""The result of one gait: a small class, its JSON schema and its trajectory CSV.

``solution.json`` (schema version 1; fields are only ever added):

============================  ===========================================================
``schema_version``            1
``model``                     ``"slip"`` or ``"slip_cop"``
``mu``                        0 or 1 for SLIP_COP, null for SLIP
``method``                    ``"collocation"`` or ``"shooting"``
``status``                    ``"converged"`` or ``"failed"``
``failure``                   null, or which check failed (solver status / verification)
``solver_status``             the NLP solver's return status (IPOPT's, or the shooting
                              solver's)
``iterations``                solver iterations
``solve_time_s``              wall time of the solve, seconds
``apex_speed``                apex speed xd0, units sqrt(g L0)
``apex_height``               apex height y0, units L0
``touchdown_angle_rad``       theta0
``stiffness``                 relative stiffness k L0 / (m g)
``cop_speed_apex``            right COP speed at the starting apex (0 for SLIP)
``cop_speed_touchdown``       left COP speed at touchdown (0 for SLIP)
``cop_bounds``                [fd_LB, fd_UB] used
``phase_durations``           [single stance 1, double stance, single stance 2], units
                              sqrt(L0/g)
``periodicity_error``         [xd - xd0, x - f_l, y - y0, yd, fd_l - fd_r0] of the
                              method's own solution
``verification``              independent re-simulation (see :mod:`slipcop_ocp.verify`)
``floquet_multipliers``       eigenvalues of the linearised apex return map, as
                              [re, im] pairs (null until computed)
``stable``                    bool or null
``metrics``                   gait metrics (null until computed)
``branch``                    label of the continuation branch (null for single solves)
``judge_time_s``              wall time of the judge (collocation: with the completion
                              to the full step; apex-error check, re-simulation,
                              Floquet multipliers, metrics), seconds
``period``                    what the gait is periodic over (its cycle,
                              :mod:`slipcop_ocp.cycle`): ``"step"`` (3 phases),
                              ``"stride"`` (two steps, 5 phases) or ``"<n>_steps"``
                              (``2 n + 1`` phases)
``apex_offset``               ``x - f`` at the starting apex (0 for the symmetric step;
                              absent in older files: 0)
``legs``                      null for equal legs with one touchdown COP speed; else
                              ``stiffness_scale``, ``apex_offset``, ``right`` / ``left``
                              (stiffness, mu, touchdown angle, touchdown COP speed,
                              per-leg metrics) and ``symmetry_index`` / ``ratio`` per
                              metric (docs/metrics.md)
``package_version``           slipcop_ocp version
``library_versions``          {casadi, numpy, scipy, python}
``provenance``                what produced the file: ``command`` (the command line,
                              ``sys.argv``), ``time_utc``, ``package_version``,
                              ``git_commit`` and ``git_dirty`` (null outside a
                              checkout), ``library_versions``; null in older files
``config``                    the full validated config the gait was computed with
============================  ===========================================================

``trajectory.csv`` columns: ``t, phase, x, xd, y, yd, f_r, fd_r, f_l, fd_l, F_r, F_l``
(time from the starting apex; COP states of a leg in swing are ``nan``; leg force
magnitudes are 0 for a leg in swing); phases are numbered 1.. in the order of the
cycle's segments (:func:`slipcop_ocp.cycle.cycle_of_period`), and with ``legs`` each leg's
force uses its own stiffness).

Both files are described in ``docs/outputs.md``; the JSON Schema of ``solution.json``
ships in the package (:func:`slipcop_ocp.schema.solution_schema`) and :func:`load_result`
checks every file against it, raising :class:`ResultFileError` for a file that cannot be
used.
"""

from __future__ import annotations

import datetime
import errno
import functools
import json
import os
import platform
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__
from .config import ConfigError
from .cycle import cycle_of_period, phase_named
from .model import leg_forces
from .schema import solution_schema, validate

SCHEMA_VERSION = 1
RESULT_FILES = ("solution.json", "trajectory.csv")
CSV_COLUMNS = ("t", "phase", "x", "xd", "y", "yd", "f_r", "fd_r", "f_l", "fd_l", "F_r", "F_l")


class ResultFileError(ConfigError):
    """A saved result that cannot be read: missing, truncated, not a JSON object, of an
    unknown ``schema_version`` or not matching the schema. The message names the file,
    the field and what is expected (the command line exits with code 2)."""


def package_version() -> str:
    return __version__


@functools.cache
def git_state() -> tuple:
    """``(commit, dirty)`` of the checkout the package runs from, ``(None, None)`` for an
    installed package (no ``.git`` beside it) or without a working ``git``."""
    root = Path(__file__).resolve().parents[1]
    if not (root / ".git").exists():
        return None, None
    try:
        def git(*args):
            return subprocess.run(["git", "-C", str(root), *args], capture_output=True,
                                  text=True, timeout=10, check=True).stdout.strip()

        commit = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return None, None
    return commit or None, dirty


def provenance() -> dict:
    """What produced a result, now: the command line (``sys.argv``), the UTC time, the
    package version and, run from a checkout, its git commit and whether tracked files
    differ from it (``provenance`` of ``solution.json``, ``provenance.json``)."""
    commit, dirty = git_state()
    return {"command": [str(a) for a in sys.argv],
            "time_utc": datetime.datetime.now(datetime.timezone.utc).strftime(
                "%Y-%m-%dT%H:%M:%SZ"),
            "package_version": package_version(), "git_commit": commit, "git_dirty": dirty,
            "library_versions": library_versions()}


PROVENANCE_NAME = "provenance.json"


def write_provenance(folder) -> Path:
    """Write :func:`provenance` as ``folder/provenance.json`` (next to a branch table)."""
    path = Path(folder) / PROVENANCE_NAME
    _atomic_write(path, lambda fh: fh.write(json.dumps(provenance(), indent=2) + "\n"))
    return path


def library_versions() -> dict:
    import casadi
    import scipy

    return {"casadi": casadi.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "python": platform.python_version()}


@dataclass
class PhaseTrajectory:
    """States of one phase at increasing times ``t`` (from the starting apex)."""

    name: str
    t: np.ndarray
    states: np.ndarray  # (n, n_states) in the phase's state order

    @property
    def phase(self):
        return phase_named(self.name)


@dataclass
class GaitResult:
    """One periodic gait (or a failed attempt) with everything needed to check it."""

    model: str
    mu: int | None
    method: str
    status: str
    solver_status: str
    iterations: int
    solve_time_s: float
    apex_speed: float
    apex_height: float
    touchdown_angle_rad: float
    stiffness: float
    cop_speed_apex: float
    cop_speed_touchdown: float
    phase_durations: list
    periodicity_error: list
    cop_bounds: list
    config: dict
    failure: str | None = None
    verification: dict | None = None
    floquet_multipliers: list | None = None
    stable: bool | None = None
    metrics: dict | None = None
    branch: str | None = None
    judge_time_s: float | None = None
    period: str = "step"  # the cycle: "step", "stride" or "<n>_steps" (slipcop_ocp.cycle)
    legs: dict | None = None  # per-leg parameters and metrics, symmetry indices (strides)
    apex_offset: float = 0.0  # x - f at the starting apex (0: the symmetric step)
    package_version: str = field(default_factory=package_version)
    library_versions: dict = field(default_factory=library_versions)
    provenance: dict | None = field(default_factory=provenance)  # null in older files
    trajectory: list = field(default_factory=list, repr=False)  # PhaseTrajectory per phase
    warm_start: dict | None = field(default=None, repr=False)  # solver state, not saved

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    def __repr__(self) -> str:
        def num(v, spec):
            try:
                return format(float(v), spec)
            except (TypeError, ValueError):
                return repr(v)

        cop = ""
        if self.model == "slip_cop":
            cop = (f", fd_apex={num(self.cop_speed_apex, '.6g')}, "
                   f"fd_touchdown={num(self.cop_speed_touchdown, '.6g')}")
        residual = (self.verification or {}).get("periodicity_residual")
        return (f"GaitResult({self.method} {self.model}, mu={self.mu}, {self.status}, "
                f"k={num(self.stiffness, '.6g')}{cop}, residual={num(residual, '.1e')})")

    # -- JSON -----------------------------------------------------------------------
    def to_json(self) -> dict:
        d = {"schema_version": SCHEMA_VERSION}
        for name in self.__dataclass_fields__:
            if name not in ("trajectory", "warm_start"):
                d[name] = _plain(getattr(self, name))
        return d

    @classmethod
    def from_json(cls, data: dict, trajectory=None) -> GaitResult:
        known = {k: v for k, v in data.items() if k in cls.__dataclass_fields__}
        known.setdefault("provenance", None)  # a file older than the field: unknown
        return cls(**known, trajectory=trajectory or [])

    # -- trajectory -----------------------------------------------------------------
    def trajectory_table(self) -> np.ndarray:
        """Rows of :data:`CSV_COLUMNS` (phase as its index 1..3); the column names are
        :data:`CSV_COLUMNS` (or use :meth:`trajectory_columns`)."""
        k = self.leg_stiffness()
        rows = []
        for ip, pt in enumerate(self.trajectory):
            ph = pt.phase
            for t, s in zip(pt.t, pt.states):
                row = dict(t=t, phase=ip + 1, x=s[0], xd=s[1], y=s[2], yd=s[3], F_r=0.0,
                           F_l=0.0)
                forces = leg_forces(ph, s, k)
                for leg in ("r", "l"):
                    if leg in ph.stance:
                        row[f"f_{leg}"] = s[ph.index(f"f_{leg}")]
                        row[f"fd_{leg}"] = s[ph.index(f"fd_{leg}")]
                        row[f"F_{leg}"] = max(float(forces[leg]), 0.0)
                    else:
                        row[f"f_{leg}"] = row[f"fd_{leg}"] = np.nan
                rows.append([row[c] for c in CSV_COLUMNS])
        return np.array(rows, float).reshape(-1, len(CSV_COLUMNS))

    def leg_stiffness(self):
        """The stiffness the leg forces use: one for both legs, or ``{"r": .., "l": ..}``
        with per-leg parameters (``legs``)."""
        if not self.legs:
            return self.stiffness
        return {"r": self.stiffness, "l": self.legs.get("stiffness_scale", 1.0) * self.stiffness}

    @property
    def cycle(self):
        """The apex-to-apex :class:`~slipcop_ocp.cycle.Cycle` the gait is periodic over."""
        return cycle_of_period(self.period)

    def trajectory_columns(self) -> dict:
        """The trajectory as ``{column name: array}`` in :data:`CSV_COLUMNS` order."""
        table = self.trajectory_table()
        return {name: table[:, i] for i, name in enumerate(CSV_COLUMNS)}

    def to_dataframe(self):
        """The trajectory as a ``pandas.DataFrame`` (columns :data:`CSV_COLUMNS`).

        Raises
        ------
        ImportError
            pandas is not installed (it is not a dependency of the package).
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_dataframe() needs pandas (pip install pandas); "
                              "trajectory_columns() gives the same columns as a dict of "
                              "arrays") from None
        return pd.DataFrame(self.trajectory_columns())

    def sample(self, column: str) -> tuple:
        """``(t, values)`` of one trajectory column over the whole step.

        Raises
        ------
        ValueError
            ``column`` is not one of :data:`CSV_COLUMNS`.
        """
        if column not in CSV_COLUMNS:
            raise ValueError(f"unknown trajectory column {column!r} (allowed: "
                             f"{', '.join(CSV_COLUMNS)})")
        table = self.trajectory_table()
        return table[:, 0], table[:, CSV_COLUMNS.index(column)]

    # -- files ----------------------------------------------------------------------
    def save(self, directory, overwrite: bool = False) -> Path:
        """Write ``solution.json`` and ``trajectory.csv`` into ``directory`` (atomically).

        A gait without trajectory points (a failed solve that produced none) writes no
        ``trajectory.csv``, and a stale one from an earlier run is removed: a header-only
        table would pass for a trajectory. A failed gait that has points writes them (the
        attempt that failed, ``status`` says so).

        Parameters
        ----------
        directory : str or Path
            Created if needed.
        overwrite : bool
            Replace the files of a gait already saved there; without it such a folder is
            refused before anything is written.

        Raises
        ------
        FileExistsError
            ``directory`` holds ``solution.json`` or ``trajectory.csv`` and ``overwrite``
            is false.
        """
        directory = Path(directory)
        held = [name for name in RESULT_FILES if (directory / name).exists()]
        if held and not overwrite:
            raise FileExistsError(errno.EEXIST, f"holds {' and '.join(held)} (a gait was "
                                  "saved here); pass overwrite=True (--overwrite) to replace "
                                  "it", str(directory))
        directory.mkdir(parents=True, exist_ok=True)
        table = self.trajectory_table()
        header = ",".join(CSV_COLUMNS)
        fmt = ["%.12g", "%d"] + ["%.12g"] * (len(CSV_COLUMNS) - 2)
        csv = directory / "trajectory.csv"
        if len(table):
            _atomic_write(csv, lambda fh: np.savetxt(fh, table, delimiter=",",
                                                     header=header, comments="", fmt=fmt))
        elif csv.exists():
            csv.unlink()
        _atomic_write(directory / "solution.json",
                      lambda fh: fh.write(json.dumps(self.to_json(), indent=2) + "\n"))
        return directory / "solution.json"


def read_solution(path) -> dict:
    """The JSON object of a ``solution.json``, checked against the shipped schema.

    Raises
    ------
    ResultFileError
        The file cannot be read, is not JSON (e.g. truncated or empty), is not an object,
        has an unknown ``schema_version`` or does not match the schema.
    """
    path = Path(path)
    allowed = "a solution.json written by slipcop-ocp (slipcop-ocp help outputs)"
    try:
        text = path.read_text()
    except OSError as exc:
        raise ResultFileError(path, "<file>", f"cannot read: {exc.strerror}", allowed) from None
    except UnicodeDecodeError:
        raise ResultFileError(path, "<file>", "not a text file", allowed) from None
    if not text.strip():
        raise ResultFileError(path, "<file>", "empty file", allowed)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultFileError(path, "<file>", f"not valid JSON (truncated?): {exc.msg} at "
                              f"line {exc.lineno} column {exc.colno}", allowed) from None
    if not isinstance(data, dict):
        raise ResultFileError(path, "<top>", f"expected a JSON object, got "
                              f"{type(data).__name__}", allowed)
    version = data.get("schema_version")
    if version != SCHEMA_VERSION or isinstance(version, bool):
        raise ResultFileError(path, "schema_version", f"unknown schema version {version!r} "
                              "(written by another slipcop_ocp version?)",
                              f"{SCHEMA_VERSION}, the version this package reads")
    errors = validate(data, solution_schema())
    if errors:
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        key = errors[0].split(":", 1)[0].removeprefix("$.").removeprefix("$") or "<top>"
        raise ResultFileError(path, key, errors[0].split(": ", 1)[1] + more,
                              "the solution.json schema (slipcop-ocp help outputs)")
    return data


def load_result(path) -> GaitResult:
    """Read a ``solution.json`` (or a folder holding one) and its ``trajectory.csv``.

    Raises
    ------
    ResultFileError
        Either file is missing, unreadable, damaged or of an unknown schema version.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "solution.json"
    if not path.exists():
        raise ResultFileError(path, "<file>", "does not exist",
                              "a solution.json or a run folder holding one")
    data = read_solution(path)
    trajectory = []
    csv = path.parent / "trajectory.csv"
    if csv.exists():
        try:
            table = np.atleast_2d(np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2))
            if table.size and table.shape[1] != len(CSV_COLUMNS):
                raise ValueError(f"{table.shape[1]} columns")
        except (OSError, ValueError) as exc:
            raise ResultFileError(csv, "<file>", f"cannot be read as a trajectory: {exc}",
                                  "columns " + ", ".join(CSV_COLUMNS)) from None
        for ip, ph in enumerate(cycle_of_period(data.get("period", "step")).phases):
            rows = table[table[:, 1] == ip + 1] if table.size else table.reshape(0, 12)
            cols = [CSV_COLUMNS.index(n) for n in ph.state_names]
            trajectory.append(PhaseTrajectory(ph.name, rows[:, 0], rows[:, cols]))
    return GaitResult.from_json(data, trajectory)


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if np.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _atomic_write(path: Path, write):
    """Write through a temporary file and rename, so a file is whole or absent."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; an output respects the umask
        with os.fdopen(fd, "w") as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
