"""Independent check of a gait: event-driven re-simulation of its step.

The gait's apex state and parameters (stiffness, COP speeds) are integrated by
:func:`slipcop_ocp.simulate.simulate_step` (DOP853, events located by the
integrator), independently of how the gait was found. Recorded:

- ``periodicity_residual``: max |component| of the five-component apex error after
  the simulated step;
- ``max_state_error``: largest difference between the method's trajectory and the
  simulated one at the method's own nodes (each phase compared from its own start);
- ``phase_durations``: the simulated ones, and ``duration_error``, the largest
  difference from the method's;
- ``passed``: ``periodicity_residual <= periodicity_tolerance`` and
  ``duration_error <= duration_tolerance`` (``verification.*`` of the config;
  defaults 1e-6 and 1e-5).

:func:`verify_saved` re-runs the check on saved results (``slipcop-ocp verify``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .config import VerificationConfig
from .gait import PERIODICITY_COMPONENTS, GaitConditions
from .simulate import simulate_step


def conditions_of(result) -> GaitConditions:
    return GaitConditions(result.model, result.mu, result.apex_speed, result.apex_height,
                          result.touchdown_angle_rad)


def tolerances_of(result) -> VerificationConfig:
    raw = (result.config or {}).get("verification") or {}
    return VerificationConfig(**raw)


def verify(result, tolerances: VerificationConfig | None = None) -> dict:
    """Re-simulate a :class:`~slipcop_ocp.result.GaitResult` and judge it.

    Returns
    -------
    dict
        The ``verification`` object of ``solution.json`` (see the module docstring),
        with a human-readable ``message``.
    """
    tol = tolerances or tolerances_of(result)
    sim = simulate_step(conditions_of(result), result.stiffness, result.cop_speed_apex,
                        result.cop_speed_touchdown, rtol=tol.rtol, atol=tol.atol)
    out = {"periodicity_tolerance": tol.periodicity_tolerance,
           "duration_tolerance": tol.duration_tolerance, "rtol": tol.rtol}
    if not sim.ok:
        out.update(passed=False, periodicity_residual=None, max_state_error=None,
                   phase_durations=sim.phase_durations, duration_error=None,
                   periodicity_error=None,
                   message=f"re-simulation is not a walking step: {sim.status}")
        return out
    residual = float(np.max(np.abs(sim.periodicity_error)))
    duration_error = float(np.max(np.abs(np.subtract(sim.phase_durations,
                                                     result.phase_durations))))
    state_error = _max_state_error(result.trajectory, sim)
    passed = residual <= tol.periodicity_tolerance and duration_error <= tol.duration_tolerance
    if passed:
        message = (f"passed: periodicity residual {residual:.2e} <= "
                   f"{tol.periodicity_tolerance:.0e}, phase durations within "
                   f"{duration_error:.2e} <= {tol.duration_tolerance:.0e}")
    else:
        bad = []
        if residual > tol.periodicity_tolerance:
            bad.append(f"periodicity residual {residual:.3e} > {tol.periodicity_tolerance:.0e} "
                       "(the re-simulated step does not return to its apex)")
        if duration_error > tol.duration_tolerance:
            bad.append(f"phase durations differ by {duration_error:.3e} > "
                       f"{tol.duration_tolerance:.0e}")
        message = "failed: " + "; ".join(bad)
    out.update(passed=bool(passed), periodicity_residual=residual,
               periodicity_error=sim.periodicity_error.tolist(), max_state_error=state_error,
               phase_durations=sim.phase_durations, duration_error=duration_error,
               message=message)
    return out


def _max_state_error(trajectory, sim) -> float | None:
    if not trajectory:
        return None
    worst = 0.0
    for pt, ps in zip(trajectory, sim.phases):
        if len(pt.t) == 0:
            continue
        t_rel = pt.t - pt.t[0]
        t_sim = np.clip(ps.t[0] + t_rel, ps.t[0], ps.t[-1])
        worst = max(worst, float(np.max(np.abs(ps.sample(t_sim) - pt.states))))
    return worst


def saved_results(path) -> list:
    """``solution.json`` files at ``path``: the file itself, the one in a run folder, or
    every one below a folder (recursively, e.g. a sweep's ``gaits/``), sorted."""
    path = Path(path)
    if path.is_file():
        return [path]
    if (path / "solution.json").is_file():
        return [path / "solution.json"]
    return sorted(path.rglob("solution.json")) if path.is_dir() else []


def verify_saved(path) -> tuple:
    """Load a saved result and re-run :func:`verify` on it (its own recorded tolerances).

    Returns
    -------
    (GaitResult, dict)
        The result as saved and the fresh verification.

    Raises
    ------
    slipcop_ocp.result.ResultFileError
        The file is missing, empty, truncated, not a JSON object, of an unknown
        ``schema_version`` or not matching the schema (``slipcop-ocp verify`` reports it
        and goes on with the next file; exit code 2).
    """
    from .result import load_result

    result = load_result(path)
    if not all(np.isfinite(np.asarray(result.phase_durations, float))):
        return result, {"passed": False, "message": "failed: the saved phase durations are "
                        "not finite (a failed solve)"}
    return result, verify(result)


def verification_report(result, ver: dict) -> str:
    """The figures of a verification, one per line, for the command line."""
    mu = "" if result.mu is None else f" mu={result.mu}"
    lines = [f"{result.method} {result.model}{mu} apex_speed={result.apex_speed:g} "
             f"apex_height={result.apex_height:g} k={result.stiffness:.10g} "
             f"fd_apex={result.cop_speed_apex:.10g} "
             f"fd_touchdown={result.cop_speed_touchdown:.10g} (saved status: {result.status})"]

    def fig(name, value, fmt=".3e"):
        if value is not None:
            lines.append(f"  {name:<22s} {value:{fmt}}")

    fig("periodicity residual", ver.get("periodicity_residual"))
    if ver.get("periodicity_error") is not None:
        lines.append("  apex error             " + " ".join(
            f"{n}={v:+.2e}" for n, v in zip(PERIODICITY_COMPONENTS, ver["periodicity_error"])))
    fig("max state error", ver.get("max_state_error"))
    fig("duration error", ver.get("duration_error"))
    if ver.get("phase_durations"):
        lines.append("  phase durations        " + ", ".join(
            f"{v:.9f}" for v in ver["phase_durations"]) + " (simulated)")
    lines.append(f"  {ver['message']}")
    return "\n".join(lines)
