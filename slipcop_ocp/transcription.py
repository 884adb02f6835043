"""Direct collocation of the gait: the half-step gait system and the full-step map.

Two transcriptions of the same phases (:mod:`slipcop_ocp.gait`), each built once per
structure and re-evaluated with new parameters (CasADi SX):

:class:`GaitTranscription` -- the **gait system**. The symmetric half step: from the apex
(``single_stance_1`` on the right leg) through touchdown into ``double_stance`` up to its
symmetric point, where the reversibility conditions are imposed::

    touchdown      y = sin(theta0)                 (end of single stance 1)
    symmetric      yd = 0,  2 x - f_r - f_l = 0,  [SLIP_COP] fd_r - fd_l = 0

Every root of these equations is a periodic gait (its mirror image completes the step
back to an apex above the new stance COP), and every periodic gait from an apex above its
COP has such a symmetric point: the argument and the count of equations against unknowns
are in ``docs/formulation.md``. With the apex COP speed fixed, the equality system is
square; the NLP (with its inequalities and an optional objective) goes to IPOPT, the
square system to Newton (:mod:`slipcop_ocp.corrector`).

:class:`StepMapTranscription` -- the **step map**. The full step ``single_stance_1 ->
double_stance -> single_stance_2`` from a given apex state to the next apex (events
``y = sin theta0``, ``L_r = 1``, ``yd = 0``), with nothing periodic imposed. Its equations
are square in the states and durations, so a gait of the gait system is completed here to
a collocated full step (its five-component apex error is then a real check), and the
implicit function theorem on its Jacobian gives the Jacobian of the apex return map
(Floquet multipliers) at no further cost.

Each phase ``p`` runs on normalised time ``tau in [0, 1]`` with ``dx/dtau = T_p f(x)``,
split into ``n_p`` equal intervals, each carrying a Lagrange polynomial of degree ``d``
(Radau IIA or Gauss-Legendre points). The first state of each phase is an expression, not
a variable: the apex state, or the touchdown / lift-off reset of the previous phase's end.

Decision vector of the gait system (:class:`Layout`, the one place it is sliced)::

    stiffness k, cop_speed_apex fd_r(0), cop_speed_touchdown fd_l(TD),
    durations [T_1, T_2/2],
    per phase: colloc[n_p, d, n_x]  (states at the collocation points)
               ends[n_p, n_x]       (interval ends; Legendre only)

Inequalities: stance legs compressed (``L^2 <= 1``) and no touchdown before the event
(``y >= sin theta0`` in single stance 1, at every collocation point but the touchdown
itself, where the event equation holds); COP moving forward (``fd >= 0``, bounds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from . import gait
from .collocation import collocation_scheme
from .model import STEP_PHASES, stance_dynamics
from .problem import OBJECTIVES

PARAMETERS = ("apex_speed", "apex_height", "touchdown_angle_rad", "target_mean_cop_speed",
              "target_cop_distance")
DURATION_BOUNDS = (1e-3, 5.0)
GAIT_SCALARS = ("stiffness", "cop_speed_apex", "cop_speed_touchdown")
# inputs of the step map besides its states: the apex state on the section yd = 0 (with
# the stance COP at the origin), the gait's parameters, and theta0
STEP_MAP_INPUTS = ("x0", "xd0", "y0", "fd_r0", "stiffness", "cop_speed_touchdown",
                   "touchdown_angle_rad")
HALF_PHASES = STEP_PHASES[:2]

__all__ = ["DURATION_BOUNDS", "GaitTranscription", "Layout", "OBJECTIVES", "PARAMETERS",
           "StepMapTranscription", "Structure", "half_step_intervals"]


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

    def indices(self, name) -> np.ndarray:
        start, shape = self.blocks[name]
        n = int(np.prod(shape)) if shape else 1
        return np.arange(start, start + n).reshape(shape) if shape else np.array(start)

    def symbols(self, vector):
        """``{name: array of symbols}`` views of a symbolic vector."""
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
    """What fixes a transcription's shape: the gait problem's and the collocation's."""

    model: str
    mu: int | None
    scheme: str
    degree: int
    intervals: tuple  # of the full step: single stance 1, double stance, single stance 2
    objective: str  # one of OBJECTIVES

    @property
    def cop_moves(self) -> bool:
        return self.model == "slip_cop"

    @property
    def mu_value(self) -> float:
        return float(self.mu) if self.cop_moves else 0.0


