"""Branches of gaits: the square collocation system as a continuation problem.

:class:`BranchProblem` offers the square system of one solver (through
:class:`~slipcop_ocp.branches.system.BranchSystem`: the symmetric half step or the
stride) to the generic pseudo-arclength engine (:mod:`slipcop_ocp.arclength`), with one
config key as the continuation parameter ``lam`` (config units,
:class:`~slipcop_ocp.branches.parameters.ParameterMap`):

=============================  ====================================================
``apex.speed``                 non-dimensional; a numeric ``touchdown_angle_deg``
                               stays fixed, ``table2`` follows the relation
                               (theta0(lam)); with ``cop.selection:
                               apex_speed_fraction`` the apex COP speed
                               ``LB(lam) + f (UB(lam) - LB(lam))`` moves with lam too
``apex.height``                non-dimensional
``touchdown_angle_deg``        degrees (step branches)
``cop.apex_speed``             non-dimensional, SLIP_COP step branches: the family at
                               fixed speed, height and angle (the config is switched to
                               ``fixed_apex_speed``)
``legs.left.stiffness_scale``  ``k_l / k_r``, stride branches (the asymmetry study)
=============================  ====================================================

Unknowns ``u``: the free variables of the square system, with the stiffness divided by
:data:`STIFFNESS_SCALE` (the engine's arclength norm is unweighted; the states and
durations are O(1) and k is O(10-80), so an unscaled k would dominate the tangent and
the step length). ``G_lam`` is ``dG/dc dc/dlam + dG/dp dp/dlam``, the parameter and fixed
vectors filled by name (:meth:`ParameterMap.values`).

Hooks: ``admissible`` (bounds and inequality rows as named margins, the minimum over
each group), ``monitor`` (Floquet multipliers of the judged gait: every corrected point
is judged once and the judged gait is kept for the branch table) and ``fallback`` (the
solver at fixed lam). :class:`GaitBranchProblem` (a step) and
:class:`StrideBranchProblem` (a stride) differ only in the parameters they offer, the
solver they build by default and the stride's trivial multipliers.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .. import cycle as cyc
from ..config import Config
from ..result import GaitResult
from ..solver import GaitSolver
from ..stability import equal_cop_speeds, trivial_multipliers
from ..transcription import APEX_OFFSET_BOUNDS, DURATION_BOUNDS
from .parameters import (
    CONTINUATION_PARAMETERS,
    SCALE_PARAMETER,
    STRIDE_CONTINUATION_PARAMETERS,
    ParameterMap,
)
from .system import BranchSystem

STIFFNESS_SCALE = 10.0
#: decision-vector scalars with bounds a branch watches, and their bounds (config ->
#: (lower, upper)); the COP speeds' bounds move with the apex speed (Table 2)
SCALAR_BOUNDS = {
    "cop_speed_touchdown": lambda cfg: cfg.cop_bounds,
    "cop_speed_touchdown_right": lambda cfg: cfg.cop_bounds,
    "cop_speed_touchdown_left": lambda cfg: cfg.left_cop_bounds,
}


def early_apex_margin(yd: np.ndarray) -> float:
    """``>= 0`` while the COM rises to the apex that ends its phase: the smallest vertical
    speed from the first rising point on (the phase may start falling after a lift-off),
    or the largest if it never rises (a minimum, not an apex)."""
    rising = np.flatnonzero(yd > 0)
    return float(yd[rising[0]:].min() if rising.size else yd.max())


def point_key(u, lam) -> tuple:
    """The key of a corrected point in a problem's caches."""
    return np.asarray(u, float).tobytes(), float(lam)


