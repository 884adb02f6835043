"""Pseudo-arclength continuation of ``G(u, lam) = 0``: predictor, corrector, step control,
special points, targets.

One step from the last point ``a`` with unit direction ``d`` (tangent, or secant):

1. correct ``a + ds d`` with the branch's :class:`~.corrector.Corrector` (its LU kept
   across steps, locations and landings); on failure (or a turn
   sharper than ``StepControl.max_turn_deg``) retry with smaller steps down to ``ds_min``,
   then with the problem's ``fallback`` hook; if all fail the branch ends with a
   ``failed`` point (the last converged point, with a note saying so);
2. evaluate the new point ``b`` (tangent, multipliers, margins);
3. locate every special point between ``a`` and ``b``, and land on every target (and on
   the ends of ``lam_range``) crossed between them, on each monotone piece of the step
   (a fold inside a step splits it);
4. insert these points in order of ``sigma``; stop at a ``bound`` or at the end of the
   range, else append ``b`` and adapt ``ds``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from . import special as sp_
from .branch import Branch, Point
from .corrector import Corrector
from .linalg import SingularMatrix
from .predictor import initial_tangent, secant
from .protocol import Problem
from .state import State, evaluate
from .stepsize import StepControl


@dataclass
class _Event:
    """A point found inside a step, at ``sigma`` along it; ``stop`` ends the branch."""

    sigma: float
    point: Point
    stop: str | None = None


@dataclass(frozen=True)
class _Settings:
    problem: Problem
    corrector: Corrector
    control: StepControl
    lam_tol: float
    lam_range: tuple[float, float]
    targets: tuple[float, ...]
    branch_points: bool


def _point(cfg: _Settings, state: State, *, ds, iterations, status, special=None,
           target=None, **data) -> Point:
    """A :class:`Point` from a :class:`State`, with the monitor data every point carries."""
    base = {"residual_norm": state.residual_norm, "solve_time_s": state.solve_time_s,
            "max_multiplier_modulus": state.max_modulus, "stable": state.stable,
            "margins": dict(state.margins), "det_sign": state.det_sign}
    if state.multipliers is not None:
        base["multipliers"] = state.multipliers
    if state.events:  # the problem's own test functions, by the special point they locate
        base["events"] = {special: value for (special, _), value in state.events.items()}
    base.update(data)
    return Point(u=state.u, lam=state.lam, tangent=state.t, ds=float(ds), iterations=iterations,
                 status=status, special=special, target=target, data=base)


def _start(cfg: _Settings, u0, lam0, direction, tangent0=None) -> tuple[State | None, int, str]:
    """Correct the start point at fixed ``lam0``; its state, iterations and a status.

    The start tangent has ``direction * t_lam > 0``, or, given ``tangent0``, is oriented
    like it (a start next to a branch point, where ``t_lam`` may be ~0)."""
    corrector = cfg.corrector
    res = corrector.fixed(u0, lam0)
    status = "start"
    fallback = getattr(cfg.problem, "fallback", None)
    if not res.converged and fallback is not None:
        u_fb = fallback(np.asarray(u0, dtype=float), lam0)
        if u_fb is not None:
            res = corrector.fixed(u_fb, lam0)
            status = "fallback"
    if not res.converged:
        return None, res.iterations, res.status
    lin = res.linearization
    t_ref = initial_tangent(lin.Ju, lin.G_lam, direction) if tangent0 is None else tangent0
    return (evaluate(cfg.problem, res.u, lam0, t_ref, corrector, lin, res.time_s),
            res.iterations, status)


def _step(cfg: _Settings, a: State, d: np.ndarray, ds: float):
    """One corrected step from ``a``: ``(state, iterations, tested_iterations, ds, status)``,
    or a failure note."""
    problem, control, corrector = cfg.problem, cfg.control, cfg.corrector
    while True:
        # Newton proper (no chord steps): its iteration count steers the step length,
        # and with it which points the monitors see (a pair of multiplier crossings inside
        # one step is not seen)
        res = corrector.arclength(a.x, d, ds, chord=False)
        why = f"{res.status}, residual {res.residual_norm:.3g}"
        if res.converged:
            try:
                b = evaluate(problem, res.u, res.lam, d, corrector, res.linearization,
                             res.time_s)
                if control.too_sharp(a.t, b.t, ds):
                    why = "tangent turned too sharply"
                elif control.moved_too_far(sp_.multiplier_move(a, b), ds):
                    why = "a multiplier moved too far"
                else:
                    return b, res.iterations, res.tested_iterations, ds, "converged"
            except SingularMatrix:
                why = "singular bordered system at the corrected point"
        smaller = control.after_failure(ds)
        if smaller is None:
            break
        ds = smaller
    note = f"corrector failed at ds_min={ds:.3g} ({why})"
    fallback = getattr(problem, "fallback", None)
    if fallback is None:
        return note + "; no fallback"
    x_pred = a.x + ds * d
    u_fb = fallback(x_pred[:-1], float(x_pred[-1]))
    if u_fb is None:
        return note + "; fallback found no solution"
    res = corrector.fixed(u_fb, float(x_pred[-1]))
    if res.converged:
        try:
            return (evaluate(problem, res.u, res.lam, d, corrector, res.linearization,
                             res.time_s),
                    res.iterations, res.tested_iterations, ds, "fallback")
        except SingularMatrix:
            return note + "; fallback point has a singular bordered system"
    return note + f"; Newton from the fallback's answer: {res.status}"


def _crossed(l0: float, l1: float, value: float) -> bool:
    """``value`` lies between ``l0`` (excluded) and ``l1`` (included)."""
    return (l0 - value) * (l1 - value) < 0 or (l1 == value and l0 != value)


def _events(cfg: _Settings, a: State, b: State, b_iterations: int, d: np.ndarray,
            notes: list[str]) -> list[_Event]:
    """Special points, targets and range ends between ``a`` and ``b``, sorted by ``sigma``."""
    problem = cfg.problem
    sigma_b = float(d @ (b.x - a.x))
    cache = {0.0: (a, 0), sigma_b: (b, b_iterations)}

    def phi_it(s: float) -> tuple[State, int]:
        if s not in cache:
            # a step landing exactly on a singular point (a branch point) is nudged by far
            # less than lam_tol, so that the bordered system can be solved
            # (or its bordered matrix there, for the tangent)
            for shift in (0.0, 1e-3 * cfg.lam_tol, -1e-3 * cfg.lam_tol):
                res = cfg.corrector.arclength(a.x, d, s + shift)
                if res.converged:
                    try:
                        cache[s] = (evaluate(problem, res.u, res.lam, d, cfg.corrector,
                                             res.linearization, res.time_s), res.iterations)
                        break
                    except SingularMatrix:
                        continue
                if res.status != "singular":
                    break
            if s not in cache:
                status = "singular bordered system" if res.converged else res.status
                raise sp_.LocationFailed(f"corrector {status} at sigma={s:.6g}")
        return cache[s]

    def phi(s: float) -> State:
        return phi_it(s)[0]

    events: list[_Event] = []

    def locate(kind: str, psi, data_fn, stop=None, bracket=None, special_of=None) -> None:
        """Locate the sign change of ``psi`` in ``bracket`` (default: the whole step) and
        add the point; ``special_of(data)`` names it from its located data (a crossing's
        kind), else it is ``kind``."""
        s0, s1 = bracket or (0.0, sigma_b)
        t0, n_cached = time.perf_counter(), len(cache)
        try:
            s = sp_.locate(phi, psi, s0, s1, cfg.lam_tol)
            state, iterations = phi_it(s)
            data = {"located": True, "evaluations": len(cache) - n_cached, **data_fn(state)}
        except (sp_.LocationFailed, SingularMatrix, ValueError) as exc:
            bracket_reached = getattr(exc, "bracket", None)
            why = _plain(exc)
            if bracket_reached is None:
                s = s1
                state, iterations = phi_it(s1)
                lam_lo = phi(s0).lam
                notes.append(f"{kind} between lam={lam_lo:.10g} and {state.lam:.10g} not "
                             f"located: {why}")
                data = {"located": False, **data_fn(state),
                        "lam_bracket": abs(state.lam - lam_lo),
                        "note": f"between {lam_lo:.10g} and {state.lam:.10g}, not located: "
                                f"{why}"}
            else:  # the closest bracket the corrector reached: its nearer end
                s, width = bracket_reached
                state, iterations = phi_it(s)
                notes.append(f"{kind} at lam={state.lam:.10g} bracketed to {width:.2g} in lam, "
                             f"not to lam_tol: {why}")
                data = {"located": False, "lam_bracket": width, **data_fn(state),
                        "note": f"bracketed to {width:.2g} in lam, not located to "
                                f"{cfg.lam_tol:g}: {why}"}
        special = kind if special_of is None else special_of(data)
        point = _point(cfg, state, ds=s, iterations=iterations, status="located",
                       special=special, **data)
        point.data["time_s"] = time.perf_counter() - t0  # with the point's monitors
        events.append(_Event(s, point, stop))

    if sp_.fold_crossed(a, b):
        locate(sp_.FOLD, sp_.fold_test, lambda st: sp_.fold_data(st, a, b, sigma_b))
    if cfg.branch_points and sp_.branch_point_crossed(a, b):
        locate(sp_.BRANCH_POINT, sp_.branch_point_test, sp_.branch_point_data)
    try:
        crossings = sp_.multiplier_crossings(phi, 0.0, sigma_b, a, b)
    except SingularMatrix:
        crossings = sp_.multiplier_crossings(phi, 0.0, sigma_b, a, b, sp_.MAX_REFINE_DEPTH)
    for detected, s0, s1 in crossings:
        locate(sp_.CROSSING_SPECIAL[detected], sp_.MULTIPLIER_TESTS[detected],
               lambda st, k=detected: sp_.multiplier_data(st, k), bracket=(s0, s1),
               special_of=lambda data: sp_.CROSSING_SPECIAL[data["kind"]])
    for name in sp_.bound_crossings(a, b):
        locate(sp_.BOUND, sp_.bound_test(name),
               lambda st, name=name: {"kind": name, "margin": name}, stop="bound")
    for special, kind in sp_.event_crossings(a, b):
        locate(special, sp_.event_test((special, kind)),
               lambda st, kind=kind: {"kind": kind, "event": True})
    events[:] = _merged(events, cfg.lam_tol)

    # targets and range ends, on each monotone piece of the step (folds split it)
    folds = sorted(((e.sigma, e.point) for e in events
                    if e.point.special == sp_.FOLD and e.point.data["located"]),
                   key=lambda item: item[0])
    knots = [(0.0, a.u, a.lam)] + [(s, p.u, p.lam) for s, p in folds] + [(sigma_b, b.u, b.lam)]
    lo, hi = cfg.lam_range
    values = {v: False for v in cfg.targets if lo <= v <= hi} | {lo: True, hi: True}
    for (s0, u0, l0), (s1, u1, l1) in zip(knots[:-1], knots[1:]):
        for value, is_end in sorted(values.items()):
            if not _crossed(l0, l1, value):
                continue
            landed = _land(cfg, a, d, value, (s0, u0, l0), (s1, u1, l1), phi, notes)
            if landed is None:
                continue
            s, state, iterations, t_land = landed
            target = value if value in cfg.targets else None
            extra = ({"kind": sp_.KIND_RANGE, "note": f"branch leaves lam_range at {value:.10g}"}
                     if is_end else {})
            t1 = time.perf_counter()
            point = _point(cfg, state, ds=s, iterations=iterations, status="target",
                           target=target, special=sp_.END if is_end else None, **extra)
            point.data["time_s"] = t_land + time.perf_counter() - t1
            events.append(_Event(s, point, "range" if is_end else None))
    return sorted(events, key=lambda e: e.sigma)


#: two located points of one special point closer than this (times ``max(1, |lam|)``) in
#: lam are one: a multiplier's crossing is located to ``lam_tol`` by a different test
#: function than the fold or branch point it is part of
MERGE_TOL = 1e-6


def _merged(events: list[_Event], lam_tol: float) -> list[_Event]:
    """The events without duplicates: a ``+1`` crossing at a fold or a bordered-determinant
    branch point is that point (which records the multiplier), a fold at a point of the
    problem's own test functions (``events``: a cusp of a curve of folds is where the curve
    turns) is that point (``turns`` True), and two points of one special and kind at the
    same lam are one."""
    def same(e, f):
        tol = max(MERGE_TOL, 10 * lam_tol) * max(1.0, abs(e.point.lam))
        return abs(e.point.lam - f.point.lam) <= tol

    own = [e for e in events if e.point.data.get("event")]
    kept: list[_Event] = []
    for e in events:
        p = e.point
        if p.special == sp_.FOLD and p.data.get("located"):
            host = next((f for f in own if same(e, f)), None)
            if host is not None:
                host.point.data["turns"] = True
                continue
        if p.data.get("kind") == sp_.KIND_PLUS and p.data.get("multiplier") is not None:
            host = next((f for f in kept if f.point.special in (sp_.FOLD, sp_.BRANCH_POINT)
                         and f.point.data.get("kind") != sp_.KIND_PLUS and same(e, f)), None)
            if host is not None:
                host.point.data["multiplier"] = p.data["multiplier"]
                if host.point.special == sp_.FOLD:
                    host.point.data["kind"] = sp_.KIND_PLUS
                continue
        if any(f.point.special == p.special and f.point.data.get("kind") == p.data.get("kind")
               and same(e, f) for f in kept):
            continue
        kept.append(e)
    return kept


def _repeats(points: list[Point], point: Point, lam_tol: float) -> bool:
    """``point`` is the special point the branch's last special point already is (a
    crossing located at the end of one step is not found again by the next: its counts
    changed in the first)."""
    last = next((p for p in reversed(points) if p.special is not None), None)
    if last is None or point.special is None or point.special in (sp_.END, sp_.FAILED):
        return False
    tol = max(MERGE_TOL, 10 * lam_tol) * max(1.0, abs(point.lam))
    return (last.special == point.special and last.data.get("kind") == point.data.get("kind")
            and abs(last.lam - point.lam) <= tol and np.allclose(last.u, point.u, atol=1e-6))


def _plain(exc: Exception) -> str:
    """The reason of a failed location in the package's words (scipy's messages say
    nothing to a user)."""
    if isinstance(exc, ValueError) and "different signs" in str(exc):
        return ("its test function has the same sign at both ends of the bracket (two "
                "crossings of one kind there, or one that leaves and comes back)")
    return str(exc)


def _land(cfg: _Settings, a: State, d, value, k0, k1, phi, notes):
    """Solve at exactly ``lam = value`` between knots ``k0 = (s0, u0, l0)`` and ``k1``.

    Natural-parameter Newton from the linear interpolation in lam; if it fails or lands
    outside the piece ``[s0, s1]`` (another part of the branch), from the point located
    by ``lam(phi(sigma)) = value`` instead. Returns ``(sigma, state, iterations, time)``.
    """
    t0 = time.perf_counter()
    (s0, u0, l0), (s1, u1, l1) = k0, k1
    margin = 1e-8 * max(abs(s1), 1.0)

    def solve_from(u_pred):
        res = cfg.corrector.fixed(u_pred, value)
        if not res.converged:
            return None
        state = evaluate(cfg.problem, res.u, value, d, cfg.corrector, res.linearization,
                         res.time_s)
        s = float(d @ (state.x - a.x))
        return (s, state, res.iterations) if s0 - margin <= s <= s1 + margin else None

    try:
        landed = solve_from(u0 + (value - l0) / (l1 - l0) * (u1 - u0))
        if landed is None:
            s = sp_.locate(phi, lambda st: st.lam - value, s0, s1, 1e-3 * cfg.lam_tol)
            landed = solve_from(phi(s).u)
    except (sp_.LocationFailed, SingularMatrix, ValueError) as exc:
        notes.append(f"lam={value:.10g} crossed but not landed on: {_plain(exc)}")
        return None
    if landed is None:
        notes.append(f"lam={value:.10g} crossed but not landed on: Newton at fixed lam failed")
        return None
    return (*landed, time.perf_counter() - t0)


def continuation(problem: Problem, u0: np.ndarray, lam0: float, *,
                 lam_range: tuple[float, float], direction: int = +1, ds: float = 0.01,
                 ds_min: float = 1e-6, ds_max: float = 0.1, max_points: int = 500,
                 tol: float = 1e-10, step_tol: float = 1e-10, max_newton: int = 10,
                 targets: Sequence[float] | None = None, predictor: str = "tangent",
                 lam_tol: float = 1e-10, branch_points: bool = True,
                 step_control: StepControl | None = None,
                 progress: Callable[[Point], None] | None = None,
                 tangent0: np.ndarray | None = None) -> Branch:
    """Follow the branch of ``G(u, lam) = 0`` through ``(u0, lam0)`` by pseudo-arclength.

    Parameters
    ----------
    problem : Problem
        Square system with ``residual`` and ``jacobian`` (optional hooks ``admissible``,
        ``monitor``, ``fallback``; see :mod:`.protocol`).
    u0, lam0 : start guess; corrected at fixed ``lam0`` first.
    lam_range : (lo, hi)
        The branch stops where lam leaves it (landing exactly on the end, ``special="end"``).
    direction : +1 or -1
        Initial sign of ``dlam``.
    ds, ds_min, ds_max : initial, smallest and largest step (arclength in ``(u, lam)``).
    max_points : int
        Stop after this many points (special and target points included).
    tol, max_newton : Newton's convergence test (``max |G| <= tol``) and iteration limit
        (:class:`~.corrector.Corrector`).
    step_tol : float
        The relative step size the step-length control counts a step's iterations to
        (:attr:`~.corrector.CorrectorResult.tested_iterations`); not a convergence test.
    targets : sequence of float, optional
        lam values to land on exactly (``Point.target``) each time the branch crosses them.
    predictor : ``"tangent"`` or ``"secant"``
    lam_tol : float
        Location tolerance of special points in lam.
    branch_points : bool
        Detect and locate branch points (sign of the bordered determinant).
    step_control : StepControl, optional
        Replaces the default ``StepControl(ds_min, ds_max)``.
    progress : callable, optional
        Called with every point appended to the branch.
    tangent0 : ndarray, shape (n+1,), optional
        Orientation of the start tangent in place of ``direction`` (the start tangent is
        the one with a positive product with it): used by :func:`~.switch.switch`.

    Returns
    -------
    Branch
        Points in order of traversal; ``stop_reasons == [reason]`` with reason one of
        ``"range"``, ``"bound"``, ``"max_points"``, ``"failed"``.
    """
    if predictor not in ("tangent", "secant"):
        raise ValueError(f"predictor must be 'tangent' or 'secant', got {predictor!r}")
    if direction not in (1, -1):
        raise ValueError(f"direction must be +1 or -1, got {direction!r}")
    control = step_control or StepControl(ds_min=ds_min, ds_max=ds_max)
    lo, hi = sorted(map(float, lam_range))
    if not lo <= lam0 <= hi:
        raise ValueError(f"lam0={lam0} is outside lam_range=({lo}, {hi})")
    cfg = _Settings(problem, Corrector(problem, tol=tol, max_iter=max_newton,
                                       step_tol=step_tol),
                    control, lam_tol, (lo, hi), tuple(sorted(map(float, targets or ()))),
                    branch_points)
    branch = Branch()
    callbacks = [0.0]  # seconds spent in ``progress``: the caller's, not a point's

    def add(point: Point) -> None:
        branch.points.append(point)
        if progress is not None:
            t = time.perf_counter()
            progress(point)
            callbacks[0] += time.perf_counter() - t

    t0 = time.perf_counter()
    state, iterations, status = _start(cfg, u0, lam0, direction, tangent0)
    if state is None:
        n = np.asarray(u0).size
        add(Point(u=np.asarray(u0, dtype=float), lam=float(lam0), tangent=np.zeros(n + 1), ds=0.0,
                  iterations=iterations, status="failed", special=sp_.FAILED,
                  data={"kind": sp_.KIND_CORRECTOR,
                        "note": f"start point not converged ({status})"}))
        branch.stop_reasons.append("failed")
        return branch
    point = _point(cfg, state, ds=0.0, iterations=iterations, status=status,
                   target=float(lam0) if float(lam0) in cfg.targets else None)
    point.data["time_s"] = time.perf_counter() - t0
    add(point)

    ds = control.clip(ds)
    x_prev = None
    while len(branch.points) < max_points:
        t0, callbacks[0] = time.perf_counter(), 0.0
        d = state.t if predictor == "tangent" or x_prev is None else secant(x_prev, state.x)
        step = _step(cfg, state, d, ds)
        if isinstance(step, str):
            add(_point(cfg, state, ds=0.0, iterations=0, status="failed", special=sp_.FAILED,
                       kind=sp_.KIND_CORRECTOR, note=step + "; this is the last converged point"))
            branch.stop_reasons.append("failed")
            break
        new, iterations, tested, ds_used, status = step
        stop = None
        events = _events(cfg, state, new, iterations, d, branch.notes)
        for event in events:
            if _repeats(branch.points, event.point, cfg.lam_tol):
                continue
            add(event.point)
            if event.stop:
                stop = event.stop
                break
        if stop is None and not lo <= new.lam <= hi:
            branch.notes.append(f"lam={new.lam:.10g} outside lam_range, end not landed on")
            stop = "range"
        if stop:
            branch.stop_reasons.append(stop)
            break
        point = _point(cfg, new, ds=ds_used, iterations=iterations, status=status)
        # the step, its tangent and monitors: all since t0 but the event points' own time
        point.data["time_s"] = time.perf_counter() - t0 - callbacks[0] - sum(
            e.point.data["time_s"] for e in events)
        add(point)
        x_prev, state = state.x, new
        ds = control.after_success(ds_used, tested)
    else:
        branch.stop_reasons.append("max_points")
    return branch


def continuation_both(problem: Problem, u0: np.ndarray, lam0: float, **options) -> Branch:
    """Both directions from ``(u0, lam0)``, joined: from the ``direction=-1`` end to the
    ``direction=+1`` end, in order of traversal (``options`` as for :func:`continuation`)."""
    options.pop("direction", None)
    down = continuation(problem, u0, lam0, direction=-1, **options)
    up = continuation(problem, u0, lam0, direction=+1, **options)
    return Branch.join(down, up)
