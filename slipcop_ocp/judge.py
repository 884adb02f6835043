"""The judge: a method's gait -> a result whose status can be trusted, and its one builder.

Every method (collocation, shooting) and every cycle (step, step with a free apex offset,
stride, n steps) hands :func:`judge` a :class:`GaitResult` with its own five-component
apex error (``periodicity_error``) and, optionally, its own Jacobian of the cycle's
return map. The judge, in order of cost:

1. rejects a result that is not finite or whose solver did not succeed;
2. rejects a result whose own apex error exceeds :data:`METHOD_ERROR_TOLERANCE` (a root
   of the method's equations that is not a cycle of the gait costs nothing more);
3. re-simulates the cycle independently (:func:`slipcop_ocp.verify.verify`) and rejects
   what does not return to its apex;
4. for a converged gait: Floquet multipliers (from the method's return-map Jacobian, or,
   for a step of equal legs, from the variational equations when the method has none),
   with the trivial multipliers of the cycle and its legs excluded from ``stable``
   (:func:`slipcop_ocp.stability.result_trivial_multipliers`); then the metrics: the
   step's gait metrics (:func:`slipcop_ocp.metrics.gait_metrics`) for a one-step result
   of equal legs, the per-leg metrics and symmetry indices
   (:func:`slipcop_ocp.leg_asymmetry.leg_metrics`, merged into ``legs``) for a stride with the
   ``legs`` block.

``judge_time_s`` records the time of all of it.
"""

from __future__ import annotations

import time

import numpy as np

from .config import Config, to_dict
from .leg_asymmetry import leg_metrics
from .metrics import gait_metrics
from .result import GaitResult
from .stability import floquet, result_trivial_multipliers, return_map_jacobian
from .verify import verify

# Largest |component| of a method's own five-component apex error for its gait to be
# re-simulated at all: 100x the verification's integration tolerance (rtol 1e-10), far
# below the verification's own threshold (1e-6), and far above the collocation's
# discretisation error at the default transcription (about 1e-11).
METHOD_ERROR_TOLERANCE = 1e-8


def gait_result(config: Config, method: str, *, stiffness, cop_speed_apex, cop_speed_touchdown,
                phase_durations, periodicity_error, trajectory, solver_status, iterations,
                solve_time_s, warm_start=None, period: str = "step", apex_offset=0.0,
                cop_speed_touchdown_right=None) -> GaitResult:
    """The one builder of a (not yet judged) result, for every method and every cycle.

    Parameters
    ----------
    period : str
        The cycle the gait is periodic over (:func:`slipcop_ocp.cycle.period_name`): its
        ``phase_durations`` has one entry per segment.
    apex_offset : float
        ``x - f`` at the starting apex (0 for the symmetric step).
    cop_speed_touchdown, cop_speed_touchdown_right : float
        The touchdown COP speed of the left leg, and of the right leg when the cycle has
        both legs touch down (default: the left's).

    A result with per-leg parameters (unequal legs, or a cycle of more than one step)
    carries the ``legs`` block (right and left stiffness, mu, touchdown angle and COP
    speed, the stiffness scale and the apex offset).
    """
    c = config
    cop = c.model == "slip_cop"
    b_l = float(cop_speed_touchdown)
    b_r = b_l if cop_speed_touchdown_right is None else float(cop_speed_touchdown_right)
    legs = None
    if c.stride or period != "step":
        scale = c.legs.left.stiffness_scale
        legs = {"stiffness_scale": scale, "apex_offset": float(apex_offset),
                "right": {"stiffness": float(stiffness), "mu": c.mu,
                          "touchdown_angle_rad": c.touchdown_angle_rad,
                          "cop_speed_touchdown": b_r if cop else 0.0},
                "left": {"stiffness": float(scale * stiffness), "mu": c.left_mu,
                         "touchdown_angle_rad": c.left_touchdown_angle_rad,
                         "cop_speed_touchdown": b_l if cop else 0.0}}
    return GaitResult(
        model=c.model, mu=c.mu, method=method, status="failed",
        solver_status=solver_status, iterations=int(iterations), solve_time_s=solve_time_s,
        apex_speed=c.apex.speed, apex_height=c.apex.height,
        touchdown_angle_rad=c.touchdown_angle_rad, stiffness=float(stiffness),
        cop_speed_apex=float(cop_speed_apex) if cop else 0.0,
        cop_speed_touchdown=b_l if cop else 0.0,
        phase_durations=[float(v) for v in phase_durations],
        periodicity_error=[float(v) for v in periodicity_error],
        cop_bounds=list(c.cop_bounds) if cop else [0.0, 0.0],
        config=to_dict(c), trajectory=trajectory, warm_start=warm_start, period=period,
        legs=legs, apex_offset=float(apex_offset))