class BranchProblem(ParameterMap):
    """The square system of ``solver`` with ``parameter`` as lam (the module docstring).

    Parameters
    ----------
    config : Config
        The base config (square structure); every other condition stays at its value.
    parameter : str
        One of ``allowed``.
    solver : GaitSolver
        Of the config's structure.
    height_fraction : float, optional
        ``apex.speed`` only: the apex height follows the speed at this fraction of
        (sin(theta0), 1), as on a sweep's speed line.
    allowed : tuple of str
        The parameters this kind of branch offers.
    """

    #: the view of the solver (a subclass may offer a reduced square system)
    system_class = BranchSystem

    def __init__(self, config: Config, parameter: str, solver, height_fraction=None,
                 allowed=CONTINUATION_PARAMETERS):
        super().__init__(config, parameter, height_fraction, allowed)
        self.solver = solver
        view = self.system = self.system_class(solver)
        tr = self.transcription = solver.transcription
        self.free_index, self.fixed_index = view.free_index, view.fixed_index
        self.n = self.free_index.size
        self.scale = np.ones(self.n)
        k_index = int(tr.layout.indices("stiffness"))
        self.k_position = int(np.flatnonzero(self.free_index == k_index)[0])
        self.scale[self.k_position] = STIFFNESS_SCALE
        indptr, _ = view.pattern
        self._entry_scale = np.repeat(self.scale, np.diff(indptr))  # Ju = J diag(scale)
        self._p0 = view.parameters(config)  # the conditions lam leaves, and any targets
        self._p_names = {name: i for i, name in enumerate(view.parameter_names)}
        self._durations = tr.layout.indices("durations").ravel()
        self._scalars = [name for name in SCALAR_BOUNDS if name in tr.layout.blocks]
        self.trivial_multipliers = trivial_multipliers(config.model, config.mu)
        self.gaits: dict[tuple, GaitResult] = {}  # judged gait per corrected point
        self.carried: set[tuple] = set()  # points whose multipliers were carried over
        self._last_multipliers = None
        self.evaluations = 0

    # -- the vectors at lam, by name ------------------------------------------------
    def parameters(self, lam: float) -> tuple[np.ndarray, np.ndarray]:
        """``p(lam)`` of the square system and ``dp/dlam``."""
        return self.parameter_vector(self.values(lam))

    def parameter_vector(self, values: dict) -> tuple[np.ndarray, np.ndarray]:
        """``p`` and its derivative from ``{name: (value, derivative)}`` (a
        :meth:`ParameterMap.values`; names it does not give keep the base config's value,
        derivative 0): the one filling of ``p`` by name, for one parameter or two."""
        p, dp = self._p0.copy(), np.zeros(len(self._p0))
        for name, (value, d) in values.items():
            i = self._p_names.get(name)
            if i is not None:
                p[i], dp[i] = value, d
        return p, dp

    def fixed(self, lam: float) -> tuple[np.ndarray, np.ndarray]:
        """The fixed scalars ``c(lam)`` (``w[fixed_index]``) and ``dc/dlam``."""
        return self.fixed_vector(self.values(lam) if self.system.fixed_names else {})

    def fixed_vector(self, values: dict) -> tuple[np.ndarray, np.ndarray]:
        """The fixed scalars ``c`` and their derivative from ``{name: (value,
        derivative)}`` (every fixed name must be in it)."""
        names = self.system.fixed_names
        c = np.array([values[name][0] for name in names], float)
        return c, np.array([values[name][1] for name in names], float)

    def w(self, u, lam=None) -> np.ndarray:
        """The full decision vector at ``(u, lam)``."""
        w = np.zeros(self.transcription.layout.size)
        w[self.free_index] = np.asarray(u, float) * self.scale
        if self.fixed_index.size:
            w[self.fixed_index] = self.fixed(lam)[0]
        return w

    def u_of(self, w) -> np.ndarray:
        """``u`` (scaled free variables) of a decision vector."""
        return np.asarray(w, float)[self.free_index] / self.scale

    def adopt(self, start) -> np.ndarray:
        """``u`` of the converged gait ``start`` the branch begins at."""
        return self.u_of(start.warm_start["x"])

    def stiffness(self, u) -> float:
        return float(u[self.k_position] * self.scale[self.k_position])

    # -- the protocol ---------------------------------------------------------------
    def linearize(self, u, lam):
        """``(G, nonzeros of Ju in jacobian_pattern, G_lam)`` from one evaluation."""
        self.evaluations += 1
        p, dp = self.parameters(lam)
        c, dc = self.fixed(lam)
        G, J, G_lam = self.system.linearize(np.asarray(u, float) * self.scale, c, p, dc, dp)
        return G, J * self._entry_scale, G_lam

    @property
    def jacobian_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        return self.system.pattern

    def residual(self, u, lam) -> np.ndarray:
        return self.linearize(u, lam)[0]

    def jacobian(self, u, lam):
        _, J, G_lam = self.linearize(u, lam)
        indptr, indices = self.jacobian_pattern
        return sp.csc_matrix((J, indices, indptr), shape=(self.n, self.n)), G_lam

    def _bounds_config(self, lam) -> Config:
        # the bounds move with the apex speed only (Table 2), which a fixed apex energy
        # moves with the height; the base config elsewhere
        moving = self.parameter == "apex.speed" or self.energy is not None
        return self.config_at(lam) if moving else self.config

    def admissible(self, u, lam) -> list[tuple[str, float]]:
        """Named margins (``>= 0`` inside): bounds and inequality rows."""
        tr, view = self.transcription, self.system
        cfg = self._bounds_config(lam)
        w = self.w(u, lam)
        p, _ = self.parameters(lam)
        vals = tr.layout.unpack(w)
        k = self.stiffness(u)
        out = [("stiffness_lower", k - cfg.stiffness.lower),
               ("stiffness_upper", cfg.stiffness.upper - k)]
        if "stiffness_scale" in self._p_names:  # the left leg's k_l = scale k_r
            scale = p[self._p_names["stiffness_scale"]]
            out.append(("left_stiffness_lower", scale * k - cfg.stiffness.lower))
        if "apex_offset" in tr.layout.blocks:
            out.append(("apex_offset", APEX_OFFSET_BOUNDS[1] - abs(vals["apex_offset"])))
        T = w[self._durations]
        out += [("duration_lower", float(T.min() - DURATION_BOUNDS[0])),
                ("duration_upper", float(DURATION_BOUNDS[1] - T.max()))]
        if cfg.model == "slip_cop":
            for name in self._scalars:
                lo, hi = SCALAR_BOUNDS[name](cfg)
                out += [(f"{name}_lower", vals[name] - lo), (f"{name}_upper", hi - vals[name])]
            if self.parameter == "cop.apex_speed" or (
                    cfg.cop.selection == "fixed_apex_speed" and self.parameter != SCALE_PARAMETER):
                lo, hi = cfg.cop_bounds  # a fixed apex COP speed leaves a moving interval
                fd_apex, _ = self.cop_speed_apex(lam)
                out += [("cop_speed_apex_lower", fd_apex - lo),
                        ("cop_speed_apex_upper", hi - fd_apex)]
            out.append(("cop_speed_nonnegative", float(w[tr.cop_speed_state_index].min())))
        g = np.asarray(tr.constraints(w, p)).ravel()
        over, early = view.over_length_rows, view.early_touchdown_rows
        out.append(("leg_over_length", float(np.min(tr.ubg[over] - g[over]))))
        if early.size:
            out.append(("early_touchdown", float(np.min(g[early] - tr.lbg[early]))))
        if view.apex_phase_yd:
            out.append(("early_apex", early_apex_margin(view.apex_phase_vertical_speed(w))))
        return [(name, float(m)) for name, m in out]

    _key = staticmethod(point_key)

    def gait(self, u, lam) -> GaitResult:
        """The judged gait at a corrected point (judged once, then kept)."""
        key = self._key(u, lam)
        if key not in self.gaits:
            self.gaits[key] = self.system.judge(self.config_at(lam), self.w(u, lam),
                                                self.parameters(lam)[0])
        return self.gaits[key]

    def monitor(self, u, lam, Ju) -> np.ndarray:
        """Floquet multipliers of the judged gait at a corrected point.

        A point the judge does not verify (e.g. just outside the walking domain, on the
        step that crosses a bound) still has the multipliers of its collocated map; if
        even that does not close, the last point's multipliers are carried over and the
        row's note says so (the engine needs finite multipliers at every point).
        """
        mu = self.gait(u, lam).floquet_multipliers
        if mu is None:
            mu = self.system.multipliers(self.config_at(lam), self.w(u, lam),
                                         self.parameters(lam)[0])
            if mu is None:
                mu = self._last_multipliers
                self.carried.add(self._key(u, lam))
        self._last_multipliers = mu
        return np.array([complex(re, im) for re, im in mu])

    def fallback(self, u_pred, lam):
        """The solver at fixed lam from the predicted point; None if it fails."""
        w = self.system.correct(self.config_at(lam), self.w(u_pred, lam))
        return None if w is None else self.u_of(w)