def half_step_intervals(intervals) -> tuple:
    """Intervals of the half step: single stance 1 as in the step, half of double stance."""
    return (int(intervals[0]), max(1, math.ceil(intervals[1] / 2)))


class _Rows:
    """Constraint rows with bounds and names, in the order they are added."""

    def __init__(self):
        self.g, self.lbg, self.ubg, self.names = [], [], [], []

    def add(self, expr, lo, hi, name):
        self.g.append(expr)
        self.lbg.append(lo)
        self.ubg.append(hi)
        self.names.append(name)

    def equal(self, expr, name):
        self.add(expr, 0.0, 0.0, name)


class _Collocation:
    """Collocation of consecutive phases: the shared machinery of both transcriptions."""

    def __init__(self, structure: Structure, phases, intervals):
        self.structure = structure
        self.phases = tuple(phases)
        self.intervals = tuple(intervals)
        self.scheme = collocation_scheme(structure.degree, structure.scheme)
        # Radau's last point is the interval end: no separate end states, no continuity rows
        self.end_is_collocated = bool(abs(self.scheme.points[-1] - 1.0) < 1e-14)

    def add_blocks(self, layout: Layout):
        d = self.structure.degree
        for phase, n in zip(self.phases, self.intervals):
            layout.add(f"{phase.name}.colloc", (n, d, phase.n_states))
            if not self.end_is_collocated:
                layout.add(f"{phase.name}.ends", (n, phase.n_states))

    def state_index(self, layout: Layout, name_of) -> np.ndarray:
        """Indices in the vector of one state per stance leg at every node of every
        phase: ``name_of(leg)`` names it (e.g. ``fd_<leg>``, the COP speed)."""
        out = []
        for phase in self.phases:
            for leg in phase.stance:
                m = phase.index(name_of(leg))
                for block in (f"{phase.name}.colloc", f"{phase.name}.ends"):
                    if block in layout.blocks:
                        out.append(layout.indices(block)[..., m].ravel())
        return np.concatenate(out)

    def phase(self, ip, v, start, duration, k, rows: _Rows, path):
        """Collocation rows of phase ``ip`` from ``start``; returns its end state.

        ``path(rows, name, interval, j, state)`` adds the path constraints at one
        collocation point.
        """
        s, sch = self.structure, self.scheme
        phase, n = self.phases[ip], self.intervals[ip]
        colloc = v[f"{phase.name}.colloc"]
        h = duration / n
        x_begin = list(start)
        for i in range(n):
            points = [x_begin] + [list(colloc[i, j]) for j in range(s.degree)]
            for j in range(1, s.degree + 1):
                xj = points[j]
                rate = stance_dynamics(phase, xj, k, s.mu_value, s.cop_moves)
                for m in range(phase.n_states):
                    slope = sum(sch.C[r, j - 1] * points[r][m] for r in range(s.degree + 1))
                    rows.equal(h * rate[m] - slope, f"{phase.name}[{i}].colloc{j}.{m}")
                path(rows, phase, i, j, xj)
            if self.end_is_collocated:
                x_begin = points[-1]
                continue
            ends = v[f"{phase.name}.ends"]
            for m in range(phase.n_states):
                end = sum(sch.D[r] * points[r][m] for r in range(s.degree + 1))
                rows.equal(ends[i, m] - end, f"{phase.name}[{i}].continuity.{m}")
            x_begin = list(ends[i])
        return x_begin

    def trajectory(self, vals: dict, starts) -> list:
        """Per phase ``(tau, states)`` at all nodes in time order, from ``tau = 0`` to 1."""
        out = []
        pts = self.scheme.points
        d = self.structure.degree
        for phase, n, x0 in zip(self.phases, self.intervals, starts):
            colloc = vals[f"{phase.name}.colloc"]
            ends = vals[f"{phase.name}.ends"] if not self.end_is_collocated else colloc[:, -1]
            taus, states = [0.0], [np.asarray(x0, float)]
            for i in range(n):
                for j in range(d):
                    if pts[j + 1] < 1.0:
                        taus.append((i + pts[j + 1]) / n)
                        states.append(colloc[i, j])
                taus.append((i + 1) / n)
                states.append(ends[i])
            out.append((np.array(taus), np.array(states)))
        return out

    def evaluate(self, vals: dict, starts, ip: int, tau) -> np.ndarray:
        """States of phase ``ip`` at normalised times ``tau`` from its polynomials."""
        phase, n = self.phases[ip], self.intervals[ip]
        colloc = vals[f"{phase.name}.colloc"]
        ends = vals.get(f"{phase.name}.ends")
        tau = np.clip(np.atleast_1d(np.asarray(tau, float)), 0.0, 1.0)
        i = np.minimum((tau * n).astype(int), n - 1)
        basis = self.scheme.basis(tau * n - i)  # (len(tau), d + 1)
        begins = np.vstack([np.asarray(starts[ip], float)[None, :],
                            colloc[:-1, -1] if ends is None else ends[:-1]])
        nodes = np.concatenate([begins[:, None, :], colloc], axis=1)  # (n, d + 1, n_x)
        return np.einsum("kr,krm->km", basis, nodes[i])

    def sample_into(self, vals: dict, sample_phase):
        """Fill the state blocks from ``sample_phase(ip, tau) -> states (len(tau), n_x)``."""
        pts = self.scheme.points
        d = self.structure.degree
        for ip, (phase, n) in enumerate(zip(self.phases, self.intervals)):
            tau = (np.arange(n)[:, None] + pts[None, 1:]) / n
            vals[f"{phase.name}.colloc"] = sample_phase(ip, tau.ravel()).reshape(n, d, -1)
            if not self.end_is_collocated:
                vals[f"{phase.name}.ends"] = sample_phase(ip, np.arange(1, n + 1) / n)
        return vals


