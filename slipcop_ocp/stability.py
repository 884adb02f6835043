"""Stability of a gait: Floquet multipliers of the linearised apex return map.

The return map ``P`` takes the state at one apex (the section ``yd = 0``) to the state
at the next apex, with the gait's parameters ``k`` and ``fd_touchdown`` held fixed (they
are the controller's, not the state's). By translation invariance only the COM position
relative to the stance COP matters, so the section is

    z = (x - f, xd, y)        for SLIP
    z = (x - f, xd, y, fd)    for SLIP_COP  (f, fd: the stance leg's COP)

and a gait is a fixed point ``z* = (0, apex_speed, apex_height[, fd_apex])``. Its
Jacobian ``M = dP/dz`` comes, for the collocation, from the implicit function theorem on
its collocated step map (:mod:`slipcop_ocp.solver`), and otherwise from the variational
equations of one simulated step (:func:`slipcop_ocp.simulate.simulate_step` with
sensitivities, event-time corrected, exact to the integration tolerance). The Floquet
multipliers are the eigenvalues of ``M``.

Trivial multipliers (they say nothing about stability, and ``stable`` ignores them):

- SLIP: **1**. The energy ``E = xd^2/2 + yd^2/2 + y + k (1 - L)^2/2`` is conserved, so
  ``dE M = dE``; the apex states of one energy form a 2-D map whose two multipliers
  decide stability (and the fixed points with this ``k`` form a one-parameter family
  along the energy).
- SLIP_COP, mu = 0: **1** and **0**. The COP speed is constant in stance and is set anew
  at touchdown, so the next apex COP speed does not depend on the state (a zero row of
  ``M``: multiplier 0). With both COPs at the gait's speed ``b = fd_touchdown`` the energy
  in the frame moving with them, ``(xd - b)^2/2 + yd^2/2 + y + k (1 - L)^2/2``, is
  conserved (multiplier 1).
- SLIP_COP, mu = 1: **1**. Within each phase ``E - sum fd_i^2 / 2`` is conserved
  (``fdd_i`` equals the horizontal force of leg ``i``, so the COP behaves as a unit mass
  of negative inertia) and so is ``xd - sum fd_i``; across touchdown and lift-off their
  combination ``Phi_b = (xd - b)^2/2 + yd^2/2 + y + k (1 - L)^2/2 - (fd - b)^2/2`` with
  ``b = fd_touchdown`` changes only by ``(fd_r(lift-off) - b)^2 / 2``, which is of second
  order at a symmetric gait (``fd_r(lift-off) = fd_touchdown``). So ``d Phi_b M = d Phi_b``.

These identities are checked in ``tests/test_stability.py`` (left eigenvectors of ``M``),
together with a finite-difference Jacobian from a different integrator.

Cycles of more steps (:func:`trivial_multipliers` covers them all): with equal legs the
map of ``n`` steps is the step map applied ``n`` times (on the stance leg's relative
section), so its multipliers are the ``n``-th powers of the step's and the trivial ones
stay 1 and 0. With unequal legs (stiffness, mu or touchdown angle differ) the conserved
quantities of SLIP_COP are not conserved over the cycle (measured: 0.9967 for mu = 1 at
stiffness scale 0.8), so that multiplier counts, except for mu = 0 on the branch with
both touchdown COP speeds equal (``equal_cop_speeds``): there the energy in the frame
moving with the COPs is conserved (multiplier 1 to 1e-9). SLIP keeps its energy 1, and
mu = 0 of the stance leg at the section keeps its 0 (that leg's COP speed is set anew at
its touchdown).

``stable`` is true when every non-trivial multiplier lies inside the unit circle. In the
list ``floquet_multipliers`` (as ``[re, im]`` pairs, by decreasing modulus) the trivial
ones are those nearest 1 (and 0 for mu = 0). One augmented integration per gait: about
15-30 ms.
"""

from __future__ import annotations

import numpy as np

from .cycle import result_start, steps_of_period
from .problem import conditions_of
from .simulate import section_map, simulate_step_sensitivity
from .verify import tolerances_of

EQUAL_COP_SPEEDS = 1e-6  # |b_l - b_r| below this: the mu = 0 branch with equal COP speeds


