"""Human walking data the paper compares its gaits with (Section 3, eqs 7-10).

All functions take and return dimensional quantities (m, s, m/s). The references
and why each was chosen where the paper is silent are in ``docs/metrics.md``.

- COM amplitude (eq 7, Miff et al.): ``a = 0.054 v + 0.002`` (v in m/s, a in m), read
  as the peak-to-peak vertical COM excursion;
- walking speed (eq 8): ``v = c s_l``; the reference is the speed the gait's apex
  speed stands for, ``xd0 sqrt(g L0)`` (the speed at which Table 2 was evaluated);
- VPP factor (eq 9): ``L_VPP = gamma L`` with gamma about 1.8;
- COP distance over a stance (eq 10, Winter): ``D_COP = 0.152 h``;
- swing/stance ratio of one leg: about 0.4 (as the paper states);
- mean COP speed over a stance: not given by the paper; the reference is the
  experimental COP distance over the stance time a human would have at the gait's
  stride time and the experimental swing/stance ratio,
  ``0.152 h (1 + 0.4) / t_stride``.
"""

from __future__ import annotations

COM_AMPLITUDE_SLOPE_S = 0.054  # eq 7, a = slope v + offset
COM_AMPLITUDE_OFFSET_M = 0.002
VPP_FACTOR = 1.8  # eq 9
COP_DISTANCE_PER_BODY_HEIGHT = 0.152  # eq 10
SWING_STANCE_RATIO = 0.4


def com_amplitude_m(walking_speed_mps: float) -> float:
    """Vertical COM excursion of human walking at a speed (eq 7)."""
    return COM_AMPLITUDE_SLOPE_S * walking_speed_mps + COM_AMPLITUDE_OFFSET_M


def cop_distance_m(body_height_m: float) -> float:
    """COP travel over one stance, about a foot length (eq 10)."""
    return COP_DISTANCE_PER_BODY_HEIGHT * body_height_m


def cop_mean_speed_mps(body_height_m: float, stride_time_s: float) -> float:
    """Mean COP speed over a stance of a human walking with this stride time.

    The stance time of a leg with swing/stance ratio r over a stride t_stride is
    ``t_stride / (1 + r)``; the COP covers ``0.152 h`` in it.
    """
    stance_time_s = stride_time_s / (1.0 + SWING_STANCE_RATIO)
    return cop_distance_m(body_height_m) / stance_time_s


def relative_error(model: float, reference: float) -> float:
    """Signed relative error ``(model - reference) / reference`` (a fraction)."""
    return (model - reference) / reference
