"""SLIP_COP families: at each grid point, the gaits of every apex COP speed in the bounds.

At fixed apex speed, apex height and theta0 the SLIP_COP gaits form a one-parameter family
in the apex COP speed fd_r (``cop.apex_speed``). :func:`trace_family` follows it by
pseudo-arclength continuation (:class:`~slipcop_ocp.branches.GaitBranchProblem`, the
entry's solver) over the COP bounds [fd_LB, fd_UB] at the point, both ways from a start
member, landing exactly on the member the configured ``cop.selection`` picks
(``apex_speed_fraction``, ``fixed_apex_speed``; ``min_stiffness``: the traced member of
least k). Its row of ``families.csv`` records the extent of the traced members (min/max of
k, fd_r, fd_l, D_COP, gamma, swing/stance; see :data:`~.table.FAMILY_QUANTITIES`), how
each end of the family ended, the rule's member and the time spent.

Only the members the row writes are judged (re-simulated, :meth:`GaitBranchProblem.gait`):
the landings at :data:`SAMPLE_FRACTIONS` of the bounds, the rule's member and the two
ends. The other corrected points are traced by the corrector only; the extents are taken
over all corrected points, from their collocated full step (the half step and its mirror
image, the exact collocation polynomials; :func:`corrected_values`), so an interior
extremum is still resolved to the continuation's step. A corrected point whose
collocated step fails one of the re-simulation's walking-step guards is judged too (and
left out when it does not verify): the gait system's rows do not keep the COM from rising
after the apex (leg force above body weight there), and families do run through such
roots.

By the moving-frame invariance (docs/formulation.md, "The moving frame"; theta0 and the
apex height are fixed along a family) a family at lab apex speed v is the speed branch at
the relative speeds ``v - fd_r``: the row records that interval
(``relative_speed_min/max``).

The start member is the line's verified gait at the point; where the line has none,
cold solves at apex COP speeds at :data:`PROBE_FRACTIONS` of the bounds. A family is
``empty`` when no start member is found (the note lists what was tried): then there is
no gait at this speed and height within the bounds, as far as these starts can tell.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import arclength
from ..branches import LAM_TOL, GaitBranchProblem
from ..config import from_dict, to_dict
from ..judge import gait_result
from ..metrics import gait_metrics
from ..model import STEP_PHASES
from ..result import PhaseTrajectory
from ..transcription import segment_intervals
from ..walking_domain import speed_class
from .plan import family_id
from .table import FAMILY_COLUMNS, FAMILY_QUANTITIES

PROBE_FRACTIONS = (0.25, 0.75)
MAX_POINTS = 200  # per direction
#: apex COP speeds landed on exactly (fractions of the bounds), besides the rule's member
#: and the ends: the members the extents are taken over include at least these
SAMPLE_FRACTIONS = tuple(i / 10 for i in range(1, 10))
DS0, DS_MAX_FAMILY = 0.05, 0.3  # arclength steps (as a sweep line's)


class FamilyProblem(GaitBranchProblem):
    """The family in ``cop.apex_speed`` without the stability monitor: a family row
    records extents, not stability changes (no Floquet multipliers per step)."""

    monitor = None


def with_fixed_apex_cop_speed(config, fd: float):
    """A copy of ``config`` whose apex COP speed is fixed at ``fd`` (a square problem)."""
    raw = to_dict(config)
    raw["cop"]["selection"] = "fixed_apex_speed"
    raw["cop"]["apex_speed"] = float(fd)
    return from_dict(raw, source=config.source)


def rule_apex_speed(config) -> float | None:
    """The apex COP speed the configured selection picks at ``config``'s point, if it is
    a fixed value there (else None: the rule is applied to the traced members)."""
    lo, hi = config.cop_bounds
    sel = config.cop.selection
    if sel == "apex_speed_fraction":
        return lo + config.cop.apex_speed_fraction * (hi - lo)
    if sel == "fixed_apex_speed":
        return float(config.cop.apex_speed)
    return None


def _value(gait, name):
    if hasattr(gait, name) and name in ("stiffness", "cop_speed_apex", "cop_speed_touchdown"):
        return float(getattr(gait, name))
    return (gait.metrics or {}).get(name)


#: Margins of the walking-step guards on a corrected point's collocated step: the
#: polynomials are exact to the collocation's discretisation error (about 1e-10), so a
#: guard that fails by more than this is a real violation
GUARD_TOLERANCE = 1e-8


def _walking_step(trajectory, stiffness: float) -> bool:
    """The re-simulation's event guards (``verify``), on the collocated step: no rise of
    the COM in single stance 1 (the starting apex a maximum of the height: the
    verification's ``no_touchdown``) and no stance leg longer than its rest length
    inside a phase (``flight_before_touchdown``, ``front_leg_liftoff_first``,
    ``flight_before_apex``). The gait system's rows do not impose the first, so a branch
    can pass through points that are roots but not walking steps."""
    first = trajectory[0]
    if np.max(first.states[1:, first.phase.index("yd")]) > GUARD_TOLERANCE:
        return False
    # a rise shorter than the first sample gap: the apex's vertical acceleration, the leg
    # force's vertical part minus the weight (k (1 - y0) - 1 with the COM above the COP)
    x, y, f = (first.states[0, first.phase.index(n)] for n in ("x", "y", "f_r"))
    length = math.hypot(x - f, y)
    if stiffness * (1.0 - length) * y / length - 1.0 > -GUARD_TOLERANCE:
        return False
    for pt in trajectory:
        x, y = pt.states[1:-1, 0], pt.states[1:-1, 2]
        for leg in pt.phase.stance:
            f = pt.states[1:-1, pt.phase.index(f"f_{leg}")]
            if np.max(np.hypot(x - f, y)) > 1.0 + GUARD_TOLERANCE:
                return False
    return True


def corrected_values(problem, u, lam) -> dict | None:
    """The family quantities (:data:`FAMILY_QUANTITIES`) of a corrected point, not judged;
    None if its collocated step fails a walking-step guard (:func:`_walking_step`; the
    caller judges such a point instead).

    The point's full step is the half step and its mirror image
    (``full_step_sampler``), sampled at ``degree + 1`` evenly spaced points per
    collocation interval of each phase: the metrics' polynomial refinement through them
    reproduces the collocation polynomials exactly.
    """
    tr = problem.transcription
    cfg = problem.config_at(lam)
    w = problem.w(u, lam)
    p, _ = problem.parameters(lam)
    vals = tr.layout.unpack(w)
    sample, durations = tr.full_step_sampler(w, p)
    n1, nh = segment_intervals(tr.cycle, tr.structure.intervals)
    counts = (n1, 2 * nh, n1)  # the mirrored half step's intervals in the full step
    d = tr.structure.degree
    trajectory, t0 = [], 0.0
    for ip, (phase, n, T) in enumerate(zip(STEP_PHASES, counts, durations)):
        tau = np.linspace(0.0, 1.0, n * d + 1)
        trajectory.append(PhaseTrajectory(phase.name, t0 + tau * T, sample(ip, tau)))
        t0 += T
    if not _walking_step(trajectory, float(vals["stiffness"])):
        return None
    result = gait_result(cfg, "collocation", stiffness=vals["stiffness"],
                         cop_speed_apex=vals["cop_speed_apex"],
                         cop_speed_touchdown=vals["cop_speed_touchdown"],
                         phase_durations=durations, periodicity_error=[0.0] * 5,
                         trajectory=trajectory, solver_status="corrected", iterations=0,
                         solve_time_s=0.0)
    result.config["transcription"]["intervals"] = list(counts)
    result.metrics = gait_metrics(result)
    return {name: _value(result, name) for _, name in FAMILY_QUANTITIES}


def _end_text(p) -> str:
    at = f"fd_r {p.lam:.6g}"
    if p.special == "bound":
        return f"bound ({p.data.get('margin', '')}) at {at}"
    if p.special in ("fold", "end"):
        return f"{p.special} at {at}"
    if p.special == "failed":
        return f"corrector did not converge after {at}"
    return f"stopped after {MAX_POINTS} points at {at}"


def trace_family(config, start, solver) -> dict:
    """The family row of one grid point (without ids and the point's coordinates).

    ``config``: the point's config (the entry's rule); ``start``: a verified gait there
    (the line's) or None.
    """
    lo, hi = config.cop_bounds
    rule_fd = rule_apex_speed(config)
    row = {c: None for c in FAMILY_COLUMNS}
    row.update(cop_speed_lower_bound=lo, cop_speed_upper_bound=hi,
               rule=config.cop.selection, members=0)
    tried = []
    origin = "line gait"
    if start is None or not start.converged:
        start = None
        for f in PROBE_FRACTIONS:
            fd = lo + f * (hi - lo)
            result = solver.solve(with_fixed_apex_cop_speed(config, fd))
            if result.converged:
                start, origin = result, f"cold start at fd_r {fd:.6g}"
                break
            tried.append(f"{fd:.6g} ({result.failure})")
    if start is None:
        row.update(status="empty", start="none",
                   note=f"no gait at this point within the COP bounds [{lo:.6g}, {hi:.6g}]: "
                   "the line has no verified gait here and cold starts at fd_r "
                   + ", ".join(tried) + " did not converge")
        return row
    fd0 = float(start.cop_speed_apex)
    family_config = with_fixed_apex_cop_speed(config, min(max(fd0, lo), hi))
    problem = FamilyProblem(family_config, "cop.apex_speed", solver)
    u0 = problem.u_of(start.warm_start["x"])
    targets = [lo + f * (hi - lo) for f in SAMPLE_FRACTIONS]
    if rule_fd is not None:
        targets.append(rule_fd)
    branch = arclength.continuation_both(
        problem, u0, fd0, lam_range=(min(lo, fd0), max(hi, fd0)), targets=targets,
        ds=DS0, ds_max=DS_MAX_FAMILY, max_points=MAX_POINTS, lam_tol=LAM_TOL,
        branch_points=False)
    points = [p for p in branch.points
              if not str(p.data.get("note", "")).startswith("start point not converged")]
    ends = {id(branch.points[0]), id(branch.points[-1])}
    members, judged, rejected = [], 0, 0  # (point, its quantities, its gait if judged)
    for p in points:
        values = None
        if p.target is None and id(p) not in ends:  # not written to the row
            values = corrected_values(problem, p.u, p.lam)
        if values is not None:
            members.append((p, values, None))
        else:  # written to the row, or failing a walking-step guard: judged
            gait = problem.gait(p.u, p.lam)
            judged += 1
            if gait.converged:
                members.append((p, {name: _value(gait, name) for _, name in
                                    FAMILY_QUANTITIES}, gait))
            else:
                rejected += 1
    row.update(start=origin, members=len(members),
               end_low=_end_text(branch.points[0]), end_high=_end_text(branch.points[-1]))
    if not any(g is not None for _, _, g in members):
        row.update(status="empty", note="the family's judged points did not verify: "
                   + "; ".join(branch.notes)[:300])
        return row
    row["status"] = "family"
    for stem, name in FAMILY_QUANTITIES:
        values = [v for v in (q[name] for _, q, _ in members) if v is not None]
        if values:
            row[f"{stem}_min"], row[f"{stem}_max"] = min(values), max(values)
    if row["fd_r_min"] is not None:
        row["relative_speed_min"] = config.apex.speed - row["fd_r_max"]
        row["relative_speed_max"] = config.apex.speed - row["fd_r_min"]
    pick, notes = None, []
    if rule_fd is not None:
        pick = next((g for p, _, g in members if p.target == rule_fd and g is not None), None)
        if pick is None:
            notes.append(f"the rule's fd_r {rule_fd:.6g} is not on the traced family")
    elif config.cop.selection == "min_stiffness":
        p, _, pick = min(members, key=lambda m: float(m[1]["stiffness"]))
        if pick is None:
            pick = problem.gait(p.u, p.lam)
            judged += 1
            pick = pick if pick.converged else None
        notes.append("the rule's member: the traced member of least k")
    else:
        notes.append(f"rule {config.cop.selection}: not applied to the family")
    if pick is not None:
        for stem, name in FAMILY_QUANTITIES:
            row[f"rule_{stem}"] = _value(pick, name)
    notes.append(f"judged {judged} of the {len(points)} corrected points (the landings, the "
                 "rule's member, the ends, any that fails a walking-step guard)"
                 + (f", {rejected} not verified and left out" if rejected else ""))
    row["note"] = "; ".join(notes)
    return row


def family_events(entry, runs, solver, scale: float):
    """The ``families.csv`` rows of an entry's grid points (one per line and point)."""
    for run in runs:
        line = run.line
        gaits = {}
        for b in run.branches:
            for land in b.landed:
                if land.gait.converged and land.index not in gaits:
                    gaits[land.index] = land.gait
        for i, config in enumerate(run.configs):
            t0 = time.perf_counter()
            row = trace_family(config, gaits.get(i), solver)
            speed = line.apex_speed(i)
            row.update(family_id=family_id(line, i), model=config.model, mu=config.mu,
                       branch=line.branch, line=line.line_id, direction=line.direction,
                       point=i, height_fraction=line.height_fraction(i), apex_speed=speed,
                       apex_speed_mps=speed * scale,
                       speed_class=speed_class(speed * scale) or "",
                       apex_height=config.apex.height,
                       touchdown_angle_rad=config.touchdown_angle_rad,
                       family_time_s=time.perf_counter() - t0)
            yield {"kind": "family", "row": row, "gait": None}
