"""Two-parameter continuation of special points (issue 19): curves of folds, of period
doublings, of Neimark-Sacker points and of +1 symmetry breakings.

- :mod:`~slipcop_ocp.codim2.pair`: two config keys as parameters (:class:`ParameterPair`);
- :mod:`~slipcop_ocp.codim2.fold`: the minimally extended system of a test matrix as a
  problem of the arclength engine (:class:`CurveProblem`, :class:`FoldCurveProblem`);
- :mod:`~slipcop_ocp.codim2.twisted`: the twisted map matrix, singular at a multiplier -1
  of a periodic cycle (the test matrix of a period doubling);
- :mod:`~slipcop_ocp.codim2.neimark_sacker`: the doubled twisted map matrix, with a
  two-dimensional kernel at a pair of multipliers on the unit circle;
- :mod:`~slipcop_ocp.codim2.held_step`: the symmetry-reduced full step (apex offset held
  at 0), the base system of a curve of +1 symmetry breakings;
- :mod:`~slipcop_ocp.codim2.boundary`: :func:`boundary` (``slipcop-ocp boundary``), its
  result and figure.
"""

from .fold import CurveProblem, FoldCurveProblem, curve_functions
from .pair import ParameterPair

__all__ = ["CurveProblem", "FoldCurveProblem", "ParameterPair", "curve_functions"]
