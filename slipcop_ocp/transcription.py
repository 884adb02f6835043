"""Direct collocation of any gait cycle: one transcription, built once per structure.

A :class:`~slipcop_ocp.cycle.Cycle` (segments, terminal events, resets, closure) and the
collocation's scheme, degree and intervals fix a :class:`Structure`; :class:`CycleTranscription`
builds its equations once (CasADi SX) and they are re-evaluated for new parameters:

- the start state at the apex (``x = a``, ``f_r = 0``, ``xd = xd0``, ``y = y0``,
  ``yd = 0``, ``fd_r = fd0``; ``a = 0`` for the half step);
- per segment: the collocation equations (:class:`~slipcop_ocp.collocation.PhaseCollocation`),
  the path inequalities (stance legs compressed ``L^2 <= 1``; in the segment from the apex
  no touchdown before its event, ``y >= sin theta``, at every collocation point but the
  touchdown itself), the terminal event row, and the reset into the next segment;
- the closure: the half step's symmetric-point conditions (``yd = 0``,
  ``2x - f_r - f_l = 0``, [SLIP_COP] ``fd_r - fd_l = 0``), or the periodicity rows that
  :func:`~slipcop_ocp.cycle.imposed_rows` names (the others follow; ``docs/formulation.md``).

Decision vector (:class:`~slipcop_ocp.layout.Layout`, scalars first)::

    half step:      stiffness, cop_speed_apex, cop_speed_touchdown, durations[2], states
    periodic cycle: stiffness, apex_offset, cop_speed_apex, touchdown COP speed(s),
                    durations[n_segments], states

The scalars a structure fixes (SLIP: the COP speeds, at 0; a fixed apex COP speed) are
:attr:`CycleTranscription.fixed_names`; with them fixed the equality system is square
(:attr:`CycleTranscription.square`). Every equation but the closure maps the apex state to
the end of the cycle: those **map rows** are square in the durations and states ``W``, so
the implicit-function theorem on them gives the Jacobian of the cycle's return map, and
with the scalars fixed they complete a half step to a collocated full step
(:attr:`CycleTranscription.map_functions`). Inequalities: the path rows above, and
``fd >= 0`` at every node (the COP moves forward), as bounds.

Non-dimensional throughout (lengths / L0, time / sqrt(L0/g)); angles enter through
``sin`` and ``cos`` of the parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np

from . import cycle as cyc
from . import gait
from .collocation import PhaseCollocation
from .layout import Layout, Rows
from .problem import OBJECTIVES

# the parameter vector of every transcription, in order (the first five as ever)
PARAMETERS = ("apex_speed", "apex_height", "touchdown_angle_rad", "target_mean_cop_speed",
              "target_cop_distance", "touchdown_angle_left_rad", "stiffness_scale")
DURATION_BOUNDS = (1e-3, 5.0)
APEX_OFFSET_BOUNDS = (-0.5, 0.5)
HALF_STEP_SCALARS = ("stiffness", "cop_speed_apex", "cop_speed_touchdown")

__all__ = ["APEX_OFFSET_BOUNDS", "CycleTranscription", "DURATION_BOUNDS", "Layout",
           "completion_structure",
           "OBJECTIVES", "PARAMETERS", "Structure", "scalar_names",
           "segment_intervals"]


@dataclass(frozen=True)
class Structure:
    """What fixes a transcription's shape: the cycle, the gait problem's and the collocation's.

    Attributes
    ----------
    model, mu : the model and its COP mode (right leg; ``mu_left`` the left's, None: the same)
    scheme, degree : the collocation scheme
    intervals : tuple
        Intervals of a step's three phases (single stance 1, double stance, single stance
        2); :func:`segment_intervals` spreads them over the cycle's segments.
    objective : str
        One of :data:`~slipcop_ocp.problem.OBJECTIVES` (``"none"``: square).
    cycle : Cycle
        The cycle (default the symmetric half step).
    equal_legs : bool
        Whether the configured legs are equal (the imposed rows of a periodic SLIP_COP
        cycle depend on it, :func:`~slipcop_ocp.cycle.imposed_rows`).
    xd_row : bool
        Impose ``xd = xd0`` whatever the legs (the general rows of SLIP_COP).
    """

    model: str
    mu: int | None
    scheme: str
    degree: int
    intervals: tuple
    objective: str
    cycle: cyc.Cycle = field(default_factory=cyc.half_step)
    mu_left: int | None = None
    equal_legs: bool = True
    xd_row: bool = False

    @property
    def cop_moves(self) -> bool:
        return self.model == "slip_cop"

    @property
    def mu_value(self):
        """The COP mode of each leg: one float, or ``{"r": .., "l": ..}`` when they differ."""
        if not self.cop_moves:
            return 0.0
        left = self.mu if self.mu_left is None else self.mu_left
        return float(self.mu) if left == self.mu else {"r": float(self.mu), "l": float(left)}

    @property
    def periodic(self) -> bool:
        return self.cycle.closure == "periodic"

    @property
    def imposed(self) -> tuple:
        """Names of the closure rows (periodic cycles; docs/formulation.md)."""
        left = self.mu if self.mu_left is None else self.mu_left
        return cyc.imposed_rows(self.model, self.cycle, self.mu, left, self.equal_legs,
                                self.xd_row)


def completion_structure(structure: Structure) -> Structure:
    """The structure of the full step (``steps(1)``, square) that a half step of
    ``structure``'s model, mu and collocation completes to."""
    s = structure
    return Structure(s.model, s.mu, s.scheme, s.degree, s.intervals, "none",
                     cycle=cyc.steps(1), mu_left=s.mu_left)


