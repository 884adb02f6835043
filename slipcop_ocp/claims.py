"""The paper's statements against this package's numbers: one :class:`Claim` per value the
paper states, judged per gait family by the rules of :mod:`slipcop_ocp.verdicts`
(:func:`paper_claims`: Table 1, Fig. 5, the VPP factor, the errors at named speeds, the
trends and the speed ranges)."""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field

import numpy as np

from . import verdicts
from .sweep_rows import (
    apex_mps,
    converged,
    curve_order,
    family_order,
    fig6_rows,
    grid_spacing_mps,
    height_lines,
    mean_errors_by_speed,
)
from .table1 import TABLE1_INDEPENDENT, TABLE1_PAPER, table1_tolerances
from .verdicts import half_unit
from .walking_domain import SPEED_CLASSES_MPS, speed_class


@dataclass
class Claim:
    """One value the paper states, this package's value, and the verdict.

    ``agrees`` is None when the sweep cannot give the value; ``rule`` names the row of
    :data:`TOLERANCES` that decided it and ``tolerance`` is that rule's number here.
    """

    statement: str
    paper: str
    ours: str
    difference: str
    agrees: bool | None
    why: str
    rule: str = "printed"
    tolerance: float | None = None
    paper_value: float | None = None
    ours_value: float | None = None
    id: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        return {True: "yes", False: "no", None: "not testable"}[self.agrees]


def _pct(x):
    return f"{100 * x:.1f} %"


def _fmt(x, digits=3):
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def _value_claim(cid, statement, paper: str, ours, why_differs, unit="", tol=None,
                 rule="printed", digits=3, extra=None):
    """A value the paper prints against ours; ``tol`` defaults to the printed rule."""
    pv = float(paper)
    tol = half_unit(paper) if tol is None else tol
    extra = dict(extra or {})
    if ours is None or not np.isfinite(ours):
        return Claim(statement, f"{paper}{unit}", "n/a", "n/a", None, why_differs, rule,
                     tol, pv, None, cid, extra)
    diff = ours - pv
    agrees = bool(abs(diff) <= tol)
    text = (f"{diff:+.1f} points" if unit == " %" else
            f"{diff:+.3f} ({100 * diff / pv:+.1f} %)")
    return Claim(statement, f"{paper}{unit}", f"{ours:.{digits}f}{unit}", text, agrees,
                 "" if agrees else why_differs, rule, tol, pv, float(ours), cid, extra)


def _nearest(speeds, speed, spacing):
    """Index of the grid speed standing for ``speed`` (rule "speed"), or a reason."""
    speeds = np.asarray(speeds, float)
    if not len(speeds):
        return None, "no gaits of this family in this sweep"
    i = int(np.argmin(np.abs(speeds - speed)))
    v = speeds[i]
    limit = spacing / 2 if spacing else 0.0
    if abs(v - speed) > limit + 1e-9:
        return None, (f"no gait of this family within half the grid spacing ({limit:.3f} "
                      f"m/s) of {speed} m/s (nearest {v:.3f} m/s)")
    return i, ""


def _spread_text(values, unit="%") -> str:
    if not len(values):
        return ""
    lo, hi = min(values), max(values)
    if unit == "%":
        return f"{100 * lo:+.1f} % to {100 * hi:+.1f} %"
    return f"{lo:.3f} to {hi:.3f}"


def _family_info(mine, all_rows):
    """The ``extra`` of a family claim: its gaits, those excluded on a bound, spread."""
    excluded = [r for r in all_rows if r.get("bound")]
    return {"family": mine[0]["family"] if mine else (all_rows[0]["family"] if all_rows
                                                      else ""),
            "gaits": len(mine), "on_bound": len(excluded)}


