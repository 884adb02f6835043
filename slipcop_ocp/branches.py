"""Branches of gaits: the gait system as a continuation problem, and :func:`trace`.

:class:`GaitBranchProblem` offers the square collocation system of one structure
(:attr:`~slipcop_ocp.transcription.GaitTranscription.square`) to the generic
pseudo-arclength engine (:mod:`slipcop_ocp.arclength`), with one config key as the
continuation parameter ``lam`` (config units):

=======================  ==========================================================
``apex.speed``           non-dimensional; a numeric ``touchdown_angle_deg`` stays
                         fixed, ``table2`` follows the relation (theta0(lam)); with
                         ``cop.selection: apex_speed_fraction`` the apex COP speed
                         ``LB(lam) + f (UB(lam) - LB(lam))`` moves with lam too
``apex.height``          non-dimensional
``touchdown_angle_deg``  degrees
``cop.apex_speed``       non-dimensional, SLIP_COP: the family at fixed speed, height
                         and angle (the config is switched to ``fixed_apex_speed``)
=======================  ==========================================================

Unknowns ``u``: the free variables of the square system, with the stiffness divided by
:data:`STIFFNESS_SCALE` (the engine's arclength norm is unweighted; the states and
durations are O(1) and k is O(10-80), so an unscaled k would dominate the tangent and
the step length). ``G_lam`` is ``dG/dp dp/dlam + dG/dc dc/dlam`` (chain rule through the
Table 2 relations where they apply).

Hooks: ``admissible`` (bounds and inequality rows as named margins, the minimum over
each group), ``monitor`` (Floquet multipliers of the judged gait: every corrected point
is judged once, by :meth:`~slipcop_ocp.solver.GaitSolver.judge_at`, and the judged
:class:`~slipcop_ocp.result.GaitResult` is kept for the branch table) and ``fallback``
(IPOPT at fixed lam).
"""

from __future__ import annotations

import csv
import math
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import casadi as ca
import numpy as np
import scipy.sparse as sp

from . import arclength
from .config import (
    TABLE2,
    Config,
    ConfigError,
    cop_bounds_at,
    from_dict,
    to_dict,
    touchdown_angle_at,
)
from .newton import SparseSystem
from .result import GaitResult
from .solver import GaitSolver, nlp_parameters, transcription_structure
from .stability import trivial_multipliers
from .transcription import DURATION_BOUNDS

PARAMETERS = ("apex.speed", "apex.height", "touchdown_angle_deg", "cop.apex_speed")
#: of these, the ones a stride (unequal legs) is traced in (besides the left stiffness scale)
STRIDE_PARAMETERS = PARAMETERS[:2]
METHODS = ("collocation", "shooting")
STIFFNESS_SCALE = 10.0
# largest arclength step per parameter: lam in degrees moves ~57x faster than in radians
DS_MAX = {"apex.speed": 0.1, "apex.height": 0.1, "touchdown_angle_deg": 1.0,
          "cop.apex_speed": 0.1}
SHOOTING_FD_STEP = 1e-6
# the shooting residual carries the integration error (rtol 1e-10): Newton steps below
# ~1e-11 are noise, so the step size the step-length control counts to is 1e-8, not 1e-10
SHOOTING_STEP_TOL = 1e-8
LAM_TOL = 1e-9  # location tolerance of special points, in the parameter's units

BRANCH_COLUMNS = (
    "index", "parameter", "parameter_value", "status", "special", "kind", "target",
    "stiffness", "cop_speed_apex", "cop_speed_touchdown", "t_single_1", "t_double",
    "t_single_2", "periodicity_residual", "max_floquet_modulus", "stable", "solve_time_s",
    "judge_time_s", "total_time_s", "iterations", "ds", "tangent_lam", "sigma_min",
    "margin", "gait_status", "note")


_BRANCH_SYSTEMS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def branch_system(solver) -> SparseSystem:
    """The square system of a solver with ``G_lam`` by the chain rule, into buffers
    (:class:`~slipcop_ocp.corrector.SparseSystem`): one evaluation gives the
    continuation corrector all it needs at an iterate. Built once per solver (every line
    and branch of a structure shares it).

    A step (:class:`~slipcop_ocp.solver.GaitSolver`): ``(u, c, p, dc, dp) -> (G, dG/du,
    dG/dc dc + dG/dp dp)``; a stride (:class:`~slipcop_ocp.stride.StrideSolver`):
    ``(w, p, dp) -> (G, dG/dw, dG/dp dp)``.
    """
    if solver not in _BRANCH_SYSTEMS:
        tr = solver.transcription
        if getattr(solver, "stride", False):
            w, p = (ca.SX.sym(name, tr.square.size1_in(i)) for i, name in enumerate("wp"))
            dp = ca.SX.sym("dp", tr.square.size1_in(1))
            G, J = tr.square(w, p)
            G_lam = ca.mtimes(tr.parameter_jacobian(w, p), dp)
            inputs = [w, p, dp]
        else:
            sq = tr.square  # raises if the structure is not square
            u, c, p = (ca.SX.sym(name, sq.size1_in(i)) for i, name in enumerate("ucp"))
            dc, dp = ca.SX.sym("dc", sq.size1_in(1)), ca.SX.sym("dp", sq.size1_in(2))
            G, J, Jc, Jp = sq(u, c, p)
            G_lam = ca.mtimes(Jc, dc) + ca.mtimes(Jp, dp)
            inputs = [u, c, p, dc, dp]
        _BRANCH_SYSTEMS[solver] = SparseSystem(ca.Function(
            "branch_system", inputs, [G, J, ca.densify(G_lam)]))
    return _BRANCH_SYSTEMS[solver]


def _dpoly(coeffs, x) -> float:
    return float(np.polyval(np.polyder(np.asarray(coeffs, float)), x))


