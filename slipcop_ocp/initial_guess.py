"""The default initial guess: a short event-driven simulation of the step.

A zero guess is useless (``L = 0`` gives NaN). Instead the step is simulated from
the apex with guessed parameters, and the collocation variables are sampled from
that trajectory; the phase durations are the simulated ones. Parameters:

- stiffness: the config's ``stiffness.guess``; if null, the bounds are scanned by
  simulation and the lowest stiffness at which ``x - f_l`` at the next apex changes
  sign is taken (the low-stiffness branch);
- touchdown COP speed: the config's guess; if null, the right COP speed at lift-off
  (reversibility makes the two equal on a symmetric gait), found by a few
  fixed-point passes of the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .gait import GaitConditions, liftoff_reset, touchdown_reset, touchdown_trig
from .simulate import StepSimulation, simulate_step

GUESS_RTOL = 1e-8
SCAN_POINTS = 24
FIXED_POINT_PASSES = 4


@dataclass
class GuessParameters:
    stiffness: float
    cop_speed_apex: float
    cop_speed_touchdown: float
    simulation: StepSimulation


def _liftoff_cop_speed(sim: StepSimulation) -> float | None:
    if len(sim.phases) < 2 or sim.phases[1].phase.name != "double_stance":
        return None
    return float(sim.phases[1].states[-1][5])


def _simulate(cond, k, fd_apex, fd_td_guess):
    """Simulate, updating the touchdown COP speed towards its symmetric value."""
    fd_td = fd_apex if fd_td_guess is None else fd_td_guess
    sim = simulate_step(cond, k, fd_apex, fd_td, rtol=GUESS_RTOL, atol=1e-10)
    if cond.cop_moves and fd_td_guess is None and cond.mu_value != 0:
        for _ in range(FIXED_POINT_PASSES):
            lo_speed = _liftoff_cop_speed(sim)
            if lo_speed is None or lo_speed <= 0:
                break
            fd_td = lo_speed
            sim = simulate_step(cond, k, fd_apex, fd_td, rtol=GUESS_RTOL, atol=1e-10)
    return fd_td, sim


def guess_parameters(cond: GaitConditions, stiffness_guess, stiffness_bounds, fd_apex,
                     fd_td_guess=None) -> GuessParameters:
    """Choose guess parameters and simulate the step with them (see module docstring)."""
    if stiffness_guess is not None:
        fd_td, sim = _simulate(cond, stiffness_guess, fd_apex, fd_td_guess)
        return GuessParameters(stiffness_guess, fd_apex, fd_td, sim)
    ks = np.geomspace(stiffness_bounds[0], stiffness_bounds[1], SCAN_POINTS)
    scanned = []
    for k in ks:
        fd_td, sim = _simulate(cond, float(k), fd_apex, fd_td_guess)
        residual = sim.periodicity_error[1] if sim.ok else np.nan
        scanned.append((float(k), fd_td, sim, residual))
    for a, b in zip(scanned, scanned[1:]):
        if np.isfinite(a[3]) and np.isfinite(b[3]) and np.sign(a[3]) != np.sign(b[3]):
            # linear interpolation of the sign change, then one more simulation
            k = a[0] - a[3] * (b[0] - a[0]) / (b[3] - a[3])
            fd_td, sim = _simulate(cond, k, fd_apex, fd_td_guess)
            if sim.ok:
                return GuessParameters(k, fd_apex, fd_td, sim)
            return GuessParameters(a[0], fd_apex, a[1], a[2])
    ok = [s for s in scanned if np.isfinite(s[3])]
    best = min(ok, key=lambda s: abs(s[3])) if ok else scanned[len(scanned) // 2]
    return GuessParameters(best[0], fd_apex, best[1], best[2])


def phase_sampler(sim: StepSimulation, cond: GaitConditions, cop_speed_touchdown: float,
                  durations_fallback=(0.25, 0.4, 0.25)):
    """``sample(ip, tau) -> states`` from a simulation (complete or not).

    A phase the simulation did not reach is filled with the reset of the last
    simulated state held constant, so that the guess is finite everywhere.
    """
    phases = list(sim.phases)
    sin_td, cos_td = touchdown_trig(cond.touchdown_angle_rad)
    last = phases[-1].states[-1]
    held = []
    for ip in range(len(phases), 3):
        last = (touchdown_reset(last, sin_td, cos_td, cop_speed_touchdown) if ip == 1
                else liftoff_reset(last))
        held.append(np.asarray(last, float))

    def sample(ip, tau):
        tau = np.asarray(tau, float)
        if ip < len(phases):
            ph = phases[ip]
            t = ph.t[0] + tau * ph.duration
            return ph.sample(np.clip(t, ph.t[0], ph.t[-1]))
        return np.repeat(held[ip - len(phases)][None, :], len(tau), axis=0)

    durations = [p.duration for p in phases] + list(durations_fallback[len(phases):])
    return sample, durations