def _signed_claim(cid, statement, paper_pct, mine, all_rows, key, sign, why, rule="signed",
                  extra=None):
    """Rule signed on a family's gaits ``mine``: the mean signed error of ``key``."""
    vals = [r[key] for r in mine if isinstance(r.get(key), float)]
    info = dict(_family_info(mine, all_rows), **(extra or {}))
    tol = half_unit(paper_pct) / 100
    paper_text = (f"{paper_pct} %" if sign is None else
                  f"{'+' if sign > 0 else '-'}{paper_pct} %")
    if not vals:
        return Claim(statement, paper_text, "n/a", "n/a", None, why or "no gaits",
                     rule, tol, float(paper_pct) / 100, None, cid, info)
    mean = float(np.mean(vals))
    agrees, compared = verdicts.signed_error(mean, paper_pct, sign)
    target = float(paper_pct) / 100 * (1 if sign is None else sign)
    diff = 100 * (compared - target)
    ours = (f"{100 * mean:+.1f} % (mean of {len(vals)}; spread {_spread_text(vals)}"
            + (f"; {info['on_bound']} on a bound excluded" if info["on_bound"] else "") + ")")
    info.update(mean_signed=mean, spread=[min(vals), max(vals)],
                compared="magnitude" if sign is None else "signed")
    return Claim(statement, paper_text, ours, f"{diff:+.1f} points", agrees,
                 "" if agrees else why, rule, tol, target, mean, cid, info)


def _cop_travel_text(mine):
    if not mine:
        return ""
    travel = np.mean([r["cop_distance_m"] for r in mine])
    ref = np.mean([r["cop_distance_exp_m"] for r in mine])
    fd = [r["cop_speed_apex"] for r in mine]
    return (f"our COP travels {travel:.3f} m per stance there (eq 10: {ref:.3f} m); "
            f"apex COP speeds {min(fd):.3f}-{max(fd):.3f}, from this branch's rule")


def _ratio_text(mine):
    mine = sorted(mine, key=lambda r: r["apex_height"])
    if not mine:
        return ""
    ratios = [r["swing_stance_ratio"] for r in mine]
    text = "our ratios there: " + ", ".join(
        f"{q:.3f} at y0 = {r['apex_height']:.4f}" for q, r in zip(ratios, mine))
    if len(mine) > 1 and np.all(np.diff(ratios) > 0):
        # only said when these rows show it
        text += ("; the ratio rises with the apex height, so the mean depends on the "
                 "heights averaged over, which the paper does not state")
    return text


def _gamma_text(mine):
    gam = np.array([r["vpp_factor"] for r in mine])
    travel = np.array([r["cop_distance_m"] for r in mine])
    text = f"range {gam.min():.2f}-{gam.max():.2f} over {len(mine)} gaits"
    if len(mine) > 2 and np.std(gam) > 0 and np.std(travel) > 0:
        r = float(np.corrcoef(gam, travel)[0, 1])
        text += f"; correlation of gamma with the COP travel per stance over them: {r:.2f}"
    return text


def table1_claims(table1, tolerances=None) -> list:
    """Table 1 stiffness claims; ``tolerances`` from :func:`table1_tolerances` (computed
    here, by re-solving the shipped configs, when not given)."""
    if tolerances is None:
        tolerances = table1_tolerances(table1)
    out = []
    for label, g in table1.items():
        if label not in TABLE1_PAPER:
            continue
        printed = TABLE1_PAPER[label]["stiffness"]
        tol = tolerances.get(label)
        ours = g.stiffness if g.converged else None
        ind = TABLE1_INDEPENDENT.get(label, (None,))[0]
        why = ""
        if tol is None:
            c = Claim(f"Table 1: stiffness of {label}", printed, _fmt(ours), "n/a", None,
                      "the rounding of the paper's inputs could not be propagated (a "
                      "perturbed solve failed or left the branch)", "table1", None,
                      float(printed), ours, f"table1_k_{_slug(label)}")
            out.append(c)
            continue
        if ind is not None and ours is not None:
            why = (f"the independent shooting code of issue 2 gives {ind} (ours "
                   f"{ours:.4f}); the paper's value is {abs(float(printed) - ind):.3f} "
                   f"from it, outside the {tol:.3f} its printed digits allow")
        out.append(_value_claim(f"table1_k_{_slug(label)}", f"Table 1: stiffness of {label}",
                                printed, ours, why, tol=tol, rule="table1"))
    return out


