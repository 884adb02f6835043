"""Unequal legs: the stride problem (right step, then left step) and its collocation.

With unequal legs (``legs.left.*`` of the config differs from the right leg) a gait is
periodic over a stride, not a step, and the COM need not be above the stance COP at the
apex. The stride runs from the apex of right single stance to the next one
(:data:`~slipcop_ocp.model.STRIDE_PHASES`, ``docs/formulation.md``, "The stride")::

    single_stance_r      from the apex: x = a, f_r = 0, xd = xd0, y = y0, yd = 0, fd_r = fd0
                         until the left touchdown  y = sin(theta_l)
    double_stance_rl     f_l = x + cos(theta_l), fd_l = fd_td_l; until L_r = 1
    single_stance_l      through the left apex (no event there); until y = sin(theta_r)
    double_stance_lr     f_r = x + cos(theta_r), fd_r = fd_td_r; until L_l = 1
    single_stance_r_end  until the apex yd = 0

The configured apex speed and height are those of the apex of right single stance; the
apex offset ``a = x - f_r`` there is an unknown. Periodicity of every root: SLIP imposes
``x - f_r = a`` and ``y = y0`` at the end (energy conservation makes ``xd = xd0`` follow);
SLIP_COP imposes ``x - f_r = a``, ``xd = xd0``, ``y = y0`` and ``fd_r = fd0``, except at
equal legs and for mu = 0, where ``fd_td_l = fd_td_r`` takes the place of ``xd = xd0``
(:attr:`StrideStructure.equal_cop_rows`). Unknowns:
``k_r`` (``k_l = scale k_r``), ``a``, for SLIP_COP both touchdown COP speeds, the five
durations and the collocation states: the system is square (a fixed apex COP speed).

Decision vector (:class:`~slipcop_ocp.transcription.Layout`)::

    stiffness k_r, apex_offset a, [cop_speed_touchdown_left, cop_speed_touchdown_right],
    durations[5], per phase colloc[n_p, d, n_x] (and ends, Legendre)

Solving: the step gait of the right leg's parameters (:class:`~slipcop_ocp.solver.
GaitSolver`) doubled is an exact root at ``legs`` equal; Newton's method
(:class:`~slipcop_ocp.corrector.SparseSystem`) follows the homotopy from equal legs to the
configured left leg (stiffness scale and touchdown angle blended); IPOPT takes over when a
Newton step fails or the left COP mode differs.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from . import gait
from .config import Config, to_dict
from .model import STRIDE_PHASES
from .newton import SparseSystem
from .problem import cop_apex_bounds, structure_of
from .result import GaitResult, PhaseTrajectory
from .transcription import DURATION_BOUNDS, Layout, _Collocation, _Rows, _stance_path

STRIDE_PARAMETERS = ("apex_speed", "apex_height", "touchdown_angle_r", "touchdown_angle_l",
                     "stiffness_scale", "cop_speed_apex")
APEX_OFFSET_BOUNDS = (-0.5, 0.5)
NEWTON_TOLERANCE = 1e-12
NEWTON_MAX_ITER = 20
HOMOTOPY_MIN_STEP = 1.0 / 64
EQUATION_TOLERANCE = 1e-8
FEASIBILITY_TOLERANCE = 1e-9
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
# the imposed periodicity components per model (the others follow, docs/formulation.md)
IMPOSED = {"slip": ("x_minus_f", "y"), "slip_cop": ("x_minus_f", "xd", "y", "fd")}


def stride_unknowns(model: str) -> tuple:
    """The stride's unknown parameters in vector order (the one place they are named)."""
    if model == "slip":
        return ("stiffness", "apex_offset")
    return ("stiffness", "apex_offset", "cop_speed_touchdown_left",
            "cop_speed_touchdown_right")


def stride_intervals(intervals) -> tuple:
    """Intervals of the five stride phases from the step's three: [n1, n2, n3 + n1, n2, n3]."""
    n1, n2, n3 = (int(v) for v in intervals)
    return (n1, n2, n3 + n1, n2, n3)