class GaitBranchProblem:
    """The square gait system of ``config``'s structure with ``parameter`` as lam.

    Parameters
    ----------
    config : Config
        The base config (square structure: no objective selection); every other
        condition stays at its value.
    parameter : str
        One of :data:`PARAMETERS`.
    solver : GaitSolver, optional
        Reused if given (it must have the config's structure).
    height_fraction : float, optional
        ``apex.speed`` only: the apex height follows the speed at this fraction f of the
        interval (sin(theta0), 1), y = sin(theta0) + f (1 - sin(theta0)) with theta0 at
        lam (a speed line of the sweep); default: the config's height, fixed.
    """

    def __init__(self, config: Config, parameter: str, solver: GaitSolver | None = None,
                 height_fraction: float | None = None):
        if parameter not in PARAMETERS:
            raise ConfigError(config.source, "--parameter", f"unknown key {parameter!r}",
                              " | ".join(PARAMETERS))
        if parameter == "cop.apex_speed" and (config.model != "slip_cop"
                                              or config.cop.selection != "fixed_apex_speed"):
            raise ValueError("cop.apex_speed needs SLIP_COP with cop.selection "
                             "fixed_apex_speed (see to_square_config)")
        if height_fraction is not None and parameter != "apex.speed":
            raise ValueError("height_fraction needs the parameter apex.speed")
        self.config, self.parameter = config, parameter
        self.height_fraction = height_fraction
        self._nlp_parameters = nlp_parameters(config)  # its objective targets
        self.solver = solver or GaitSolver(config)
        tr = self.solver.transcription
        self.transcription = tr
        self._system = branch_system(self.solver)  # raises if the structure is not square
        self.free_index, self.fixed_index = tr.free_index, tr.fixed_index
        self.n = tr.free_index.size
        self.scale = np.ones(self.n)
        k_free = int(np.flatnonzero(tr.free_index == int(tr.layout.indices("stiffness")))[0])
        self.k_position = k_free
        self.scale[k_free] = STIFFNESS_SCALE
        indptr, _ = self._system.pattern
        self._entry_scale = np.repeat(self.scale, np.diff(indptr))  # Ju = J diag(scale)
        self._ineq = ~tr.equality
        names = np.array(tr.constraint_names)
        self._over_length = np.flatnonzero(np.char.find(names.astype(str), ".compressed") >= 0)
        self._early_td = np.flatnonzero(np.char.find(names.astype(str), ".above_td") >= 0)
        self._durations = tr.layout.indices("durations").ravel()
        self._cop_states = tr.cop_speed_state_index if tr.structure.cop_moves else None
        self.trivial_multipliers = trivial_multipliers(config.model, config.mu)
        self.gaits: dict[tuple, GaitResult] = {}  # judged gait per corrected point
        self.carried: set[tuple] = set()  # points whose multipliers were carried over
        self._last_multipliers = None
        self.evaluations = 0

    # -- the parameter --------------------------------------------------------------
    def value(self, config: Config | None = None) -> float:
        """The parameter's value in a config (default: the base config)."""
        return _config_value(config or self.config, self.parameter)

    def config_at(self, lam: float) -> Config:
        """The base config with the parameter at ``lam``.

        Not validated: a corrected point may lie just outside the config's rules (an apex
        COP speed below the Table 2 bound, say) on the step that crosses a bound; the
        admissibility margins, not the config, end the branch there.
        """
        cfg, lam = self.config, float(lam)
        if self.parameter == "apex.speed":
            return replace(cfg, apex=replace(cfg.apex, speed=lam, height=self._height(lam)))
        if self.parameter == "apex.height":
            return replace(cfg, apex=replace(cfg.apex, height=lam))
        if self.parameter == "touchdown_angle_deg":
            return replace(cfg, touchdown_angle_deg=lam)
        return replace(cfg, cop=replace(cfg.cop, apex_speed=lam))

    def _speed(self, lam):
        return lam if self.parameter == "apex.speed" else self.config.apex.speed

    def _height(self, lam) -> float:
        if self.parameter == "apex.height":
            return float(lam)
        if self.height_fraction is None:
            return self.config.apex.height
        s = math.sin(touchdown_angle_at(self.config, self._speed(lam)))
        return s + self.height_fraction * (1.0 - s)

    def conditions(self, lam: float) -> tuple[tuple, tuple]:
        """The apex speed, apex height and (right) touchdown angle at lam, and their
        lam-derivatives: ``((speed, height, theta), (d_speed, d_height, d_theta))``.

        The one place the parameter maps onto these conditions (the Table 2 relation
        theta0(v) and a speed line's height fraction by the chain rule); the step and the
        stride branch problems both use it.
        """
        cfg, key = self.config, self.parameter
        speed = self._speed(lam)
        height = self._height(lam)
        if key == "touchdown_angle_deg":
            theta, d_theta = math.radians(lam), math.pi / 180
        else:
            theta = touchdown_angle_at(cfg, speed)
            d_theta = (_dpoly(cfg.walking_domain.touchdown_angle_coeffs, speed)
                       if key == "apex.speed" and cfg.touchdown_angle_deg == TABLE2 else 0.0)
        d_speed = float(key == "apex.speed")
        d_height = float(key == "apex.height")
        if self.height_fraction is not None:  # y = s + f (1 - s), s = sin(theta0(lam))
            d_height = (1.0 - self.height_fraction) * math.cos(theta) * d_theta
        return (speed, height, theta), (d_speed, d_height, d_theta)

    def parameters(self, lam: float) -> tuple[np.ndarray, np.ndarray]:
        """``p(lam)`` of the square system and ``dp/dlam``."""
        p = self._nlp_parameters.copy()  # the objective's targets as configured
        dp = np.zeros(len(p))
        p[:3], dp[:3] = self.conditions(lam)
        return p, dp

    def cop_bounds(self, lam: float) -> tuple[float, float, float, float]:
        """Table 2 (or configured) COP bounds at lam and their lam derivatives."""
        cfg, speed = self.config, self._speed(lam)
        lo, hi = cop_bounds_at(cfg, speed)
        moving = self.parameter == "apex.speed"
        dlo = _dpoly(cfg.walking_domain.cop_speed_lower_coeffs, speed) \
            if moving and cfg.cop.lower_bound == TABLE2 else 0.0
        dhi = _dpoly(cfg.walking_domain.cop_speed_upper_coeffs, speed) \
            if moving and cfg.cop.upper_bound == TABLE2 else 0.0
        return lo, hi, dlo, dhi

    def fixed(self, lam: float) -> tuple[np.ndarray, np.ndarray]:
        """The fixed scalars ``c(lam)`` (``w[fixed_index]``) and ``dc/dlam``."""
        cfg = self.config
        if cfg.model == "slip":
            return np.zeros(2), np.zeros(2)
        if self.parameter == "cop.apex_speed":
            return np.array([lam]), np.ones(1)
        if cfg.cop.selection == "fixed_apex_speed":
            return np.array([cfg.cop.apex_speed]), np.zeros(1)
        lo, hi, dlo, dhi = self.cop_bounds(lam)
        f = cfg.cop.apex_speed_fraction
        return np.array([lo + f * (hi - lo)]), np.array([dlo + f * (dhi - dlo)])

    # -- vectors --------------------------------------------------------------------
    def w(self, u, lam) -> np.ndarray:
        """The full decision vector of the gait system at ``(u, lam)``."""
        w = np.zeros(self.transcription.layout.size)
        w[self.free_index] = np.asarray(u) * self.scale
        w[self.fixed_index] = self.fixed(lam)[0]
        return w

    def u_of(self, w) -> np.ndarray:
        """``u`` (scaled free variables) of a decision vector."""
        return np.asarray(w, float)[self.free_index] / self.scale

    def stiffness(self, u) -> float:
        return float(u[self.k_position] * self.scale[self.k_position])

    # -- the protocol ---------------------------------------------------------------
    def linearize(self, u, lam):
        """``(G, nonzeros of Ju in jacobian_pattern, G_lam)`` from one evaluation."""
        self.evaluations += 1
        p, dp = self.parameters(lam)
        c, dc = self.fixed(lam)
        G, J, G_lam = self._system.evaluate_all(np.asarray(u, float) * self.scale, c, p, dc,
                                                dp)
        return G, J * self._entry_scale, G_lam

    @property
    def jacobian_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        return self._system.pattern

    def residual(self, u, lam) -> np.ndarray:
        return self.linearize(u, lam)[0]

    def jacobian(self, u, lam):
        _, J, G_lam = self.linearize(u, lam)
        indptr, indices = self.jacobian_pattern
        return sp.csc_matrix((J, indices, indptr), shape=(self.n, self.n)), G_lam

    def admissible(self, u, lam) -> list[tuple[str, float]]:
        """Named margins (``>= 0`` inside): bounds and inequality rows."""
        cfg, tr = self.config, self.transcription
        w = self.w(u, lam)
        p, _ = self.parameters(lam)
        k = self.stiffness(u)
        out = [("stiffness_lower", k - cfg.stiffness.lower),
               ("stiffness_upper", cfg.stiffness.upper - k)]
        T = w[self._durations]
        out += [("duration_lower", float(T.min() - DURATION_BOUNDS[0])),
                ("duration_upper", float(DURATION_BOUNDS[1] - T.max()))]
        if cfg.model == "slip_cop":
            lo, hi, _, _ = self.cop_bounds(lam)
            fd_td = w[int(tr.layout.indices("cop_speed_touchdown"))]
            out += [("cop_speed_touchdown_lower", fd_td - lo),
                    ("cop_speed_touchdown_upper", hi - fd_td)]
            if self.parameter == "cop.apex_speed" or cfg.cop.selection == "fixed_apex_speed":
                fd_apex = self.fixed(lam)[0][0]
                out += [("cop_speed_apex_lower", fd_apex - lo),
                        ("cop_speed_apex_upper", hi - fd_apex)]
            out.append(("cop_speed_nonnegative", float(w[self._cop_states].min())))
        g = np.asarray(tr.constraints(w, p)).ravel()
        out.append(("leg_over_length", float(np.min(tr.ubg[self._over_length]
                                                    - g[self._over_length]))))
        if self._early_td.size:
            out.append(("early_touchdown", float(np.min(g[self._early_td]
                                                        - tr.lbg[self._early_td]))))
        return [(name, float(m)) for name, m in out]

    def gait(self, u, lam) -> GaitResult:
        """The judged gait at a corrected point (judged once, then kept)."""
        key = self._key(u, lam)
        if key not in self.gaits:
            self.gaits[key] = self.solver.judge_at(self.config_at(lam), self.w(u, lam))
        return self.gaits[key]

    @staticmethod
    def _key(u, lam):
        return np.asarray(u, float).tobytes(), float(lam)

    def monitor(self, u, lam, Ju) -> np.ndarray:
        """Floquet multipliers of the judged gait at a corrected point.

        A point the judge does not verify (e.g. just outside the walking domain, on the
        step that crosses a bound) still has the multipliers of its collocated full step;
        if even that does not close, the last point's multipliers are carried over and
        the row's note says so (the engine needs finite multipliers at every point).
        """
        gait = self.gait(u, lam)
        mu = gait.floquet_multipliers
        if mu is None:
            mu = self.solver.multipliers_at(self.config_at(lam), self.w(u, lam))
            if mu is None:
                mu = self._last_multipliers
                self.carried.add(self._key(u, lam))
        self._last_multipliers = mu
        return np.array([complex(re, im) for re, im in mu])

    def fallback(self, u_pred, lam):
        """IPOPT (after Newton) at fixed lam from the predicted point; None if it fails."""
        result = self.solver.solve(self.config_at(lam), warm_start={"x": self.w(u_pred, lam)})
        if result.warm_start is None or not result.solver_status.startswith(
                ("Newton_Converged", "Solve_Succeeded", "Solved_To_Acceptable")):
            return None
        return self.u_of(result.warm_start["x"])