def _slug(label, side=None):
    """An id from a model or curve label: the model and the branch (not the COP rule),
    and the branch side when given."""
    model = label.split(" [")[0]
    branch = ""
    if "[" in label:
        branch = label.split("[")[1].split("]")[0].split(";")[0].split(":")[0]
        branch = branch.removesuffix(" branch")
    text = f"{model} {branch} {side or ''}".replace("-", " ").lower()
    return re.sub(r"[^a-z0-9]+", "_", text).strip("_")


def _family_slug(rows):
    return _slug(rows[0]["curve"], rows[0].get("branch_side"))


def fig5_claims(lines, continued=None) -> list:
    """The Fig. 5 claims: SLIP's k from 22.75 to 29.54 over the heights, its swing/stance
    ratio 'around 0.4' as y0 -> 1, mu = 1's step length 0.46 at y0 = 0.99.

    ``continued`` (from :func:`slipcop_ocp.paper_checks.fig5_continuation`) holds, per
    model, the height branch through the Table 1 gait continued to the ends of
    (sin theta0, 1); without it the sweep's height grid stands in (and the end values
    depend on where the grid ends: said in the row).
    """
    out = []
    source = continued or {}
    slip = source.get("SLIP")
    if slip is None:
        slip = next((d for n, d in lines.items() if n.startswith("SLIP") and "COP" not in n),
                    None)
        where = "the sweep's height grid (not continued to the interval's ends)"
    else:
        where = "the height branch continued to the ends of (sin theta0, 1)"
    if slip is not None and len(slip["apex_height"]) > 1:
        h, k = np.asarray(slip["apex_height"]), np.asarray(slip["stiffness"])
        interval = slip.get("interval") or (math.sin(slip["rows"][0]["touchdown_angle_rad"]),
                                            1.0)
        span = (f"{where}: y0 = {h.min():.4f}-{h.max():.4f} of ({interval[0]:.4f}, 1), "
                f"k = {k.min():.3f}-{k.max():.3f}")
        for cid, printed, stmt in (("fig5a_k_low", "22.75", "lowest"),
                                   ("fig5a_k_high", "29.54", "highest")):
            at = verdicts_heights_at(h, k, float(printed), half_unit(printed))
            reached = bool(at)
            extra = {"heights_reached": at, "k_range": [float(k.min()), float(k.max())],
                     "interval": list(interval), "source": where}
            ours = f"reached at y0 = {', '.join(_height(y) for y in at)}" if at else \
                f"not reached (k {k.min():.3f}-{k.max():.3f})"
            out.append(Claim(f"SLIP stiffness {printed} at the {stmt} apex height of Fig. 5a "
                             "(reached inside the height interval?)", printed, ours,
                             "-" if reached else "outside k's range", reached,
                             "" if reached else span, "reach", half_unit(printed),
                             float(printed), None, cid, extra))
        tr = verdicts.trend(h, k, sign=+1)
        out.append(Claim("SLIP stiffness rises with the apex height (Fig. 5a)", "rises",
                         "n/a" if tr["slope"] is None else
                         f"dk/dy0 = {tr['slope']:+.1f} +- {tr['standard_error']:.1f} "
                         f"(fit over {tr['points']} heights)", "-", tr["agrees"],
                         "" if tr["agrees"] else span, "trend", None, None, tr["slope"],
                         "fig5a_k_trend", tr))
        q = np.asarray(slip["swing_stance_ratio"])
        top = int(np.argmax(h))
        out.append(_value_claim(
            "fig5f_ratio", f"SLIP swing/stance ratio 'around 0.4' as y0 -> 1 (Fig. 5f; ours at "
            f"the highest height, y0 = {_height(h[top])})", "0.4", float(q[top]),
            f"our SLIP ratio goes from {q[np.argmin(h)]:.3f} to {q[top]:.3f} over {where}",
            extra={"source": where}))
    else:
        out.append(Claim("SLIP stiffness 22.75 -> 29.54 with apex height (Fig. 5a)",
                         "22.75 -> 29.54", "n/a", "n/a", None,
                         "not testable: the sweep has no SLIP height line at apex speed "
                         "0.335 and no continuation was given", id="fig5a_k"))
    mu1 = source.get("SLIP_COP, mu = 1")
    if mu1 is None:
        mu1 = next((d for n, d in lines.items() if n.startswith("SLIP_COP, mu = 1")), None)
    if mu1 is not None and len(mu1["apex_height"]) > 1:
        h = np.asarray(mu1["apex_height"])
        order = np.argsort(h)
        inside = h.min() <= 0.99 <= h.max()
        ours = float(np.interp(0.99, h[order], np.asarray(mu1["step_length_m"])[order])) \
            if inside else None
        why = (f"our mu = 1 height branch at apex COP speed {mu1['cop_speed_apex'][0]:.3f}"
               if inside else
               f"not testable: our mu = 1 heights span y0 = {h.min():.4f}-{h.max():.4f}, "
               "not 0.99")
        out.append(_value_claim("fig5c_step", "SLIP_COP mu = 1 step length at y0 = 0.99 "
                                "(Fig. 5c; ours interpolated on the height branch)", "0.46",
                                ours, why, unit=" m"))
    else:
        out.append(Claim("SLIP_COP mu = 1 step length at y0 = 0.99 (Fig. 5c)", "0.46 m",
                         "n/a", "n/a", None, "not testable: no SLIP_COP mu = 1 height line "
                         "at 0.335", id="fig5c_step"))
    return out


