"""The shooting baseline's system as a continuation problem (``--method shooting``)."""

from __future__ import annotations

import numpy as np

from ..config import Config
from ..result import GaitResult
from ..shooting import SUCCESS, ShootingSolver
from ..stability import stability, trivial_multipliers
from .parameters import CONTINUATION_PARAMETERS, ParameterMap
from .problem import STIFFNESS_SCALE, point_key

SHOOTING_FD_STEP = 1e-6
# the shooting residual carries the integration error (rtol 1e-10): Newton steps below
# ~1e-11 are noise, so the step size the step-length control counts to is 1e-8, not 1e-10
SHOOTING_STEP_TOL = 1e-8
CACHE_SIZE = 64  # step simulations kept (a corrector step evaluates each point twice)


class ShootingBranchProblem(ParameterMap):
    """The shooting system of ``config`` (:class:`~slipcop_ocp.shooting.ShootingSolver`,
    its own unknowns and equations) with ``parameter`` as lam, for the same engine.

    Unknowns: the shooting unknowns (``k``, and ``fd_touchdown`` for SLIP_COP with a fixed
    apex COP speed), k divided by :data:`~slipcop_ocp.branches.problem.STIFFNESS_SCALE`
    as in :class:`~slipcop_ocp.branches.problem.GaitBranchProblem`. ``dG/du`` is the
    simulation's sensitivity Jacobian; ``G_lam`` is a central finite difference in lam
    (step :data:`SHOOTING_FD_STEP` times ``max(1, |lam|)``, two more step simulations;
    its error, ~rtol / step ~1e-5 relative, only slows the corrector). The theta0 and COP
    relations enter through the config at lam. Inequalities (leg over-length, early
    touchdown) are the simulation's events: a step that violates them is no walking step
    (a non-finite residual, the corrector shortens its step), so the margins are the
    stiffness and COP bounds only. Multipliers: the judge's, from the variational
    equations.

    ``cycle`` (a :class:`~slipcop_ocp.cycle.Cycle`, default the config's) is any cycle of
    :class:`~slipcop_ocp.shooting.ShootingSolver`: the symmetric half step, the full step
    (``steps(1)``, the apex offset an unknown) or ``steps(n)`` (e.g. the period-2 strides
    of equal legs); the trivial multipliers are that cycle's.
    """

    def __init__(self, config: Config, parameter: str, solver=None,
                 height_fraction: float | None = None, cycle=None):
        super().__init__(config, parameter, height_fraction, CONTINUATION_PARAMETERS)
        self.solver = solver or ShootingSolver(config, cycle)
        self.names = self.solver.names
        self.k_position = self.names.index("stiffness")
        self.scale = np.ones(len(self.names))
        self.scale[self.k_position] = STIFFNESS_SCALE
        self.trivial_multipliers = trivial_multipliers(config.model, config.mu,
                                                       self.solver.cycle)
        self.gaits: dict[tuple, GaitResult] = {}
        self.carried: set[tuple] = set()
        self._last_multipliers = None
        self._cache: dict[tuple, object] = {}

    _key = staticmethod(point_key)

    def stiffness(self, u) -> float:
        return float(self.x(u)[self.k_position])

    def u_of(self, x) -> np.ndarray:
        return np.asarray(x, float) / self.scale

    def x(self, u) -> np.ndarray:
        return np.asarray(u, float) * self.scale

    def w(self, u, lam=None):
        return self.x(u)

    def _evaluate(self, u, lam):
        key = self._key(u, lam)
        if key not in self._cache:
            if len(self._cache) > CACHE_SIZE:
                self._cache.clear()
            self._cache[key] = self.solver.evaluate(self.config_at(lam), self.x(u))
        return self._cache[key]

    def residual(self, u, lam) -> np.ndarray:
        ev = self._evaluate(u, lam)
        return ev.residual if ev.ok else np.full(len(self.names), np.nan)

    def jacobian(self, u, lam):
        ev = self._evaluate(u, lam)
        n = len(self.names)
        if not ev.ok:
            return np.full((n, n), np.nan), np.full(n, np.nan)
        h = SHOOTING_FD_STEP * max(1.0, abs(lam))
        G_lam = (self.residual(u, lam + h) - self.residual(u, lam - h)) / (2 * h)
        return ev.jacobian * self.scale[None, :], G_lam

    def admissible(self, u, lam) -> list[tuple[str, float]]:
        cfg, k = self.config, self.stiffness(u)
        out = [("stiffness_lower", k - cfg.stiffness.lower),
               ("stiffness_upper", cfg.stiffness.upper - k)]
        if cfg.model == "slip_cop":
            lo, hi, _, _ = self.cop_bounds(lam)
            fd_td = self.x(u)[self.names.index("cop_speed_touchdown")]
            fd_apex, _ = self.cop_speed_apex(lam)
            out += [("cop_speed_touchdown_lower", fd_td - lo),
                    ("cop_speed_touchdown_upper", hi - fd_td),
                    ("cop_speed_apex_lower", fd_apex - lo), ("cop_speed_apex_upper", hi - fd_apex)]
        return [(name, float(m)) for name, m in out]

    def gait(self, u, lam) -> GaitResult:
        key = self._key(u, lam)
        if key not in self.gaits:
            self.gaits[key] = self.solver._result(self.config_at(lam), self._evaluate(u, lam),
                                                  0, SUCCESS, 0.0)
        return self.gaits[key]

    def monitor(self, u, lam, Ju) -> np.ndarray:
        """Floquet multipliers of the judged gait (variational equations); carried over
        from the last point (and said so in the row) where the judge has none."""
        mu = self.gait(u, lam).floquet_multipliers
        if mu is None:
            try:
                mu = stability(self.gait(u, lam))[0]
            except Exception:  # noqa: BLE001 - no walking step to linearise
                mu = self._last_multipliers
                self.carried.add(self._key(u, lam))
        self._last_multipliers = mu
        return np.array([complex(re, im) for re, im in mu])

    def fallback(self, u_pred, lam):
        result = self.solver.solve(self.config_at(lam), warm_start={"x": self.x(u_pred)})
        return self.u_of(result.warm_start["x"]) if result.solver_status == "Converged" \
            else None


__all__ = ["SHOOTING_FD_STEP", "SHOOTING_STEP_TOL", "ShootingBranchProblem"]
