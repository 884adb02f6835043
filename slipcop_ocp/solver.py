"""The collocation method for any gait cycle: Newton (warm) or IPOPT (cold), then the judge.

:class:`GaitSolver` builds the collocated cycle of a config's structure
(:class:`~slipcop_ocp.transcription.CycleTranscription`) once, and re-solves it for any apex
speed, apex height, touchdown angles, leg parameters and bounds. The cycle is the config's
(:func:`config_cycle`): the symmetric half step by default, the full step with the apex
offset free (``gait.cycle: step``), the stride for unequal legs; any other cycle of
:mod:`slipcop_ocp.cycle` can be passed (the period-2 gaits of equal legs are
``cycle.steps(2)``).

- a **warm** start (a previous or predicted solution) of a square structure is corrected
  by Newton's method on the square equality system (:mod:`slipcop_ocp.newton`), then
  every inequality and bound is checked; if Newton fails or a check fails, IPOPT is
  started from the same point;
- a **cold** start goes to IPOPT from the default guess: for the half step a simulation
  of the step (:mod:`slipcop_ocp.initial_guess`); for a periodic cycle the symmetric step
  gait, repeated over the cycle's steps and corrected by Newton first
  (:mod:`slipcop_ocp.cold_start`: the homotopy in the legs, the held apex offset).

A half step is then completed to a collocated full step (:class:`~slipcop_ocp.cycle_map.
CycleMap` of ``steps(1)``): its five-component apex error and return map are the judge's
(:mod:`slipcop_ocp.judge`); a periodic cycle brings its own. :func:`solve` is the one-call
API.
"""

from __future__ import annotations

import time
from functools import cached_property

import casadi as ca
import numpy as np

from . import cold_start
from . import cycle as cyc
from .config import Config, as_config
from .cycle_map import CycleMap
from .judge import gait_result, judge
from .newton import (
    NEWTON_MAX_ITER,
    NEWTON_SUCCESS,
    NEWTON_TOLERANCE,
    DenseOutputs,
    SparseSystem,
)
from .problem import (
    config_cycle,
    cop_apex_bounds,
    cop_touchdown_bounds,
    leg_conditions,
    structure_of,
)
from .result import GaitResult, PhaseTrajectory
from .stability import equal_cop_speeds, floquet, trivial_multipliers
from .transcription import (
    APEX_OFFSET_BOUNDS,
    PARAMETERS,
    CycleTranscription,
    Structure,
    completion_structure,
)

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
BOUNDS_CACHE_SIZE = 64
FULL_STEP_CACHE_SIZE = 4  # completed full steps kept (GaitSolver._full_step)
# IPOPT moves bounds by its bound_relax_factor (1e-8 relative, default) before solving; a
# solution it returns may lie that far outside a bound. The feasibility check accepts the
# same slack, plus the absolute FEASIBILITY_TOLERANCE for equations near zero.
BOUND_RELAX_FACTOR = 1e-8
FEASIBILITY_TOLERANCE = 1e-9
# equation residual of an accepted solution: IPOPT's tol (1e-10 by default) bounds a
# scaled error, Newton polishes to 1e-12; this accepts both with margin
EQUATION_TOLERANCE = 1e-8
# MUMPS' scaling and permutation cost more than they help on these small banded systems
LINEAR_SOLVER_OPTIONS = {"mumps_permuting_scaling": 0, "mumps_scaling": 0}
# IPOPT started at a converged neighbour with its multipliers: few barrier iterations
WARM_START_OPTIONS = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "mu_init": 1e-6,
}

__all__ = ["GaitSolver", "config_cycle", "nlp_parameters", "solve", "transcription_structure"]