def _height(y) -> str:
    """An apex height with the digits that tell it from 1 (0.9727; 0.999997)."""
    return f"{y:.6f}" if y > 0.9999 else f"{y:.4f}"


def verdicts_heights_at(h, k, value, tol=0.0) -> list:
    """The apex heights where the piecewise-linear k(y0) crosses ``value`` (sorted); where
    it never crosses, the height of the gait nearest to it if that is within ``tol``."""
    order = np.argsort(h)
    h, k = np.asarray(h, float)[order], np.asarray(k, float)[order]
    out = []
    for i in range(len(h) - 1):
        a, b = k[i] - value, k[i + 1] - value
        if a == 0:
            out.append(float(h[i]))
        elif a * b < 0:
            out.append(float(h[i] + (h[i + 1] - h[i]) * a / (a - b)))
    if len(k) and k[-1] == value:
        out.append(float(h[-1]))
    if not out and len(k):
        i = int(np.argmin(np.abs(k - value)))
        if abs(k[i] - value) <= tol:
            out.append(float(h[i]))
    return out


#: the sign of an error where the paper's text fixes it, with the line that does
ERROR_SIGNS = {
    "vpp_factor_rel_error": (-1, "'The average gamma value ... is around 1.4' (l. 265), "
                                 "below the experimental 1.8"),
    "swing_stance_rel_error": (-1, "'SLIP_COP shows a reduced swing/stance duration' "
                                   "(l. 142)"),
}


def _sign(key, label):
    if key == "swing_stance_rel_error" and label == "SLIP":
        return None  # the paper fixes the sign for SLIP_COP only
    return ERROR_SIGNS.get(key, (None, ""))[0]