def trivial_multipliers(model: str, mu, period="step", equal_legs: bool = True,
                        equal_cop_speeds: bool = True) -> tuple:
    """The multipliers the structure of a cycle fixes (see the module docstring).

    Parameters
    ----------
    model : {"slip", "slip_cop"}
    mu : float or None
        COP mode of the stance leg at the section (the right leg).
    period : str or Cycle
        The cycle (``"step"``, ``"stride"``, ``"<n>_steps"``, or a
        :class:`~slipcop_ocp.cycle.Cycle`); the rule is the same for every one (the
        module docstring), the period is checked.
    equal_legs : bool
        Both legs have one stiffness, mu and touchdown angle (always so for a step).
    equal_cop_speeds : bool
        Both touchdown COP speeds are equal (always so for one touchdown speed).
    """
    steps_of_period(getattr(period, "period", period))  # an unknown period is an error
    if model == "slip":
        return (1.0,)
    conserved = equal_legs or (mu == 0 and equal_cop_speeds)
    return ((1.0,) if conserved else ()) + ((0.0,) if mu == 0 else ())


def equal_legs(result) -> bool:
    """Whether a result's legs are equal: no ``legs`` block, or both legs with one
    stiffness, mu and touchdown angle."""
    legs = result.legs
    if not legs:
        return True
    r, left = legs["right"], legs["left"]
    return (legs.get("stiffness_scale", 1.0) == 1.0 and left["mu"] == r["mu"]
            and left["touchdown_angle_rad"] == r["touchdown_angle_rad"])


def equal_cop_speeds(legs) -> bool:
    """Whether both touchdown COP speeds of a ``legs`` block agree to
    :data:`EQUAL_COP_SPEEDS` (no block: one speed)."""
    if not legs:
        return True
    return abs(legs["left"]["cop_speed_touchdown"]
               - legs["right"]["cop_speed_touchdown"]) < EQUAL_COP_SPEEDS


def result_trivial_multipliers(result) -> tuple:
    """:func:`trivial_multipliers` of a result's cycle and legs."""
    return trivial_multipliers(result.model, result.mu, result.period, equal_legs(result),
                               equal_cop_speeds(result.legs))


def return_map_jacobian(result, rtol=None, atol=None) -> np.ndarray:
    """``M = dP/dz`` of the apex return map at a one-step gait (a GaitResult, its apex at
    ``x - f = apex_offset``).

    Rows and columns are ``(x - f, xd, y[, fd])``; ``k`` and ``fd_touchdown`` are fixed.

    Raises
    ------
    ValueError
        If the gait's step is not a walking step, or the result is not one step of equal
        legs (the variational equations of the step are those of one leg).
    """
    if result.period != "step" or not equal_legs(result):
        raise ValueError(f"the variational equations here are of one step of equal legs, "
                         f"not of a {result.period} (pass the method's return map)")
    tol = tolerances_of(result)
    start = result_start(result)
    step = simulate_step_sensitivity(
        conditions_of(result), result.stiffness, result.cop_speed_apex,
        result.cop_speed_touchdown, rtol=rtol or tol.rtol, atol=atol or tol.atol,
        initial_state=start)
    if not step.ok:
        raise ValueError(f"the gait's step is not a walking step: {step.simulation.status}")
    # the starting COP is at f_r = 0, so a shift of x0 is a shift of x - f
    return section_map(step, result.model)


def floquet(M, model: str, mu, trivial=None) -> tuple:
    """``(multipliers, stable)`` from a return-map Jacobian ``M`` (any method's, any
    cycle's), the ``trivial`` multipliers (default: :func:`trivial_multipliers` of the
    step; a result's: :func:`result_trivial_multipliers`) excluded from ``stable``.

    Returns
    -------
    multipliers : list of [re, im]
        Eigenvalues of ``M``, by decreasing modulus.
    stable : bool
        All non-trivial multipliers strictly inside the unit circle.
    """
    eig = np.linalg.eigvals(np.asarray(M, float))
    eig = eig[np.argsort(-np.abs(eig), kind="stable")]
    rest = list(eig)
    for value in (trivial_multipliers(model, mu) if trivial is None else trivial):
        rest.pop(int(np.argmin([abs(e - value) for e in rest])))
    stable = bool(all(abs(e) < 1.0 for e in rest))
    return [[float(e.real), float(e.imag)] for e in eig], stable


def stability(result) -> tuple:
    """``(multipliers, stable)`` of a one-step gait from the variational equations (see
    :func:`floquet`)."""
    return floquet(return_map_jacobian(result), result.model, result.mu,
                   result_trivial_multipliers(result))


__all__ = ["EQUAL_COP_SPEEDS", "equal_cop_speeds", "equal_legs", "floquet",
           "result_trivial_multipliers", "return_map_jacobian",
           "stability", "trivial_multipliers"]