def nlp_parameters(config: Config, blend: float = 1.0) -> np.ndarray:
    """The parameter vector (:data:`~slipcop_ocp.transcription.PARAMETERS`) of a config:
    the conditions, the objective's targets (non-dimensional), and the left leg's touchdown
    angle and stiffness scale, moved by ``blend`` in [0, 1] from the right leg's values
    (0) to the configured ones (1) (the homotopy of a stride)."""
    target = config.cop.target_mean_speed or 0.0
    distance = (config.cop.target_cop_distance_m or 0.0) / config.physical.leg_length_m
    speed, height, th_r, th_l, scale = leg_conditions(config, blend)
    values = dict(apex_speed=speed, apex_height=height, touchdown_angle_rad=th_r,
                  target_mean_cop_speed=target, target_cop_distance=distance,
                  touchdown_angle_left_rad=th_l, stiffness_scale=scale)
    return np.array([values[n] for n in PARAMETERS], float)


def transcription_structure(config: Config, cycle: cyc.Cycle | None = None,
                            xd_row: bool = False) -> Structure:
    """The collocation's structure: the cycle, the gait problem's and the transcription's.

    ``xd_row``: a periodic SLIP_COP cycle imposes ``xd = xd0`` whatever the legs (the
    general rows: regular at unequal legs, singular at equal legs; the continuation in the
    stiffness scale uses them)."""
    ps = structure_of(config)
    t = config.transcription
    return Structure(ps.model, ps.mu, t.scheme, t.degree, config.intervals, ps.objective,
                     cycle=cycle or config_cycle(config),
                     mu_left=config.left_mu if ps.model == "slip_cop" else None,
                     equal_legs=not config.stride, xd_row=xd_row)