class GaitBranchProblem(BranchProblem):
    """The square gait system (the symmetric half step) of ``config``'s structure with
    ``parameter`` (:data:`~slipcop_ocp.branches.parameters.CONTINUATION_PARAMETERS`) as
    lam; ``solver`` (a :class:`~slipcop_ocp.solver.GaitSolver` of the config's structure)
    is reused if given. See :class:`BranchProblem`."""

    def __init__(self, config: Config, parameter: str, solver: GaitSolver | None = None,
                 height_fraction: float | None = None):
        if parameter == "cop.apex_speed" and (config.model != "slip_cop"
                                              or config.cop.selection != "fixed_apex_speed"):
            raise ValueError("cop.apex_speed needs SLIP_COP with cop.selection "
                             "fixed_apex_speed (see to_square_config)")
        super().__init__(config, parameter, solver or GaitSolver(config), height_fraction,
                         CONTINUATION_PARAMETERS)


class StrideBranchProblem(BranchProblem):
    """The stride system of ``config`` with ``parameter`` (:data:`~slipcop_ocp.branches.
    parameters.STRIDE_CONTINUATION_PARAMETERS`) as lam.

    ``config``: a stride config (unequal legs; or equal legs with a ``solver`` built with
    ``unequal_rows``, as for the period-2 branches of :mod:`slipcop_ocp.period_doubling`).
    ``apex.speed`` follows the Table 2 relations where the config uses them (theta0(v),
    the COP bounds, an ``apex_speed_fraction`` apex COP speed); the left touchdown angle
    follows the right one when ``legs.left.touchdown_angle_deg`` is null, the Table 2
    relation when it is ``table2``, and is fixed otherwise. See :class:`BranchProblem`.
    """

    def __init__(self, config: Config, parameter: str = SCALE_PARAMETER,
                 solver: GaitSolver | None = None, height_fraction: float | None = None):
        solver = solver or GaitSolver(config, cyc.steps(2))
        s = solver.transcription.structure
        if not s.cycle.per_leg or (s.equal_legs and not s.xd_row):
            raise ValueError("the branch needs the stride rows of unequal legs")
        super().__init__(config, parameter, solver, height_fraction,
                         STRIDE_CONTINUATION_PARAMETERS)
        self.trivial_multipliers = trivial_multipliers(config.model, config.mu, "stride",
                                                       False, False)

    def adopt(self, start) -> np.ndarray:
        """``u`` of the converged stride ``start`` the branch begins at; its COP speeds
        fix the trivial multipliers (mu = 0 with equal touchdown COP speeds conserves the
        energy in the COPs' frame: a multiplier 1 that does not count for stability)."""
        cfg = self.config
        self.trivial_multipliers = trivial_multipliers(
            cfg.model, cfg.mu, "stride", False, equal_cop_speeds(start.legs))
        return super().adopt(start)


__all__ = ["BranchProblem", "GaitBranchProblem", "STIFFNESS_SCALE", "StrideBranchProblem",
           "point_key"]