class ShootingBranchProblem:
    """The shooting system of ``config`` (:class:`~slipcop_ocp.shooting.ShootingSolver`,
    its own unknowns and equations) with ``parameter`` as lam, for the same engine.

    Unknowns: the shooting unknowns (``k``, and ``fd_touchdown`` for SLIP_COP with a fixed
    apex COP speed), k divided by :data:`STIFFNESS_SCALE` as in :class:`GaitBranchProblem`.
    ``dG/du`` is the simulation's sensitivity Jacobian; ``G_lam`` is a central finite
    difference in lam (step :data:`SHOOTING_FD_STEP` times ``max(1, |lam|)``, two more
    step simulations; its error, ~rtol / step ~1e-5 relative, only slows the corrector).
    The theta0 and COP relations enter through the config at lam. Inequalities (leg
    over-length, early touchdown) are the simulation's events: a step that violates
    them is no walking step (a non-finite residual, the corrector shortens its step), so
    the margins are the stiffness and COP bounds only. Multipliers: the judge's, from the
    variational equations.
    """

    def __init__(self, config: Config, parameter: str, solver=None,
                 height_fraction: float | None = None):
        from .shooting import ShootingSolver

        self.config, self.parameter = config, parameter
        self.height_fraction = height_fraction
        self.solver = solver or ShootingSolver(config)
        self.names = self.solver.names
        self.k_position = self.names.index("stiffness")
        self.scale = np.ones(len(self.names))
        self.scale[self.k_position] = STIFFNESS_SCALE
        self.trivial_multipliers = trivial_multipliers(config.model, config.mu)
        self.gaits: dict[tuple, GaitResult] = {}
        self.carried: set[tuple] = set()
        self._last_multipliers = None
        self._cache: dict[tuple, object] = {}

    value = GaitBranchProblem.value
    config_at = GaitBranchProblem.config_at
    _key = staticmethod(GaitBranchProblem._key)
    stiffness = GaitBranchProblem.stiffness
    _speed = GaitBranchProblem._speed
    _height = GaitBranchProblem._height
    cop_bounds = GaitBranchProblem.cop_bounds
    fixed = GaitBranchProblem.fixed

    def u_of(self, x) -> np.ndarray:
        return np.asarray(x, float) / self.scale

    def x(self, u) -> np.ndarray:
        return np.asarray(u, float) * self.scale

    def _evaluate(self, u, lam):
        key = self._key(u, lam)
        if key not in self._cache:
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = self.solver.evaluate(self.config_at(lam), self.x(u))
        return self._cache[key]

    def residual(self, u, lam) -> np.ndarray:
        ev = self._evaluate(u, lam)
        return ev.residual if ev.ok else np.full(len(self.names), np.nan)

    def jacobian(self, u, lam):
        ev = self._evaluate(u, lam)
        n = len(self.names)
        if not ev.ok:
            return np.full((n, n), np.nan), np.full(n, np.nan)
        h = SHOOTING_FD_STEP * max(1.0, abs(lam))
        G_lam = (self.residual(u, lam + h) - self.residual(u, lam - h)) / (2 * h)
        return ev.jacobian * self.scale[None, :], G_lam

    def admissible(self, u, lam) -> list[tuple[str, float]]:
        cfg, k = self.config, self.stiffness(u)
        out = [("stiffness_lower", k - cfg.stiffness.lower),
               ("stiffness_upper", cfg.stiffness.upper - k)]
        if cfg.model == "slip_cop":
            lo, hi, _, _ = self.cop_bounds(lam)
            fd_td = self.x(u)[self.names.index("cop_speed_touchdown")]
            fd_apex = self.fixed(lam)[0][0]
            out += [("cop_speed_touchdown_lower", fd_td - lo),
                    ("cop_speed_touchdown_upper", hi - fd_td),
                    ("cop_speed_apex_lower", fd_apex - lo), ("cop_speed_apex_upper", hi - fd_apex)]
        return [(name, float(m)) for name, m in out]

    def gait(self, u, lam) -> GaitResult:
        from .shooting import SUCCESS

        key = self._key(u, lam)
        if key not in self.gaits:
            self.gaits[key] = self.solver._result(self.config_at(lam), self._evaluate(u, lam),
                                                  0, SUCCESS, 0.0)
        return self.gaits[key]

    def monitor(self, u, lam, Ju) -> np.ndarray:
        """Floquet multipliers of the judged gait (variational equations); carried over
        from the last point (and said so in the row) where the judge has none."""
        mu = self.gait(u, lam).floquet_multipliers
        if mu is None:
            from .stability import stability

            try:
                mu = stability(self.gait(u, lam))[0]
            except Exception:  # noqa: BLE001 - no walking step to linearise
                mu = self._last_multipliers
                self.carried.add(self._key(u, lam))
        self._last_multipliers = mu
        return np.array([complex(re, im) for re, im in mu])

    def fallback(self, u_pred, lam):
        result = self.solver.solve(self.config_at(lam), warm_start={"x": self.x(u_pred)})
        return self.u_of(result.warm_start["x"]) if result.solver_status == "Converged" \
            else None

    def w(self, u, lam):
        return self.x(u)