class GaitSolver:
    """The collocated cycle built once, re-solved for new conditions.

    Parameters
    ----------
    config : Config
        Fixes the structure (model, mu, cycle, transcription, objective) and the IPOPT
        options. Later :meth:`solve` calls may pass other configs of the same structure.
    cycle : Cycle, optional
        Default: the config's (:func:`config_cycle`).
    xd_row : bool
        See :func:`transcription_structure`.
    completion : CycleMap, optional
        A half step's map of the full step, if one of this structure is built already (a
        full-step solver hands its own to the half-step solver of its cold start).
    """

    method = "collocation"

    def __init__(self, config: Config, cycle: cyc.Cycle | None = None, xd_row: bool = False,
                 completion: CycleMap | None = None):
        self.xd_row = xd_row
        if completion is not None:
            self.__dict__["cycle_map"] = completion  # the cached property, given
        self.structure = transcription_structure(config, cycle, xd_row)
        self.cycle = self.structure.cycle
        t0 = time.perf_counter()
        self.transcription = CycleTranscription(self.structure)
        opts = {"ipopt.tol": config.solver.tol, "ipopt.max_iter": config.solver.max_iter,
                "ipopt.print_level": config.solver.print_level, "ipopt.sb": "yes",
                "print_time": False}
        opts.update({f"ipopt.{k}": v for k, v in LINEAR_SOLVER_OPTIONS.items()})
        opts.update({f"ipopt.{k}": v for k, v in config.solver.ipopt.items()})
        self._options = opts
        self._solvers = {}
        self._bounds = {}
        self._full_steps = {}
        self.step_solvers = {}  # the symmetric step's solvers a cold start uses, built once
        self.build_time_s = time.perf_counter() - t0

    @property
    def unknown_scalars(self) -> tuple:
        """The scalars of the decision vector the structure leaves free (the stiffness,
        the apex offset of a periodic cycle, free COP speeds)."""
        tr = self.transcription
        return tuple(n for n in tr.scalars if n not in tr.fixed_names)

    def _solver(self, warm: bool):
        """IPOPT of the cycle (built on first use: a solver that only corrects by Newton,
        along a branch or from a warm start, never needs it)."""
        if warm not in self._solvers:
            opts = dict(self._options)
            if warm:
                opts.update({f"ipopt.{k}": v for k, v in WARM_START_OPTIONS.items()})
            self._solvers[warm] = ca.nlpsol(f"gait_{self.cycle.name}", "ipopt",
                                            self.transcription.nlp, opts)
        return self._solvers[warm]

    @cached_property
    def newton_system(self) -> SparseSystem | None:
        """The square equality system ``(u, c, p) -> (G, dG/du)``; None if not square."""
        if not self.structure.objective == "none":
            return None
        sq = self.transcription.square
        u = ca.SX.sym("u", sq.size1_in(0))
        c = ca.SX.sym("c", sq.size1_in(1))
        p = ca.SX.sym("p", sq.size1_in(2))
        G, J = sq(u, c, p)[:2]
        return SparseSystem(ca.Function("gait_newton", [u, c, p], [G, J]))

    @cached_property
    def _constraints(self) -> DenseOutputs:
        return DenseOutputs(self.transcription.constraints)

    @cached_property
    def cycle_map(self) -> CycleMap:
        """The map rows of the periodic cycle, or of the full step a half step completes to
        (built on first use)."""
        if self.structure.periodic:
            return CycleMap(self.transcription)
        return CycleMap(CycleTranscription(completion_structure(self.structure)))

    # -- inputs -----------------------------------------------------------------------
    def parameters(self, config: Config, blend: float = 1.0) -> np.ndarray:
        return nlp_parameters(config, blend)

    def scalar_bounds(self, config: Config) -> dict:
        """``{scalar: (lo, hi)}`` of the config (equal ends fix a value)."""
        st = config.stiffness
        out = {"stiffness": (st.lower, st.upper), "apex_offset": APEX_OFFSET_BOUNDS,
               "cop_speed_apex": cop_apex_bounds(config),
               "cop_speed_touchdown": cop_touchdown_bounds(config)}
        if config.model == "slip_cop":
            out["cop_speed_touchdown_left"] = tuple(config.left_cop_bounds)
            out["cop_speed_touchdown_right"] = tuple(config.cop_bounds)
        else:
            out["cop_speed_touchdown_left"] = out["cop_speed_touchdown_right"] = (0.0, 0.0)
        return {n: out[n] for n in self.transcription.scalars}

    def bounds(self, config: Config):
        key = tuple(sorted(self.scalar_bounds(config).items()))
        if key not in self._bounds:  # a few distinct bounds per branch: keep them
            if len(self._bounds) >= BOUNDS_CACHE_SIZE:
                self._bounds.clear()
            self._bounds[key] = self.transcription.variable_bounds(dict(key))
        return tuple(b.copy() for b in self._bounds[key])

    def default_guess(self, config: Config) -> np.ndarray:
        """Decision vector of a cold start (:mod:`slipcop_ocp.cold_start`)."""
        return cold_start.default_guess(self, config)

    # -- solve ------------------------------------------------------------------------
    def solve(self, config: Config, warm_start: dict | None = None, x0=None) -> GaitResult:
        """Solve for the gait of ``config``, then judge it.

        Parameters
        ----------
        config : Config
            Must have this solver's structure.
        warm_start : dict, optional
            ``{"x", ...}`` of a previous solve (``GaitResult.warm_start``), possibly with a
            predicted ``x``: corrected by Newton when the system is square, else by IPOPT
            with its warm-start options (``lam_x``, ``lam_g`` if present).
        x0 : array_like, optional
            Primal guess for a cold solve (default: :meth:`default_guess`).
        """
        if config.stride and not self.cycle.per_leg:
            raise ValueError(f"the legs differ (legs.left.*): the gait is a stride, not a "
                             f"{self.cycle.name}; use slipcop_ocp.solve")
        if transcription_structure(config, self.cycle, self.xd_row) != self.structure:
            raise ValueError("config has another structure; build a new GaitSolver")
        p = self.parameters(config)
        lbx, ubx = self.bounds(config)
        t0 = time.perf_counter()
        w = status = None
        iterations = 0
        if warm_start is not None and self.newton_system is not None:
            w, status, iterations = self.newton(warm_start["x"], p, lbx, ubx)
        elif warm_start is None and x0 is None and self.structure.periodic:
            w, status, iterations, x0 = cold_start.periodic(self, config, p, lbx, ubx)
        if status != NEWTON_SUCCESS:
            w, status, it, warm = self._ipopt(config, p, lbx, ubx, warm_start, x0)
            iterations += it
            success = status in SUCCESS_STATUSES
            if success and self.newton_system is not None:
                # IPOPT's tol bounds a scaled error (k to about 1e-8); Newton polishes the
                # root of the square system to the NEWTON_TOLERANCE in a step or two
                polished, _, _ = self.newton(w, p, lbx, ubx)
                if polished is not None:
                    w = warm["x"] = polished
            if success:
                problem = self.infeasibility(w, p, lbx, ubx)
                if problem:
                    success, status = False, f"{status} ({problem})"
        else:
            success = True
            warm = {"x": w}
        elapsed = time.perf_counter() - t0
        return self._judged(config, w, p, status, iterations, elapsed, warm, success)

    def judge_at(self, config: Config, w) -> GaitResult:
        """Judge a root ``w`` at ``config`` as it is (no correction, no feasibility check:
        a continuation step checks its own bounds), e.g. a point of a branch."""
        w = np.asarray(w, float)
        return self._judged(config, w, self.parameters(config), NEWTON_SUCCESS, 0, 0.0,
                            {"x": w}, True)

    def multipliers_at(self, config: Config, w) -> list | None:
        """Floquet multipliers (``[re, im]`` pairs) of the collocated cycle through a root
        ``w``, whether or not it passes the judge; None if its map does not close."""
        w = np.asarray(w, float)
        p = self.parameters(config)
        if self.structure.periodic:
            W, s = self.cycle_map.split(w)
            M = self.cycle_map.return_map(W, s, p)
        else:
            full = self._full_step(w, p, config)
            if full is None:
                return None
            M = full[3]()
        return floquet(M, config.model, config.mu, trivial=self.trivial_multipliers(config,
                                                                                     w))[0]

    def trivial_multipliers(self, config: Config, w) -> tuple:
        """The multipliers the structure fixes at ``w`` (:mod:`slipcop_ocp.stability`)."""
        if not self.cycle.per_leg:
            return trivial_multipliers(config.model, config.mu, self.cycle)
        vals = self.transcription.layout.unpack(w)
        legs = {"left": {"cop_speed_touchdown": vals["cop_speed_touchdown_left"]},
                "right": {"cop_speed_touchdown": vals["cop_speed_touchdown_right"]}}
        return trivial_multipliers(config.model, config.mu, self.cycle, not config.stride,
                                   equal_cop_speeds(legs))

    def return_map(self, config: Config, w) -> np.ndarray:
        """The collocated return map ``M`` on the section ``(x - f, xd, y[, fd])`` through a
        root ``w`` (a periodic cycle's own map; a half step's completed full step's)."""
        w = np.asarray(w, float)
        p = self.parameters(config)
        if self.structure.periodic:
            return self.cycle_map.return_map(*self.cycle_map.split(w), p)
        full = self._full_step(w, p, config)
        if full is None:
            raise ValueError("the full step of this half step does not close")
        return full[3]()

    def equality_jacobian(self, config: Config, w) -> np.ndarray:
        """The square system's Jacobian ``dG/du`` at ``w`` (dense; for checks of rank)."""
        tr = self.transcription
        w = np.asarray(w, float)
        sys_ = self.newton_system
        sys_.evaluate(w[tr.free_index], w[tr.fixed_index], self.parameters(config))
        return sys_.jacobian().toarray()

    def jacobian_rank(self, w, config: Config) -> tuple:
        """``(rank, rows)`` of the square system's Jacobian at ``w`` (the count check)."""
        J = self.equality_jacobian(config, w)
        return int(np.linalg.matrix_rank(J)), J.shape[0]

    def newton(self, w0, p, lbx, ubx):
        """Newton on the square system from ``w0``: ``(w, status, iterations)``, ``w``
        None unless it converged inside the walking domain."""
        tr = self.transcription
        w = np.clip(np.asarray(w0, float), lbx, ubx)
        c = lbx[tr.fixed_index]
        if self.structure.periodic:
            # a periodic cycle's starts (a homotopy's steps, a branch's fallbacks) lie far
            # apart: a factorisation kept from another point would draw its chord steps off
            self.newton_system.lu = None
        res = self.newton_system.newton(w[tr.free_index], c, p, tol=NEWTON_TOLERANCE,
                                        max_iter=NEWTON_MAX_ITER)
        if not res.converged:
            return None, f"Newton: {res.status}", res.iterations
        w[tr.free_index] = res.u
        if self.infeasibility(w, p, lbx, ubx):
            return None, "Newton: outside the walking domain", res.iterations
        return w, NEWTON_SUCCESS, res.iterations

    def _ipopt(self, config, p, lbx, ubx, warm_start, x0):
        tr = self.transcription
        args = dict(p=p, lbx=lbx, ubx=ubx, lbg=tr.lbg, ubg=tr.ubg)
        warm = warm_start is not None and "lam_g" in warm_start
        if warm_start is not None:
            args["x0"] = np.clip(warm_start["x"], lbx, ubx)
            if warm:
                args.update(lam_x0=warm_start["lam_x"], lam_g0=warm_start["lam_g"])
        else:
            args["x0"] = np.clip(self.default_guess(config) if x0 is None else x0, lbx, ubx)
        solver = self._solver(warm=warm)
        sol = solver(**args)
        stats = solver.stats()
        w = np.asarray(sol["x"]).ravel()
        return (w, stats.get("return_status", "unknown"), int(stats.get("iter_count", -1)),
                {"x": w, "lam_x": np.asarray(sol["lam_x"]).ravel(),
                 "lam_g": np.asarray(sol["lam_g"]).ravel()})

    def infeasibility(self, w, p, lbx, ubx) -> str | None:
        """Which bound, inequality or equation a solution violates, or None (the one
        feasibility rule of every cycle)."""
        tr = self.transcription
        g = self._constraints(w, p)[0].ravel()
        eq = tr.equality
        if not np.all(np.isfinite(g)):
            return "constraints not finite"
        if np.max(np.abs(g[eq] - tr.lbg[eq])) > EQUATION_TOLERANCE:
            return f"equations violated by {np.max(np.abs(g[eq] - tr.lbg[eq])):.1e}"
        viol = _excess(g, tr.lbg, tr.ubg)
        if viol.max() > 0:
            return f"inequality {tr.constraint_names[int(np.argmax(viol))]} violated"
        viol_x = _excess(w, lbx, ubx)
        if viol_x.max() > 0:
            return f"bound of variable {int(np.argmax(viol_x))} violated"
        return None

    # -- the judge --------------------------------------------------------------------
    def _judged(self, config, w, p, status, iterations, elapsed, warm, success) -> GaitResult:
        t0 = time.perf_counter()
        tr = self.transcription
        vals = tr.layout.unpack(w)
        if self.structure.periodic:
            cycle_map = self.cycle_map
            W, s = cycle_map.split(w)
            durations = [float(v) for v in vals["durations"]]
            error = np.asarray(tr.error(w, p)).ravel()
            trajectory = self._trajectory(tr, w, p, durations)
            return_map = cycle_map.deferred_return_map(W, s, p)
        else:
            full = self._full_step(w, p, config) if success else None
            if full is None:
                T1, Th = vals["durations"]
                durations, error, trajectory, return_map = [T1, 2 * Th, T1], [np.nan] * 5, [], None
                if success:
                    success, status = False, f"{status} (the full step did not close)"
            else:
                durations, error, trajectory, return_map = full
        td = cyc.touchdown_speed_of_leg(self.cycle)
        result = gait_result(
            config, self.method, stiffness=vals["stiffness"],
            cop_speed_apex=vals["cop_speed_apex"], cop_speed_touchdown=vals[td["l"]],
            cop_speed_touchdown_right=vals[td["r"]], phase_durations=durations,
            periodicity_error=error, trajectory=trajectory, solver_status=status,
            iterations=iterations, solve_time_s=elapsed, warm_start=warm,
            period=self.cycle.period, apex_offset=vals.get("apex_offset", 0.0))
        result = judge(result, success=success, return_map=return_map)
        result.judge_time_s = time.perf_counter() - t0  # with the completion to the full step
        return result

    @staticmethod
    def _trajectory(tr, w, p, durations) -> list:
        out, t_start = [], 0.0
        for (tau, states), phase, Tp in zip(tr.trajectory(w, p), tr.cycle.phases, durations):
            out.append(PhaseTrajectory(phase.name, t_start + tau * Tp, states))
            t_start += Tp
        return out

    def _full_step(self, w, p, config):
        """The collocated full step of a half step: ``(durations, apex error, trajectory,
        return_map)``, or None if its map rows do not close.

        The last few are kept by ``(w, p)``: a branch point whose multipliers the
        continuation monitor asked for (:meth:`multipliers_at`) and that then becomes a
        row is completed once, not again by the judge."""
        key = (np.asarray(w, float).tobytes(), np.asarray(p, float).tobytes())
        if key not in self._full_steps:
            if len(self._full_steps) >= FULL_STEP_CACHE_SIZE:
                self._full_steps.pop(next(iter(self._full_steps)))
            self._full_steps[key] = self._complete(w, p)
        return self._full_steps[key]

    def _complete(self, w, p):
        cm = self.cycle_map
        step = cm.transcription
        vals = self.transcription.layout.unpack(w)
        sample, durations = self.transcription.full_step_sampler(w, p)
        scalars = {n: vals[n] for n in ("stiffness", "cop_speed_apex", "cop_speed_touchdown")}
        w0 = step.guess_from_states(sample, durations, scalars)
        W0, s = cm.split(w0)
        W = cm.complete(W0, s, p)
        if W is None:
            return None
        w_full = np.concatenate([s, W])
        error = np.asarray(step.error(w_full, p)).ravel()
        T = [float(v) for v in step.layout.unpack(w_full)["durations"]]
        trajectory = self._trajectory(step, w_full, p, T)
        return T, [float(v) for v in error], trajectory, cm.deferred_return_map(W, s, p)


