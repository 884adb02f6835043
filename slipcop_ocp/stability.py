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

``stable`` is true when every non-trivial multiplier lies inside the unit circle. In the
list ``floquet_multipliers`` (as ``[re, im]`` pairs, by decreasing modulus) the trivial
ones are those nearest 1 (and 0 for mu = 0). One augmented integration per gait: about
15-30 ms.
"""

from __future__ import annotations

import numpy as np

from .problem import conditions_of
from .simulate import simulate_step_sensitivity
from .verify import tolerances_of

# section coordinates z -> columns of the sensitivity matrix (initial x, xd, y, fd_r)
_SECTION_COLUMNS = {"slip": (0, 1, 2), "slip_cop": (0, 1, 2, 5)}


def trivial_multipliers(model: str, mu) -> tuple:
    """The multipliers the model's structure fixes (see the module docstring)."""
    if model == "slip":
        return (1.0,)
    return (1.0, 0.0) if mu == 0 else (1.0,)


def return_map_jacobian(result, rtol=None, atol=None) -> np.ndarray:
    """``M = dP/dz`` of the apex return map at a gait (a GaitResult).

    Rows and columns are ``(x - f, xd, y[, fd])``; ``k`` and ``fd_touchdown`` are fixed.

    Raises
    ------
    ValueError
        If the gait's step is not a walking step.
    """
    tol = tolerances_of(result)
    step = simulate_step_sensitivity(
        conditions_of(result), result.stiffness, result.cop_speed_apex,
        result.cop_speed_touchdown, rtol=rtol or tol.rtol, atol=atol or tol.atol)
    if not step.ok:
        raise ValueError(f"the gait's step is not a walking step: {step.simulation.status}")
    J = step.final_jacobian  # final (x, xd, y, yd, f_l, fd_l) w.r.t. initial state, k, fd_td
    rows = [J[0] - J[4], J[1], J[2], J[5]]  # next apex (x - f_l, xd, y, fd_l)
    cols = list(_SECTION_COLUMNS[result.model])
    # the starting COP is at f_r = 0, so a shift of x0 is a shift of x - f
    return np.array([r[cols] for r in rows[:len(cols)]])


def floquet(M, model: str, mu, trivial=None) -> tuple:
    """``(multipliers, stable)`` from a return-map Jacobian ``M`` (any method's), the
    ``trivial`` multipliers (default: :func:`trivial_multipliers` of the step) excluded
    from ``stable``.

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
    """``(multipliers, stable)`` of a gait from the variational equations (see
    :func:`floquet`)."""
    return floquet(return_map_jacobian(result), result.model, result.mu)


def section_jacobian(J_end: np.ndarray, model: str) -> np.ndarray:
    """``M`` from the Jacobian of the next apex state ``(x, xd, y, yd, f_l, fd_l)`` with
    respect to the starting apex ``(x0, xd0, y0, fd_r0)`` (both on the section)."""
    rows = [J_end[0] - J_end[4], J_end[1], J_end[2], J_end[5]]
    n = len(_SECTION_COLUMNS[model])
    return np.array([r[:n] for r in rows[:n]])


__all__ = ["floquet", "return_map_jacobian", "section_jacobian", "stability",
           "trivial_multipliers"]
