"""The report's re-solves of the model against the paper: Fig. 5 continued to the ends of
the paper's height interval, and the paper's own inconsistencies, computed.

- :func:`fig5_continuation`: the height branch of each Table 1 gait traced by
  :func:`slipcop_ocp.branches.trace` in ``apex.height`` over (sin theta0, 1), so the
  Fig. 5 end values are the model's, not where a height grid ends;
- :func:`inconsistencies`: Table 2's theta0 at the Table 1 apex speed beside Table 1's
  76.33 deg (the three gaits solved at both), eq. 11's sign against the model's apex leg
  force, and the text's Fig. 6e citation for the VPP factor error.
"""

from __future__ import annotations

import math

import numpy as np

from . import branches, walking_domain
from .config import load_config
from .metrics import ERROR_METRICS, stride
from .paper_figures import FIG5_PANELS
from .table1 import TABLE1_PAPER_K, table1_solver

#: Table 1's printed touchdown angle (deg) and apex speed
TABLE1_THETA0_DEG = "76.33"
TABLE1_APEX_SPEED = 0.335
#: Fig. 5's height branches: first and largest arclength step, points per direction, and
#: the heights landed on near the interval's ends (fractions of its width from each end:
#: the branch's steps grow too long there to come close otherwise)
FIG5_DS, FIG5_DS_MAX, FIG5_MAX_POINTS = 0.02, 0.1, 60
FIG5_END_FRACTIONS = (1e-2, 1e-3, 1e-4)
#: the paper's lines the Fig. 6e citation and the panel order are read from
PAPER_FIG6_CAPTION = ("Figure 6: Mean errors of the obtained model parameters (amplitude, "
                      "swing/stance duration ratio, average walking speed, VPP factor, "
                      "average COP speed and COP distance) with respect to experimental "
                      "human data.")
PAPER_GAMMA_LINES = (
    "l. 178: 'In Fig. 6d the VPP factor (γ) is compared with the physiologically measured "
    "value of 1.8'",
    "l. 183-184: 'The error remains constant at 20% for most of the speed range but "
    "decreases to 10% at very fast speed ran (see Fig. 6e)'",
)


def fig5_continuation(configs: dict) -> dict:
    """The height branch through each Table 1 gait over (sin theta0, 1).

    Parameters
    ----------
    configs : dict
        ``{model label: path of its Table 1 config}``.

    Returns
    -------
    dict
        ``{model label: {"apex_height": array, <FIG5_PANELS column>: array,
        "cop_speed_apex": array, "interval": (sin theta0, 1), "ends": [how each end of the
        branch ended], "points": n}}`` over the branch's verified gaits, sorted by height;
        a model whose branch has under two verified gaits is left out.
    """
    out = {}
    for label, path in configs.items():
        config = load_config(path)
        lo = math.sin(config.touchdown_angle_rad)
        w = 1.0 - lo
        targets = [lo + f * w for f in FIG5_END_FRACTIONS] + [1.0 - f * w
                                                              for f in FIG5_END_FRACTIONS]
        result = branches.trace(config, "apex.height", lo, 1.0, direction="both",
                                max_points=FIG5_MAX_POINTS, ds=FIG5_DS, ds_max=FIG5_DS_MAX,
                                targets=targets, solver=table1_solver(str(path)))
        pairs = [(row, g) for row, g in zip(result.rows, result.gaits) if g.converged]
        if len(pairs) < 2:
            continue
        pairs.sort(key=lambda p: p[0]["parameter_value"])
        d = {"apex_height": np.array([r["parameter_value"] for r, _ in pairs]),
             "stiffness": np.array([r["stiffness"] for r, _ in pairs]),
             "cop_speed_apex": np.array([r["cop_speed_apex"] for r, _ in pairs])}
        for col, _, _ in FIG5_PANELS:
            if col != "stiffness":
                d[col] = np.array([(g.metrics or {}).get(col, np.nan) for _, g in pairs],
                                  float)
        d["interval"] = (lo, 1.0)
        d["ends"] = [f"{r['special']} ({r['margin']})" if r["margin"] else r["special"]
                     for r in result.rows if r["special"] in ("bound", "end", "fold",
                                                              "failed")]
        d["points"] = len(pairs)
        out[label] = d
    return out


