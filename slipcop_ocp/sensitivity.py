"""Kept only so that ``from slipcop_ocp.sensitivity import ...`` still works: the step
with sensitivities is :func:`slipcop_ocp.simulate.simulate_step` (``sensitivities=True``),
also importable as :func:`slipcop_ocp.simulate.simulate_step_sensitivity`."""

from .simulate import simulate_step_sensitivity

__all__ = ["simulate_step_sensitivity"]