@dataclass(frozen=True)
class StrideStructure:
    """What fixes the stride transcription's shape (models and COP modes per leg)."""

    model: str
    mu: int | None
    mu_left: int | None
    scheme: str
    degree: int
    intervals: tuple  # five, one per stride phase
    equal_legs: bool = False  # SLIP_COP: impose fd_td_l = fd_td_r in place of xd = xd0
    xd_row: bool = False  # SLIP_COP: impose xd = xd0 whatever the legs (the general rows)

    @property
    def equal_cop_rows(self) -> bool:
        """SLIP_COP rows with ``fd_td_l = fd_td_r`` in place of ``xd = xd0``: at equal legs,
        and for mu = 0 on both legs at any scale (there the energy in the frame moving
        with the COPs is conserved, so ``xd`` follows; docs/formulation.md)."""
        return self.cop_moves and not self.xd_row and (
            self.equal_legs or (self.mu == 0 and self.mu_left == 0))

    @property
    def imposed(self) -> tuple:
        """Names of the imposed rows at the end of the stride (docs/formulation.md)."""
        if self.equal_cop_rows:
            return ("x_minus_f", "y", "fd", "equal_touchdown_cop_speeds")
        return IMPOSED[self.model]

    @property
    def cop_moves(self) -> bool:
        return self.model == "slip_cop"

    @property
    def mu_value(self):
        if not self.cop_moves:
            return 0.0
        return {"r": float(self.mu), "l": float(self.mu_left)}


def stride_structure(config: Config) -> StrideStructure:
    t = config.transcription
    return StrideStructure(config.model, config.mu, config.left_mu, t.scheme, t.degree,
                           stride_intervals(config.intervals), equal_legs=not config.stride)


def check_square(config: Config) -> None:
    """The stride problem needs a fixed apex COP speed (SLIP, or a fixing selection)."""
    if not structure_of(config).square:
        raise ValueError(f"cop.selection {config.cop.selection!r} leaves the apex COP speed "
                         "free; the stride problem (unequal legs) needs it fixed: use "
                         "fixed_apex_speed or apex_speed_fraction")


def stride_parameters(config: Config, blend: float = 1.0) -> np.ndarray:
    """Parameter vector (:data:`STRIDE_PARAMETERS`); ``blend`` in [0, 1] moves the left
    leg's stiffness scale and touchdown angle from the right leg's values (0) to the
    configured ones (1)."""
    th_r, th_l = config.touchdown_angle_rad, config.left_touchdown_angle_rad
    scale = config.legs.left.stiffness_scale
    fd0 = cop_apex_bounds(config)[0]
    return np.array([config.apex.speed, config.apex.height, th_r, th_r + blend * (th_l - th_r),
                     1.0 + blend * (scale - 1.0), fd0], float)