def paper_claims(rows, table1=None, table1_tol=None, continued=None, boundary=None) -> list:
    """This package's numbers next to the values the paper states in its text, each
    judged per gait family (rule "family") by a rule of :data:`TOLERANCES`.

    Parameters
    ----------
    rows : list
        From :func:`read_sweep`.
    table1 : dict, optional
        ``{model label: GaitResult}`` of the Table 1 gaits.
    table1_tol : dict, optional
        ``{model label: tolerance on k}`` (rule "table1"), from :func:`table1_tolerances`.
    continued : dict, optional
        The Fig. 5 height branches (:func:`slipcop_ocp.paper_checks.fig5_continuation`).
    boundary : dict, optional
        ``{model label: existence region}`` for the speed ranges
        (:func:`speed_range_claims`).
    """
    claims = table1_claims(table1, table1_tol) if table1 else []
    spacing = grid_spacing_mps(rows)
    claims += fig5_claims(height_lines(rows), continued)
    speed_rows = converged(fig6_rows(rows))

    def families(label=None, model=None):
        for fam in family_order(speed_rows):
            allr = [r for r in speed_rows if r["family"] == fam]
            if (label and allr[0]["label"] != label) or (model and allr[0]["model"] != model):
                continue
            yield fam, [r for r in allr if not r.get("bound")], allr

    for fam, mine, allr in families(model="slip_cop"):
        mine = [r for r in mine if isinstance(r.get("vpp_factor"), float)]
        if not mine:
            continue
        slug = _family_slug(allr)
        info = _family_info(mine, allr)
        gam = [r["vpp_factor"] for r in mine]
        claims.append(_value_claim(
            f"gamma_{slug}", f"mean VPP factor gamma 'around 1.4' (sec. 4), {fam}", "1.4",
            float(np.mean(gam)), _gamma_text(mine), rule="mean+printed", digits=2,
            extra=dict(info, spread=[min(gam), max(gam)])))
        ends = (min(gam), max(gam))
        ok = [verdicts.printed_agrees(ends[0], "1.33"), verdicts.printed_agrees(ends[1], "2.1")]
        claims.append(Claim(
            f"VPP factor gamma 'between 1.33 and 2.1' (sec. 4), {fam}", "1.33-2.1",
            f"{ends[0]:.2f}-{ends[1]:.2f} over {len(gam)} gaits",
            f"{ends[0] - 1.33:+.2f}, {ends[1] - 2.1:+.2f}", all(ok),
            "" if all(ok) else _gamma_text(mine), "printed", None, None, None,
            f"gamma_range_{slug}", dict(info, spread=list(ends))))
        claims.append(_signed_claim(
            f"gamma_error_{slug}", f"mean VPP factor error 'approximately 20 %' (Fig. 6d, "
            f"sec. 4), {fam}", "20", mine, allr, "vpp_factor_rel_error", -1,
            _gamma_text(mine), rule="mean+signed"))
        fast = [r for r in mine if speed_class(apex_mps(r)) == "very fast"]
        claims.append(_signed_claim(
            f"gamma_error_fast_{slug}", f"VPP factor error 'decreases to 10 %' at very fast "
            f"speeds (l. 183), {fam}", "10", fast, allr, "vpp_factor_rel_error", -1,
            "not testable: this family has no gait at very fast speeds" if not fast else
            _gamma_text(fast), rule="signed+classes"))

    def at_speed(label, speed, key, paper, cid, statement, text_fn):
        found = False
        for fam, mine, allr in families(label=label):
            found = True
            speeds = sorted({round(r["apex_speed_mps"], 9) for r in mine})
            i, reason = _nearest(speeds, speed, spacing)
            extra = {"speed_window_mps": spacing / 2 if spacing else 0.0}
            at = [] if i is None else [r for r in mine
                                       if abs(r["apex_speed_mps"] - speeds[i]) < 1e-9]
            if i is not None:
                extra["speed_mps"] = speeds[i]
            # the family's gaits at the grid speed, those on a bound included (counted)
            all_at = [] if i is None else [r for r in allr
                                           if abs(r["apex_speed_mps"] - speeds[i]) < 1e-9]
            c = _signed_claim(f"{cid}_{_family_slug(allr)}",
                              f"{statement} (at {speeds[i]:.3f} m/s), {fam}" if at else
                              f"{statement}, {fam}", paper, at, all_at or allr, key,
                              _sign(key, label),
                              text_fn(at) if at else f"not testable: {reason}",
                              rule="signed+speed", extra=extra)
            claims.append(c)
        if not found:
            claims.append(Claim(f"{statement}, {label}", f"{paper} %", "n/a", "n/a", None,
                                f"not testable: no gaits of {label} in this sweep",
                                "signed+speed", id=f"{cid}_{_slug(label)}"))

    at_speed("SLIP_COP, mu = 1", 0.75, "cop_distance_rel_error", "4", "dcop",
             "D_COP error at 0.75 m/s (Fig. 6f)", _cop_travel_text)
    at_speed("SLIP_COP, mu = 0", 1.4, "cop_distance_rel_error", "7", "dcop",
             "D_COP error at 1.4 m/s (Fig. 6f)", _cop_travel_text)
    for label, paper in (("SLIP", "25.72"), ("SLIP_COP, mu = 0", "55.17"),
                         ("SLIP_COP, mu = 1", "61.13")):
        at_speed(label, 1.36, "swing_stance_rel_error", paper, "swing",
                 "swing/stance error at 1.36 m/s (Fig. 6b)", _ratio_text)
    claims += trend_claims(rows)
    claims += speed_range_claims(rows, boundary)
    return claims


