"""The collocation method: the gait system solved by Newton (warm) or IPOPT (cold).

:class:`GaitSolver` builds the gait system (:class:`~slipcop_ocp.transcription.
GaitTranscription`, the symmetric half step) once for a config's structure, and re-solves
it for any apex speed, apex height, touchdown angle and bounds:

- a **warm** step (a previous or predicted solution) with the apex COP speed fixed is
  corrected by Newton's method on the square equality system
  (:mod:`slipcop_ocp.corrector`), then every inequality and bound is checked; if Newton
  fails or a check fails, IPOPT is started from the same point;
- a **cold** start (the default guess, a simulation of the step) and the objective
  selections (``min_stiffness``, ``target_mean_speed``) go to IPOPT.

Every solution is then completed to a collocated full step (the step map,
:class:`~slipcop_ocp.transcription.StepMapTranscription`, corrected by Newton from the
half step and its mirror image), whose five-component apex error and return-map Jacobian
(by the implicit function theorem on its Jacobian) the judge uses
(:mod:`slipcop_ocp.judge`). :func:`solve` is the one-call API.
"""

from __future__ import annotations

import time
from functools import cache, cached_property

import casadi as ca
import numpy as np

from .config import Config, as_config
from .initial_guess import guess_parameters, phase_sampler
from .judge import gait_result, judge
from .model import STEP_PHASES
from .newton import DenseOutputs, SparseSystem
from .problem import (
    apex_cop_speed_guess,
    conditions_of,
    cop_apex_bounds,
    cop_touchdown_bounds,
    structure_of,
)
from .result import GaitResult, PhaseTrajectory
from .stability import floquet, section_jacobian
from .transcription import PARAMETERS, GaitTranscription, StepMapTranscription, Structure

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
NEWTON_SUCCESS = "Newton_Converged"
NEWTON_MAX_ITER = 20
# max |equation| of a Newton root: the rows are O(1) sums of a few O(10) terms, so their
# rounding floor is about 1e-14; 1e-12 costs at most one more step than 1e-10
NEWTON_TOLERANCE = 1e-12
# iterative refinement of dW/dq with a kept factorisation: at most this many steps, to
# a residual of REFINEMENT_TOLERANCE relative to G_q (the multipliers need about 1e-7; the
# step map's Jacobian has condition numbers up to about 1e5 on the paper's grid)
REFINEMENT_STEPS = 6
REFINEMENT_TOLERANCE = 1e-10
BOUNDS_CACHE_SIZE = 64
FULL_STEP_CACHE_SIZE = 4  # completed full steps kept (GaitSolver._full_step)
# Largest violation of a bound or inequality row accepted after Newton or IPOPT (the
# inequalities are not part of the Newton system, so they are checked on their own):
# IPOPT's own relaxation of bounds (bound_relax_factor 1e-8, relative to max(1, |bound|))
# plus an absolute 1e-9.
BOUND_RELAX_FACTOR = 1e-8
FEASIBILITY_TOLERANCE = 1e-9
# Largest |equation| of a solution IPOPT calls successful: its tol (1e-10) bounds a
# scaled error, so the raw rows are checked too before anything else is done.
EQUATION_TOLERANCE = 1e-8

# MUMPS's matrix permutation and scaling cost more than they give on these small, well
# scaled KKT systems (benchmarks/results.md, "levers"). solver.ipopt overrides.
LINEAR_SOLVER_OPTIONS = {"mumps_permuting_scaling": 0, "mumps_scaling": 0}

WARM_START_OPTIONS = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "mu_init": 1e-6,
}


def nlp_parameters(config: Config) -> np.ndarray:
    """The gait system's parameter vector (:data:`~slipcop_ocp.transcription.PARAMETERS`)
    of a config: the conditions, and the objective's targets (non-dimensional)."""
    target = config.cop.target_mean_speed or 0.0
    distance = (config.cop.target_cop_distance_m or 0.0) / config.physical.leg_length_m
    values = dict(apex_speed=config.apex.speed, apex_height=config.apex.height,
                  touchdown_angle_rad=config.touchdown_angle_rad,
                  target_mean_cop_speed=target, target_cop_distance=distance)
    return np.array([values[n] for n in PARAMETERS], float)


