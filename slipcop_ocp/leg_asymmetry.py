"""Per-leg gait metrics of a stride and their clinical (a)symmetry indices.

The clinical index of gait analysis measures how unequal the legs are (0 for equal legs);
it is not the symmetric-point condition of the half-step gait system.

A stride (``cycle.steps(2)``) runs from the apex of right single stance (``t = 0``)
through phases 1..5 with durations ``T1..T5`` (``T = sum``) and advances the COM by the
stride length ``S``. With ``P_l`` the left touchdown point (start of phase 2) and ``P_r``
the right one (start of phase 4), per leg (dimensional with the config's ``physical``):

- ``step_length_m``: how far this leg's touchdown point lies ahead of the other leg's
  previous one: left ``P_l - (P_r - S)``, right ``P_r - P_l`` (they sum to ``S``);
- ``stance_time_s``: touchdown to lift-off: left ``T2 + T3 + T4``, right
  ``T4 + T5 + T1 + T2``;
- ``swing_time_s``: the stride time minus the stance time;
- ``double_support_time_s``: the double support that this leg's touchdown begins
  (left ``T2``, right ``T4``);
- ``peak_vertical_grf_bw``, ``peak_braking_grf_bw``, ``peak_propulsive_grf_bw``: the largest
  vertical, backward and forward force of this leg over its stance, in body weights;
- ``cop_travel_m``: the COP's travel from touchdown to lift-off.

For each metric ``X``: the asymmetry index ``2 |X_R - X_L| / (X_R + X_L)`` (0 for equal
legs; the clinical "symmetry index", kept as the field name ``symmetry_index`` of
``legs`` in solution.json and ``si_*`` in sweep.csv) and ``ratio = X_L / X_R``.
"""

from __future__ import annotations

import numpy as np

from .metrics import peak, scales_of
from .model import leg_forces

LEG_METRICS = ("step_length_m", "stance_time_s", "swing_time_s", "double_support_time_s",
               "peak_vertical_grf_bw", "peak_braking_grf_bw", "peak_propulsive_grf_bw",
               "cop_travel_m")
ZERO = 1e-9  # |X| below this (m, s or body weights) is zero: no index, no ratio


def _leg_curve(parts, leg, k):
    """``(t, Fx, Fy)`` of one leg over the given ``(PhaseTrajectory, t_shift)`` (forces
    depend on relative positions only, so a part of the next stride needs no x shift)."""
    ts, fx, fy = [], [], []
    for pt, t_shift in parts:
        ph = pt.phase
        s = np.asarray(pt.states, float).T
        F = np.asarray(leg_forces(ph, s, k)[leg], float)
        i = 4 + 2 * ph.stance.index(leg)
        L = np.hypot(s[0] - s[i], s[2])
        ts.append(np.asarray(pt.t, float) + t_shift)
        fx.append(F * (s[0] - s[i]) / L)
        fy.append(F * s[2] / L)
    t = np.concatenate(ts)
    keep = np.concatenate([[True], np.diff(t) > 0])  # phase ends repeat the next start
    return t[keep], np.concatenate(fx)[keep], np.concatenate(fy)[keep]


def asymmetry_index(right: float, left: float) -> float:
    """``2 |X_R - X_L| / (X_R + X_L)``."""
    if max(abs(right), abs(left)) < ZERO:
        return 0.0  # both zero (e.g. the COP travel of SLIP): symmetric
    return float(2 * abs(right - left) / abs(right + left))


def leg_metrics(result) -> dict:
    """``{"right": {...}, "left": {...}, "symmetry_index": {...}, "ratio": {...}}`` of a
    stride result with its trajectory (module docstring)."""
    sc = scales_of(result)
    tr = result.trajectory
    T = [float(v) for v in result.phase_durations]
    period = sum(T)
    S = float(tr[-1].states[-1, 0] - tr[0].states[0, 0])
    P_l = float(tr[1].states[0, tr[1].phase.index("f_l")])
    P_r = float(tr[3].states[0, tr[3].phase.index("f_r")])
    k = result.leg_stiffness()
    lo_l = float(tr[3].states[-1, tr[3].phase.index("f_l")])
    lo_r = float(tr[1].states[-1, tr[1].phase.index("f_r")]) + S
    raw = {"left": {"step_length": P_l - (P_r - S), "stance": T[1] + T[2] + T[3],
                    "double_support": T[1], "cop_travel": lo_l - P_l},
           "right": {"step_length": P_r - P_l, "stance": T[3] + T[4] + T[0] + T[1],
                     "double_support": T[3], "cop_travel": lo_r - P_r}}
    curves = {"left": _leg_curve([(tr[i], 0.0) for i in (1, 2, 3)], "l", k),
              "right": _leg_curve([(tr[3], 0.0), (tr[4], 0.0), (tr[0], period),
                                   (tr[1], period)], "r", k)}
    out = {}
    for side in ("right", "left"):
        r = raw[side]
        t, fx, fy = curves[side]
        out[side] = {
            "step_length_m": r["step_length"] * sc.leg_length_m,
            "stance_time_s": r["stance"] * sc.time_s,
            "swing_time_s": (period - r["stance"]) * sc.time_s,
            "double_support_time_s": r["double_support"] * sc.time_s,
            "peak_vertical_grf_bw": peak(t, fy),
            "peak_braking_grf_bw": max(0.0, peak(t, -fx)),
            "peak_propulsive_grf_bw": max(0.0, peak(t, fx)),
            "cop_travel_m": r["cop_travel"] * sc.leg_length_m,
        }
    out["symmetry_index"] = {m: asymmetry_index(out["right"][m], out["left"][m])
                             for m in LEG_METRICS}
    out["ratio"] = {m: (out["left"][m] / out["right"][m] if abs(out["right"][m]) >= ZERO
                        else float("nan"))
                    for m in LEG_METRICS}
    merged = {"right": {**result.legs["right"], **out["right"]},
              "left": {**result.legs["left"], **out["left"]},
              "symmetry_index": out["symmetry_index"], "ratio": out["ratio"],
              "stride_length_m": S * sc.leg_length_m, "stride_time_s": period * sc.time_s}
    return merged


__all__ = ["LEG_METRICS", "leg_metrics", "asymmetry_index"]
