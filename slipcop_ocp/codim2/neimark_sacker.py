"""The doubled twisted map matrix: a Neimark-Sacker point as a singular matrix of the
period-1 cycle.

A Neimark-Sacker point of a periodic cycle is a pair of multipliers ``exp(+-i theta)``
of its collocated return map ``M`` on the unit circle (:mod:`~slipcop_ocp.codim2.twisted`:
``M = S E_z - S E_W R_W^-1 R_z``). ``M`` has that pair iff

    M^2 - 2 kappa M + I,    kappa = cos theta,  |kappa| < 1,

is singular, and then its kernel is two-dimensional: the pair's real invariant plane.
Without ``R_W^-1``, on two copies ``(W1, z1, W2, z2)`` of the map's unknowns:

    T2(kappa) = [[R_W,    R_z,    0,      0              ],
                 [S E_W,  S E_z,  0,      -I             ],
                 [0,      0,      R_W,    R_z            ],
                 [0,      I,      S E_W,  S E_z - 2kappa I]]

Its rows say ``z2 = M z1`` (the first copy is the linearised step from ``z1``) and
``z1 + M z2 - 2 kappa z2 = 0`` (the second copy, from ``z2``), i.e. ``(M^2 - 2 kappa M
+ I) z1 = 0``; by the Schur complement ``det T2 = det(R_W)^2 det(M^2 - 2 kappa M + I)``
(``R_W`` regular wherever the map rows are solved). So ``T2`` has a two-dimensional
kernel exactly at a Neimark-Sacker point with ``kappa`` its pair's real part, and the
curve's extended system borders it with two vectors each side, with ``kappa`` an extra
unknown (Govaerts 2000; Kuznetsov, *Elements of Applied Bifurcation Theory*, ch. 10;
MatCont's Neimark-Sacker continuation of cycles): :class:`~slipcop_ocp.codim2.fold.
CurveProblem` of kind ``neimark_sacker``.

A multiplier ``+1`` (the energy of the conservative models) makes ``M^2 - 2 kappa M + I``
singular only at ``kappa = 1`` (``2 (1 - kappa)``); a multiplier ``-1`` at ``kappa = -1``.
At ``|kappa| -> 1`` the pair meets the real axis (a 1:1 or 1:2 resonance), where the curve
is stopped (:func:`kappa_margin`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..arclength.state import remove_trivial
from .twisted import map_blocks

#: how close to 1 |kappa| may come before the curve stops at the resonance bound
KAPPA_MAX = 0.999


def neimark_sacker_matrix(transcription, w, p, kappa):
    """``T2(kappa)`` (the module docstring) as a sparse CasADi expression of the decision
    vector ``w``, the parameters ``p`` and the scalar ``kappa``."""
    R_W, R_z, SE_W, SE_z = map_blocks(transcription, w, p)
    nw, nz = R_W.size2(), R_z.size2()
    eye = ca.SX.eye(nz)
    O_w, O_wz, O_zw = ca.SX(R_W.size1(), nw), ca.SX(R_W.size1(), nz), ca.SX(nz, nw)
    return ca.blockcat([[R_W, R_z, O_w, O_wz],
                        [SE_W, SE_z, O_zw, -eye],
                        [O_w, O_wz, R_W, R_z],
                        [O_zw, eye, SE_W, SE_z - 2 * kappa * eye]])


def kappa_of(multipliers, trivial=(1.0,)) -> float:
    """``kappa = Re mu`` of the complex pair of ``multipliers`` (the ``trivial`` ones
    removed) nearest the unit circle: the Neimark-Sacker point's ``cos theta``.

    Raises
    ------
    ValueError
        No complex pair among the multipliers.
    """
    mu = remove_trivial(np.asarray(multipliers, complex), trivial)
    pair = mu[np.abs(mu.imag) > 1e-9]
    if pair.size == 0:
        raise ValueError(f"no complex pair of multipliers: {mu}")
    return float(pair[np.argmin(np.abs(np.abs(pair) - 1.0))].real)


def kappa_margin(kappa: float) -> tuple[str, float]:
    """The curve's margin (``>= 0`` inside) of the resonance bound ``|kappa| <=``
    :data:`KAPPA_MAX`."""
    return ("kappa", KAPPA_MAX - abs(float(kappa)))


__all__ = ["KAPPA_MAX", "kappa_margin", "kappa_of", "neimark_sacker_matrix"]