def segment_intervals(cycle: cyc.Cycle, intervals) -> tuple:
    """Intervals per segment from a step's three ``(n1, n2, n3)``: the half step takes
    ``(n1, ceil(n2 / 2))``; ``n`` steps take ``n1, n2``, then ``n3 + n1, n2`` for each
    later step (a single stance through an apex), and ``n3`` for the last single stance."""
    n1, n2, n3 = (int(v) for v in intervals)
    if cycle.closure == "symmetric_point":
        return (n1, max(1, math.ceil(n2 / 2)))
    return (n1, n2) + (n3 + n1, n2) * (cycle.n_steps - 1) + (n3,)


def scalar_names(structure: Structure) -> tuple:
    """The scalars of the decision vector, in order (the one place they are named)."""
    if structure.cycle.closure == "symmetric_point":
        return HALF_STEP_SCALARS
    return ("stiffness", "apex_offset", "cop_speed_apex") + cyc.touchdown_speed_names(
        structure.cycle)


def _fixed_names(structure: Structure) -> tuple:
    names = scalar_names(structure)
    cops = tuple(n for n in names if n.startswith("cop_speed"))
    if structure.model == "slip":
        return cops
    if structure.objective == "none":
        return ("cop_speed_apex",)
    if structure.periodic:
        raise ValueError(f"the cycle {structure.cycle.name!r} needs the apex COP speed fixed "
                         "(cop.selection fixed_apex_speed or apex_speed_fraction), not the "
                         f"objective {structure.objective!r}")
    return ()


