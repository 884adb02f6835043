"""Solve the collocation NLP of a gait with IPOPT; warm starts; status -> result.

:class:`GaitSolver` builds the NLP once for a config's structure (model, mu,
transcription, objective) and re-solves it for any apex speed, apex height,
touchdown angle and bounds. :func:`solve` is the one-call API.

How one gait is selected (``cop.selection``, SLIP_COP only):

- ``fixed_apex_speed``: the apex COP speed is fixed to ``cop.apex_speed``;
- ``apex_speed_fraction`` (default): fixed to ``fd_LB + fraction (fd_UB - fd_LB)``;
- ``target_mean_speed``: free in the bounds; minimise (mean COP speed over a
  stance - ``cop.target_mean_speed``)^2;
- ``min_stiffness``: free in the bounds; minimise the stiffness.

With the apex COP speed fixed, several gaits still coexist; which one is returned
is set by ``stiffness.guess`` (and ``cop.touchdown_speed_guess``) through the
initial guess, or narrowed by the stiffness bounds.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from .config import Config, to_dict
from .gait import GaitConditions
from .initial_guess import guess_parameters, phase_sampler
from .metrics import gait_metrics
from .model import STEP_PHASES
from .result import GaitResult, PhaseTrajectory
from .stability import stability
from .transcription import PARAMETERS, StepTranscription, Structure
from .verify import verify

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

# MUMPS's matrix permutation and scaling cost more than they give on these small, well
# scaled KKT systems: without them a warm re-solve takes about 0.65x the time with the same
# iterations and the same gait (benchmarks/results.md, "levers"). solver.ipopt overrides.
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


def structure_of(config: Config) -> Structure:
    sel = config.cop.selection
    objective = "none"
    if config.model == "slip_cop" and sel in ("target_mean_speed", "min_stiffness"):
        objective = sel
    return Structure(config.model, config.mu, config.transcription.scheme,
                     config.transcription.degree, config.intervals, objective)


def conditions_of(config: Config) -> GaitConditions:
    return GaitConditions(config.model, config.mu, config.apex.speed, config.apex.height,
                          config.touchdown_angle_rad)


def cop_apex_bounds(config: Config) -> tuple:
    """Bounds of the apex COP speed that implement ``cop.selection`` (equal = fixed)."""
    if config.model == "slip":
        return (0.0, 0.0)
    lo, hi = config.cop_bounds
    sel = config.cop.selection
    if sel == "fixed_apex_speed":
        return (config.cop.apex_speed, config.cop.apex_speed)
    if sel == "apex_speed_fraction":
        v = lo + config.cop.apex_speed_fraction * (hi - lo)
        return (v, v)
    return (lo, hi)


class GaitSolver:
    """A collocation NLP built once, re-solved for new conditions.

    Parameters
    ----------
    config : Config
        Fixes the structure (model, mu, transcription, objective) and the IPOPT
        options. Later :meth:`solve` calls may pass other configs of the same
        structure (other apex speed, height, angle, bounds, guesses).
    """

    def __init__(self, config: Config):
        self.structure = structure_of(config)
        t0 = time.perf_counter()
        self.transcription = StepTranscription(self.structure)
        opts = {"ipopt.tol": config.solver.tol, "ipopt.max_iter": config.solver.max_iter,
                "ipopt.print_level": config.solver.print_level, "ipopt.sb": "yes",
                "print_time": False}
        opts.update({f"ipopt.{k}": v for k, v in LINEAR_SOLVER_OPTIONS.items()})
        opts.update({f"ipopt.{k}": v for k, v in config.solver.ipopt.items()})
        self._options = opts
        self._solvers = {}
        self._solver(warm=False)
        self.build_time_s = time.perf_counter() - t0

    def _solver(self, warm: bool):
        if warm not in self._solvers:
            opts = dict(self._options)
            if warm:
                opts.update({f"ipopt.{k}": v for k, v in WARM_START_OPTIONS.items()})
            self._solvers[warm] = ca.nlpsol("gait_step", "ipopt", self.transcription.nlp, opts)
        return self._solvers[warm]

    # -- inputs ---------------------------------------------------------------------
    def parameters(self, config: Config) -> np.ndarray:
        target = config.cop.target_mean_speed or 0.0
        values = dict(apex_speed=config.apex.speed, apex_height=config.apex.height,
                      touchdown_angle_rad=config.touchdown_angle_rad,
                      target_mean_cop_speed=target)
        return np.array([values[n] for n in PARAMETERS], float)

    def bounds(self, config: Config):
        st = config.stiffness
        fd_td = (0.0, 0.0) if config.model == "slip" else config.cop_bounds
        return self.transcription.variable_bounds((st.lower, st.upper), cop_apex_bounds(config),
                                                  fd_td)

    def default_guess(self, config: Config) -> np.ndarray:
        """Decision vector from a simulation of the step (see :mod:`initial_guess`)."""
        cond = conditions_of(config)
        lo, hi = cop_apex_bounds(config)
        fd_apex = lo if lo == hi else (config.cop.apex_speed_guess
                                       if config.cop.apex_speed_guess is not None
                                       else lo + 0.125 * (hi - lo))
        gp = guess_parameters(cond, config.stiffness.guess,
                              (config.stiffness.lower, config.stiffness.upper), fd_apex,
                              config.cop.touchdown_speed_guess)
        sample, durations = phase_sampler(gp.simulation, cond, gp.cop_speed_touchdown)
        vals = self.transcription.guess_from_states(
            sample, durations, {"stiffness": gp.stiffness, "cop_speed_apex": gp.cop_speed_apex,
                                "cop_speed_touchdown": gp.cop_speed_touchdown})
        return self.transcription.layout.pack(vals)

    # -- solve ----------------------------------------------------------------------
    def solve(self, config: Config, warm_start: dict | None = None, x0=None) -> GaitResult:
        """Solve for the gait of ``config``.

        Parameters
        ----------
        config : Config
            Must have this solver's structure.
        warm_start : dict, optional
            ``{"x", "lam_x", "lam_g"}`` of a previous solve (``GaitResult.warm_start``),
            possibly with a predicted ``x``; IPOPT's warm-start options are then used.
        x0 : array_like, optional
            Primal guess for a cold solve (default: :meth:`default_guess`).
        """
        if structure_of(config) != self.structure:
            raise ValueError("config has another NLP structure; build a new GaitSolver")
        p = self.parameters(config)
        lbx, ubx = self.bounds(config)
        tr = self.transcription
        args = dict(p=p, lbx=lbx, ubx=ubx, lbg=tr.lbg, ubg=tr.ubg)
        if warm_start is not None:
            args.update(x0=np.clip(warm_start["x"], lbx, ubx), lam_x0=warm_start["lam_x"],
                        lam_g0=warm_start["lam_g"])
            solver = self._solver(warm=True)
        else:
            args["x0"] = np.clip(self.default_guess(config) if x0 is None else x0, lbx, ubx)
            solver = self._solver(warm=False)
        t0 = time.perf_counter()
        sol = solver(**args)
        elapsed = time.perf_counter() - t0
        stats = solver.stats()
        w = np.asarray(sol["x"]).ravel()
        return self._result(config, w, p, stats, elapsed,
                            {"x": w, "lam_x": np.asarray(sol["lam_x"]).ravel(),
                             "lam_g": np.asarray(sol["lam_g"]).ravel()})

    def _result(self, config, w, p, stats, elapsed, warm) -> GaitResult:
        tr = self.transcription
        vals = tr.layout.unpack(w)
        durations = [float(v) for v in vals["durations"]]
        trajectory = []
        t_start = 0.0
        for (tau, states), phase, T in zip(tr.trajectory(w, p), STEP_PHASES, durations):
            trajectory.append(PhaseTrajectory(phase.name, t_start + tau * T, states))
            t_start += T
        solver_status = stats.get("return_status", "unknown")
        res = GaitResult(
            model=config.model, mu=config.mu, method="collocation", status="failed",
            solver_status=solver_status, iterations=int(stats.get("iter_count", -1)),
            solve_time_s=elapsed, apex_speed=config.apex.speed, apex_height=config.apex.height,
            touchdown_angle_rad=config.touchdown_angle_rad, stiffness=vals["stiffness"],
            cop_speed_apex=vals["cop_speed_apex"],
            cop_speed_touchdown=vals["cop_speed_touchdown"], phase_durations=durations,
            periodicity_error=np.asarray(tr.periodicity(w, p)).ravel().tolist(),
            cop_bounds=list(config.cop_bounds) if config.model == "slip_cop" else [0.0, 0.0],
            config=to_dict(config), trajectory=trajectory, warm_start=warm)
        return judge(res, success=solver_status in SUCCESS_STATUSES)


def judge(result: GaitResult, success: bool) -> GaitResult:
    """Verify a result and set its status: converged only if the solver succeeded
    and the independent re-simulation passed."""
    if not all(np.isfinite(result.phase_durations)) or not np.isfinite(result.stiffness):
        result.verification = {"passed": False, "message": "solution is not finite"}
    else:
        result.verification = verify(result)
    if not success:
        result.status, result.failure = "failed", f"solver: {result.solver_status}"
    elif not result.verification["passed"]:
        result.status = "failed"
        result.failure = f"verification: {result.verification['message']}"
    else:
        result.status, result.failure = "converged", None
        result.floquet_multipliers, result.stable = stability(result)
        result.metrics = gait_metrics(result) if result.trajectory else None
    return result


def solve(config: Config, warm_start: dict | None = None,
          solver: GaitSolver | None = None) -> GaitResult:
    """Solve one gait of a config: build the NLP (unless ``solver`` is given), solve,
    verify.

    Examples
    --------
    >>> from slipcop_ocp import load_config, solve          # doctest: +SKIP
    >>> gait = solve(load_config("configs/table1_slip.yaml"))  # doctest: +SKIP
    >>> gait.status, round(gait.stiffness, 3)                # doctest: +SKIP
    ('converged', 28.562)
    """
    solver = solver or GaitSolver(config)
    return solver.solve(config, warm_start=warm_start)


__all__ = ["GaitSolver", "solve", "judge", "cop_apex_bounds", "structure_of"]