class StrideTranscription:
    """The stride system of one structure, built once (see the module docstring).

    Attributes
    ----------
    layout : Layout
    nlp : dict
        ``{"x", "p", "f", "g"}`` for ``casadi.nlpsol`` (``f = 0``: the system is square).
    lbg, ubg, equality, constraint_names
        Rows and their bounds.
    """

    def __init__(self, structure: StrideStructure):
        self.structure = s = structure
        self.colloc = co = _Collocation(s, STRIDE_PHASES, s.intervals)
        lay = self.layout = Layout()
        self.unknowns = stride_unknowns(s.model)
        for name in self.unknowns:
            lay.add(name, ())
        lay.add("durations", (5,))
        co.add_blocks(lay)
        w = ca.SX.sym("w", lay.size)
        p = ca.SX.sym("p", len(STRIDE_PARAMETERS))
        v = lay.symbols(w)
        xd0, y0, th_r, th_l, scale, fd0 = (p[i] for i in range(len(STRIDE_PARAMETERS)))
        sin_r, cos_r, sin_l, cos_l = ca.sin(th_r), ca.cos(th_r), ca.sin(th_l), ca.cos(th_l)
        k_r, a = v["stiffness"], v["apex_offset"]
        k = {"r": k_r, "l": scale * k_r}
        fd_l = v.get("cop_speed_touchdown_left", 0 * k_r)
        fd_r = v.get("cop_speed_touchdown_right", 0 * k_r)
        if not s.cop_moves:
            fd0 = 0 * k_r
        # the left touchdown may not come early in right single stance; left single stance
        # has no such row: with unequal legs the COM may lift off the right leg below the
        # right touchdown height and rise through it before its apex (only a downward
        # crossing is a touchdown), and an early downward crossing there is caught by the
        # verification (slipcop_ocp.stride_check)
        touchdown_point = (co.intervals[0] - 1, s.degree) if co.end_is_collocated else None
        path = _stance_path(sin_l, touchdown_point, before_touchdown="single_stance_r")
        rows = _Rows()
        T = v["durations"]
        events = (("touchdown_l", lambda e: gait.touchdown_event(e, sin_l)),
                  ("liftoff_r", gait.liftoff_event),
                  ("touchdown_r", lambda e: gait.touchdown_event(e, sin_r)),
                  ("liftoff_l", gait.liftoff_event), ("apex", gait.apex_event))
        starts, end = [], None
        for ip, (name, event) in enumerate(events):
            starts.append([a, xd0, y0, 0 * a, 0 * a, fd0] if ip == 0 else
                          gait.stride_phase_start(ip, end, (sin_l, cos_l, fd_l),
                                                  (sin_r, cos_r, fd_r)))
            end = co.phase(ip, v, starts[ip], T[ip], k, rows, path)
            rows.equal(event(end), name)
        error = stride_error(end, xd0, y0, a, fd0)
        for name in s.imposed:
            if name == "equal_touchdown_cop_speeds":
                rows.equal(fd_l - fd_r, name)
            else:
                rows.equal(error[gait.PERIODICITY_COMPONENTS.index(name)], f"periodic.{name}")
        g = ca.vertcat(*rows.g)
        self.nlp = {"x": w, "p": p, "f": ca.SX(0), "g": g}
        self.lbg, self.ubg = np.array(rows.lbg, float), np.array(rows.ubg, float)
        self.constraint_names = rows.names
        self.equality = self.lbg == self.ubg
        self.constraints = ca.Function("stride_constraints", [w, p], [g])
        self.starts = ca.Function("stride_starts", [w, p], [ca.vertcat(*st) for st in starts])
        self.error = ca.Function("stride_error", [w, p], [ca.vertcat(*error)])
        n_eq = int(self.equality.sum())
        if n_eq != lay.size:
            raise AssertionError(f"the stride system is not square: {n_eq} equations, "
                                 f"{lay.size} unknowns")
        G = g[np.flatnonzero(self.equality).tolist()]
        self.square = ca.Function("stride_square", [w, p], [G, ca.jacobian(G, w)])
        self.parameter_jacobian = ca.Function("stride_G_p", [w, p], [ca.jacobian(G, p)])
        # the state on the section yd = 0 at the stride's end, (x - f_r, xd, y[, fd_r]),
        # and its derivatives: the return map by the implicit-function theorem
        z_end = ca.vertcat(error[1] + a, error[0] + xd0, error[2] + y0,
                           *([error[4] + fd0] if s.cop_moves else []))
        self.end_section = ca.Function("stride_end_section", [w, p],
                                       [z_end, ca.jacobian(z_end, w), ca.jacobian(z_end, p)])
        eq_names = [n for n, e in zip(rows.names, self.equality) if e]
        imposed = {f"periodic.{n}" for n in s.imposed} | {"equal_touchdown_cop_speeds"}
        #: rows of the square system that map the apex state to the end (all but the
        #: imposed periodicity rows) and the unknowns they fix (all but the scalars)
        self.map_rows = np.array([i for i, n in enumerate(eq_names) if n not in imposed])
        scalars = {int(lay.indices(n)) for n in self.unknowns}
        self.map_unknowns = np.array([i for i in range(lay.size) if i not in scalars])

    @cached_property
    def newton_system(self) -> SparseSystem:
        return SparseSystem(self.square)

    def bounds(self, config: Config):
        lo = {"stiffness": config.stiffness.lower, "apex_offset": APEX_OFFSET_BOUNDS[0],
              "durations": DURATION_BOUNDS[0]}
        hi = {"stiffness": config.stiffness.upper, "apex_offset": APEX_OFFSET_BOUNDS[1],
              "durations": DURATION_BOUNDS[1]}
        if self.structure.cop_moves:
            lo["cop_speed_touchdown_left"], hi["cop_speed_touchdown_left"] = \
                config.left_cop_bounds
            lo["cop_speed_touchdown_right"], hi["cop_speed_touchdown_right"] = \
                config.cop_bounds
        lbx, ubx = self.layout.pack(lo, fill=-np.inf), self.layout.pack(hi, fill=np.inf)
        if self.structure.cop_moves:
            lbx[self.cop_speed_state_index] = 0.0
        return lbx, ubx

    @cached_property
    def cop_speed_state_index(self) -> np.ndarray:
        """Indices of every stance leg's COP speed state (``fd``) in the vector."""
        return self.colloc.state_index(self.layout, lambda leg: f"fd_{leg}")

    def trajectory(self, w, p) -> list:
        starts = [np.asarray(o).ravel() for o in self.starts(w, p)]
        return self.colloc.trajectory(self.layout.unpack(w), starts)

    def infeasibility(self, w, p, lbx, ubx) -> str | None:
        g = np.asarray(self.constraints(w, p)).ravel()
        eq = self.equality
        if not np.all(np.isfinite(g)):
            return "constraints not finite"
        if np.max(np.abs(g[eq])) > EQUATION_TOLERANCE:
            return f"equations violated by {np.max(np.abs(g[eq])):.1e}"
        tol = FEASIBILITY_TOLERANCE
        bad = (g < self.lbg - tol) | (g > self.ubg + tol)
        if bad.any():
            return f"inequality {self.constraint_names[int(np.argmax(bad))]} violated"
        bad_x = (w < lbx - tol) | (w > ubx + tol)
        if bad_x.any():
            return f"bound of variable {int(np.argmax(bad_x))} violated"
        return None


