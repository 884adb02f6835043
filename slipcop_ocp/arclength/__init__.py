"""Generic pseudo-arclength continuation of square systems ``G(u, lam) = 0``.

It knows nothing of gaits: a problem supplies ``residual(u, lam)`` and
``jacobian(u, lam) -> (Ju, G_lam)`` and, optionally, ``admissible``, ``monitor`` and
``fallback`` hooks (:mod:`.protocol`). The pieces, one module each:

- :mod:`.corrector`: Newton, pseudo-arclength and at fixed lam;
- :mod:`.predictor`: tangent (bordered system) and secant;
- :mod:`.stepsize`: step-length control;
- :mod:`.special`: folds, branch points, period doublings, Neimark-Sacker points, bounds:
  detection (test functions per kind, multiplier counts), location;
- :mod:`.branch`: the result, a table of labelled points;
- :mod:`.engine`: :func:`continuation`, :func:`continuation_both`;
- :mod:`.switch`: :func:`switch`, onto the other branch at a branch point.

Example: the fold of ``lam e^u = u`` at ``lam = 1/e``::

    class P:
        def residual(self, u, lam):
            return np.array([lam * np.exp(u[0]) - u[0]])

        def jacobian(self, u, lam):
            return np.array([[lam * np.exp(u[0]) - 1]]), np.array([np.exp(u[0])])

    branch = continuation(P(), np.array([0.0]), 0.1, lam_range=(0.05, 1.0), targets=[0.2])
    (fold,) = branch.specials("fold")          # fold.lam == 1/e to ~1e-16
    rows = branch.to_rows(lambda p: {"u": p.u[0]}, parameter="lam")
"""

from .branch import Branch, Point
from .corrector import CorrectorResult, newton_arclength, newton_fixed
from .engine import continuation, continuation_both
from .protocol import Problem
from .stepsize import StepControl
from .switch import SwitchFailed, switch, switch_direction

__all__ = ["Branch", "CorrectorResult", "Point", "Problem", "StepControl", "SwitchFailed",
           "continuation", "continuation_both", "newton_arclength", "newton_fixed", "switch",
           "switch_direction"]
