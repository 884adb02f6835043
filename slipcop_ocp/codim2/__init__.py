"""Two-parameter continuation of special points (issue 19): curves of folds.

- :mod:`~slipcop_ocp.codim2.pair`: two config keys as parameters (:class:`ParameterPair`);
- :mod:`~slipcop_ocp.codim2.fold`: the minimally extended fold system as a problem of the
  arclength engine (:class:`FoldCurveProblem`);
- :mod:`~slipcop_ocp.codim2.boundary`: :func:`boundary` (``slipcop-ocp boundary``), its
  result and figure.
"""

from .fold import FoldCurveProblem, fold_functions
from .pair import ParameterPair

__all__ = ["FoldCurveProblem", "ParameterPair", "fold_functions"]
