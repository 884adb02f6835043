"""Transitional: the stride's old names, each forwarding to the one verification and judge.

The stride's own re-simulation, judge and trivial-multiplier rule are gone: any cycle is
verified by :func:`slipcop_ocp.verify.verify`, judged by :func:`slipcop_ocp.judge.judge`,
and its trivial multipliers are :func:`slipcop_ocp.stability.trivial_multipliers`. The
names below stay only until their last importers (``stride.py``, ``stride_shooting.py``,
``stride_branches.py``, of other owners) call those; then this module is deleted.
"""

from __future__ import annotations

from .judge import judge
from .stability import equal_cop_speeds, trivial_multipliers
from .stride_shooting import stride_return_map


def judge_stride(result, success: bool, return_map=None):
    """``judge(result, success, return_map)``, the map defaulting to the shooting
    baseline's finite differences of its DOP853 stride (:func:`stride_return_map`)."""
    return judge(result, success, return_map or (lambda: stride_return_map(result)))


def stride_trivial_multipliers(model: str, mu, equal_legs: bool,
                               equal_cop_speeds: bool = False) -> tuple:
    """``trivial_multipliers(model, mu, "stride", equal_legs, equal_cop_speeds)``."""
    return trivial_multipliers(model, mu, "stride", equal_legs, equal_cop_speeds)


__all__ = ["equal_cop_speeds", "judge_stride", "stride_trivial_multipliers"]