def stride_error(end, xd0, y0, a, fd0) -> list:
    """The stride's five-component apex error at the end of ``single_stance_r_end``:
    ``[xd - xd0, (x - f_r) - a, y - y0, yd, fd_r - fd0]``."""
    x, xd, y, yd, f_r, fd_r = end[:6]
    return [xd - xd0, x - f_r - a, y - y0, yd, fd_r - fd0]


def step_config(config: Config) -> Config:
    """The config with the left leg as the right one: the symmetric step problem."""
    raw = to_dict(config)
    raw["legs"] = {}
    from .config import from_dict

    return from_dict(raw, source=config.source)


def doubled_step(step_sampler, step_durations, k, fd_td) -> tuple:
    """``(sample(ip, tau), durations, scalars)`` of the stride made of two copies of a
    symmetric step (the second shifted by the step length, legs swapped)."""
    T1, T2, T3 = step_durations
    D = float(step_sampler(2, [1.0])[0, 0])

    def shift(states, cols):
        out = np.array(states, float)
        out[:, cols] += D
        return out

    def sample(ip, tau):
        tau = np.atleast_1d(np.asarray(tau, float))
        if ip in (0, 1):
            return step_sampler(ip, tau)
        if ip == 3:
            return shift(step_sampler(1, tau), [0, 4, 6])
        if ip == 4:
            return shift(step_sampler(2, tau), [0, 4])
        t = tau * (T3 + T1)
        out = np.empty((len(tau), 6))
        first = t <= T3
        out[first] = step_sampler(2, t[first] / T3)
        out[~first] = shift(step_sampler(0, (t[~first] - T3) / T1), [0, 4])
        return out

    scalars = {"stiffness": k, "apex_offset": 0.0, "cop_speed_touchdown_left": fd_td,
               "cop_speed_touchdown_right": fd_td}
    return sample, [T1, T2, T3 + T1, T2, T3], scalars


class StridePhaseTrajectory(PhaseTrajectory):
    """A phase of a stride (its name is one of :data:`STRIDE_PHASES`)."""

    @property
    def phase(self):
        return next(p for p in STRIDE_PHASES if p.name == self.name)


@dataclass
class StrideResult(GaitResult):
    """A stride gait: ``stiffness`` is the right leg's, ``legs`` holds both legs'."""

    def leg_stiffness(self) -> dict:
        scale = (self.legs or {}).get("stiffness_scale", 1.0)
        return {"r": self.stiffness, "l": scale * self.stiffness}