def table2_theta0_deg(apex_speed: float = TABLE1_APEX_SPEED, config=None) -> float:
    """theta0 of Table 2's fitted relation at ``apex_speed`` [deg]."""
    coeffs = None if config is None else config.walking_domain.touchdown_angle_coeffs
    if coeffs is None:
        return math.degrees(walking_domain.touchdown_angle_rad(apex_speed))
    return math.degrees(walking_domain.touchdown_angle_rad(apex_speed, coeffs))


def theta0_check(configs: dict, table1: dict, tolerances=None) -> dict:
    """The three Table 1 gaits at Table 1's 76.33 deg and at Table 2's theta0(0.335), and
    whether the paper's k agrees with each under rule "table1" (``tolerances``: from
    :func:`slipcop_ocp.table1.table1_tolerances`)."""
    first = load_config(next(iter(configs.values())))
    td2 = table2_theta0_deg(first.apex.speed, first)
    half = 0.005  # half a unit in 76.33's last printed digit
    rows = []
    for label, path in configs.items():
        g = table1.get(label)
        if g is None or not g.converged:
            continue
        cfg = load_config(path, [f"touchdown_angle_deg={td2!r}"])
        r = table1_solver(str(path)).solve(cfg, warm_start=g.warm_start)
        k2 = float(r.stiffness) if r.converged else None
        tol, paper = (tolerances or {}).get(label), TABLE1_PAPER_K.get(label)
        rows.append({"label": label, "k_table1_theta0": float(g.stiffness),
                     "k_table2_theta0": k2, "status": r.status, "paper_k": paper,
                     "tolerance": tol,
                     "paper_agrees_at_table1_theta0": None if tol is None else bool(
                         abs(paper - float(g.stiffness)) <= tol),
                     "paper_agrees_at_table2_theta0": None if tol is None or k2 is None
                     else bool(abs(paper - k2) <= tol)})
    return {"id": "theta0_table2", "table1_deg": float(TABLE1_THETA0_DEG),
            "table2_deg": td2, "difference_deg": float(TABLE1_THETA0_DEG) - td2,
            "times_rounding": (float(TABLE1_THETA0_DEG) - td2) / half, "gaits": rows}


def eq11_check(table1: dict) -> dict:
    """eq. 11 (m xd^2 / y = k (L0 - y) - m g) against the model's apex leg force.

    At the apex of an arc over the foot the centripetal acceleration points down, to the
    foot, so the leg force is below body weight: F = m g - m xd^2 / y. Eq. 11 as printed
    gives F = m g + m xd^2 / y. Both readings and the model's own apex force (its stance
    leg's vertical GRF at the apex, body weights) and vertical acceleration are returned.
    """
    rows = []
    for label, g in table1.items():
        if not g.converged:
            continue
        s = stride(g)
        i = int(np.argmin(np.abs(np.asarray(s["t"]))))  # the first apex: t = 0
        fy = float(np.nansum([s["Fy_A"][i], s["Fy_B"][i]]))  # the swing leg's is nan
        v, y = float(g.apex_speed), float(g.apex_height)
        rows.append({"label": label, "model_apex_force_bw": fy,
                     "model_apex_vertical_acceleration_g": fy - 1.0,
                     "spring_force_bw": float(g.stiffness) * (1.0 - y),
                     "eq11_as_printed_bw": 1.0 + v * v / y,
                     "eq11_sign_reversed_bw": 1.0 - v * v / y})
    below = all(r["model_apex_force_bw"] < 1.0 for r in rows) if rows else None
    return {"id": "eq11_sign", "gaits": rows, "model_force_below_body_weight": below}


def fig6e_check() -> dict:
    """The panel the text cites for the VPP factor error, against the caption's order."""
    names = PAPER_FIG6_CAPTION.split("(")[1].split(")")[0].replace(" and ", ", ").split(", ")
    panels = {chr(ord("a") + i): n.strip() for i, n in enumerate(names)}
    gamma_panel = next(p for p, n in panels.items() if n.startswith("VPP"))
    ours = {chr(ord("a") + i): t for i, (_, t) in enumerate(ERROR_METRICS)}
    return {"id": "fig6e_citation", "caption_panels": panels, "gamma_panel": gamma_panel,
            "cited_panel": "e", "cited_panel_shows": panels["e"],
            "report_panels": ours, "lines": list(PAPER_GAMMA_LINES)}


def inconsistencies(configs: dict, table1: dict, tolerances=None) -> list:
    """The paper's own inconsistencies, each computed (see the module docstring)."""
    out = []
    if table1:
        out.append(theta0_check(configs, table1, tolerances))
        out.append(eq11_check(table1))
    out.append(fig6e_check())
    return out