# --- the Python API -----------------------------------------------------------------------

def to_square_config(config: Config, parameter: str, start: GaitResult) -> tuple[Config, str]:
    """The config a branch follows, and a note if it had to be changed.

    SLIP_COP with an objective selection (``target_mean_speed``, ``min_stiffness``) is not a
    square system, and the ``cop.apex_speed`` family needs the apex COP speed fixed: both
    switch to ``fixed_apex_speed`` at the start gait's apex COP speed.
    """
    if config.model != "slip_cop":
        return config, ""
    sel = config.cop.selection
    if sel == "fixed_apex_speed" or (sel == "apex_speed_fraction"
                                     and parameter != "cop.apex_speed"):
        return config, ""
    raw = to_dict(config)
    raw["cop"]["selection"] = "fixed_apex_speed"
    raw["cop"]["apex_speed"] = float(start.cop_speed_apex)
    note = (f"cop.selection {sel} replaced by fixed_apex_speed at the start gait's apex COP "
            f"speed {start.cop_speed_apex:.10g} along the branch")
    return from_dict(raw, source=config.source), note


@dataclass
class BranchResult:
    """A traced branch of gaits.

    Attributes
    ----------
    parameter : str
    start : GaitResult
        The cold-solved gait of the config the branch starts from.
    branch : arclength.Branch or None
        None if the start gait failed.
    rows : list of dict
        One per point, the :data:`BRANCH_COLUMNS`.
    gaits : list of GaitResult
        The judged gait of each row.
    notes : list of str
    problem, options, row_builder
        The traced problem, the engine's options and the row function (kept for
        :func:`switch_branch`).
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

    #: the row columns of ``branch.csv`` (a subclass with other rows sets its own)
    columns = BRANCH_COLUMNS

    def write_csv(self, path) -> Path:
        path = Path(path)
        with open(path, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=self.columns)
            writer.writeheader()
            for row in self.rows:
                writer.writerow({k: row.get(k, "") for k in self.columns})
        return path

    def save(self, directory) -> Path:
        """``branch.csv`` and ``gaits/NNNN/`` (one per row with a gait) in ``directory``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        for row, gait in zip(self.rows, self.gaits):
            gait.save(directory / "gaits" / f"{row['index']:04d}")
        return self.write_csv(directory / "branch.csv")


