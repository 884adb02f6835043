"""The paper's COP-dependent claims against the whole SLIP_COP family (``families.csv``).

SLIP_COP's gaits form a one-parameter family at each speed and height (the apex COP speed
within the Table 2 bounds), so a claim the configured selection rule misses may still be
met by another member. For every claim that depends on the COP's motion this module reads
the family extents the sweep recorded (``slipcop_ocp.sweep.families``) at the grid speed
nearest the claim's speed (within half the grid spacing: rule "speed" of the report) and
gives, per model:

- the range the family reaches there (over the sweep's apex heights at that speed), as
  the claim's quantity (a relative error where the paper states an error);
- whether the paper's value lies inside it;
- the configured rule's member beside it.

A relative error the paper states without a sign is inside when either signed value,
``+e`` or ``-e``, is reached: the family's quantity is continuous along the family, so the
range of a connected family is the interval between its extents.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from . import experiment
from .walking_domain import speed_class

FAMILIES_NAME = "families.csv"


@dataclass(frozen=True)
class FamilyClaim:
    """One paper statement about a COP-dependent quantity at a speed or speed class."""

    cid: str
    statement: str
    mu: int
    quantity: str  # the families.csv stem: d_cop_m, gamma, swing_stance
    reference: float  # the experimental value the error is taken against
    paper_error: float | None  # unsigned relative error the paper states, or None
    paper_value: float | None  # a value the paper states, or None
    speed_mps: float | None = None  # neither this nor speed_class: over all speeds
    speed_class: str | None = None


def _claims(body_height_m: float) -> tuple:
    d_exp = experiment.cop_distance_m(body_height_m)
    return (
        FamilyClaim("family_dcop_075", "D_COP error 4 % at 0.75 m/s (mu = 1)", 1, "d_cop_m",
                    d_exp, 0.04, None, speed_mps=0.75),
        FamilyClaim("family_dcop_14", "D_COP error 7 % at 1.4 m/s (mu = 0)", 0, "d_cop_m",
                    d_exp, 0.07, None, speed_mps=1.4),
        *(FamilyClaim(f"family_gamma_mu{mu}", f"gamma near 1.44 (mu = {mu})", mu, "gamma",
                      experiment.VPP_FACTOR, None, 1.44) for mu in (0, 1)),
        *(FamilyClaim(f"family_gamma_fast_mu{mu}",
                      f"gamma error 10 % at very fast speeds (mu = {mu})", mu, "gamma",
                      experiment.VPP_FACTOR, 0.10, None, speed_class="very fast")
          for mu in (0, 1)),
        FamilyClaim("family_swing_stance_mu0", "swing/stance error 55.17 % at 1.36 m/s "
                    "(mu = 0)", 0, "swing_stance", experiment.SWING_STANCE_RATIO, 0.5517,
                    None, speed_mps=1.36),
        FamilyClaim("family_swing_stance_mu1", "swing/stance error 61.13 % at 1.36 m/s "
                    "(mu = 1)", 1, "swing_stance", experiment.SWING_STANCE_RATIO, 0.6113,
                    None, speed_mps=1.36),
    )


def read_families(sweep_dir) -> list:
    """Rows of ``families.csv`` (empty list if the sweep traced no families)."""
    path = Path(sweep_dir) / FAMILIES_NAME
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _num(v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _at_claim(rows, claim: FamilyClaim) -> tuple:
    """The family rows of the claim's model at its grid speed (or class); a note."""
    mine = [r for r in rows if r["model"] == "slip_cop" and _num(r["mu"]) == claim.mu
            and r.get("direction", "speed") == "speed"]
    if not mine:
        return [], f"no families of SLIP_COP mu = {claim.mu} in this sweep"
    if claim.speed_class is None and claim.speed_mps is None:  # a claim over all speeds
        return mine, "all speeds"
    if claim.speed_class is not None:
        at = [r for r in mine if speed_class(_num(r["apex_speed_mps"])) == claim.speed_class]
        return at, f"{claim.speed_class} speeds"
    speeds = sorted({_num(r["apex_speed_mps"]) for r in mine})
    v = min(speeds, key=lambda s: abs(s - claim.speed_mps))
    spacing = min((b - a for a, b in zip(speeds, speeds[1:])), default=0.0)
    if abs(v - claim.speed_mps) > spacing / 2 + 1e-9:
        return [], (f"no family within half the grid spacing of {claim.speed_mps} m/s "
                    f"(nearest {v:.3f} m/s)")
    return [r for r in mine if abs(_num(r["apex_speed_mps"]) - v) < 1e-9], f"{v:.3f} m/s"