def stride_result(config: Config, method: str, params: dict, durations, error, trajectory,
                  status, iterations, elapsed, warm=None) -> StrideResult:
    """The one builder of a (not yet judged) stride result, for both methods."""
    c = config
    legs = {"stiffness_scale": c.legs.left.stiffness_scale,
            "apex_offset": float(params["apex_offset"]),
            "right": {"stiffness": float(params["stiffness"]), "mu": c.mu,
                      "touchdown_angle_rad": c.touchdown_angle_rad,
                      "cop_speed_touchdown": float(params.get("cop_speed_touchdown_right",
                                                              0.0))},
            "left": {"stiffness": float(c.legs.left.stiffness_scale * params["stiffness"]),
                     "mu": c.left_mu, "touchdown_angle_rad": c.left_touchdown_angle_rad,
                     "cop_speed_touchdown": float(params.get("cop_speed_touchdown_left",
                                                             0.0))}}
    return StrideResult(
        model=c.model, mu=c.mu, method=method, status="failed", solver_status=status,
        iterations=int(iterations), solve_time_s=elapsed, apex_speed=c.apex.speed,
        apex_height=c.apex.height, touchdown_angle_rad=c.touchdown_angle_rad,
        stiffness=float(params["stiffness"]),
        cop_speed_apex=float(cop_apex_bounds(c)[0]) if c.model == "slip_cop" else 0.0,
        cop_speed_touchdown=legs["left"]["cop_speed_touchdown"],
        phase_durations=[float(v) for v in durations],
        periodicity_error=[float(v) for v in error],
        cop_bounds=list(c.cop_bounds) if c.model == "slip_cop" else [0.0, 0.0],
        config=to_dict(c), trajectory=trajectory, warm_start=warm, period="stride", legs=legs)