def inconsistency_markdown(items) -> list:
    """The report section (lines)."""
    if not items:
        return []
    md = ["## The paper's own inconsistencies", "",
          "Computed here, each with its effect on the comparison.", ""]
    for it in items:
        if it["id"] == "theta0_table2":
            md += [f"- **Table 2's theta0 at the Table 1 apex speed is not Table 1's.** "
                   f"Table 2's relation gives theta0({TABLE1_APEX_SPEED}) = "
                   f"{it['table2_deg']:.2f} deg, Table 1 prints {it['table1_deg']:.2f} deg: "
                   f"{it['difference_deg']:.3f} deg apart, {it['times_rounding']:.0f} times "
                   "the half unit of 76.33's last digit that rule `table1` allows. Effect "
                   "on k (this package, each gait re-solved at Table 2's angle):", ""]
            md += ["| model | k at 76.33 deg (Table 1) | k at Table 2's theta0 | change | "
                   "paper's k | paper agrees (rule table1) at 76.33 / at Table 2's |",
                   "|---|---|---|---|---|---|"]
            words = {True: "yes", False: "no", None: "-"}
            for g in it["gaits"]:
                k2 = g["k_table2_theta0"]
                md.append(f"| {g['label']} | {g['k_table1_theta0']:.4f} | "
                          + ("failed |  |" if k2 is None else
                             f"{k2:.4f} | {k2 - g['k_table1_theta0']:+.4f} |")
                          + f" {g['paper_k']} | {words[g['paper_agrees_at_table1_theta0']]} / "
                          f"{words[g['paper_agrees_at_table2_theta0']]} |")
            md += ["", "So Table 1's gaits are not on the Table 2 walking domain the "
                   "speed sweep uses: the height line at 76.33 deg (Fig. 5) and the speed "
                   "lines at Table 2's theta0 (Fig. 6) meet at different gaits.", ""]
        elif it["id"] == "eq11_sign":
            rows = it["gaits"]
            md += ["- **Eq. 11's sign.** Eq. 11 reads m xd^2 / y = k (L0 - y) - m g, i.e. "
                   "a leg force k (L0 - y) = m g + m xd^2 / y above body weight at the apex. "
                   "At the apex of an arc over the foot the centripetal acceleration points "
                   "down, so the leg force must be below body weight: m g - m xd^2 / y. The "
                   "model's own apex (stance leg's vertical GRF at the apex, Table 1 "
                   "gaits):", "",
                   "| model | model's apex force [BW] | its vertical acceleration [g] | "
                   "k (1 - y0) [BW] | eq. 11 as printed [BW] | eq. 11 sign reversed [BW] |",
                   "|---|---|---|---|---|---|"]
            for g in rows:
                md.append(f"| {g['label']} | {g['model_apex_force_bw']:.3f} | "
                          f"{g['model_apex_vertical_acceleration_g']:+.3f} | "
                          f"{g['spring_force_bw']:.3f} | {g['eq11_as_printed_bw']:.3f} | "
                          f"{g['eq11_sign_reversed_bw']:.3f} |")
            verdict = ("below body weight in every gait: the sign of eq. 11 as printed is "
                       "reversed" if it["model_force_below_body_weight"] else
                       "not below body weight in every gait")
            md += ["", f"The model's apex force is {verdict}. (Neither reading is the "
                   "model's value: the COM path at the apex is not a circle of radius y0 "
                   "about the foot, because the leg compresses; eq. 11 gives the sign, not "
                   "the size.) Effect: the argument of eqs. 11-13 for k > k_VPP rests on "
                   "the printed sign.", ""]
        elif it["id"] == "fig6e_citation":
            md += [f"- **The Fig. 6e citation.** The text cites Fig. 6e for the VPP factor "
                   f"error ({it['lines'][1]}), but by the caption's panel order (a-f: "
                   + ", ".join(f"{p} {n}" for p, n in it["caption_panels"].items())
                   + f") panel {it['cited_panel']} is {it['cited_panel_shows']}; the VPP "
                   f"factor is panel {it['gamma_panel']}, as {it['lines'][0]}. Effect: the "
                   "claim 'decreases to 10 % at very fast speeds' is read here as a claim "
                   f"about the VPP factor (panel {it['gamma_panel']} of this report's "
                   "Fig. 6 too).", ""]
    return md


__all__ = ["fig5_continuation", "inconsistencies", "inconsistency_markdown",
           "table2_theta0_deg", "theta0_check", "eq11_check", "fig6e_check"]
