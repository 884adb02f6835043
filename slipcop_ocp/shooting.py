"""The shooting baseline: one solver for every gait cycle, by event-driven integration.

This is the paper's approach (Algorithm 1), tuned as a fair peer of the collocation. One
:class:`ShootingSolver` takes any cycle of :mod:`slipcop_ocp.cycle`:

- **The cycle map**: the cycle's segments integrated by DOP853 with their terminal events
  located by the integrator, with the variational equations and the saltation at every
  event (:func:`slipcop_ocp.simulate.simulate_cycle`), at ``shooting.rtol`` /
  ``shooting.atol`` (default 1e-10 / 1e-12): one augmented integration gives the residual
  and its exact Jacobian.
- **The symmetric step** (``cycle.half_step()``, the default for equal legs): the
  collocation's gait system (``docs/formulation.md``). Unknowns ``k`` for SLIP;
  ``k, fd_touchdown`` for SLIP_COP when ``cop.selection`` fixes the apex COP speed;
  ``k, fd_apex, fd_touchdown`` when it leaves it free. Equations at the symmetric point of
  double stance (``yd = 0`` is the event): ``2 x - f_r - f_l = 0`` and (SLIP_COP)
  ``fd_r - fd_l = 0``, so every root is a periodic gait; the full step is simulated once at
  the root for the trajectory and the five-component apex error.
- **Periodic cycles with the apex offset free** (``cycle.steps(n)``: the full step of equal
  legs, the stride of unequal legs, n steps): unknowns ``k_r`` (``k_l = scale k_r``), the
  apex offset ``a = x - f`` and, for SLIP_COP, the touchdown COP speeds of the cycle
  (:func:`slipcop_ocp.cycle.touchdown_speed_names`); equations
  :func:`slipcop_ocp.cycle.imposed_rows` of the periodicity error at the closing apex
  (the apex COP speed is fixed: a square system).
- **Solver**: a square system by Newton's method with the exact Jacobian and a
  backtracking line search inside the bounds (:meth:`ShootingSolver._newton`, its one
  acceptance rule); free apex COP speed (``target_mean_speed``, ``target_cop_distance``,
  ``min_stiffness``, the symmetric step only) is the collocation's objective with the two
  equations as constraints, solved by SLSQP with exact gradients.
- **Guess**: the symmetric step starts from the collocation's default
  (:mod:`slipcop_ocp.initial_guess`), so both methods return the same one of the
  coexisting gaits; a periodic cycle from the symmetric shooting gait of the right leg's
  parameters repeated, with the apex offset guess, and with unequal legs follows the
  homotopy in the left leg's stiffness scale, touchdown angle and COP mode from equal legs
  (:func:`slipcop_ocp.problem.leg_conditions`); or a warm start ``{"x": unknowns}``.

The result is a :class:`~slipcop_ocp.result.GaitResult` (:func:`slipcop_ocp.judge.
gait_result`) with ``method = "shooting"``, judged like a collocation result with the
return map from the variational equations (:func:`slipcop_ocp.simulate.cycle_return_map`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from . import cycle as cycles
from . import gait
from .cold_start import HOMOTOPY_MIN_STEP
from .cold_start import symmetric_step_config as step_config
from .config import Config, as_config
from .cycle import CycleParameters
from .initial_guess import guess_parameters
from .judge import gait_result, judge
from .problem import (
    apex_cop_speed_guess,
    check_square,
    conditions_of,
    config_cycle,
    cop_apex_bounds,
    leg_conditions,
    structure_of,
    unknown_names,
)
from .result import GaitResult, PhaseTrajectory
from .simulate import (
    B_COLUMNS,
    COLUMN,
    K_COLUMNS,
    N_Q,
    CycleSimulation,
    cycle_return_map,
    simulate_cycle,
)
from .transcription import APEX_OFFSET_BOUNDS

SUCCESS = "Converged"
# SLSQP's exit 8, "Positive directional derivative for linesearch": with ftol 1e-14 it
# also ends there at an optimum on a bound (min_stiffness at k = 5); such an exit counts
# only where the first-order (KKT) conditions hold to KKT_TOL.
SLSQP_LINE_SEARCH_EXIT = 8
KKT_TOL = 1e-8
ACTIVE_BOUND_TOL = 1e-9
TRAJECTORY_POINTS = 61  # samples per segment written to trajectory.csv (from dense output)
LINE_SEARCH_HALVINGS = 10
ARMIJO = 1e-4  # sufficient decrease of ||r|| for a step lam dx: (1 - ARMIJO lam)


@dataclass
class _Evaluation:
    """The cycle map at one vector of unknowns: equations, their Jacobian, the simulation."""

    x: np.ndarray
    params: dict
    step: CycleSimulation
    residual: np.ndarray | None = None
    jacobian: np.ndarray | None = None
    blend: float = 1.0

    @property
    def ok(self) -> bool:
        return self.step.ok


class ShootingSolver:
    """Shooting for periodic gaits of any cycle; the interface of
    :class:`~slipcop_ocp.solver.GaitSolver`.

    Parameters
    ----------
    config : Config
        Fixes the structure (model, mu, selection, cycle); later :meth:`solve` calls may
        pass other configs of that structure (other apex speed, height, angles, bounds).
    cycle : Cycle, optional
        The cycle (:mod:`slipcop_ocp.cycle`): ``half_step()`` (the symmetric step, the
        default for equal legs), ``steps(1)`` (the full step, apex offset free),
        ``steps(2)`` (the stride, the default and the only choice for unequal legs),
        ``steps(n)``.
    apex_offset_guess : float, optional
        The apex offset a cold start of a periodic cycle begins with (default the
        config's ``gait.apex_offset_guess``).
    """

    method = "shooting"

    def __init__(self, config: Config, cycle: cycles.Cycle | None = None,
                 apex_offset_guess: float | None = None):
        self.cycle = config_cycle(config) if cycle is None else cycle
        self.symmetric = self.cycle.closure == "symmetric_point"
        if not self.symmetric and self.cycle.closure != "periodic":
            raise ValueError(f"the {self.cycle.name} cycle is open: nothing to solve")
        if config.stride and self.cycle.n_steps % 2:
            raise ValueError(f"the legs differ (legs.left.*): the gait is a stride, not a "
                             f"{self.cycle.name} cycle")
        if not self.symmetric:
            check_square(config)
        self.stride = self.cycle.n_steps == 2 and not self.symmetric
        self.apex_offset_guess = float(config.gait.apex_offset_guess if apex_offset_guess
                                       is None else apex_offset_guess)
        self.structure = structure_of(config)
        self.names = self._names(config)
        self.build_time_s = 0.0  # nothing to build; kept for the GaitSolver interface
        self._step_solver = None

    def _names(self, config: Config) -> tuple:
        if self.symmetric:
            return unknown_names(config)
        cop = cycles.touchdown_speed_names(self.cycle) if config.model == "slip_cop" else ()
        return ("stiffness", "apex_offset") + cop

    def _check(self, config: Config) -> None:
        if structure_of(config) != self.structure or self._names(config) != self.names:
            raise ValueError("config has another structure; build a new ShootingSolver")
        if config.stride and self.cycle.n_steps % 2:
            raise ValueError("the legs differ (legs.left.*): the gait is a stride; use "
                             "ShootingSolver(config) or slipcop_ocp.shoot")

    # -- the unknowns ---------------------------------------------------------------
    def parameters(self, config: Config, x) -> dict:
        """The unknowns ``x`` by name, with ``cop_speed_apex`` (fixed, or an unknown)."""
        vals = dict(zip(self.names, (float(v) for v in x)))
        if config.model == "slip":
            vals["cop_speed_apex"] = 0.0
        elif "cop_speed_apex" not in vals:
            vals["cop_speed_apex"] = cop_apex_bounds(config)[0]
        return vals

    def bounds(self, config: Config) -> tuple:
        """``(lower, upper)`` of the unknowns: the collocation's bounds."""
        lo = {"stiffness": config.stiffness.lower, "apex_offset": APEX_OFFSET_BOUNDS[0]}
        hi = {"stiffness": config.stiffness.upper, "apex_offset": APEX_OFFSET_BOUNDS[1]}
        if config.model == "slip_cop":
            for name in ("cop_speed_apex", "cop_speed_touchdown", "cop_speed_touchdown_right"):
                lo[name], hi[name] = config.cop_bounds
            lo["cop_speed_touchdown_left"], hi["cop_speed_touchdown_left"] = \
                config.left_cop_bounds
        return (np.array([lo[n] for n in self.names]), np.array([hi[n] for n in self.names]))

    def default_guess(self, config: Config) -> np.ndarray:
        """The collocation's default guess parameters (symmetric step,
        :mod:`slipcop_ocp.initial_guess`); a periodic cycle: :meth:`cycle_start`."""
        if not self.symmetric:
            return self.cycle_start(config)
        gp = guess_parameters(conditions_of(config), config.stiffness.guess,
                              (config.stiffness.lower, config.stiffness.upper),
                              apex_cop_speed_guess(config), config.cop.touchdown_speed_guess)
        vals = {"stiffness": gp.stiffness, "cop_speed_apex": gp.cop_speed_apex,
                "cop_speed_touchdown": gp.cop_speed_touchdown}
        return np.array([vals[n] for n in self.names], float)

    def cycle_start(self, config: Config) -> np.ndarray:
        """A periodic cycle's cold start: the symmetric shooting gait of the right leg's
        parameters, on every step, at the apex offset guess (with equal legs and offset
        0 an exact root of every ``steps(n)``)."""
        cfg = step_config(config)
        if self._step_solver is None or self._step_solver.structure != structure_of(cfg):
            self._step_solver = ShootingSolver(cfg)
        step = self._step_solver.solve(cfg)
        if not step.converged:
            raise RuntimeError(f"the step gait (the cycle's start) failed: {step.failure}")
        b = step.cop_speed_touchdown
        vals = {"stiffness": step.stiffness, "apex_offset": self.apex_offset_guess,
                "cop_speed_touchdown": b, "cop_speed_touchdown_left": b,
                "cop_speed_touchdown_right": b}
        return np.array([vals[n] for n in self.names], float)

    def _cycle_parameters(self, config: Config, vals: dict, blend: float) -> tuple:
        """``(CycleParameters, start state, stiffness scale)`` at unknowns ``vals``;
        ``blend`` moves the left leg from the right one's (0) to the config's (1)."""
        xd0, y0, th_r, th_l, scale = leg_conditions(config, blend)
        cop = config.model == "slip_cop"
        mu_r = float(config.mu or 0) if cop else 0.0
        mu_l = mu_r + blend * (float(config.left_mu or 0) - mu_r) if cop else 0.0
        k = vals["stiffness"]
        b = {leg: vals.get(name, 0.0) if cop else 0.0
             for leg, name in cycles.touchdown_speed_of_leg(self.cycle).items()}
        params = CycleParameters({"r": k, "l": scale * k}, {"r": mu_r, "l": mu_l},
                                 {"r": th_r, "l": th_l}, b, cop)
        start = cycles.start_state(vals.get("apex_offset", 0.0), xd0, y0,
                                   vals["cop_speed_apex"] if cop else 0.0)
        return params, np.array(start, float), scale

    def _unknown_columns(self, scale: float) -> np.ndarray:
        """``dq / dx``: the sensitivity columns (:data:`~slipcop_ocp.simulate.
        SENSITIVITY_COLUMNS`) each unknown moves, shape ``(N_Q, n_unknowns)``."""
        D = np.zeros((N_Q, len(self.names)))
        of_leg = cycles.touchdown_speed_of_leg(self.cycle)
        for j, name in enumerate(self.names):
            if name == "stiffness":
                D[K_COLUMNS["r"], j], D[K_COLUMNS["l"], j] = 1.0, scale
            elif name == "apex_offset":
                D[COLUMN["x0"], j] = 1.0
            elif name == "cop_speed_apex":
                D[COLUMN["fd0"], j] = 1.0
            else:  # a touchdown COP speed: of the legs it is the speed of
                for leg in (g for g, n in of_leg.items() if n == name):
                    D[B_COLUMNS[leg], j] = 1.0
        return D

    # -- the cycle map ----------------------------------------------------------------
    def evaluate(self, config: Config, x, blend: float = 1.0,
                 jacobian: bool = True) -> _Evaluation:
        """Simulate the cycle at unknowns ``x``: the imposed equations and (unless
        ``jacobian`` is False: no variational equations, about a third of the cost) their
        Jacobian.

        Symmetric step: ``2 x - f_r - f_l`` and, for SLIP_COP, ``fd_r - fd_l`` at the
        symmetric point. Periodic cycles: :func:`slipcop_ocp.cycle.imposed_rows`.
        """
        x = np.asarray(x, float)
        vals = self.parameters(config, x)
        params, start, scale = self._cycle_parameters(config, vals, blend)
        sh = config.shooting
        sim = simulate_cycle(self.cycle, params, start, rtol=sh.rtol, atol=sh.atol,
                             sensitivities=jacobian)
        ev = _Evaluation(x, vals, sim, blend=blend)
        if not sim.ok:
            return ev
        rows, drows = self._rows(config, sim, params.cop_speed_touchdown)
        ev.residual = np.array(rows, float)
        if jacobian:
            ev.jacobian = np.array(drows) @ self._unknown_columns(scale)
        return ev

    def _rows(self, config: Config, sim: CycleSimulation, b: dict) -> tuple:
        """The imposed equations and their gradients in the sensitivity columns (``b``:
        each leg's touchdown COP speed; zero gradients from a simulation without
        sensitivities)."""
        s = sim.final_state
        J = sim.final_jacobian if sim.end_jacobians else np.zeros((len(s), N_Q))
        cop = config.model == "slip_cop"
        if self.symmetric:
            cond = gait.symmetric_point_conditions(s, cop)[1:]  # yd = 0 is the event
            grads = [2 * J[0] - J[4] - J[6]] + ([J[5] - J[7]] if cop else [])
            return cond, grads
        e = sim.periodicity_error
        unit = np.eye(N_Q)
        # d error / dq: the start state enters as xd0, x0 - f0 (= a), y0, fd0
        de = [J[1] - unit[COLUMN["xd0"]], J[0] - J[4] - unit[COLUMN["x0"]] + unit[COLUMN["f0"]],
              J[2] - unit[COLUMN["y0"]], J[3], J[5] - unit[COLUMN["fd0"]]]
        rows, grads = [], []
        for name in cycles.imposed_rows(config.model, self.cycle, config.mu, config.left_mu,
                                        not config.stride):
            if name == cycles.EQUAL_COP_ROW:
                rows.append(b["l"] - b["r"])
                grads.append(unit[B_COLUMNS["l"]] - unit[B_COLUMNS["r"]])
            else:
                i = cycles.PERIODICITY_COMPONENTS.index(name)
                rows.append(e[i])
                grads.append(de[i])
        return rows, grads

    # -- solve ----------------------------------------------------------------------
    def solve(self, config: Config, warm_start: dict | None = None, x0=None) -> GaitResult:
        """Find the gait of ``config`` by shooting.

        Parameters
        ----------
        config : Config
            Of this solver's cycle and structure (model, mu, selection).
        warm_start : dict, optional
            ``{"x": unknowns}`` of a previous result (``GaitResult.warm_start``), possibly
            extrapolated by a predictor.
        x0 : array_like, optional
            Unknowns to start from (default: :meth:`default_guess`; a periodic cycle of
            unequal legs: the homotopy from equal legs).
        """
        self._check(config)
        lb, ub = self.bounds(config)
        homotopy = warm_start is None and x0 is None and not self.symmetric and config.stride
        if warm_start is not None:
            start = np.asarray(warm_start["x"], float)
        else:
            start = self.default_guess(config) if x0 is None else np.asarray(x0, float)
        if start.shape != lb.shape:
            raise ValueError(f"start vector has {start.size} entries; the unknowns are "
                             f"{self.names}")
        start = np.clip(start, lb, ub)
        t0 = time.perf_counter()
        if homotopy:
            ev, iterations, status = self._homotopy(config, start, lb, ub)
        elif "cop_speed_apex" not in self.names:  # as many unknowns as equations
            ev, iterations, status = self._newton(config, start, lb, ub)
        else:
            ev, iterations, status = self._optimise(config, start, lb, ub)
        elapsed = time.perf_counter() - t0
        return self._result(config, ev, iterations, status, elapsed)

    def _newton(self, config, x, lb, ub, blend=1.0):
        """Damped Newton on the square system, inside the bounds: the one acceptance rule
        of the shooting, for every cycle.

        Converged (``SUCCESS``) at the first iterate where both hold:

        - ``max |r| <= shooting.tol``, and
        - the full Newton step from that iterate, ``dx = -J^-1 r`` (the step Newton takes
          next, an estimate of the remaining error in ``x``), satisfies
          ``max |dx| <= shooting.step_tol * (1 + max |x|)``.

        Otherwise a step ``x + lam dx`` (projected into the bounds, ``lam`` halved up to
        :data:`LINE_SEARCH_HALVINGS` times) is taken if it reduces ``||r||`` (Armijo). If
        none does, the solve stops with ``Line_Search_Failed``. A stall at the integration
        noise floor with ``max |r| <= tol`` but a step still above ``step_tol`` is a
        failure too, for every cycle: with quadratic convergence the step is the error
        left in ``x``, so a large one at a small residual means the Jacobian is
        ill-conditioned and the residual does not pin the unknowns down to ``step_tol``;
        calling that a success would report parameters less accurate than the result
        says (the stride's former finite-difference Newton accepted it).
        """
        sh = config.shooting
        ev = self.evaluate(config, x, blend)
        for it in range(sh.max_iter + 1):
            if not ev.ok:
                return ev, it, f"Not_A_Walking_Step: {ev.step.status}"
            r = ev.residual
            try:
                dx = np.linalg.solve(ev.jacobian, -r)
            except np.linalg.LinAlgError:
                return ev, it, "Singular_Jacobian"
            if not np.all(np.isfinite(dx)):
                return ev, it, "Singular_Jacobian"
            small_residual = np.max(np.abs(r)) <= sh.tol
            small_step = np.max(np.abs(dx)) <= sh.step_tol * (1 + np.max(np.abs(ev.x)))
            if small_residual and small_step:
                return ev, it, SUCCESS
            if it == sh.max_iter:
                break
            norm0 = np.linalg.norm(r)
            accepted, lam = None, 1.0
            for _ in range(LINE_SEARCH_HALVINGS):
                trial = self.evaluate(config, np.clip(ev.x + lam * dx, lb, ub), blend)
                if trial.ok and np.linalg.norm(trial.residual) < (1 - ARMIJO * lam) * norm0:
                    accepted = trial
                    break
                lam /= 2
            if accepted is None:
                return ev, it, "Line_Search_Failed"
            ev = accepted
        return ev, sh.max_iter, "Maximum_Iterations_Exceeded"

    def _homotopy(self, config, x, lb, ub):
        """Newton along ``blend`` from equal legs (0, ``x`` a root) to the config's legs
        (1), the secant predictor from the last two roots; the step doubles after a
        success and halves after a failure, down to ``HOMOTOPY_MIN_STEP``."""
        blend, step, prev, iterations = 0.0, 1.0, None, 0
        ev, status = None, SUCCESS
        while blend < 1.0:
            target = min(1.0, blend + step)
            guess = x if prev is None else x + (x - prev[1]) * (target - blend) / (
                blend - prev[0])
            trial, it, st = self._newton(config, np.clip(guess, lb, ub), lb, ub, target)
            iterations += it
            if st == SUCCESS:
                prev, x, blend, ev = (blend, x), trial.x, target, trial
                step = min(1.0, step * 2)
                continue
            step /= 2
            if step < HOMOTOPY_MIN_STEP:
                return trial, iterations, f"{st} (homotopy stalled at blend {blend:.4f})"
        return ev, iterations, status

    def _optimise(self, config, x, lb, ub):
        """SLSQP on the collocation's objective with the imposed equations as constraints.

        Converged only if SLSQP reports success (``ftol`` 1e-14 on the objective) and the
        equations at its point satisfy ``max |r| <= shooting.tol``, the same residual
        criterion as Newton's (``step_tol`` does not apply: there is no Newton step). At
        the Table 1 conditions SLSQP ends with ``max |r|`` ~6e-16 for both selections.
        """
        cache = {}
        target = config.cop.target_mean_speed or 0.0
        selection = config.cop.selection

        def at(z):
            key = np.asarray(z, float).tobytes()
            if key not in cache:
                cache.clear()  # SLSQP asks for f, g and their gradients at the same point
                cache[key] = self.evaluate(config, z)
            return cache[key]

        def objective(z):
            ev = at(z)
            if not ev.ok:
                return np.nan, np.full(len(z), np.nan)
            if selection == "min_stiffness":
                grad = np.zeros(len(z))
                grad[self.names.index("stiffness")] = 1.0
                return ev.params["stiffness"], grad
            if selection == "target_cop_distance":
                d, dd = self._cop_distance(config, ev)
                goal = config.cop.target_cop_distance_m / config.physical.leg_length_m
                return (d - goal) ** 2, 2 * (d - goal) * dd
            m, dm = self._mean_cop_speed(config, ev)
            return (m - target) ** 2, 2 * (m - target) * dm

        def constraint(z):
            ev = at(z)
            return ev.residual if ev.ok else np.full(2, np.nan)

        def constraint_jac(z):
            ev = at(z)
            return ev.jacobian if ev.ok else np.full((2, len(z)), np.nan)

        sol = minimize(lambda z: objective(z)[0], x, jac=lambda z: objective(z)[1],
                       method="SLSQP", bounds=list(zip(lb, ub)),
                       constraints=[{"type": "eq", "fun": constraint, "jac": constraint_jac}],
                       options={"maxiter": config.shooting.max_iter, "ftol": 1e-14})
        ev = self.evaluate(config, sol.x)
        if not ev.ok:
            status = f"Not_A_Walking_Step: {ev.step.status}"
        elif sol.status == 9:
            status = "Maximum_Iterations_Exceeded"
        elif np.max(np.abs(ev.residual)) > config.shooting.tol:
            status = "Constraint_Residual_Above_Tol"
        elif sol.success or (sol.status == SLSQP_LINE_SEARCH_EXIT
                             and self._first_order_optimal(objective(sol.x)[1], ev, lb, ub)):
            status = SUCCESS
        else:
            status = f"SLSQP: {sol.message}"
        return ev, int(sol.nit), status

    @staticmethod
    def _first_order_optimal(grad, ev, lb, ub) -> bool:
        """KKT conditions at a feasible point: the objective gradient on the free unknowns
        is a combination of the equations' gradients (to :data:`KKT_TOL`), and at an
        active bound the rest pushes outward (a minimum, not a saddle)."""
        x, J = ev.x, ev.jacobian
        at_lo = x - lb <= ACTIVE_BOUND_TOL * (1 + np.abs(lb))
        at_hi = ub - x <= ACTIVE_BOUND_TOL * (1 + np.abs(ub))
        free = ~(at_lo | at_hi)
        lam = np.linalg.lstsq(J[:, free].T, grad[free], rcond=None)[0]
        reduced = grad - J.T @ lam
        return bool(np.max(np.abs(reduced[free]), initial=0.0) <= KKT_TOL
                    and np.all(reduced[at_lo] >= -KKT_TOL) and np.all(reduced[at_hi] <= KKT_TOL))

    def _half_stance(self, config, ev) -> tuple:
        """Half a stance's COP travel and time, with their gradients in the unknowns: by
        the symmetry, a stance (touchdown -> lift-off) travels 2 (2 x_mid - f_l(TD)) in
        2 (T_1 + 2 T_half), as in the collocation's objectives."""
        st = ev.step
        D = self._unknown_columns(1.0)
        cos_td = math.cos(config.touchdown_angle_rad)
        x_mid, d_mid = st.end_states[1][0], st.end_jacobians[1][0]
        f_l_td, d_td = st.end_states[0][0] + cos_td, st.end_jacobians[0][0]
        T = st.phase_durations
        dT = st.duration_jacobians
        return (2 * x_mid - f_l_td, (2 * d_mid - d_td) @ D, T[0] + 2 * T[1],
                (dT[0] + 2 * dT[1]) @ D)

    def _mean_cop_speed(self, config, ev) -> tuple:
        """Mean COP speed over one stance and its gradient (as the NLP's objective)."""
        travel, d_travel, time_, d_time = self._half_stance(config, ev)
        return travel / time_, d_travel / time_ - travel * d_time / time_**2

    def _cop_distance(self, config, ev) -> tuple:
        """COP travel over one stance, D_COP / L0, and its gradient (the NLP's objective)."""
        travel, d_travel, _, _ = self._half_stance(config, ev)
        return 2 * travel, 2 * d_travel

    # -- result ---------------------------------------------------------------------
    def _result(self, config, ev, iterations, status, elapsed) -> GaitResult:
        """The judged result at the evaluation ``ev``: the closed cycle (the symmetric
        step's full step) simulated once at the config's legs for the trajectory and the
        five-component apex error."""
        vals, sh = ev.params, config.shooting
        cycle = cycles.steps(1) if self.symmetric else self.cycle
        params, start, _ = self._cycle_parameters(config, vals, 1.0)
        sim = simulate_cycle(cycle, params, start, rtol=sh.rtol, atol=sh.atol)
        trajectory = []
        for ps in sim.phases:
            t = np.linspace(ps.t[0], ps.t[-1], TRAJECTORY_POINTS)
            trajectory.append(PhaseTrajectory(ps.phase.name, t, ps.sample(t)))
        n = cycle.n_segments
        durations = sim.phase_durations + [math.nan] * (n - len(sim.phases))
        err = (sim.periodicity_error.tolist() if sim.periodicity_error is not None
               else [math.nan] * 5)
        b = params.cop_speed_touchdown
        res = gait_result(
            config, self.method, stiffness=vals["stiffness"],
            cop_speed_apex=vals["cop_speed_apex"], cop_speed_touchdown=b["l"],
            cop_speed_touchdown_right=b["r"], phase_durations=durations,
            periodicity_error=err, trajectory=trajectory if sim.ok else [],
            solver_status=status, iterations=iterations, solve_time_s=elapsed,
            warm_start={"x": np.array(ev.x, float)}, period=cycle.period,
            apex_offset=vals.get("apex_offset", 0.0))
        success = status == SUCCESS and sim.ok
        return judge(res, success, return_map=lambda: cycle_return_map(res))


def shoot(config: Config | str, warm_start: dict | None = None,
          solver: ShootingSolver | None = None) -> GaitResult:
    """Find one gait of a config by shooting, then verify it (like :func:`solve`).

    ``config`` is a :class:`~slipcop_ocp.config.Config` or the path of a YAML config
    (anything else: ``TypeError``); unequal legs give the stride.

    Examples
    --------
    >>> from slipcop_ocp import load_config, shoot               # doctest: +SKIP
    >>> gait = shoot(load_config("configs/table1_slip.yaml"))      # doctest: +SKIP
    >>> gait.method, gait.status, round(gait.stiffness, 4)       # doctest: +SKIP
    ('shooting', 'converged', 28.5619)
    """
    config = as_config(config, "shoot")
    if solver is None or solver.cycle != config_cycle(config):
        solver = ShootingSolver(config)
    return solver.solve(config, warm_start=warm_start)


__all__ = ["ShootingSolver", "shoot", "unknown_names"]
