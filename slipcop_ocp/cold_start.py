"""Cold starts of the collocated cycles: the default guesses and the Newton paths to a gait.

- **The half step** starts from a short event-driven simulation of the step
  (:mod:`slipcop_ocp.initial_guess`), sampled into the collocation variables.
- **A periodic cycle** starts from the symmetric step gait of the same conditions with
  equal legs (solved by the half step), completed to its full step and repeated over the
  cycle's steps, each shifted by the step length (an exact root at equal legs and apex
  offset 0). Then, by Newton on the square system (:meth:`GaitSolver.newton`):

  - with unequal legs (a stride), a **homotopy** from equal legs to the configured left
    leg: its stiffness scale and touchdown angle are blended linearly (``blend`` 0 -> 1),
    the step doubled on success and halved on failure down to
    :data:`HOMOTOPY_MIN_STEP`; each step predicted by the secant of the last two;
  - for the full step with a starting apex offset ``a0 != 0``
    (``gait.apex_offset_guess``), a **held offset** stage: with ``a = a0`` fixed and the
    ``y = y0`` row left out, Newton finds the stiffness (and COP speed) that returns the
    apex offset, then all of it is released. From the symmetric gait with only the
    offset moved, Newton is drawn back to the symmetric root; the held stage starts the
    full system near the asymmetric one (at apex speed 0.366, height 0.986, theta0 76.33
    deg, SLIP: ``a0 = -0.04`` gives ``k = 41.81`` held, then the gait ``a = -0.0372``,
    ``k = 41.557``; the symmetric gait there has ``k = 37.715``).

  Where Newton fails, IPOPT solves the cycle from the last point (the solver's job).
All quantities are non-dimensional.
"""

from __future__ import annotations

import numpy as np

from . import cycle as cyc
from .config import Config, from_dict, to_dict
from .initial_guess import guess_parameters, phase_sampler
from .newton import NEWTON_MAX_ITER, NEWTON_SUCCESS, NEWTON_TOLERANCE, SparseSystem
from .problem import apex_cop_speed_guess, conditions_of, cop_touchdown_bounds
from .transcription import completion_structure

HOMOTOPY_MIN_STEP = 1.0 / 64

__all__ = ["HOMOTOPY_MIN_STEP", "default_guess", "half_step_guess", "periodic",
           "repeated_step", "symmetric_step_config"]


def symmetric_step_config(config: Config) -> Config:
    """The config with equal legs (the left leg as the right) and the symmetric half step."""
    raw = to_dict(config)
    raw["legs"] = {}
    raw.setdefault("gait", {})["cycle"] = "symmetric_step"
    raw["gait"]["apex_offset_guess"] = 0.0
    return from_dict(raw, source=config.source)


def half_step_guess(solver, config: Config) -> np.ndarray:
    """Decision vector of the half step from a simulation of the step."""
    cond = conditions_of(config)
    gp = guess_parameters(cond, config.stiffness.guess,
                          (config.stiffness.lower, config.stiffness.upper),
                          apex_cop_speed_guess(config), config.cop.touchdown_speed_guess,
                          cop_touchdown_bounds(config))
    sample, durations = phase_sampler(gp.simulation, cond, gp.cop_speed_touchdown)

    def half(ip, tau):  # the half step covers the first half of double stance
        return sample(ip, np.asarray(tau) if ip == 0 else np.asarray(tau) / 2)

    return solver.transcription.guess_from_states(
        half, [durations[0], durations[1] / 2],
        {"stiffness": gp.stiffness, "cop_speed_apex": gp.cop_speed_apex,
         "cop_speed_touchdown": gp.cop_speed_touchdown})


def repeated_step(step_sampler, step_durations, n: int) -> tuple:
    """``(sample(ip, tau), durations)`` of ``n`` copies of a symmetric full step, the
    ``j``-th shifted by ``j`` step lengths (legs alternating), over the segments of
    ``cycle.steps(n)``: the single stance between two steps is the end of one step and
    the start of the next."""
    T1, T2, T3 = step_durations
    D = float(step_sampler(2, [1.0])[0, 0])  # the step length: the next apex is above f_l

    def shifted(ip_step, tau, j):
        out = np.array(step_sampler(ip_step, tau), float)
        out[:, 0] += j * D
        out[:, 4::2] += j * D  # the COP positions, not their speeds
        return out

    def sample(ip, tau):
        tau = np.atleast_1d(np.asarray(tau, float))
        j, odd = divmod(ip, 2)
        if ip == 0:
            return shifted(0, tau, 0)
        if odd:
            return shifted(1, tau, j)
        if ip == 2 * n:
            return shifted(2, tau, n - 1)
        t = tau * (T3 + T1)
        out = np.empty((len(tau), 6))
        first = t <= T3
        out[first] = shifted(2, t[first] / T3, j - 1)
        out[~first] = shifted(0, (t[~first] - T3) / T1, j)
        return out

    return sample, [T1, T2] + [T3 + T1, T2] * (n - 1) + [T3]