def amplitude_trend(rows) -> list:
    """"The COM amplitude error falls with speed" (SLIP_COP) against the family: per COP
    mode, the family's range of the error at the slowest and at the fastest grid speed
    with a family; the claim can hold if some member at the fastest speed has a smaller
    error than some member at the slowest."""
    out = []
    for mu in (0, 1):
        mine = [r for r in rows if r["model"] == "slip_cop" and _num(r["mu"]) == mu
                and r.get("direction", "speed") == "speed" and r["status"] != "empty"
                and _num(r.get("com_amplitude_error_min")) is not None]
        entry = {"id": f"family_amplitude_trend_mu{mu}", "statement": "COM amplitude error "
                 f"falls with speed (mu = {mu})", "quantity": "com_amplitude_error",
                 "kind": "relative error", "points": len(mine), "families": len(mine)}
        if not mine:
            entry.update(at="-", range=None, paper=None, inside=None, rule=None,
                         note="no family records the COM amplitude")
            out.append(entry)
            continue
        speeds = sorted({_num(r["apex_speed_mps"]) for r in mine})
        ends = {}
        for v in (speeds[0], speeds[-1]):
            at = [r for r in mine if abs(_num(r["apex_speed_mps"]) - v) < 1e-9]
            ends[v] = (min(_num(r["com_amplitude_error_min"]) for r in at),
                       max(_num(r["com_amplitude_error_max"]) for r in at))
        slow, fast = ends[speeds[0]], ends[speeds[-1]]
        # the smallest |error| a member reaches at the fastest speed (0 if the range
        # straddles it) against the largest at the slowest
        least_fast = 0.0 if fast[0] <= 0 <= fast[1] else min(abs(fast[0]), abs(fast[1]))
        most_slow = max(abs(slow[0]), abs(slow[1]))
        entry.update(at=f"{speeds[0]:.3f} and {speeds[-1]:.3f} m/s", range=[*slow, *fast],
                     paper=None, rule=None, inside=bool(least_fast < most_slow),
                     note=(f"at {speeds[0]:.3f} m/s {100 * slow[0]:+.1f} % to "
                           f"{100 * slow[1]:+.1f} %; at {speeds[-1]:.3f} m/s "
                           f"{100 * fast[0]:+.1f} % to {100 * fast[1]:+.1f} %"))
        out.append(entry)
    return out


def _as_error(value, claim):
    return None if value is None else (value - claim.reference) / claim.reference


def evaluate(rows, body_height_m: float) -> list:
    """One dict per claim: family range, the paper's value, inside or not, the rule's."""
    out = []
    for claim in _claims(body_height_m):
        at, where = _at_claim(rows, claim)
        full = [r for r in at if r["status"] != "empty"]
        lo = [_num(r[f"{claim.quantity}_min"]) for r in full]
        hi = [_num(r[f"{claim.quantity}_max"]) for r in full]
        rule = [_num(r[f"rule_{claim.quantity}"]) for r in full]
        lo, hi = [x for x in lo if x is not None], [x for x in hi if x is not None]
        rule = [x for x in rule if x is not None]
        entry = {"id": claim.cid, "statement": claim.statement, "at": where,
                 "families": len(full), "points": len(at), "quantity": claim.quantity}
        if not lo or not hi:
            entry.update(range=None, paper=None, inside=None, rule=None,
                         note=("every family there is empty within the COP bounds"
                               if at else where))
            out.append(entry)
            continue
        vmin, vmax = min(lo), max(hi)
        if claim.paper_error is not None:  # an unsigned relative error
            e = claim.paper_error
            targets = [claim.reference * (1 + e), claim.reference * (1 - e)]
            entry.update(range=[_as_error(vmin, claim), _as_error(vmax, claim)],
                         paper=[e, -e], kind="relative error",
                         rule=[_as_error(min(rule), claim), _as_error(max(rule), claim)]
                         if rule else None)
        else:
            targets = [claim.paper_value]
            entry.update(range=[vmin, vmax], paper=[claim.paper_value], kind="value",
                         rule=[min(rule), max(rule)] if rule else None)
        entry["inside"] = any(vmin <= t <= vmax for t in targets)
        entry["note"] = ""
        out.append(entry)
    return out + amplitude_trend(rows)


def _fmt(v, kind) -> str:
    if v is None:
        return "-"
    return f"{100 * v:+.1f} %" if kind == "relative error" else f"{v:.3f}"


def markdown(entries) -> list:
    """The report section (lines)."""
    if not entries:
        return []
    rows = []
    for e in entries:
        kind = e.get("kind", "value")
        if e["range"] is None:
            rng = "-"
        elif len(e["range"]) == 4:  # a trend: the ranges at the slowest and fastest speed
            rng = e["note"]
        else:
            rng = f"{_fmt(e['range'][0], kind)} to {_fmt(e['range'][1], kind)}"
        paper = "-" if e["paper"] is None else " or ".join(_fmt(v, kind) for v in e["paper"])
        rule = "-" if e["rule"] is None else \
            f"{_fmt(e['rule'][0], kind)} to {_fmt(e['rule'][1], kind)}"
        inside = {True: "yes", False: "no", None: "-"}[e["inside"]]
        note = "" if e["range"] is not None and len(e["range"]) == 4 else e["note"]
        if e["paper"] is None and e["range"] is not None and len(e["range"]) == 4:
            paper = "falls with speed"
        rows.append((e["statement"], e["at"], f"{e['families']}/{e['points']}", rng, paper,
                     inside, rule, note))
    head = ("claim", "at", "families (non-empty/points)", "the family reaches", "paper",
            "paper inside", "configured rule", "note")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return ["## The paper's COP claims against the whole family", "",
            "SLIP_COP's gaits form a family in the apex COP speed at each speed and height; "
            "the sweep traced it within the Table 2 bounds (`families.csv`). Per claim: "
            "the range the family reaches at the claim's grid speed (over the sweep's apex "
            "heights there), whether the paper's value lies inside it, and the configured "
            "COP rule's members beside it. An unsigned error is inside when either sign is "
            "reached.", "", *lines, ""]


__all__ = ["FamilyClaim", "evaluate", "markdown", "read_families"]