#: the trends the paper states: (metric, models, the paper's words and line)
PAPER_TRENDS = (
    ("com_amplitude_rel_error", ("SLIP_COP, mu = 0", "SLIP_COP, mu = 1"),
     "COM amplitude error decreases as the walking speed increases (l. 169, 249-250)"),
    ("swing_stance_rel_error", ("SLIP", "SLIP_COP, mu = 0", "SLIP_COP, mu = 1"),
     "swing/stance error decreases as the walking speed increases (l. 172-173)"),
)


def trend_claims(rows) -> list:
    """Rule trend per gait family: the slope of Fig. 6's mean |error| against speed."""
    out = []
    means = mean_errors_by_speed(rows)
    for key, labels, statement in PAPER_TRENDS:
        for fam, d in means.items():
            if d["model"] not in labels:
                continue
            tr = verdicts.trend(d["apex_speed_mps"], d[key + "_abs"], sign=-1)
            slug = _slug(d["curve"], d["side"])
            ours = ("n/a" if tr["slope"] is None else
                    f"{100 * tr['slope']:+.1f} +- {100 * tr['standard_error']:.1f} points per "
                    f"m/s over {tr['points']} speeds "
                    f"({d['apex_speed_mps'][0]:.2f}-{d['apex_speed_mps'][-1]:.2f} m/s)")
            why = ("" if tr["agrees"] else
                   f"not testable: the family has gaits at {tr['points']} grid speeds"
                   if tr["agrees"] is None else
                   "the fitted slope " + ("is not negative" if tr["slope"] >= 0 else
                                          "is within two standard errors of zero"))
            out.append(Claim(f"{statement}, {fam}", "decreases", ours, "-", tr["agrees"], why,
                             "trend", None, None, tr["slope"],
                             f"trend_{key.split('_rel')[0]}_{slug}", dict(tr, family=fam)))
    return out


PAPER_SPEED_RANGE = {"SLIP": ("very slow", "slow"), "SLIP_COP, mu = 0": ("very slow", "very fast"),
                     "SLIP_COP, mu = 1": ("very slow", "very fast")}


def speed_range_claims(rows, boundary=None) -> list:
    """Which speed classes have gaits, per model: the union of its branches (the paper's
    claim is about the model), each branch's range in the row.

    ``boundary``: ``{model label: region}`` (the ``models`` of a ``speed_range.json``,
    :mod:`slipcop_ocp.speed_range`). A model with a region is judged on it (the classes
    its existence region covers over the whole height range of Algorithm 1), the grid's
    range beside it, labelled as the grid's; the others (and a model whose region has a
    ``failure``: no curve) on the grid's three heights."""
    out = [_boundary_claim(label, region, rows) for label, region in (boundary or {}).items()
           if label in PAPER_SPEED_RANGE and not region.get("failure")]
    judged = {c.extra["label"] for c in out}
    rows = [r for r in rows if r.get("label") not in judged]
    names = [c[0] for c in SPEED_CLASSES_MPS]
    good = converged(fig6_rows(rows))
    for label, (lo, hi) in PAPER_SPEED_RANGE.items():
        tried = [r for r in fig6_rows(rows) if r["label"] == label]
        if not tried:
            continue
        mine = sorted({apex_mps(r) for r in good if r["label"] == label})
        paper = f"{lo} to {hi} ({_class_edge(lo, 1):.2f}-{_class_edge(hi, 2):.2f} m/s)"
        cid = f"speeds_{_slug(label)}"
        if not mine:
            out.append(Claim(f"{label}: speeds with gaits", paper, "none", "n/a", False,
                             f"none of the {len(tried)} points converged", "classes", id=cid))
            continue
        classes = [speed_class(v) for v in mine if speed_class(v)]
        c_lo = min(classes, key=names.index) if classes else "outside"
        c_hi = max(classes, key=names.index) if classes else "outside"
        agrees = (c_lo, c_hi) == (lo, hi)
        per_branch = []
        for curve in curve_order([r for r in good if r["label"] == label]):
            v = sorted({apex_mps(r) for r in good if r["curve"] == curve})
            br = curve.split("[")[1].split("]")[0].split(":")[0] if "[" in curve else curve
            per_branch.append(f"{br}: {v[0]:.2f}-{v[-1]:.2f}")
        span = sorted({apex_mps(r) for r in tried})
        why = ""
        if not agrees:
            why = (f"the sweep tried {span[0]:.2f}-{span[-1]:.2f} m/s; gaits converged at "
                   f"{mine[0]:.2f}-{mine[-1]:.2f} m/s")
            beyond = [r for r in tried if r.get("status") != "converged"
                      and apex_mps(r) > mine[-1]]
            if beyond:
                first = min(beyond, key=apex_mps)
                text = str(first.get("note") or first.get("failure") or first["status"])
                why += (f"; above, {len(beyond)} points fail, the first at "
                        f"{apex_mps(first):.2f} m/s: {text[:160]}")
        out.append(Claim(f"{label}: speeds with gaits (all branches)", paper,
                         f"{c_lo} to {c_hi} ({mine[0]:.2f}-{mine[-1]:.2f} m/s; "
                         + "; ".join(per_branch) + ")",
                         "same classes" if agrees else "different classes", agrees, why,
                         "classes", id=cid,
                         extra={"min_mps": mine[0], "max_mps": mine[-1],
                                "first_class": c_lo, "last_class": c_hi}))
    return out