def _step_solver(solver, step_cfg: Config):
    """The half-step solver of a symmetric step config, built on first use and kept by
    the solver: every cold start (a sweep's seeds, a branch's fallbacks) begins with one,
    and a new NLP per cold start would be a build inside the loop."""
    # the solver module imports this one; the class is the solver's own type
    key = (repr(step_cfg.transcription), step_cfg.model, step_cfg.mu,
           step_cfg.cop.selection, repr(step_cfg.solver))
    if key not in solver.step_solvers:
        # a full-step solver's own map rows are those its half step completes to
        own = completion_structure(solver.structure) == solver.structure
        solver.step_solvers[key] = type(solver)(
            step_cfg, cyc.half_step(), completion=solver.cycle_map if own else None)
    return solver.step_solvers[key]


def repeated_step_guess(solver, config: Config, step=None):
    """``(w0, step gait)``: the symmetric step gait of the config's conditions repeated over
    the solver's cycle (``step``: that gait, if already solved), or ``(None, gait)`` if
    the step gait failed."""
    step_cfg = symmetric_step_config(config)
    step_solver = _step_solver(solver, step_cfg)
    step = step_solver.solve(step_cfg) if step is None else step
    if not step.converged:
        return None, step
    w = step.warm_start["x"]
    sample, durations = step_solver.transcription.full_step_sampler(
        w, step_solver.parameters(step_cfg))
    sample, durations = repeated_step(sample, durations, solver.cycle.n_steps)
    scalars = {"stiffness": step.stiffness, "apex_offset": 0.0,
               "cop_speed_apex": step.cop_speed_apex}
    for name in cyc.touchdown_speed_names(solver.cycle):
        scalars[name] = step.cop_speed_touchdown
    return solver.transcription.guess_from_states(sample, durations, scalars), step


def default_guess(solver, config: Config) -> np.ndarray:
    """The decision vector a cold IPOPT solve starts from."""
    if not solver.structure.periodic:
        return half_step_guess(solver, config)
    w0, step = repeated_step_guess(solver, config)
    if w0 is None:
        raise RuntimeError(f"the symmetric step gait (the cold start of the "
                           f"{solver.cycle.name}) failed: {step.failure}")
    return _with_offset(solver, config, w0)


def _with_offset(solver, config, w0):
    w0 = np.array(w0, float)
    if "apex_offset" in solver.transcription.scalars:
        w0[int(solver.transcription.layout.indices("apex_offset"))] = \
            config.gait.apex_offset_guess
    return w0


def periodic(solver, config: Config, p, lbx, ubx) -> tuple:
    """A cold start of a periodic cycle by Newton: ``(w, status, iterations, start)``;
    ``w`` is None (and ``start`` the point IPOPT should start from) if Newton did not
    reach a gait."""
    w0, step = repeated_step_guess(solver, config)
    if w0 is None:
        return None, f"step gait failed ({step.failure})", 0, None
    w0 = _with_offset(solver, config, w0)
    if solver.cycle.per_leg and config.stride:
        if config.left_mu != config.mu:  # the COP mode is not blended: IPOPT
            return None, "homotopy: COP modes differ", 0, w0
        return homotopy(solver, config, w0, lbx, ubx)
    iterations = 0
    if config.gait.apex_offset_guess != 0.0 and "apex_offset" in solver.transcription.scalars:
        w_held, it = held_offset(solver, w0, p, lbx, ubx)
        iterations += it
        w0 = w0 if w_held is None else w_held
    w, status, it = solver.newton(w0, p, lbx, ubx)
    return w, status, iterations + it, w0


def held_offset(solver, w0, p, lbx, ubx) -> tuple:
    """Newton with the apex offset held and the ``y = y0`` row left out:
    ``(w or None, iterations)``."""
    tr = solver.transcription
    function, free, fixed = tr.held(("apex_offset",), ("periodic.y",))
    system = SparseSystem(function)
    w = np.clip(np.asarray(w0, float), lbx, ubx)
    res = system.newton(w[free], w[fixed], p, tol=NEWTON_TOLERANCE, max_iter=NEWTON_MAX_ITER)
    if not res.converged:
        return None, res.iterations
    w[free] = res.u
    return w, res.iterations


def homotopy(solver, config: Config, w0, lbx, ubx) -> tuple:
    """Newton along ``blend`` from 0 (equal legs, ``w0`` a root) to 1 (the config):
    ``(w, status, iterations, start)``."""
    w, status, iterations = solver.newton(w0, solver.parameters(config, 0.0), lbx, ubx)
    if w is None:  # singular at equal legs (SLIP_COP mu = 1): the repeated step is a root
        w = np.asarray(w0, float)  # to the interpolation error; march from it
    blend, step, prev = 0.0, 1.0, None
    while blend < 1.0:
        target = min(1.0, blend + step)
        guess = w if prev is None else w + (w - prev[1]) * (target - blend) / (
            blend - prev[0])
        w_new, _, it = solver.newton(guess, solver.parameters(config, target), lbx, ubx)
        iterations += it
        if w_new is not None:
            prev, w, blend = (blend, w), w_new, target
            step = min(1.0, step * 2)
            continue
        step /= 2
        if step < HOMOTOPY_MIN_STEP:
            return None, f"homotopy stalled at blend {blend:.4f}", iterations, w
    return w, NEWTON_SUCCESS, iterations, w
