"""The twisted map matrix: a period doubling as a singular matrix of the period-1 cycle.

A periodic cycle's map rows ``R(W, s, p) = 0`` (every collocation equation but the
closure, square in the durations and states ``W``; :attr:`~slipcop_ocp.transcription.
CycleTranscription.map_functions`) and its end state ``E`` define the collocated return
map on the section ``z = (x - f, xd, y[, fd])``: ``M = S (E_z + E_W dW/dz0)`` with
``dW/dz0 = -R_W^{-1} R_z`` (``S`` the section rows, ``z0`` the start's apex offset, apex
speed and height [and apex COP speed], :meth:`~slipcop_ocp.transcription.
CycleTranscription.section_columns`). A multiplier of ``M`` is ``-1`` exactly where the
*twisted* map matrix

    T = [[R_W,    R_z       ],
         [S E_W,  S E_z + I ]]

is singular: ``(dW, dz0)`` in its kernel is a perturbation of the cycle whose end is
minus its start (the linearised closure ``dz_end = dz0`` of the cycle itself, twisted
to ``dz_end = -dz0``), and by the Schur complement ``det T = det R_W det(M + I)``, with
``R_W`` regular wherever the map rows can be solved. ``T`` is a sparse matrix of the
size of the period-1 system; its entries are CasADi expressions of the decision vector
and the parameters, so ``h = w^T T v`` is differentiated by AD exactly as the fold
system differentiates ``w^T Ju v`` (:mod:`~slipcop_ocp.codim2.fold`).

Why not the stride: the doubled cycle (``cycle.steps(2)``) has a Z2 pitchfork at a
period doubling, whose antisymmetric kernel makes the plain fold system on the stride's
Jacobian singular; the symmetry-reduced system would need an exact lift ``L`` of the step
into the stride. The stride's single stance through the middle apex is one segment on
``n3 + n1`` intervals of one length (:func:`~slipcop_ocp.transcription.segment_intervals`),
the step's two single stances two segments of ``n1`` and ``n3`` intervals of their own
lengths: a collocated step repeated is a collocated stride only where those meshes
coincide, i.e. with ``n1 = n3`` and equal single-stance durations (the symmetric full
step has them equal to rounding, an asymmetric full step does not). The twisted matrix
needs no lift and no symmetry, is of the period-1 system's size (the stride's is twice
that), and its ``-1`` is the collocated step map's own, on any periodic cycle (the full
step of a symmetric gait, an asymmetric full step, a stride).

The trivial multiplier ``+1`` of the conservative models (the energy) makes ``M - I``
singular everywhere, so the same matrix with ``-I`` does not give curves of ``+1``
points; a ``+1`` symmetry breaking is a fold-like singularity of the full step's own
Jacobian at a Z2 pitchfork and needs the symmetry-reduced system
(:mod:`~slipcop_ocp.codim2.held_step`).
"""

from __future__ import annotations

import casadi as ca

from .. import cycle as cyc


def section(J_end, n: int):
    """The rows ``(x - f, xd, y[, fd])`` (the first ``n``) of a Jacobian of the end state
    ``(x, xd, y, yd, f, fd)``, as one CasADi matrix."""
    return ca.vertcat(*cyc.section_rows([J_end[i, :] for i in range(6)])[:n])


def map_blocks(transcription, w, p) -> tuple:
    """``(R_W, R_z, S E_W, S E_z)``: the blocks of the collocated return map ``M = S E_z -
    S E_W R_W^-1 R_z`` as sparse CasADi expressions of the decision vector ``w`` (scalars
    first, then ``W``) and the parameters ``p``; ``z`` the start's section
    (:meth:`~slipcop_ocp.transcription.CycleTranscription.section_columns`).

    Raises
    ------
    ValueError
        The transcription's cycle is not periodic (a half step has no map rows).
    """
    tr = transcription
    system, sensitivities = tr.map_functions
    n_s = len(tr.scalars)
    s, W = w[:n_s], w[n_s:]
    _, R_W = system(W, s, p)
    R_s, R_p, _, E_W, E_s, E_p = sensitivities(W, s, p)
    columns = tr.section_columns()
    n = len(columns)

    def at_start(R_scalars, R_parameters):  # the columns of z0 = (a, xd0, y0[, fd0])
        return ca.horzcat(*[(R_scalars if kind == "s" else R_parameters)[:, j]
                            for kind, j in columns])

    return R_W, at_start(R_s, R_p), section(E_W, n), section(at_start(E_s, E_p), n)


def twisted_map_matrix(transcription, w, p):
    """``T`` (the module docstring) as a sparse CasADi expression of the decision vector
    ``w`` (scalars first, then ``W``) and the parameters ``p`` (:func:`map_blocks`)."""
    R_W, R_z, SE_W, SE_z = map_blocks(transcription, w, p)
    top = ca.horzcat(R_W, R_z)
    bottom = ca.horzcat(SE_W, SE_z + ca.SX.eye(SE_z.size1()))
    return ca.vertcat(top, bottom)


__all__ = ["map_blocks", "section", "twisted_map_matrix"]