class StrideSolver:
    """The collocated stride system built once for a config's structure, re-solved."""

    method = "collocation"
    stride = True

    def __init__(self, config: Config, unequal_rows: bool = False):
        check_square(config)
        self.unequal_rows = unequal_rows
        self.structure = self._structure(config)
        t0 = time.perf_counter()
        self.transcription = StrideTranscription(self.structure)
        self._ipopt = None
        self._config = config
        self._step_solvers = {}  # the homotopy's step solver per step structure, built once
        self.build_time_s = time.perf_counter() - t0

    def _structure(self, config):
        """The config's structure; ``unequal_rows``: the unequal-legs rows even at equal
        legs (regular there for SLIP, singular for SLIP_COP; continuation in the scale)."""
        s = stride_structure(config)
        return dataclasses.replace(s, equal_legs=False) if self.unequal_rows else s

    def ipopt(self):
        if self._ipopt is None:
            c = self._config.solver
            opts = {"ipopt.tol": c.tol, "ipopt.max_iter": c.max_iter,
                    "ipopt.print_level": c.print_level, "ipopt.sb": "yes", "print_time": False,
                    "ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0}
            opts.update({f"ipopt.{k}": v for k, v in c.ipopt.items()})
            self._ipopt = ca.nlpsol("stride", "ipopt", self.transcription.nlp, opts)
        return self._ipopt

    # -- guesses --------------------------------------------------------------------
    def step_guess(self, config: Config, step=None) -> np.ndarray:
        """Two copies of the symmetric step gait of the right leg's parameters."""
        cfg = step_config(config)
        solver = self.step_solver(cfg)
        step = solver.solve(cfg) if step is None else step
        if not step.converged:
            raise RuntimeError(f"the step gait (the homotopy's start) failed: {step.failure}")
        w = step.warm_start["x"]
        sample, durations = solver.transcription.full_step_sampler(w, solver.parameters(cfg))
        sample, durations, scalars = doubled_step(sample, durations, step.stiffness,
                                                  step.cop_speed_touchdown)
        vals = self.transcription.colloc.sample_into({"durations": durations}, sample)
        vals.update({n: scalars[n] for n in self.transcription.unknowns})
        return self.transcription.layout.pack(vals)

    def step_solver(self, step_cfg: Config):
        """The :class:`~slipcop_ocp.solver.GaitSolver` of a step config's structure and
        solver options, built on first use and kept: every cold stride solve (a sweep's
        seeds and re-seeds, a branch's fallbacks) starts from a step gait, and a new NLP
        per solve would be a build inside the loop."""
        from .solver import GaitSolver, transcription_structure

        key = (transcription_structure(step_cfg), repr(step_cfg.solver))
        if key not in self._step_solvers:
            self._step_solvers[key] = GaitSolver(step_cfg)
        return self._step_solvers[key]

    # -- solve ----------------------------------------------------------------------
    def newton(self, w0, p):
        sys_ = self.transcription.newton_system
        sys_.lu = None
        res = sys_.newton(np.asarray(w0, float), p, tol=NEWTON_TOLERANCE,
                          max_iter=NEWTON_MAX_ITER)
        return res.u if res.converged else None, res.iterations

    def homotopy(self, config: Config, w0):
        """Newton along ``blend`` from 0 (equal legs, ``w0`` a root) to 1 (the config)."""
        tr = self.transcription
        lbx, ubx = tr.bounds(config)
        w, iterations = self.newton(w0, stride_parameters(config, 0.0))
        if w is None:  # singular at equal legs (SLIP_COP mu = 1): the doubled step is a root
            w = np.asarray(w0, float)  # to the interpolation error; march from it
        blend, step, prev = 0.0, 1.0, None
        while blend < 1.0:
            target = min(1.0, blend + step)
            guess = w if prev is None else w + (w - prev[1]) * (target - blend) / (
                blend - prev[0])
            p = stride_parameters(config, target)
            w_new, it = self.newton(guess, p)
            iterations += it
            if w_new is not None and tr.infeasibility(w_new, p, lbx, ubx) is None:
                prev, w, blend = (blend, w), w_new, target
                step = min(1.0, step * 2)
                continue
            step /= 2
            if step < HOMOTOPY_MIN_STEP:
                return w, iterations, f"homotopy stalled at blend {blend:.4f}"
        return w, iterations, "Newton_Converged"

    def solve(self, config: Config, warm_start: dict | None = None, x0=None,
              step=None) -> StrideResult:
        """Solve the stride of ``config`` (unequal legs, or equal legs on request).

        ``warm_start``: ``{"x"}`` of a stride of a nearby config, corrected by Newton;
        ``x0``: a guess; default: the homotopy from the doubled step gait (``step``: that
        step gait, if already solved).
        """
        check_square(config)
        if self._structure(config) != self.structure:
            raise ValueError("config has another structure; build a new StrideSolver")
        tr = self.transcription
        p = stride_parameters(config)
        lbx, ubx = tr.bounds(config)
        t0 = time.perf_counter()
        w, status, iterations = None, "not started", 0
        if warm_start is not None or x0 is not None:
            start = warm_start["x"] if warm_start is not None else x0
            w, iterations = self.newton(start, p)
            status = "Newton_Converged" if w is not None else "Newton failed"
        else:
            start = self.step_guess(config, step)
            if self.structure.mu_left == self.structure.mu:
                w, iterations, status = self.homotopy(config, start)
                if status != "Newton_Converged":
                    start, w = (w if w is not None else start), None
        if w is None or tr.infeasibility(w, p, lbx, ubx) is not None:
            sol = self.ipopt()(x0=np.clip(start, lbx, ubx), p=p, lbx=lbx, ubx=ubx,
                               lbg=tr.lbg, ubg=tr.ubg)
            stats = self.ipopt().stats()
            iterations += int(stats.get("iter_count", 0))
            status = stats.get("return_status", "unknown")
            w = np.asarray(sol["x"]).ravel()
            if status in SUCCESS_STATUSES:
                polished, _ = self.newton(w, p)
                w = polished if polished is not None else w
        problem = tr.infeasibility(w, p, lbx, ubx)
        success = status in SUCCESS_STATUSES + ("Newton_Converged",) and problem is None
        if problem is not None:
            status = f"{status} ({problem})"
        elapsed = time.perf_counter() - t0
        return self.judged(config, w, p, status, iterations, elapsed, success)

    def judged(self, config, w, p, status, iterations, elapsed, success) -> StrideResult:
        from .stride_check import judge_stride

        tr = self.transcription
        vals = tr.layout.unpack(w)
        params = {n: vals[n] for n in tr.unknowns}
        trajectory, t_start = [], 0.0
        for (tau, states), phase, Tp in zip(tr.trajectory(w, p), STRIDE_PHASES,
                                            vals["durations"]):
            trajectory.append(StridePhaseTrajectory(phase.name, t_start + tau * Tp, states))
            t_start += Tp
        error = np.asarray(tr.error(w, p)).ravel()
        result = stride_result(config, self.method, params, vals["durations"], error,
                               trajectory, status, iterations, elapsed, warm={"x": w})
        return judge_stride(result, success=success,
                            return_map=lambda: self.return_map(w, p))

    def return_map(self, w, p) -> np.ndarray:
        """``M = dz_end / dz0`` of the collocated stride map on the section ``yd = 0`` of
        right single stance, ``z = (x - f_r, xd, y[, fd_r])``, at the stride ``w``
        (stiffness and touchdown COP speeds fixed).

        The implicit-function theorem on the collocation and event rows (the square system
        without its periodicity rows): ``dW/dz0 = -R_W^{-1} R_z0`` over the durations and
        collocation states ``W``, then ``M = E_z0 + E_W dW/dz0``. ``z0`` is the apex
        offset (an unknown of the stride system) and the apex speed, height and COP speed
        (its parameters 0, 1, 5). The same map as the shooting baseline's finite
        differences (:func:`~slipcop_ocp.stride_shooting.stride_return_map`), to the
        discretisation error, at the cost of one sparse LU (tests/test_stride.py).
        """
        import scipy.sparse as sp
        from scipy.sparse.linalg import splu

        tr = self.transcription
        w, p = np.asarray(w, float), np.asarray(p, float)
        sys_ = tr.newton_system
        sys_.evaluate(w, p)
        J = sp.csc_matrix(sys_.jacobian())
        G_p = np.asarray(tr.parameter_jacobian(w, p).full())
        _, E_w, E_p = (np.asarray(o.full()) if hasattr(o, "full") else np.asarray(o)
                       for o in tr.end_section(w, p))
        n = E_w.shape[0]
        ia = int(tr.layout.indices("apex_offset"))
        p_cols = [0, 1, 5][:n - 1]
        R = J[tr.map_rows]
        W = tr.map_unknowns
        R_W = R[:, W].tocsc()
        R_z = np.column_stack([R[:, [ia]].toarray().ravel(), G_p[tr.map_rows][:, p_cols]])
        dW = -splu(R_W).solve(R_z)
        E_z = np.column_stack([E_w[:, ia], E_p[:, p_cols]])
        return E_z + E_w[:, W] @ dW

    def jacobian_rank(self, w, config: Config) -> tuple:
        """``(rank, rows)`` of the equality Jacobian at ``w`` (the count check)."""
        sys_ = self.transcription.newton_system
        sys_.evaluate(np.asarray(w, float), stride_parameters(config))
        J = sys_.jacobian().toarray()
        return int(np.linalg.matrix_rank(J)), J.shape[0]


def solve_stride(config: Config, warm_start: dict | None = None,
                 solver: StrideSolver | None = None) -> StrideResult:
    """Solve the stride gait of a config by collocation, then judge it."""
    solver = solver or StrideSolver(config)
    return solver.solve(config, warm_start=warm_start)


def load_stride_result(path) -> StrideResult:
    """Read a saved stride (``solution.json`` with ``period: "stride"`` and its
    ``trajectory.csv``, phases 1..5)."""
    from pathlib import Path

    from .result import CSV_COLUMNS, read_solution

    path = Path(path)
    if path.is_dir():
        path = path / "solution.json"
    data = read_solution(path)  # checked against the schema
    trajectory = []
    csv = path.parent / "trajectory.csv"
    if csv.exists():
        table = np.atleast_2d(np.loadtxt(csv, delimiter=",", skiprows=1))
        for ip, ph in enumerate(STRIDE_PHASES):
            rows = table[table[:, 1] == ip + 1]
            cols = [CSV_COLUMNS.index(n) for n in ph.state_names]
            trajectory.append(StridePhaseTrajectory(ph.name, rows[:, 0], rows[:, cols]))
    return StrideResult.from_json(data, trajectory)


def with_legs(config: Config, **left) -> Config:
    """A copy of ``config`` with ``legs.left`` keys replaced (validated)."""
    from .config import from_dict

    raw = to_dict(config)
    raw["legs"]["left"].update(left)
    return from_dict(raw, source=config.source)


__all__ = ["IMPOSED", "STRIDE_PARAMETERS", "StrideResult", "StrideSolver", "StrideStructure",
           "load_stride_result",
           "StrideTranscription", "doubled_step", "solve_stride", "step_config",
           "stride_error", "stride_intervals", "stride_parameters", "stride_unknowns",
           "with_legs"]