def _row(problem, i: int, point, gait: GaitResult, judged_after: bool = False) -> dict:
    """The :data:`BRANCH_COLUMNS` of a point. ``solve_time_s``: its correction;
    ``judge_time_s``: its gait's judging (with the completion to the full step);
    ``total_time_s``: all the engine spent on the point (with the monitor's judging), and
    the judging if it ran after the engine (``judged_after``)."""
    T1, Td, T2 = (float(v) for v in gait.phase_durations)
    data = point.data
    judge_time = gait.judge_time_s or 0.0
    note = data.get("note", "")
    if problem._key(point.u, point.lam) in problem.carried:
        note = (note + "; " if note else "") + "multipliers carried over from the last point"
    if not gait.converged:
        note = (note + "; " if note else "") + f"gait not verified: {gait.failure}"
    ver = gait.verification or {}
    margin = data.get("margin", "")
    return {
        "index": i, "parameter": problem.parameter, "parameter_value": point.lam,
        "status": point.status, "special": point.special or "", "kind": data.get("kind", ""),
        "target": "" if point.target is None else point.target,
        "stiffness": problem.stiffness(point.u),
        "cop_speed_apex": float(gait.cop_speed_apex),
        "cop_speed_touchdown": float(gait.cop_speed_touchdown),
        "t_single_1": T1, "t_double": Td, "t_single_2": T2,
        "periodicity_residual": ver.get("periodicity_residual", ""),
        "max_floquet_modulus": data.get("max_multiplier_modulus", float("nan")),
        "stable": data.get("stable", ""),
        "solve_time_s": float(data.get("solve_time_s", 0.0)), "judge_time_s": judge_time,
        "total_time_s": float(data.get("time_s", 0.0)) + (judge_time if judged_after else 0.0),
        "iterations": point.iterations, "ds": point.ds,
        "tangent_lam": float(point.tangent[-1]), "sigma_min": data.get("sigma_min", ""),
        "margin": margin, "gait_status": gait.status,
        "note": note}


def _config_value(config: Config, parameter: str) -> float:
    return float({"apex.speed": lambda: config.apex.speed,
                  "apex.height": lambda: config.apex.height,
                  "touchdown_angle_deg": lambda: math.degrees(config.touchdown_angle_rad),
                  "cop.apex_speed": lambda: config.cop.apex_speed}[parameter]())


def _check_start(config, parameter, lam0, lo, hi):
    if not lo <= lam0 <= hi:
        raise ConfigError(config.source, "--range", f"the start value {parameter}={lam0:.10g} "
                          f"lies outside [{lo:g}, {hi:g}]", "a range containing the start value")