def judge(result: GaitResult, success: bool, return_map=None) -> GaitResult:
    """Set a result's status: converged only if every check passes (module docstring).

    Parameters
    ----------
    result : GaitResult
        Of any cycle (``result.period``), with or without the ``legs`` block.
    success : bool
        Whether the method's solver reported success.
    return_map : callable, optional
        ``() -> M``, the method's Jacobian of the cycle's return map on the section
        (rows and columns ``(x - f, xd, y[, fd])``, parameters fixed), or None when it
        cannot give one. Without it the variational equations of the step are integrated
        for a one-step result of equal legs; other cycles then get no multipliers
        (``floquet_multipliers`` and ``stable`` stay null).
    """
    t0 = time.perf_counter()
    error = np.asarray(result.periodicity_error, float)
    finite = (np.all(np.isfinite(result.phase_durations)) and np.isfinite(result.stiffness)
              and np.all(np.isfinite(error)))
    result.status = "failed"
    if not finite:
        result.verification = {"passed": False, "message": "not verified: the solution is "
                               "not finite"}
        result.failure = (f"solver: {result.solver_status}" if not success
                          else "solution is not finite")
    elif not success:
        result.verification = {"passed": False, "message": "not verified: the solver did "
                               "not succeed"}
        result.failure = f"solver: {result.solver_status}"
    elif np.max(np.abs(error)) > METHOD_ERROR_TOLERANCE:
        result.verification = {"passed": False, "message": "not verified: the method's own "
                               "apex error is too large"}
        result.failure = (f"{result.method}: apex error {np.max(np.abs(error)):.2e} > "
                          f"{METHOD_ERROR_TOLERANCE:.0e} (not a cycle of the gait)")
    else:
        result.verification = verify(result)
        if not result.verification["passed"]:
            result.failure = f"verification: {result.verification['message']}"
        else:
            result.status, result.failure = "converged", None
            _stability(result, return_map)
            _metrics(result)
    result.judge_time_s = time.perf_counter() - t0
    return result


def _one_step_of_equal_legs(result) -> bool:
    return result.period == "step" and not result.legs


def _stability(result: GaitResult, return_map) -> None:
    """Floquet multipliers and ``stable`` of a verified gait (module docstring, step 4)."""
    if return_map is not None:
        M = return_map()
    elif _one_step_of_equal_legs(result):
        M = return_map_jacobian(result)
    else:
        M = None
    if M is not None:
        result.floquet_multipliers, result.stable = floquet(
            M, result.model, result.mu, result_trivial_multipliers(result))


def _metrics(result: GaitResult) -> None:
    """The metrics of a verified gait: the step's, or per leg with ``legs``."""
    if not result.trajectory:
        return
    if _one_step_of_equal_legs(result):
        result.metrics = gait_metrics(result)
    elif result.legs and result.period == "stride":
        result.legs = {**result.legs, **leg_metrics(result)}


__all__ = ["METHOD_ERROR_TOLERANCE", "gait_result", "judge"]