def _excess(values, lower, upper) -> np.ndarray:
    """How far ``values`` lie outside ``[lower, upper]`` beyond the accepted relaxation."""
    with np.errstate(invalid="ignore"):
        slack_lo = BOUND_RELAX_FACTOR * np.maximum(1.0, np.abs(lower)) + FEASIBILITY_TOLERANCE
        slack_hi = BOUND_RELAX_FACTOR * np.maximum(1.0, np.abs(upper)) + FEASIBILITY_TOLERANCE
        below = np.where(np.isfinite(lower), lower - slack_lo - values, -np.inf)
        above = np.where(np.isfinite(upper), values - upper - slack_hi, -np.inf)
    return np.maximum(below, above)


def solve(config: Config | str, warm_start: dict | None = None,
          solver: GaitSolver | None = None) -> GaitResult:
    """Solve one gait of a config: build its collocated cycle (unless ``solver`` is
    given; pass one to re-solve without a rebuild), solve, judge. The cycle is the
    config's (:func:`config_cycle`).

    ``config`` is a :class:`~slipcop_ocp.config.Config` or the path of a YAML config
    (anything else: ``TypeError``).

    Examples
    --------
    >>> from slipcop_ocp import load_config, solve          # doctest: +SKIP
    >>> gait = solve(load_config("configs/table1_slip.yaml"))  # doctest: +SKIP
    >>> gait.status, round(gait.stiffness, 3)                # doctest: +SKIP
    ('converged', 28.562)
    """
    config = as_config(config, "solve")
    if solver is None or solver.cycle != config_cycle(config):
        solver = GaitSolver(config)
    return solver.solve(config, warm_start=warm_start)