def trace(config: Config, parameter: str, lo: float, hi: float, *, direction: str = "up",
          max_points: int = 100, method: str = "collocation", targets=None,
          solver: GaitSolver | None = None, progress: Callable | None = None,
          ds: float = 0.01, ds_max: float | None = None, **options) -> BranchResult:
    """Trace the branch of gaits through ``config``'s gait in ``parameter`` over [lo, hi].

    Parameters
    ----------
    config : Config
    parameter : str
        One of :data:`PARAMETERS` (config units), or ``legs.left.stiffness_scale``: the
        branch of stride gaits (unequal legs, :func:`slipcop_ocp.stride_branches.
        trace_stride`). A config with unequal legs (``config.stride``) is traced as a
        stride branch in :data:`STRIDE_PARAMETERS` too
        (:func:`slipcop_ocp.stride_branches.trace_stride_conditions`, collocation only;
        rows with :data:`~slipcop_ocp.stride_branches.STRIDE_BRANCH_COLUMNS`).
    lo, hi : float
        The branch stops where it leaves [lo, hi]; the start value must lie inside.
    direction : ``"up"``, ``"down"`` or ``"both"``
    max_points : int
        Points per direction (special and target points included).
    method : ``"collocation"`` or ``"shooting"`` (:class:`ShootingBranchProblem`: the
        shooting solver's unknowns, equations and Jacobian; G_lam by finite differences)
    targets : sequence of float, optional
        Parameter values to land on exactly each time the branch crosses them.
    solver : GaitSolver, optional
        Reused for the start and the branch when its structure fits.
    progress : callable, optional
        Called with every point (an :class:`arclength.Point`).
    ds, ds_max, options : passed on to :func:`slipcop_ocp.arclength.continuation`.

    Returns
    -------
    BranchResult
        ``ok`` False (no branch) if the start gait failed.

    Raises
    ------
    ConfigError
        Unknown parameter, method or direction, ``lo >= hi``, start outside [lo, hi],
        ``cop.apex_speed`` on SLIP, a stride in another parameter or by shooting.
    """
    source = config.source
    if parameter == "legs.left.stiffness_scale":  # unequal legs: the stride branch
        from .stride_branches import trace_stride

        if method != "collocation":
            raise ConfigError(source, "--method", f"{method!r} for {parameter}",
                              "collocation (the stride branch)")
        return trace_stride(config, lo, hi, direction=direction, max_points=max_points,
                            targets=targets, progress=progress, ds=ds, ds_max=ds_max,
                            **options)
    stride = config.stride  # unequal legs: the stride branch in an apex condition
    if stride and parameter not in STRIDE_PARAMETERS:
        raise ConfigError(source, "--parameter", f"{parameter!r} for a stride (unequal legs, "
                          "legs.left.*)", " | ".join(STRIDE_PARAMETERS
                                                     + ("legs.left.stiffness_scale",)))
    if parameter not in PARAMETERS:
        raise ConfigError(source, "--parameter", f"unknown key {parameter!r}",
                          " | ".join(PARAMETERS))
    if method not in METHODS:
        raise ConfigError(source, "--method", f"unknown method {method!r}", " | ".join(METHODS))
    if stride and method != "collocation":
        raise ConfigError(source, "--method", f"{method!r} for a stride (unequal legs, "
                          "legs.left.*): stride branches are traced by collocation",
                          "collocation (the default)")
    if direction not in ("up", "down", "both"):
        raise ConfigError(source, "--direction", f"unknown direction {direction!r}",
                          "up | down | both")
    if not lo < hi:
        raise ConfigError(source, "--range", f"LO={lo:g} must be below HI={hi:g}",
                          "LO < HI")
    if parameter == "cop.apex_speed" and config.model != "slip_cop":
        raise ConfigError(source, "--parameter", "cop.apex_speed needs model slip_cop",
                          "apex.speed | apex.height | touchdown_angle_deg")
    if max_points < 1:
        raise ConfigError(source, "--max-points", f"got {max_points}", "an integer >= 1")
    if parameter != "cop.apex_speed" or config.cop.selection == "fixed_apex_speed":
        _check_start(config, parameter, _config_value(config, parameter), lo, hi)
    if stride:
        from .stride_branches import trace_stride_conditions

        return trace_stride_conditions(config, parameter, lo, hi, direction=direction,
                                       max_points=max_points, targets=targets,
                                       progress=progress, ds=ds, ds_max=ds_max, **options)
    t_start = time.perf_counter()
    if method == "shooting":
        from .shooting import ShootingSolver

        Solver, Problem = ShootingSolver, ShootingBranchProblem
        options = {"tol": config.shooting.tol, "step_tol": SHOOTING_STEP_TOL, **options}
        solver = Solver(config)
    else:
        Solver, Problem = GaitSolver, GaitBranchProblem
        if solver is None or solver.structure != transcription_structure(config):
            solver = GaitSolver(config)
    start = solver.solve(config)
    branch_config, note = to_square_config(config, parameter, start)
    result = BranchResult(parameter=parameter, start=start, config=branch_config)
    if note:
        result.notes.append(note)
    if not start.converged:
        result.notes.append(f"the start gait failed: {start.failure}")
        result.wall_time_s = time.perf_counter() - t_start
        return result
    if branch_config is not config:
        solver = Solver(branch_config)
        start = solver.solve(branch_config, warm_start={"x": start.warm_start["x"]})
        if not start.converged:
            result.notes.append(f"the start gait failed in the branch config: {start.failure}")
            result.wall_time_s = time.perf_counter() - t_start
            return result
    problem = Problem(branch_config, parameter, solver)
    lam0 = problem.value(branch_config)
    _check_start(config, parameter, lam0, lo, hi)
    u0 = problem.u_of(start.warm_start["x"])
    kwargs = dict(lam_range=(lo, hi), ds=ds, ds_max=ds_max or DS_MAX[parameter],
                  max_points=max_points, targets=targets, lam_tol=LAM_TOL,
                  progress=progress, **options)
    follow(problem, u0, lam0, direction, kwargs, result, parameter, _row)
    result.wall_time_s = time.perf_counter() - t_start
    return result


def follow(problem, u0, lam0, direction, kwargs, result, label, row):
    """Trace the branch of ``problem`` from ``(u0, lam0)`` ``up``, ``down`` or ``both``
    and fill ``result``: its branch, notes, one row (``row(problem, i, point, gait,
    judged_after)``) and one judged gait per point (a gait branch or a stride branch
    alike)."""
    if direction == "both":
        branch = arclength.continuation_both(problem, u0, lam0, **kwargs)
    else:
        branch = arclength.continuation(problem, u0, lam0,
                                        direction=+1 if direction == "up" else -1, **kwargs)
    _fill(result, problem, branch, label, row)
    result.options = dict(kwargs)
    return result


def _fill(result, problem, branch, label, row):
    result.branch, result.problem, result.row_builder = branch, problem, row
    result.notes += branch.notes
    for i, point in enumerate(branch.points):
        judged_after = problem._key(point.u, point.lam) not in problem.gaits
        gait = problem.gait(point.u, point.lam)
        gait.branch = f"{label}[{i}]"
        # the gait records the correction of its point (one truth with the row)
        gait.iterations = point.iterations
        gait.solve_time_s = float(point.data.get("solve_time_s", 0.0))
        result.rows.append(row(problem, i, point, gait, judged_after))
        result.gaits.append(gait)


def switch_branch(result: BranchResult, index: int | None = None,
                  ds: float = 0.01) -> BranchResult:
    """The other branch through a branch point of a traced branch, both ways from it.

    Parameters
    ----------
    result : BranchResult
        A branch from :func:`trace` (a gait or a stride branch).
    index : int, optional
        Row of the branch point; default: the first ``branch_point`` row.
    ds : float
        Distance of the first point of each half from the branch point
        (:func:`slipcop_ocp.arclength.switch`).

    Returns
    -------
    BranchResult
        Of the same type, over the same range and options; its rows run from one end of
        the new branch through the branch point (``status`` ``switch``) to the other.
        ``ok`` False, with the reason in ``notes``, when there is no branch point or no
        half could be switched onto.
    """
    t0 = time.perf_counter()
    out = type(result)(parameter=result.parameter, start=result.start, config=result.config)
    if index is None:
        index = next((i for i, r in enumerate(result.rows) if r["special"] == "branch_point"),
                     None)
    if index is None or result.rows[index]["special"] != "branch_point":
        out.notes.append("no branch point to switch at")
        return out
    at = f"{result.parameter}={result.rows[index]['parameter_value']:.10g}"
    options = dict(result.options)
    lam_range = options.pop("lam_range")
    options.pop("ds", None)
    halves = []
    for side in (-1, +1):
        try:
            halves.append(arclength.switch(result.problem, result.branch, index,
                                           lam_range=lam_range, ds=ds, side=side, **options))
        except arclength.SwitchFailed as exc:
            out.notes.append(f"switch at {at}, side {side:+d}: {exc}")
    if halves:
        branch = halves[0] if len(halves) == 1 else arclength.Branch.join(*halves)
        out.notes.append(f"switched at the branch point at {at}")
        _fill(out, result.problem, branch, f"{result.parameter} switched", result.row_builder)
        out.options = result.options
    out.wall_time_s = time.perf_counter() - t0
    return out


