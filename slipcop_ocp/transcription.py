"""Multiphase direct collocation of one apex-to-apex step -> a parametrised NLP.

The step is ``single_stance_1 -> double_stance -> single_stance_2`` (see
:mod:`slipcop_ocp.gait`). Each phase ``p`` runs on normalised time ``tau in [0, 1]``
with ``dx/dtau = T_p f(x)`` and is split into ``n_p`` equal intervals, each carrying
a Lagrange polynomial of degree ``d`` (Radau IIA or Gauss-Legendre points).

Decision vector (one layout, :class:`Layout`, used by everyone)::

    stiffness k, cop_speed_apex fd_r(0), cop_speed_touchdown fd_l(TD),
    durations [T_1, T_2, T_3],
    for each phase: colloc[n_p, d, n_x]  (state at the collocation points)
                    ends[n_p, n_x]  (state at each interval's end; Legendre only:
                                     with Radau the last collocation point is the end)

The first state of each phase is not a variable: it is the apex state
(phase 1) or the touchdown / lift-off reset of the previous phase's last state.

Constraints: collocation and continuity equations; the events as boundary
conditions (touchdown ``y = sin theta0``, lift-off ``L_r = 1``, apex ``yd = 0``); an
independent subset of the periodicity conditions (below); walking-domain path
constraints (stance legs compressed, ``L <= 1``; no touchdown before the event,
``y >= sin theta0`` in ``single_stance_1``; COP moving forward, ``fd >= 0``, as
variable bounds).

Which periodicity conditions are imposed. Of the five-component apex error
``[xd - xd0, x - f_l, y - y0, yd, fd_l - fd_r0]`` the apex event makes ``yd = 0``.
SLIP has one free parameter (k) and isolated gaits, so only one more condition is
independent: energy is conserved (``xd`` follows from ``y`` and ``x - f_l``) and the
system is reversible (``t -> -t, x -> -x``), and a symmetric gait is fixed by
``x = f_l`` at the next apex. SLIP_COP has two free parameters once the apex COP speed
is selected (k, fd_l) and loses energy conservation but keeps reversibility: two
conditions are independent. The NLP therefore imposes ``x - f_l = 0`` and, for
SLIP_COP, ``fd_l(end) - fd_r(0) = 0``; the remaining components then vanish for the
symmetric gaits (to the discretisation error). Imposing all of them would make the
constraint Jacobian rank deficient. Every solution is re-simulated and all five
components are checked (:mod:`slipcop_ocp.verify`); a solution of the imposed subset
that is not a one-step cycle (e.g. a two-step cycle) fails that check.

NLP parameters (changed without rebuilding): apex speed, apex height, theta0,
target mean COP speed. Bounds (stiffness, COP speeds) are solver inputs too.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import gait
from .collocation import collocation_scheme
from .model import STEP_PHASES, stance_dynamics

PARAMETERS = ("apex_speed", "apex_height", "touchdown_angle_rad", "target_mean_cop_speed")
OBJECTIVES = ("none", "target_mean_speed", "min_stiffness")
DURATION_BOUNDS = (1e-3, 5.0)


class Layout:
    """Named blocks of a flat vector: the one place where the vector is sliced."""

    def __init__(self):
        self.blocks = {}
        self.size = 0

    def add(self, name, shape):
        shape = tuple(shape)
        n = int(np.prod(shape)) if shape else 1
        self.blocks[name] = (self.size, shape)
        self.size += n
        return name

    def symbols(self, vector):
        """``{name: SX matrix or list}`` views of a symbolic vector."""
        out = {}
        for name, (start, shape) in self.blocks.items():
            n = int(np.prod(shape)) if shape else 1
            flat = [vector[start + i] for i in range(n)]
            out[name] = np.array(flat, dtype=object).reshape(shape) if shape else flat[0]
        return out

    def unpack(self, vector) -> dict:
        vector = np.asarray(vector, float).ravel()
        out = {}
        for name, (start, shape) in self.blocks.items():
            n = int(np.prod(shape)) if shape else 1
            block = vector[start:start + n]
            out[name] = block.reshape(shape) if shape else float(block[0])
        return out

    def pack(self, values: dict, fill=0.0) -> np.ndarray:
        vector = np.full(self.size, fill, float)
        for name, value in values.items():
            start, shape = self.blocks[name]
            n = int(np.prod(shape)) if shape else 1
            vector[start:start + n] = np.broadcast_to(np.asarray(value, float), shape).ravel()
        return vector


@dataclass(frozen=True)
class Structure:
    """What fixes the NLP's shape; anything else is a parameter or a bound."""

    model: str
    mu: int | None
    scheme: str
    degree: int
    intervals: tuple
    objective: str  # one of OBJECTIVES

    @property
    def cop_moves(self) -> bool:
        return self.model == "slip_cop"


