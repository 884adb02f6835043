"""Region maps (issue 19, ``slipcop-ocp regions``): where the gaits of a config's branch
exist and where they are stable in a plane of two config keys.

- :mod:`~slipcop_ocp.regions.lines`: the lines (one-parameter branches) and the curves of
  special points followed from their located points;
- :mod:`~slipcop_ocp.regions.cells`: the classification of a point of the plane from the
  curves and the lines, and the direct solve that checks it;
- :mod:`~slipcop_ocp.regions.map`: :func:`regions` and its :class:`RegionMap`;
- :mod:`~slipcop_ocp.regions.table` and :mod:`~slipcop_ocp.regions.figure`: its files.
"""

from .cells import CurvePath, LinePath, classify
from .map import CELLS, N_LINES, RegionMap, default_range, regions

__all__ = ["CELLS", "CurvePath", "LinePath", "N_LINES", "RegionMap", "classify",
           "default_range", "regions"]
