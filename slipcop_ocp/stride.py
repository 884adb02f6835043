"""Transitional names of the stride (issue 17): a stride is ``cycle.steps(2)`` of the one
collocation solver (:class:`slipcop_ocp.solver.GaitSolver`). This module goes once its
last importers (the stride shooting, verification and branches, being merged into the
one stack) have moved."""

from __future__ import annotations

from . import cycle as cyc
from .cold_start import symmetric_step_config as step_config
from .config import Config, with_legs
from .judge import gait_result
from .problem import structure_of
from .result import GaitResult as StrideResult
from .result import PhaseTrajectory as StridePhaseTrajectory
from .result import load_result as load_stride_result
from .solver import GaitSolver, nlp_parameters, transcription_structure
from .transcription import APEX_OFFSET_BOUNDS

STRIDE_PARAMETERS = ("apex_speed", "apex_height", "touchdown_angle_r", "touchdown_angle_l",
                     "stiffness_scale", "cop_speed_apex")

__all__ = ["APEX_OFFSET_BOUNDS", "StridePhaseTrajectory", "StrideResult", "StrideSolver",
           "check_square", "load_stride_result", "solve_stride", "step_config",
           "stride_error", "stride_parameters", "stride_result", "stride_structure",
           "stride_unknowns", "with_legs"]


def StrideSolver(config: Config, unequal_rows: bool = False) -> GaitSolver:  # noqa: N802
    return GaitSolver(config, cyc.steps(2), xd_row=unequal_rows)


def solve_stride(config: Config, warm_start=None, solver=None):
    solver = solver or StrideSolver(config)
    return solver.solve(config, warm_start=warm_start)


def stride_structure(config: Config):
    return transcription_structure(config, cyc.steps(2))


def check_square(config: Config) -> None:
    if not structure_of(config).square:
        raise ValueError(f"cop.selection {config.cop.selection!r} leaves the apex COP speed "
                         "free; the stride problem (unequal legs) needs it fixed: use "
                         "fixed_apex_speed or apex_speed_fraction")


def stride_unknowns(model: str) -> tuple:
    if model == "slip":
        return ("stiffness", "apex_offset")
    return ("stiffness", "apex_offset", "cop_speed_touchdown_left",
            "cop_speed_touchdown_right")


def stride_error(end, xd0, y0, a, fd0) -> list:
    return cyc.periodicity_error(end, a, xd0, y0, fd0)


def stride_parameters(config: Config, blend: float = 1.0):
    import numpy as np

    th_r, th_l = config.touchdown_angle_rad, config.left_touchdown_angle_rad
    scale = config.legs.left.stiffness_scale
    from .problem import cop_apex_bounds

    fd0 = cop_apex_bounds(config)[0]
    return np.array([config.apex.speed, config.apex.height, th_r, th_r + blend * (th_l - th_r),
                     1.0 + blend * (scale - 1.0), fd0], float)


def stride_result(config, method, params, durations, error, trajectory, status, iterations,
                  elapsed, warm=None):
    from .problem import cop_apex_bounds

    return gait_result(
        config, method, stiffness=params["stiffness"],
        cop_speed_apex=cop_apex_bounds(config)[0],
        cop_speed_touchdown=params.get("cop_speed_touchdown_left", 0.0),
        cop_speed_touchdown_right=params.get("cop_speed_touchdown_right", 0.0),
        phase_durations=durations, periodicity_error=error, trajectory=trajectory,
        solver_status=status, iterations=iterations, solve_time_s=elapsed, warm_start=warm,
        period="stride", apex_offset=params["apex_offset"])


del nlp_parameters