class StepTranscription:
    """The collocation NLP of one step, built once for a :class:`Structure`.

    Attributes
    ----------
    layout : Layout
        Decision-vector layout.
    nlp : dict
        ``{"x", "p", "f", "g"}`` symbolic NLP for ``casadi.nlpsol``.
    lbg, ubg : ndarray
        Constraint bounds (fixed by the structure).
    constraint_names : list of str
        One name per constraint row, for diagnostics.
    """

    def __init__(self, structure: Structure):
        self.structure = s = structure
        self.scheme = collocation_scheme(s.degree, s.scheme)
        # Radau's last point is the interval end: no separate end states, no continuity rows
        self.end_is_collocated = bool(abs(self.scheme.points[-1] - 1.0) < 1e-14)
        lay = self.layout = Layout()
        lay.add("stiffness", ())
        lay.add("cop_speed_apex", ())
        lay.add("cop_speed_touchdown", ())
        lay.add("durations", (3,))
        for phase, n in zip(STEP_PHASES, s.intervals):
            lay.add(f"{phase.name}.colloc", (n, s.degree, phase.n_states))
            if not self.end_is_collocated:
                lay.add(f"{phase.name}.ends", (n, phase.n_states))
        w = ca.SX.sym("w", lay.size)
        p = ca.SX.sym("p", len(PARAMETERS))
        self._build(w, p)

    # -- building -------------------------------------------------------------------
    def _build(self, w, p):
        s, sch = self.structure, self.scheme
        v = self.layout.symbols(w)
        apex_speed, apex_height, theta0, target = (p[i] for i in range(4))
        sin_td, cos_td = ca.sin(theta0), ca.cos(theta0)
        k = v["stiffness"]
        mu = float(s.mu) if s.cop_moves else 0.0
        g, lbg, ubg, names = [], [], [], []

        def add(expr, lo, hi, name):
            g.append(expr)
            lbg.append(lo)
            ubg.append(hi)
            names.append(name)

        start = gait.apex_state(apex_speed, apex_height, v["cop_speed_apex"])
        self.phase_starts = []
        ends_of_phase = []
        for ip, (phase, n) in enumerate(zip(STEP_PHASES, s.intervals)):
            if phase.name == "double_stance":
                start = gait.touchdown_reset(ends_of_phase[-1], sin_td, cos_td,
                                             v["cop_speed_touchdown"])
            elif phase.name == "single_stance_2":
                start = gait.liftoff_reset(ends_of_phase[-1])
            self.phase_starts.append(ca.vertcat(*start))
            colloc = v[f"{phase.name}.colloc"]
            h = v["durations"][ip] / n
            x_begin = list(start)
            for i in range(n):
                points = [x_begin] + [list(colloc[i, j]) for j in range(s.degree)]
                for j in range(1, s.degree + 1):
                    xj = points[j]
                    rate = stance_dynamics(phase, xj, k, mu, s.cop_moves)
                    for m in range(phase.n_states):
                        slope = sum(sch.C[r, j - 1] * points[r][m] for r in range(s.degree + 1))
                        add(h * rate[m] - slope, 0, 0, f"{phase.name}[{i}].colloc{j}.{m}")
                    for leg_i in range(len(phase.stance)):
                        f = xj[4 + 2 * leg_i]
                        add((xj[0] - f) ** 2 + xj[2] ** 2, -ca.inf, 1,
                            f"{phase.name}[{i}].compressed{j}.{phase.stance[leg_i]}")
                    if phase.name == "single_stance_1":
                        add(xj[2] - sin_td, 0, ca.inf, f"{phase.name}[{i}].above_td{j}")
                if self.end_is_collocated:
                    x_begin = points[-1]
                    continue
                ends = v[f"{phase.name}.ends"]
                for m in range(phase.n_states):
                    end = sum(sch.D[r] * points[r][m] for r in range(s.degree + 1))
                    add(ends[i, m] - end, 0, 0, f"{phase.name}[{i}].continuity.{m}")
                x_begin = list(ends[i])
            prev_end = x_begin
            ends_of_phase.append(prev_end)
            if phase.name == "single_stance_1":
                add(gait.touchdown_event(prev_end, sin_td), 0, 0, "touchdown")
            elif phase.name == "double_stance":
                add(gait.liftoff_event(prev_end), 0, 0, "liftoff")
            else:
                add(gait.apex_event(prev_end), 0, 0, "apex")
        err = gait.periodicity_error(prev_end, apex_speed, apex_height, v["cop_speed_apex"])
        add(err[1], 0, 0, "periodicity.x_minus_f")
        if s.cop_moves:
            add(err[4], 0, 0, "periodicity.fd")

        f = self._objective(v, ends_of_phase, target)
        self.nlp = {"x": w, "p": p, "f": f, "g": ca.vertcat(*g)}
        self.lbg, self.ubg = np.array(lbg, float), np.array(ubg, float)
        self.constraint_names = names
        self.periodicity = ca.Function("periodicity", [w, p], [ca.vertcat(*err)])
        self.mean_cop_speed = ca.Function("mean_cop_speed", [w, p],
                                          [self._mean_cop_speed(v, ends_of_phase)])

    def _mean_cop_speed(self, v, ends):
        """COP travel over one stance / stance time (periodic gait, one leg).

        A stance is ``TD -> apex`` (double stance + single stance 2 of the left leg)
        followed by ``apex -> LO`` (single stance 1 + double stance of the right leg,
        the same motion one step later).
        """
        start2 = self.phase_starts[1]
        f_l_td, f_l_apex = start2[6], ends[2][4]
        f_r_lo = ends[1][4]
        T = v["durations"]
        return ((f_l_apex - f_l_td) + f_r_lo) / (T[0] + 2 * T[1] + T[2])

    def _objective(self, v, ends, target):
        obj = self.structure.objective
        if obj == "target_mean_speed":
            return (self._mean_cop_speed(v, ends) - target) ** 2
        if obj == "min_stiffness":
            return v["stiffness"]
        return ca.SX(0)

    # -- bounds -------------------------------------------------------------------------
    def variable_bounds(self, stiffness_bounds, cop_apex_bounds, cop_touchdown_bounds):
        """``(lbx, ubx)`` for the given bounds (pass equal ends to fix a value)."""
        s, lay = self.structure, self.layout
        inf = np.inf
        lo = {"stiffness": stiffness_bounds[0], "cop_speed_apex": cop_apex_bounds[0],
              "cop_speed_touchdown": cop_touchdown_bounds[0], "durations": DURATION_BOUNDS[0]}
        hi = {"stiffness": stiffness_bounds[1], "cop_speed_apex": cop_apex_bounds[1],
              "cop_speed_touchdown": cop_touchdown_bounds[1], "durations": DURATION_BOUNDS[1]}
        lbx, ubx = lay.pack(lo, fill=-inf), lay.pack(hi, fill=inf)
        if s.cop_moves:
            # the COP moves forward during stance: fd >= 0 for every stance leg state
            for phase in STEP_PHASES:
                for leg in phase.stance:
                    m = phase.index(f"fd_{leg}")
                    for block in (f"{phase.name}.ends", f"{phase.name}.colloc"):
                        if block not in lay.blocks:
                            continue
                        start, shape = lay.blocks[block]
                        idx = np.arange(int(np.prod(shape))).reshape(shape)[..., m].ravel()
                        lbx[start + idx] = 0.0
        return lbx, ubx

    # -- trajectories -----------------------------------------------------------------
    def phase_start_states(self, w, p) -> list:
        """Numeric first state of each phase for a decision vector ``w``."""
        fun = getattr(self, "_starts_fun", None)
        if fun is None:
            fun = self._starts_fun = ca.Function(
                "starts", [self.nlp["x"], self.nlp["p"]], self.phase_starts)
        return [np.asarray(o).ravel() for o in fun(w, p)]

    def trajectory(self, w, p) -> list:
        """Per phase ``(tau_nodes, states)`` at all nodes (interval starts and
        collocation points, in time order, ending with the phase's last state).

        ``tau`` is the phase-normalised time in [0, 1].
        """
        vals = self.layout.unpack(w)
        starts = self.phase_start_states(w, p)
        out = []
        pts = self.scheme.points
        for phase, n, x0 in zip(STEP_PHASES, self.structure.intervals, starts):
            colloc = vals[f"{phase.name}.colloc"]
            ends = vals[f"{phase.name}.ends"] if not self.end_is_collocated else colloc[:, -1]
            taus, states = [0.0], [x0]
            for i in range(n):
                for j in range(self.structure.degree):
                    tau = (i + pts[j + 1]) / n
                    if pts[j + 1] < 1.0:
                        taus.append(tau)
                        states.append(colloc[i, j])
                taus.append((i + 1) / n)
                states.append(ends[i])
            out.append((np.array(taus), np.array(states)))
        return out

    def guess_from_states(self, sample_phase, durations, params) -> dict:
        """Layout values from a function ``sample_phase(ip, tau) -> states``."""
        vals = {"durations": durations, **params}
        pts = self.scheme.points
        for ip, (phase, n) in enumerate(zip(STEP_PHASES, self.structure.intervals)):
            tau = (np.arange(n)[:, None] + pts[None, 1:]) / n
            colloc = sample_phase(ip, tau.ravel()).reshape(n, self.structure.degree, -1)
            vals[f"{phase.name}.colloc"] = colloc
            if not self.end_is_collocated:
                vals[f"{phase.name}.ends"] = sample_phase(ip, np.arange(1, n + 1) / n)
        return vals