def transcription_structure(config: Config) -> Structure:
    """The collocation's structure: the gait problem's and the transcription's."""
    ps = structure_of(config)
    t = config.transcription
    return Structure(ps.model, ps.mu, t.scheme, t.degree, config.intervals, ps.objective)


class GaitSolver:
    """The collocation gait system built once, re-solved for new conditions.

    Parameters
    ----------
    config : Config
        Fixes the structure (model, mu, transcription, objective) and the IPOPT options.
        Later :meth:`solve` calls may pass other configs of the same structure (other
        apex speed, height, angle, bounds, guesses).
    """

    method = "collocation"

    def __init__(self, config: Config):
        self.structure = transcription_structure(config)
        t0 = time.perf_counter()
        self.transcription = GaitTranscription(self.structure)
        opts = {"ipopt.tol": config.solver.tol, "ipopt.max_iter": config.solver.max_iter,
                "ipopt.print_level": config.solver.print_level, "ipopt.sb": "yes",
                "print_time": False}
        opts.update({f"ipopt.{k}": v for k, v in LINEAR_SOLVER_OPTIONS.items()})
        opts.update({f"ipopt.{k}": v for k, v in config.solver.ipopt.items()})
        self._options = opts
        self._solvers = {}
        self._bounds = {}
        self._full_steps = {}
        self._solver(warm=False)
        self.build_time_s = time.perf_counter() - t0

    def _solver(self, warm: bool):
        if warm not in self._solvers:
            opts = dict(self._options)
            if warm:
                opts.update({f"ipopt.{k}": v for k, v in WARM_START_OPTIONS.items()})
            self._solvers[warm] = ca.nlpsol("gait_half_step", "ipopt", self.transcription.nlp,
                                            opts)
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
    def step_map(self):
        """The collocated full step and its Newton system (built on first use)."""
        sm = StepMapTranscription(self.structure)
        W = ca.SX.sym("W", sm.n)
        q = ca.SX.sym("q", sm.system.size1_in(1))
        out = sm.system(W, q)
        system = SparseSystem(ca.Function("step_newton", [W, q], [out[0], out[1]]))
        sensitivities = DenseOutputs(ca.Function("step_sens", [W, q],
                                                 [out[2], out[3], out[4], out[5]]))
        return sm, system, sensitivities

    # -- inputs ---------------------------------------------------------------------
    def parameters(self, config: Config) -> np.ndarray:
        return nlp_parameters(config)

    def bounds(self, config: Config):
        st = config.stiffness
        key = ((st.lower, st.upper), cop_apex_bounds(config), cop_touchdown_bounds(config))
        if key not in self._bounds:  # a few distinct bounds per branch: keep them
            if len(self._bounds) >= BOUNDS_CACHE_SIZE:
                self._bounds.clear()
            self._bounds[key] = self.transcription.variable_bounds(*key)
        return tuple(b.copy() for b in self._bounds[key])

    def default_guess(self, config: Config) -> np.ndarray:
        """Decision vector from a simulation of the step (see :mod:`initial_guess`)."""
        cond = conditions_of(config)
        gp = guess_parameters(cond, config.stiffness.guess,
                              (config.stiffness.lower, config.stiffness.upper),
                              apex_cop_speed_guess(config), config.cop.touchdown_speed_guess,
                              cop_touchdown_bounds(config))
        sample, durations = phase_sampler(gp.simulation, cond, gp.cop_speed_touchdown)

        def half(ip, tau):  # the half step covers the first half of double stance
            return sample(ip, np.asarray(tau) if ip == 0 else np.asarray(tau) / 2)

        vals = self.transcription.guess_from_states(
            half, [durations[0], durations[1] / 2],
            {"stiffness": gp.stiffness, "cop_speed_apex": gp.cop_speed_apex,
             "cop_speed_touchdown": gp.cop_speed_touchdown})
        return self.transcription.layout.pack(vals)

    # -- solve ----------------------------------------------------------------------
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
        if transcription_structure(config) != self.structure:
            raise ValueError("config has another structure; build a new GaitSolver")
        if config.stride:
            raise ValueError("the legs differ (legs.left.*): the gait is a stride; use "
                             "slipcop_ocp.solve or slipcop_ocp.stride.StrideSolver")
        p = self.parameters(config)
        lbx, ubx = self.bounds(config)
        t0 = time.perf_counter()
        w = status = None
        if warm_start is not None and self.newton_system is not None:
            w, status, iterations = self._newton(warm_start["x"], p, lbx, ubx, config)
        if status != NEWTON_SUCCESS:
            w, status, iterations, warm = self._ipopt(config, p, lbx, ubx, warm_start, x0)
            success = status in SUCCESS_STATUSES
            if success and self.newton_system is not None:
                # IPOPT's tol bounds a scaled error (k to about 1e-8); Newton polishes the
                # root of the square system to the NEWTON_TOLERANCE in a step or two
                polished, _, _ = self._newton(w, p, lbx, ubx, config)
                if polished is not None:
                    w = warm["x"] = polished
            if success:
                problem = self._infeasibility(w, p, lbx, ubx)
                if problem:
                    success, status = False, f"{status} ({problem})"
        else:
            success = True
            warm = {"x": w}
        elapsed = time.perf_counter() - t0
        return self._judged(config, w, p, status, iterations, elapsed, warm, success)

    def judge_at(self, config: Config, w) -> GaitResult:
        """Judge a root ``w`` of the gait system at ``config`` as it is (no correction, no
        feasibility check: a continuation step checks its own bounds), e.g. a point of a
        branch (:mod:`slipcop_ocp.branches`)."""
        w = np.asarray(w, float)
        return self._judged(config, w, self.parameters(config), NEWTON_SUCCESS, 0, 0.0,
                            {"x": w}, True)

    def multipliers_at(self, config: Config, w) -> list | None:
        """Floquet multipliers (``[re, im]`` pairs) of the collocated full step through a
        root ``w``, whether or not it passes the judge; None if the step map's Newton fails."""
        w = np.asarray(w, float)
        vals = self.transcription.layout.unpack(w)
        full = self._full_step(w, self.parameters(config), vals["stiffness"],
                               vals["cop_speed_apex"], vals["cop_speed_touchdown"], config)
        if full is None:
            return None
        return floquet(full[3](), config.model, config.mu)[0]

    def _newton(self, w0, p, lbx, ubx, config):
        tr = self.transcription
        w = np.clip(np.asarray(w0, float), lbx, ubx)
        c = lbx[tr.fixed_index]
        res = self.newton_system.newton(w[tr.free_index], c, p, tol=NEWTON_TOLERANCE,
                                        max_iter=NEWTON_MAX_ITER)
        if not res.converged:
            return None, f"Newton: {res.status}", res.iterations
        w[tr.free_index] = res.u
        if self._infeasibility(w, p, lbx, ubx):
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

    def _infeasibility(self, w, p, lbx, ubx) -> str | None:
        """Which bound, inequality or equation a solution violates, or None."""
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

    # -- the full step and the judge ------------------------------------------------
    def _judged(self, config, w, p, status, iterations, elapsed, warm, success) -> GaitResult:
        t0 = time.perf_counter()
        vals = self.transcription.layout.unpack(w)
        k, fd_apex, fd_td = (vals[n] for n in ("stiffness", "cop_speed_apex",
                                                "cop_speed_touchdown"))
        full = self._full_step(w, p, k, fd_apex, fd_td, config) if success else None
        if full is None:
            T1, Th = vals["durations"]
            durations, error, trajectory, return_map = [T1, 2 * Th, T1], [np.nan] * 5, [], None
            if success:
                success, status = False, f"{status} (the full step did not close)"
        else:
            durations, error, trajectory, return_map = full
        result = gait_result(config, self.method, stiffness=k, cop_speed_apex=fd_apex,
                             cop_speed_touchdown=fd_td, phase_durations=durations,
                             periodicity_error=error, trajectory=trajectory,
                             solver_status=status, iterations=iterations,
                             solve_time_s=elapsed, warm_start=warm)
        result = judge(result, success=success, return_map=return_map)
        result.judge_time_s = time.perf_counter() - t0  # with the completion to the full step
        return result

    def _full_step(self, w, p, k, fd_apex, fd_td, config):
        """The collocated full step from the half step: ``(durations, apex error,
        trajectory, return_map)``, or None if the step map's Newton fails.

        The last few are kept by ``(w, p)``: a branch point whose multipliers the
        continuation monitor asked for (:meth:`multipliers_at`) and that then becomes a
        row is completed once, not again by the judge."""
        key = (np.asarray(w, float).tobytes(), np.asarray(p, float).tobytes())
        if key not in self._full_steps:
            if len(self._full_steps) >= FULL_STEP_CACHE_SIZE:
                self._full_steps.pop(next(iter(self._full_steps)))
            self._full_steps[key] = self._complete(w, p, k, fd_apex, fd_td, config)
        return self._full_steps[key]

    def _complete(self, w, p, k, fd_apex, fd_td, config):
        sm, system, sensitivities = self.step_map
        sample, durations = self.transcription.full_step_sampler(w, p)
        W0 = sm.guess_from_states(sample, durations)
        q = sm.inputs(config.apex.speed, config.apex.height, fd_apex, k, fd_td,
                      config.touchdown_angle_rad)
        # along a branch the factorisation of the previous gait's step map is kept (a chord
        # step; the corrector refactorises when it is far or slow)
        res = system.newton(W0, q, tol=NEWTON_TOLERANCE, max_iter=NEWTON_MAX_ITER)
        if not res.converged:
            return None
        W = res.u
        system.evaluate(W, q)
        J_W = system.jacobian()
        G_q, E, E_W, E_q = sensitivities(W, q)

        @cache
        def return_map():
            # dW/dq = -J_W^-1 G_q by iterative refinement on the kept factorisation; a
            # fresh one (at W) only if that does not converge, then refined as far as it goes
            lu = system.lu if system.lu is not None else system.factorize()
            scale = REFINEMENT_TOLERANCE * max(1.0, float(np.max(np.abs(G_q))))
            dW = -lu.solve(G_q)
            for _ in range(REFINEMENT_STEPS):
                r = J_W @ dW + G_q
                if np.max(np.abs(r)) <= scale:
                    return section_jacobian(E_q + E_W @ dW, config.model)
                dW -= lu.solve(r)
            system.evaluate(W, q)  # the buffer may hold another point's Jacobian by now
            lu = system.factorize()
            dW = -lu.solve(G_q)
            for _ in range(REFINEMENT_STEPS):
                r = J_W @ dW + G_q
                if np.max(np.abs(r)) <= scale:
                    break
                dW -= lu.solve(r)
            return section_jacobian(E_q + E_W @ dW, config.model)

        end = E.ravel()
        error = [end[1] - config.apex.speed, end[0] - end[4], end[2] - config.apex.height,
                 end[3], end[5] - fd_apex]
        trajectory, t_start = [], 0.0
        T = sm.layout.unpack(W)["durations"]
        for (tau, states), phase, Tp in zip(sm.trajectory(W, q), STEP_PHASES, T):
            trajectory.append(PhaseTrajectory(phase.name, t_start + tau * Tp, states))
            t_start += Tp
        return [float(v) for v in T], error, trajectory, return_map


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
    """Solve one gait of a config: build the gait system (unless ``solver`` is given),
    solve, judge. With unequal legs (``config.stride``) the stride problem is solved
    instead (:func:`slipcop_ocp.stride.solve_stride`).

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
    if config.stride:  # unequal legs: periodic over a stride (slipcop_ocp.stride)
        from .stride import solve_stride

        return solve_stride(config, warm_start=warm_start,
                            solver=solver if getattr(solver, "stride", False) else None)
    solver = solver or GaitSolver(config)
    return solver.solve(config, warm_start=warm_start)


__all__ = ["GaitSolver", "nlp_parameters", "solve", "transcription_structure"]
