"""Branches of gaits by pseudo-arclength continuation (``slipcop-ocp continue``).

The package, by concern (imports flow downwards):

- :mod:`~slipcop_ocp.branches.parameters`: the continuation parameters (config keys) and
  what each moves, by name (:class:`ParameterMap`);
- :mod:`~slipcop_ocp.branches.system`: what a branch problem needs of a collocation
  solver (:class:`BranchSystem`: the square system with ``G_lam``, parameter names, judge,
  fallback), the one place that tells the step's and the stride's solver apart;
- :mod:`~slipcop_ocp.branches.problem`: the one branch problem of a square collocation
  system (:class:`BranchProblem`; :class:`GaitBranchProblem` for steps,
  :class:`StrideBranchProblem` for strides);
- :mod:`~slipcop_ocp.branches.shooting`: the shooting baseline as a branch problem;
- :mod:`~slipcop_ocp.branches.columns` and :mod:`~slipcop_ocp.branches.table`: the one
  column schema of a gait (``branch.csv`` and ``sweep.csv``), :class:`BranchResult` and
  its rows;
- :mod:`~slipcop_ocp.branches.trace`: :func:`trace`, :func:`trace_stride`,
  :func:`trace_stride_conditions`, :func:`follow`, :func:`switch_branch`;
- :mod:`~slipcop_ocp.branches.figure`: :func:`branch_figure`, :func:`branches_figure`,
  :func:`overview_figure`.

Everything listed in ``__all__`` is importable from ``slipcop_ocp.branches``.
"""

from .columns import SCHEMA_VERSION, duration_columns, durations_row, leg_values
from .figure import (
    APEX_OFFSET_FLOOR,
    APEX_OFFSET_LABEL,
    BRANCH_KINDS,
    COP_SPEED_SPAN,
    PARAMETER_LABELS,
    SPECIAL_MARKERS,
    STIFFNESS_LABEL,
    branch_figure,
    branches_figure,
    marker_kind,
    overview_figure,
)
from .parameters import (
    CONTINUATION_PARAMETERS,
    DS_MAX,
    LAM_TOL,
    SCALE_PARAMETER,
    STRIDE_CONTINUATION_PARAMETERS,
    ParameterMap,
)
from .problem import (
    STIFFNESS_SCALE,
    BranchProblem,
    GaitBranchProblem,
    StrideBranchProblem,
)
from .shooting import SHOOTING_STEP_TOL, ShootingBranchProblem
from .system import BranchSystem, branch_system
from .table import BRANCH_COLUMNS, BranchResult, branch_columns, branch_row, write_rows
from .trace import (
    METHODS,
    follow,
    switch_branch,
    to_square_config,
    trace,
    trace_stride,
    trace_stride_conditions,
)

__all__ = ["APEX_OFFSET_FLOOR", "APEX_OFFSET_LABEL", "BRANCH_COLUMNS", "BRANCH_KINDS",
           "COP_SPEED_SPAN", "BranchProblem",
           "BranchResult", "BranchSystem", "CONTINUATION_PARAMETERS", "DS_MAX",
           "GaitBranchProblem", "LAM_TOL", "METHODS", "PARAMETER_LABELS", "ParameterMap",
           "SCALE_PARAMETER", "SCHEMA_VERSION", "SHOOTING_STEP_TOL", "SPECIAL_MARKERS",
           "STIFFNESS_LABEL", "STIFFNESS_SCALE", "STRIDE_CONTINUATION_PARAMETERS",
           "ShootingBranchProblem", "StrideBranchProblem", "branch_columns", "branch_figure",
           "branch_row", "branch_system", "branches_figure", "duration_columns",
           "durations_row", "follow", "leg_values", "marker_kind", "overview_figure",
           "switch_branch", "to_square_config", "trace", "trace_stride",
           "trace_stride_conditions", "write_rows"]