def _stance_path(sin_td, touchdown_point, before_touchdown="single_stance_1"):
    """Path constraints: stance legs compressed; in the phase ``before_touchdown`` (single
    stance 1 of a step) no touchdown of the swing leg before its event.

    ``touchdown_point``: ``(interval, j)`` of the collocation point that is the touchdown
    itself (Radau), where the event equation already holds; None if there is none.
    """
    def path(rows, phase, i, j, xj):
        for leg_i, leg in enumerate(phase.stance):
            f = xj[4 + 2 * leg_i]
            rows.add((xj[0] - f) ** 2 + xj[2] ** 2, -ca.inf, 1.0,
                     f"{phase.name}[{i}].compressed{j}.{leg}")
        if phase.name == before_touchdown and (i, j) != touchdown_point:
            rows.add(xj[2] - sin_td, 0.0, ca.inf, f"{phase.name}[{i}].above_td{j}")
    return path


class GaitTranscription:
    """The gait system (symmetric half step) of one structure, built once.

    Attributes
    ----------
    layout : Layout
        Decision-vector layout.
    nlp : dict
        ``{"x", "p", "f", "g"}`` for ``casadi.nlpsol``.
    lbg, ubg : ndarray
        Row bounds; equality rows have ``lbg == ubg``.
    constraint_names : list of str
    equality : ndarray of bool
        Which rows are equations.
    fixed_names : tuple of str
        Scalars that the structure fixes (SLIP: both COP speeds, at 0; SLIP_COP with a
        fixed apex COP speed: that speed). With these fixed the equations are square.
    """

    def __init__(self, structure: Structure):
        self.structure = s = structure
        self.colloc = _Collocation(s, HALF_PHASES, half_step_intervals(s.intervals))
        lay = self.layout = Layout()
        for name in GAIT_SCALARS:
            lay.add(name, ())
        lay.add("durations", (2,))
        self.colloc.add_blocks(lay)
        if s.model == "slip":
            self.fixed_names = ("cop_speed_apex", "cop_speed_touchdown")
        elif s.objective == "none":
            self.fixed_names = ("cop_speed_apex",)
        else:
            self.fixed_names = ()
        w = ca.SX.sym("w", lay.size)
        p = ca.SX.sym("p", len(PARAMETERS))
        self._build(w, p)

    def _build(self, w, p):
        s, co = self.structure, self.colloc
        v = self.layout.symbols(w)
        apex_speed, apex_height, theta0, target, target_distance = (p[i] for i in range(5))
        sin_td, cos_td = ca.sin(theta0), ca.cos(theta0)
        k = v["stiffness"]
        rows = _Rows()
        touchdown_point = (co.intervals[0] - 1, s.degree) if co.end_is_collocated else None
        path = _stance_path(sin_td, touchdown_point)

        start1 = gait.apex_state(apex_speed, apex_height, v["cop_speed_apex"])
        end1 = co.phase(0, v, start1, v["durations"][0], k, rows, path)
        rows.equal(gait.touchdown_event(end1, sin_td), "touchdown")
        start2 = gait.touchdown_reset(end1, sin_td, cos_td, v["cop_speed_touchdown"])
        end2 = co.phase(1, v, start2, v["durations"][1], k, rows, path)
        for name, expr in zip(gait.SYMMETRY_CONDITIONS,
                              gait.symmetric_point_conditions(end2, s.cop_moves)):
            rows.equal(expr, f"symmetric.{name}")

        # mean COP speed over one stance: by the symmetry, touchdown -> lift-off of a leg
        # travels twice (2 x_mid - f_l(TD)) in 2 (T_1 + T_2) = 2 (T_1 + 2 T_half)
        T1, Th = v["durations"][0], v["durations"][1]
        cop_distance = 2 * (2 * end2[0] - start2[6])
        mean_cop = cop_distance / (2 * (T1 + 2 * Th))
        f = {"target_mean_speed": (mean_cop - target) ** 2,
             "target_cop_distance": (cop_distance - target_distance) ** 2,
             "min_stiffness": k}.get(s.objective, ca.SX(0))
        g = ca.vertcat(*rows.g)
        self.nlp = {"x": w, "p": p, "f": f, "g": g}
        self.lbg, self.ubg = np.array(rows.lbg, float), np.array(rows.ubg, float)
        self.constraint_names = rows.names
        self.equality = self.lbg == self.ubg
        self.constraints = ca.Function("constraints", [w, p], [g])
        self.starts = ca.Function("starts", [w, p], [ca.vertcat(*start1), ca.vertcat(*start2)])
        self.mean_cop_speed = ca.Function("mean_cop_speed", [w, p], [mean_cop])
        self._w, self._p, self._g = w, p, g

    # -- the square system ----------------------------------------------------------
    @cached_property
    def free_index(self) -> np.ndarray:
        fixed = {int(self.layout.indices(n)) for n in self.fixed_names}
        return np.array([i for i in range(self.layout.size) if i not in fixed], int)

    @cached_property
    def fixed_index(self) -> np.ndarray:
        return np.array([int(self.layout.indices(n)) for n in self.fixed_names], int)

    @cached_property
    def square(self) -> ca.Function:
        """``(u, c, p) -> (G, dG/du, dG/dc, dG/dp)``: the equations in the free variables
        ``u = w[free_index]`` with the fixed ones ``c = w[fixed_index]`` as inputs.

        Raises
        ------
        ValueError
            If the structure leaves the equations underdetermined (an objective).
        """
        n_eq = int(self.equality.sum())
        if n_eq != self.free_index.size:
            raise ValueError(f"the gait system is not square: {n_eq} equations, "
                             f"{self.free_index.size} free variables")
        u = ca.SX.sym("u", self.free_index.size)
        c = ca.SX.sym("c", self.fixed_index.size)
        parts = [None] * self.layout.size
        for j, i in enumerate(self.free_index):
            parts[i] = u[j]
        for j, i in enumerate(self.fixed_index):
            parts[i] = c[j]
        w = ca.vertcat(*parts)
        g_eq = ca.Function("eq", [self._w, self._p], [self._g[np.flatnonzero(self.equality)
                                                              .tolist()]])
        G = g_eq(w, self._p)
        return ca.Function("square", [u, c, self._p],
                           [G, ca.jacobian(G, u), ca.jacobian(G, c), ca.jacobian(G, self._p)])

    # -- bounds ---------------------------------------------------------------------
    def variable_bounds(self, stiffness_bounds, cop_apex_bounds, cop_touchdown_bounds):
        """``(lbx, ubx)`` for the given bounds (equal ends fix a value)."""
        lo = {"stiffness": stiffness_bounds[0], "cop_speed_apex": cop_apex_bounds[0],
              "cop_speed_touchdown": cop_touchdown_bounds[0], "durations": DURATION_BOUNDS[0]}
        hi = {"stiffness": stiffness_bounds[1], "cop_speed_apex": cop_apex_bounds[1],
              "cop_speed_touchdown": cop_touchdown_bounds[1], "durations": DURATION_BOUNDS[1]}
        lbx, ubx = self.layout.pack(lo, fill=-np.inf), self.layout.pack(hi, fill=np.inf)
        if self.structure.cop_moves:
            lbx[self.cop_speed_state_index] = 0.0  # the COP moves forward during stance
        return lbx, ubx

    @cached_property
    def cop_speed_state_index(self) -> np.ndarray:
        """Indices of every stance leg's COP speed state (``fd``) in the vector."""
        return self.colloc.state_index(self.layout, lambda leg: f"fd_{leg}")

    # -- trajectories ---------------------------------------------------------------
    def half_trajectory(self, w, p) -> list:
        """Per phase of the half step ``(tau, states)`` at all nodes (``tau`` in [0, 1])."""
        starts = [np.asarray(o).ravel() for o in self.starts(w, p)]
        return self.colloc.trajectory(self.layout.unpack(w), starts)

    def guess_from_states(self, sample_phase, durations, params) -> dict:
        """Layout values from ``sample_phase(ip, tau) -> states`` over the half step."""
        return self.colloc.sample_into({"durations": durations, **params}, sample_phase)

    def full_step_sampler(self, w, p):
        """``(sample(ip, tau), durations)`` of the full step that a gait-system solution
        stands for: the half step and its mirror image (time reversed, legs swapped)
        about the symmetric point."""
        vals = self.layout.unpack(w)
        starts = [np.asarray(o).ravel() for o in self.starts(w, p)]
        T1, Th = vals["durations"]
        centre = float(self.colloc.evaluate(vals, starts, 1, [1.0])[0, 0])

        def half(ip, tau):
            return self.colloc.evaluate(vals, starts, ip, tau)

        def sample(ip, tau):
            tau = np.atleast_1d(np.asarray(tau, float))
            if ip == 0:
                return half(0, tau)
            if ip == 2:
                return gait.mirror_states(half(0, 1.0 - tau), centre)
            out = np.empty((len(tau), 8))
            first = tau <= 0.5
            out[first] = half(1, 2 * tau[first])
            out[~first] = gait.mirror_states(half(1, 2 * (1.0 - tau[~first])), centre)
            return out

        return sample, [T1, 2 * Th, T1]