# --- the figure ---------------------------------------------------------------------------

#: axis labels of the continuation parameters: words and units (non-dimensional units:
#: lengths / L0, speeds / sqrt(g L0), stiffness / (m g / L0))
PARAMETER_LABELS = {
    "apex.speed": "apex speed [sqrt(g L0)]",
    "apex.height": "apex height [L0]",
    "touchdown_angle_deg": "touchdown angle [deg]",
    "cop.apex_speed": "apex COP speed [sqrt(g L0)]",
    "legs.left.stiffness_scale": "left leg stiffness scale k_l / k_r",
}
STIFFNESS_LABEL = "leg stiffness k [m g / L0]"
APEX_OFFSET_LABEL = "apex offset x - f_r [L0]"
#: the apex-offset axis spans at least +-this: the offset of a symmetric gait is 0 up to
#: the corrector's tolerance (1e-8), which must not look like a feature
APEX_OFFSET_FLOOR = 1e-3
#: the COP-speed axis spans at least this (a COP speed held fixed varies by rounding only)
COP_SPEED_SPAN = 0.02

#: marker, colour and legend text of each kind of marked row: the special points (a
#: stability change by the way its multiplier leaves the unit circle), the start and the
#: landed targets
SPECIAL_MARKERS = {
    "start": ("*", "black", "start (cold solve)"),
    "target": ("^", "tab:green", "landed target"),
    "fold": ("o", "tab:red", "fold"),
    "stability +1": ("s", "tab:purple", "stability change (+1)"),
    "stability -1": ("v", "tab:purple", "period doubling (-1)"),
    "stability complex": ("p", "tab:purple", "stability change (complex pair)"),
    "branch_point": ("D", "tab:orange", "branch point"),
    "bound": ("X", "black", "bound"),
    "failed": ("x", "tab:red", "failed"),
    "end": ("|", "gray", "end of range"),
}
BRANCH_KINDS = {"branch": "branch", "switched": "switched branch",
                "period2": "period-2 branch (equal legs, unequal steps)"}


def marker_kind(row, switched: bool = False) -> str | None:
    """The :data:`SPECIAL_MARKERS` key of a branch row, or None for a plain point.

    ``switched``: the row is of a switched or period-2 branch, whose ``start`` rows are
    the first points of its halves next to the switch point, not a cold solve."""
    if row["special"] == "stability":
        kind = f"stability {row['kind']}"
        return kind if kind in SPECIAL_MARKERS else "stability +1"
    if row["special"]:
        return row["special"]
    if row["status"] == "start" and not switched:
        return "start"
    if row["status"] == "target" or row.get("target") not in (None, ""):
        return "target"
    return None


def _is_stride(result) -> bool:
    return any(r.get("apex_offset") not in (None, "") for r in result.rows)


def _column(rows, name) -> np.ndarray:
    return np.array([np.nan if r.get(name) in (None, "") else r[name] for r in rows], float)


def _draw(ax, x, y, stable, color, label, *, lw=1.4) -> set:
    """A branch curve: solid where both ends of a segment are stable, else dashed.
    Returns the line styles drawn."""
    styles = set()
    for i in range(len(x) - 1):
        style = "-" if stable[i] and stable[i + 1] else "--"
        ax.plot(x[i:i + 2], y[i:i + 2], style, color=color, lw=lw)
        styles.add(style)
    ax.plot([], [], "-", color=color, lw=lw, label=label)
    return styles


def _mark(ax, rows, x, y, shown):
    """Mark the special points, the start and the targets of ``rows`` at (x, y); a kind
    gets its legend entry once per figure (``shown``)."""
    switched = any(r["status"] == "switch" for r in rows)
    for kind, (marker, color, text) in SPECIAL_MARKERS.items():
        idx = [i for i, r in enumerate(rows)
               if marker_kind(r, switched) == kind and np.isfinite(y[i])]
        if idx:
            ax.plot(x[idx], y[idx], marker, color=color, mfc="none" if marker in "osDvp^P"
                    else color, ls="none", ms=9 if kind == "start" else 7, mew=1.5,
                    label=None if kind in shown else text, zorder=5)
            shown.add(kind)


def _floor_offset_axis(ax, *values):
    y = np.concatenate([v[np.isfinite(v)] for v in values] + [np.zeros(1)])
    lo, hi = min(y.min(), -APEX_OFFSET_FLOOR), max(y.max(), APEX_OFFSET_FLOOR)
    pad = 0.08 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)


def _floor_span(ax, span, *values):
    """Give ``ax`` a y range of at least ``span`` around its data: rounding-level
    variation of a quantity held fixed is drawn flat, not blown up to the axis height."""
    y = np.concatenate([v[np.isfinite(v)] for v in values])
    if y.size and y.max() - y.min() < span:
        mid = 0.5 * (y.max() + y.min())
        ax.set_ylim(mid - 0.5 * span, mid + 0.5 * span)


def _model_text(config) -> str:
    return config.model.upper() + ("" if config.mu is None else f" mu={config.mu}")


def _branch_title(result, kind) -> str:
    title = f"{_model_text(result.config)}: {BRANCH_KINDS[kind]} in " \
            f"{PARAMETER_LABELS.get(result.parameter, result.parameter).split(' [')[0]}"
    at = next((r for r in result.rows if r["status"] == "switch"), None)
    if at is not None:
        title += f"\n(switched onto at {result.parameter} = {at['parameter_value']:.6g})"
    return title