def _class_edge(name, i):
    return next(c[i] for c in SPEED_CLASSES_MPS if c[0] == name)


def _boundary_claim(label, region, rows) -> Claim:
    """The speed-range claim of one model from its existence region; the grid's claim
    (:func:`speed_range_claims` without a region) in its ``extra["grid"]``."""
    lo, hi = PAPER_SPEED_RANGE[label]
    paper = f"{lo} to {hi} ({_class_edge(lo, 1):.2f}-{_class_edge(hi, 2):.2f} m/s)"
    grid = speed_range_claims([r for r in rows if r.get("label") == label])
    grid_text = (f"the sweep's grid of three heights: {grid[0].ours}" if grid else
                 "the sweep's grid has no rows of this model")
    covered = region["covered"]
    low, high = region["lowest"], region["highest"]
    shares = ", ".join(f"{n} {100 * region['classes'][n]['share']:.1f} %" for n in covered
                       if region["classes"][n]["share"] is not None)
    top = region.get("at_height_one_mps")
    ours = (f"{covered[0]} to {covered[-1]} ({low['speed_mps']:.2f}-"
            f"{high['speed_mps']:.2f} m/s, the highest at {high['where']}"
            + (f"; at apex height 1 up to {top:.2f} m/s" if top is not None else "")
            + f"; share of each class's apex heights with gaits: {shares}; {grid_text})"
            if covered else f"none ({grid_text})")
    why = "" if region["agrees"] else (
        "the region boundary (the curve of folds over apex heights sin(theta0)-1) "
        f"reaches {high['speed_mps']:.2f} m/s"
        + (f", but above {top:.2f} m/s only in the band of apex heights next to "
           "sin(theta0) (a share of each class's heights given here)"
           if top is not None and high["speed_mps"] > top else ""))
    extra = {"label": label, "source": "region boundary", "min_mps": low["speed_mps"],
             "max_mps": high["speed_mps"], "max_where": high["where"],
             "first_class": covered[0] if covered else None,
             "last_class": covered[-1] if covered else None, "at_height_one_mps": top,
             "shares": {n: region["classes"][n]["share"] for n in region["classes"]},
             "grid": asdict(grid[0]) if grid else None}
    return Claim(f"{label}: speeds with gaits (region boundary over apex heights "
                 "sin(theta0)-1)", paper, ours,
                 "same classes" if region["agrees"] else "different classes",
                 bool(region["agrees"]), why, "classes", id=f"speeds_{_slug(label)}",
                 extra=extra)


__all__ = ["Claim", "paper_claims", "table1_claims", "fig5_claims", "trend_claims",
           "speed_range_claims", "PAPER_SPEED_RANGE", "PAPER_TRENDS", "ERROR_SIGNS"]