class CycleTranscription:
    """The collocated equations of one structure's cycle, built once.

    Attributes
    ----------
    layout : Layout
        Decision-vector layout (scalars, ``durations``, each segment's states).
    nlp : dict
        ``{"x", "p", "f", "g"}`` for ``casadi.nlpsol``.
    lbg, ubg, equality, constraint_names
        Rows, their bounds, which are equations, and their names.
    fixed_names : tuple of str
        Scalars the structure fixes; with them fixed the equations are square.
    scalars : tuple of str
        The decision vector's scalars (:func:`scalar_names`).
    """

    def __init__(self, structure: Structure):
        self.structure = s = structure
        self.cycle = c = s.cycle
        if c.closure == "open":
            raise ValueError("an open cycle is the map rows of its periodic cycle "
                             "(CycleTranscription.map_functions)")
        self.colloc = PhaseCollocation(s, c.phases, segment_intervals(c, s.intervals))
        lay = self.layout = Layout()
        self.scalars = scalar_names(s)
        for name in self.scalars:
            lay.add(name, ())
        lay.add("durations", (c.n_segments,))
        self.colloc.add_blocks(lay)
        self.fixed_names = _fixed_names(s)
        self._held = {}
        w = ca.SX.sym("w", lay.size)
        p = ca.SX.sym("p", len(PARAMETERS))
        self._build(w, p)

    # -- the equations ----------------------------------------------------------------
    def _legs(self, v, p):
        """Per-leg stiffness, touchdown trigonometry and COP speeds of the cycle."""
        c = self.cycle
        k = v["stiffness"]
        theta = {"r": p[2], "l": p[5]}  # touchdown angles; equal legs: the right leg's
        if c.per_leg:
            k = {"r": k, "l": p[6] * k}  # k_l = stiffness scale k_r
        else:
            theta["l"] = theta["r"]
        sin = {leg: ca.sin(th) for leg, th in theta.items()}
        cos = {leg: ca.cos(th) for leg, th in theta.items()}
        names = cyc.touchdown_speed_of_leg(c)
        b = {leg: v[names[leg]] for leg in ("r", "l")}
        return k, cyc.Legs(sin, cos, b)

    def _path(self, legs, touchdown_point):
        def path(rows, phase, i, j, xj):
            for leg_i, leg in enumerate(phase.stance):
                f = xj[4 + 2 * leg_i]
                rows.add((xj[0] - f) ** 2 + xj[2] ** 2, -ca.inf, 1.0,
                         f"{phase.name}[{i}].compressed{j}.{leg}")
            seg = self._segment_of[phase.name]
            if seg.guard and (i, j) != touchdown_point:
                rows.add(xj[2] - legs.sin[seg.end.leg], 0.0, ca.inf,
                         f"{phase.name}[{i}].above_td{j}")
        return path

    def _build(self, w, p):
        s, c, co = self.structure, self.cycle, self.colloc
        v = self.layout.symbols(w)
        self._segment_of = {seg.name: seg for seg in c.segments}
        k, legs = self._legs(v, p)
        apex_speed, apex_height = p[0], p[1]
        a = v.get("apex_offset", 0 * v["stiffness"])
        fd0 = v["cop_speed_apex"]
        touchdown_point = (co.intervals[0] - 1, s.degree) if co.end_is_collocated else None
        path = self._path(legs, touchdown_point)
        rows = Rows()
        T = v["durations"]
        starts, end = [], None
        for i, seg in enumerate(c.segments):
            start = (cyc.start_state(a, apex_speed, apex_height, fd0) if i == 0
                     else cyc.reset(c.segments[i - 1].end, end, legs))
            starts.append(start)
            end = co.phase(i, v, start, T[i], k, rows, path)
            if seg.end.kind == "symmetric_point":
                for name, expr in zip(gait.SYMMETRY_CONDITIONS,
                                      gait.symmetric_point_conditions(end, s.cop_moves)):
                    rows.equal(expr, f"symmetric.{name}")
            else:
                tag = seg.end.kind if seg.end.leg is None else f"{seg.end.kind}_{seg.end.leg}"
                rows.equal(cyc.event_value(seg.end, end, legs), tag)
        self._n_map_rows = int(sum(1 for lo, hi in zip(rows.lbg, rows.ubg) if lo == hi))
        objective = ca.SX(0)
        if c.closure == "symmetric_point":
            objective = self._objective(v, p, starts, end)
            error = None
        else:
            error = cyc.periodicity_error(end, a, apex_speed, apex_height, fd0)
            names = cyc.touchdown_speed_names(c)
            for name in s.imposed:
                if name == cyc.EQUAL_COP_ROW:
                    rows.equal(v[names[0]] - v[names[1]], name)
                else:
                    rows.equal(error[cyc.PERIODICITY_COMPONENTS.index(name)], f"periodic.{name}")
        g = ca.vertcat(*rows.g)
        self.nlp = {"x": w, "p": p, "f": objective, "g": g}
        self.lbg, self.ubg = np.array(rows.lbg, float), np.array(rows.ubg, float)
        self.constraint_names = rows.names
        self.equality = self.lbg == self.ubg
        self.constraints = ca.Function("constraints", [w, p], [g])
        self.starts = ca.Function("starts", [w, p], [ca.vertcat(*st) for st in starts])
        self.end_state = ca.Function("end_state", [w, p], [ca.vertcat(*end[:6])])
        if error is not None:
            self.error = ca.Function("periodicity_error", [w, p], [ca.vertcat(*error)])
        self._w, self._p, self._g = w, p, g

    def _objective(self, v, p, starts, end):
        """The objective that selects one half step of a family (``structure.objective``)."""
        # mean COP speed over one stance: by the symmetry, touchdown -> lift-off of a leg
        # travels twice (2 x_mid - f_l(TD)) in 2 (T_1 + T_2) = 2 (T_1 + 2 T_half)
        T1, Th = v["durations"][0], v["durations"][1]
        cop_distance = 2 * (2 * end[0] - starts[1][6])
        mean_cop = cop_distance / (2 * (T1 + 2 * Th))
        return {"target_mean_speed": (mean_cop - p[3]) ** 2,
                "target_cop_distance": (cop_distance - p[4]) ** 2,
                "min_stiffness": v["stiffness"]}.get(self.structure.objective, ca.SX(0))

    # -- the square system --------------------------------------------------------------
    @cached_property
    def free_index(self) -> np.ndarray:
        return self._free_of(self.fixed_index)

    @cached_property
    def fixed_index(self) -> np.ndarray:
        return self._index_of(self.fixed_names)

    @cached_property
    def square(self) -> ca.Function:
        """``(u, c, p) -> (G, dG/du, dG/dc, dG/dp)``: the equations in the free variables
        ``u = w[free_index]`` with the fixed ones ``c = w[fixed_index]`` as inputs.

        Raises
        ------
        ValueError
            If the structure leaves the equations underdetermined (an objective).
        """
        u, c, G = self._system(self.fixed_names, ())
        return ca.Function("square", [u, c, self._p],
                           [G, ca.jacobian(G, u), ca.jacobian(G, c), ca.jacobian(G, self._p)])

    def held(self, hold: tuple, drop: tuple) -> tuple:
        """``(function, free_index, fixed_index)`` of the equations with the scalars
        ``hold`` fixed as well and the rows named ``drop`` left out: ``function(u, c, p) ->
        (G, dG/du)``. Built on first use per ``(hold, drop)`` (a cold start's first stage,
        e.g. the apex offset held while the stiffness that returns it is found)."""
        key = (tuple(hold), tuple(drop))
        if key not in self._held:
            names = self.fixed_names + tuple(hold)
            u, c, G = self._system(names, drop)
            fixed = self._index_of(names)
            self._held[key] = (ca.Function("held", [u, c, self._p], [G, ca.jacobian(G, u)]),
                               self._free_of(fixed), fixed)
        return self._held[key]

    def _index_of(self, names) -> np.ndarray:
        return np.array([int(self.layout.indices(n)) for n in names], int)

    def _free_of(self, fixed) -> np.ndarray:
        fixed = set(np.asarray(fixed).tolist())
        return np.array([i for i in range(self.layout.size) if i not in fixed], int)

    def _system(self, fixed_names, drop):
        """``(u, c, G)``: symbols of the free and fixed variables, and the equations but
        the rows ``drop``, in them; square or a ValueError."""
        fixed = self._index_of(fixed_names)
        free = self._free_of(fixed)
        rows = [i for i in np.flatnonzero(self.equality) if self.constraint_names[i] not in drop]
        if len(rows) != free.size:
            raise ValueError(f"the {self.cycle.name} system is not square: {len(rows)} "
                             f"equations, {free.size} free variables")
        u = ca.SX.sym("u", free.size)
        c = ca.SX.sym("c", fixed.size)
        parts = [None] * self.layout.size
        for j, i in enumerate(free):
            parts[i] = u[j]
        for j, i in enumerate(fixed):
            parts[i] = c[j]
        G = ca.Function("eq", [self._w, self._p], [self._g[rows]])(ca.vertcat(*parts), self._p)
        return u, c, G

    # -- the map rows: the return map and the completion of a half step -----------------
    @cached_property
    def map_functions(self) -> tuple:
        """``(system, sensitivities)`` of the map rows (every equation but the closure).

        ``system``: ``(W, s, p) -> (R, dR/dW)`` with ``W`` the durations and states
        (``w[n_scalars:]``) and ``s`` the scalars; square in ``W``. ``sensitivities``:
        ``(W, s, p) -> (dR/ds, dR/dp, E, dE/dW, dE/ds, dE/dp)`` with ``E`` the state at
        the end of the cycle ``(x, xd, y, yd, f, fd)``.
        """
        if not self.structure.periodic:
            raise ValueError("the map rows are those of a periodic cycle")
        n_s = len(self.scalars)
        W = ca.SX.sym("W", self.layout.size - n_s)
        sc = ca.SX.sym("s", n_s)
        w = ca.vertcat(sc, W)
        eq = np.flatnonzero(self.equality)[:self._n_map_rows].tolist()
        R = ca.Function("map_rows", [self._w, self._p], [self._g[eq]])(w, self._p)
        E = self.end_state(w, self._p)
        system = ca.Function("map_system", [W, sc, self._p], [R, ca.jacobian(R, W)])
        sens = ca.Function("map_sensitivities", [W, sc, self._p],
                           [ca.jacobian(R, sc), ca.jacobian(R, self._p), E,
                            ca.jacobian(E, W), ca.jacobian(E, sc), ca.jacobian(E, self._p)])
        return system, sens

    def section_columns(self) -> tuple:
        """Where the start's section coordinates ``(a, xd0, y0[, fd0])`` enter:
        ``(("s", index of apex_offset), ("p", 0), ("p", 1)[, ("s", index of fd0)])``."""
        cols = [("s", self.scalars.index("apex_offset")), ("p", 0), ("p", 1)]
        if self.structure.cop_moves:
            cols.append(("s", self.scalars.index("cop_speed_apex")))
        return tuple(cols)

    # -- bounds ---------------------------------------------------------------------------
    def variable_bounds(self, bounds: dict):
        """``(lbx, ubx)`` from ``{scalar name: (lo, hi)}`` (equal ends fix a value); the
        durations in :data:`DURATION_BOUNDS`, ``fd >= 0`` at every node for SLIP_COP."""
        lo = {"durations": DURATION_BOUNDS[0]}
        hi = {"durations": DURATION_BOUNDS[1]}
        for name, (a, b) in bounds.items():
            lo[name], hi[name] = a, b
        lbx, ubx = self.layout.pack(lo, fill=-np.inf), self.layout.pack(hi, fill=np.inf)
        if self.structure.cop_moves:
            lbx[self.cop_speed_state_index] = 0.0  # the COP moves forward during stance
        return lbx, ubx

    @cached_property
    def cop_speed_state_index(self) -> np.ndarray:
        """Indices of every stance leg's COP speed state (``fd``) in the vector."""
        return self.colloc.state_index(self.layout, lambda leg: f"fd_{leg}")

    # -- trajectories ---------------------------------------------------------------------
    def trajectory(self, w, p) -> list:
        """Per segment ``(tau, states)`` at all nodes (``tau`` in [0, 1])."""
        starts = [np.asarray(o).ravel() for o in self.starts(w, p)]
        return self.colloc.trajectory(self.layout.unpack(w), starts)

    def guess_from_states(self, sample_phase, durations, scalars: dict) -> np.ndarray:
        """Decision vector from ``sample_phase(ip, tau) -> states`` of each segment."""
        vals = self.colloc.sample_into({"durations": durations}, sample_phase)
        vals.update({n: scalars.get(n, 0.0) for n in self.scalars})
        return self.layout.pack(vals)

    def full_step_sampler(self, w, p):
        """``(sample(ip, tau), durations)`` of the full step that a half-step solution
        stands for: the half step and its mirror image (time reversed, legs swapped)
        about the symmetric point."""
        if self.cycle.closure != "symmetric_point":
            raise ValueError("full_step_sampler is the half step's")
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