def _style_legend(fig, handles_from, styles):
    """One legend for the figure, below the axes: the series and marked rows of
    ``handles_from`` (each once) and the line styles drawn (``styles``: solid stable,
    dashed unstable)."""
    from matplotlib.lines import Line2D

    handles, labels = [], []
    for ax in handles_from:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    for style, lab in (("-", "stable"), ("--", "unstable")):
        if style in styles:
            handles.append(Line2D([], [], ls=style, color="0.3"))
            labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncols=min(4, len(labels)),
               fontsize=8, frameon=False)


def branch_figure(result: BranchResult, fig=None, kind: str = "branch"):
    """The stiffness (for strides ``k_r`` and ``k_l``), for SLIP_COP the apex and
    touchdown COP speeds, and for strides the apex offset (which tells the halves of a
    switched branch apart) against the parameter.

    Stable stretches solid, unstable dashed (a segment is solid when both its ends are
    stable); the special points, the start and the landed targets marked, each kind with
    its own marker (:data:`SPECIAL_MARKERS`); one legend below the axes.

    Parameters
    ----------
    result : BranchResult
    fig : matplotlib.figure.Figure, optional
    kind : str
        ``branch``, ``switched`` or ``period2`` (:data:`BRANCH_KINDS`): the title says
        which, and where a switched or period-2 branch leaves its parent.

    Returns
    -------
    matplotlib.figure.Figure (never shown)
    """
    import matplotlib.pyplot as plt

    rows = result.rows
    cop = result.config.model == "slip_cop"
    stride = _is_stride(result)
    n = 1 + cop + stride
    fig = fig or plt.figure(figsize=(7.5, 1.2 + 2.6 * n), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    x = _column(rows, "parameter_value")
    stable = np.array([r["stable"] is True for r in rows])
    # k_r drawn wide and k_l thin on top: with equal legs (a period-2 branch) both show
    series = [(axes[0], "stiffness", "k_r (right leg)" if stride else "stiffness k",
               "tab:blue", 2.8 if stride else 1.4)]
    if stride:
        series.append((axes[0], "stiffness_left", "k_l (left leg)", "tab:cyan", 1.2))
    if cop:
        series += [(axes[1], "cop_speed_apex", "COP speed at apex", "tab:green", 1.4),
                   (axes[1], "cop_speed_touchdown", "COP speed at touchdown", "tab:olive",
                    1.4)]
    if stride:
        series.append((axes[-1], "apex_offset", "apex offset", "tab:brown", 1.4))
    shown, styles = set(), set()
    for ax, column, label, color, lw in series:
        y = _column(rows, column)
        styles |= _draw(ax, x, y, stable, color, label, lw=lw)
        _mark(ax, rows, x, y, shown)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(STIFFNESS_LABEL)
    if cop:
        axes[1].set_ylabel("COP speed [sqrt(g L0)]")
        _floor_span(axes[1], COP_SPEED_SPAN, _column(rows, "cop_speed_apex"),
                    _column(rows, "cop_speed_touchdown"))
    for ax in axes:
        ax.ticklabel_format(axis="y", useOffset=False)
    if stride:
        axes[-1].set_ylabel(APEX_OFFSET_LABEL)
        _floor_offset_axis(axes[-1], _column(rows, "apex_offset"))
    axes[-1].set_xlabel(PARAMETER_LABELS.get(result.parameter, result.parameter))
    axes[0].set_title(_branch_title(result, kind), fontsize=10)
    _style_legend(fig, list(axes), styles)
    return fig


def overview_figure(result: BranchResult, others):
    """The main branch and the branches switched onto from it in one figure.

    Parameters
    ----------
    result : BranchResult
        The main branch.
    others : list of (kind, index, BranchResult)
        ``kind`` ``switched`` or ``period2``, ``index`` the main branch's row it leaves.

    Returns
    -------
    matplotlib.figure.Figure
        The stiffness (strides: ``k_r``) and, when a stride branch is drawn, the apex
        offset (0 on a step branch) against the parameter; one colour per branch, stable
        solid, unstable dashed, special points marked as in :func:`branch_figure`.
    """
    import matplotlib.pyplot as plt

    branches = [("main branch", result)] + [
        (f"{BRANCH_KINDS[kind].split(' (')[0]} from row {i}", other)
        for kind, i, other in others]
    offsets = any(_is_stride(b) for _, b in branches)
    fig = plt.figure(figsize=(7.5, 1.2 + 2.8 * (1 + offsets)), layout="constrained")
    axes = fig.subplots(1 + offsets, 1, sharex=True, squeeze=False)[:, 0]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    shown, styles = set(), set()
    offset_values = []
    for (label, branch), color in zip(branches, colors):
        rows = branch.rows
        x = _column(rows, "parameter_value")
        stable = np.array([r["stable"] is True for r in rows])
        k = _column(rows, "stiffness")
        styles |= _draw(axes[0], x, k, stable, color, label)
        _mark(axes[0], rows, x, k, shown)
        if offsets:
            a = _column(rows, "apex_offset") if _is_stride(branch) else np.zeros(len(rows))
            offset_values.append(a)
            _draw(axes[1], x, a, stable, color, label)
            _mark(axes[1], rows, x, a, shown)
    axes[0].set_ylabel(STIFFNESS_LABEL + (" (strides: k_r)" if offsets else ""))
    if offsets:
        axes[1].set_ylabel(APEX_OFFSET_LABEL)
        _floor_offset_axis(axes[1], *offset_values)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel(PARAMETER_LABELS.get(result.parameter, result.parameter))
    kinds = sorted({BRANCH_KINDS[kind].split(" (")[0] for kind, _, _ in others})
    axes[0].set_title(f"{_model_text(result.config)}: the branch in "
                      f"{PARAMETER_LABELS.get(result.parameter, result.parameter).split(' [')[0]}"
                      + (f" and its {' and '.join(k + 'es' for k in kinds)}" if kinds else ""),
                      fontsize=10)
    _style_legend(fig, list(axes), styles)
    return fig


__all__ = ["BRANCH_COLUMNS", "BranchResult", "GaitBranchProblem", "PARAMETERS",
           "PARAMETER_LABELS", "SPECIAL_MARKERS", "branch_figure", "marker_kind",
           "overview_figure", "switch_branch", "to_square_config", "trace"]