class StepMapTranscription:
    """The full step from an apex state to the next apex, collocated (square in W).

    Unknowns ``W``: the three phase durations and the collocation states. Inputs ``q``
    (:data:`STEP_MAP_INPUTS`): the apex state on the section ``yd = 0`` with the stance
    COP at the origin (``x0, xd0, y0, fd_r0``), ``k``, ``fd_touchdown`` and ``theta0``.
    Equations: collocation and the three events. Output: the state at the next apex.
    """

    def __init__(self, structure: Structure):
        self.structure = s = structure
        self.colloc = _Collocation(s, STEP_PHASES, s.intervals)
        lay = self.layout = Layout()
        lay.add("durations", (3,))
        self.colloc.add_blocks(lay)
        W = ca.SX.sym("W", lay.size)
        q = ca.SX.sym("q", len(STEP_MAP_INPUTS))
        v = lay.symbols(W)
        x0, xd0, y0, fd0, k, fd_td, theta0 = (q[i] for i in range(len(STEP_MAP_INPUTS)))
        sin_td, cos_td = ca.sin(theta0), ca.cos(theta0)
        rows = _Rows()

        def no_path(rows, phase, i, j, xj):
            return None

        resets = (lambda end: [x0, xd0, y0, 0 * x0, 0 * x0, fd0],
                  lambda end: gait.touchdown_reset(end, sin_td, cos_td, fd_td),
                  gait.liftoff_reset)
        events = (("touchdown", lambda end: gait.touchdown_event(end, sin_td)),
                  ("liftoff", gait.liftoff_event), ("apex", gait.apex_event))
        end, starts = None, []
        for ip, (reset, (name, event)) in enumerate(zip(resets, events)):
            start = reset(end)
            starts.append(ca.vertcat(*start))
            end = self.colloc.phase(ip, v, start, v["durations"][ip], k, rows, no_path)
            rows.equal(event(end), name)
        G = ca.vertcat(*rows.g)
        E = ca.vertcat(*end)
        self.n = lay.size
        self.system = ca.Function("step_map", [W, q], [G, ca.jacobian(G, W), ca.jacobian(G, q),
                                                       E, ca.jacobian(E, W), ca.jacobian(E, q)])
        self.starts = ca.Function("starts", [W, q], starts)

    def inputs(self, apex_speed, apex_height, cop_speed_apex, stiffness, cop_speed_touchdown,
               theta0, x0=0.0) -> np.ndarray:
        return np.array([x0, apex_speed, apex_height, cop_speed_apex, stiffness,
                         cop_speed_touchdown, theta0], float)

    def trajectory(self, W, q) -> list:
        starts = [np.asarray(o).ravel() for o in self.starts(W, q)]
        return self.colloc.trajectory(self.layout.unpack(W), starts)

    def guess_from_states(self, sample_phase, durations) -> np.ndarray:
        return self.layout.pack(self.colloc.sample_into({"durations": durations},
                                                        sample_phase))
