"""Gait metrics checked against an independent multi-step simulation.

The reference walks three consecutive steps of a Table 1 gait in the world frame with
the tests' own equations (reference_step._rhs, eqs 3-6) and scipy's implicit Radau
(rtol 1e-11), locating touchdown, lift-off and apex events. Durations, touchdown points,
COP travel, COM excursion and GRF peaks are read from that simulation, not from the
collocated trajectory the package uses, and without the periodicity argument the package
relies on (the next step is the same one shifted): here the next step is simulated.

Tolerances: the collocated gaits match an independent simulation to ~1e-8 in states and
~1e-9 in durations (tests/test_table1.py); metrics interpolated between nodes add
O(h^4) ~ 1e-8. Where the reference samples a dense output on a grid (peaks, integrals),
its own discretisation error is ~(dt/T)^2 ~ 1e-7 with 3000 points per phase. So 1e-6
(relative) is a safe bound for durations and lengths; 1e-5 for sampled quantities.
"""

import math

import numpy as np
import pytest
import reference_step
from conftest import TABLE1
from scipy.integrate import solve_ivp

from slipcop_ocp import experiment as exp
from slipcop_ocp import load_config, load_result, solve
from slipcop_ocp.metrics import (
    ERROR_METRICS,
    METRIC_NAMES,
    gait_metrics,
    leg_stance,
    metrics_reference,
    vpp_point,
)

G, L0 = 9.81, 1.0
T_S = math.sqrt(L0 / G)


def _phase(state, k, mu, legs, event, t_start, n=3000):
    event.terminal = True
    sol = solve_ivp(reference_step._rhs, (0, 10), state, method="Radau", rtol=1e-11,
                    atol=1e-13, events=event, args=(k, mu, legs), dense_output=True)
    te = sol.t_events[0][0]
    tt = np.linspace(0.0, te, n)
    return {"t0": t_start, "t1": t_start + te, "end": sol.y_events[0][0],
            "t": t_start + tt, "s": sol.sol(tt)}


def walk(gait, steps=3):
    """Simulate ``steps`` steps from the gait's apex; world frame, absolute legs.

    Returns a list of steps, each ``{"phases": [...], "touchdown_point", "stance_leg"}``
    where every phase holds dense samples and the step legs are named by which
    physical leg ("A" is in stance at the first apex) they are.
    """
    th = gait.touchdown_angle_rad
    k, mu = gait.stiffness, gait.mu or 0.0
    fd_td = gait.cop_speed_touchdown
    state = [0.0, gait.apex_speed, gait.apex_height, 0.0, 0.0, gait.cop_speed_apex]
    t, out, stance, swing = 0.0, [], "A", "B"
    for _ in range(steps):
        def touchdown(t_, s, *_):
            return s[2] - math.sin(th)

        touchdown.direction = -1
        p1 = _phase(state, k, mu, 1, touchdown, t)
        e = p1["end"]
        td_point = e[0] + math.cos(th)
        state = list(e) + [td_point, fd_td]

        def liftoff(t_, s, *_):
            return math.hypot(s[0] - s[4], s[2]) - 1.0

        liftoff.direction = 1
        p2 = _phase(state, k, mu, 2, liftoff, p1["t1"])
        e = p2["end"]
        state = list(e[:4]) + [e[6], e[7]]

        def apex(t_, s, *_):
            return s[3]

        apex.direction = -1
        p3 = _phase(state, k, mu, 1, apex, p2["t1"])
        out.append({"phases": (p1, p2, p3), "touchdown_point": td_point,
                    "stance_leg": stance, "swing_leg": swing})
        state, t = list(p3["end"]), p3["t1"]
        stance, swing = swing, stance
    return out


def leg_samples(steps, leg):
    """Dense (t, x, y, f, fd) of one physical leg while in stance, in time order."""
    rows = []
    for st in steps:
        for ip, ph in enumerate(st["phases"]):
            legs = {0: [st["stance_leg"]], 1: [st["stance_leg"], st["swing_leg"]],
                    2: [st["swing_leg"]]}[ip]
            if leg in legs:
                j = legs.index(leg)
                s = ph["s"]
                rows.append(np.vstack([ph["t"], s[0], s[2], s[4 + 2 * j], s[5 + 2 * j]]))
    return np.hstack(rows)


@pytest.fixture(scope="module")
def walks(table1_gaits):
    return {name: walk(g) for name, g in table1_gaits.items()}


NAMES = list(TABLE1)


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_timing_metrics_against_simulated_events(table1_gaits, walks, name):
    m, steps = table1_gaits[name].metrics, walks[name]
    s1, s2, s3 = steps
    # leg B: touches down in step 1 (end of its phase 1), lifts off in step 2 (end of
    # its phase 2); leg A: lifts off in step 1, touches down in step 2.
    td_b, lo_b = s1["phases"][0]["t1"], s2["phases"][1]["t1"]
    lo_a, td_a = s1["phases"][1]["t1"], s2["phases"][0]["t1"]
    step_time = s1["phases"][2]["t1"]
    stride_time = s2["phases"][2]["t1"]
    double = sum(s["phases"][1]["t1"] - s["phases"][1]["t0"] for s in (s1, s2))
    rel = 1e-6
    assert m["step_time_s"] == pytest.approx(step_time * T_S, rel=rel)
    assert m["stride_time_s"] == pytest.approx(stride_time * T_S, rel=rel)
    assert m["cadence_spm"] == pytest.approx(60 / (step_time * T_S), rel=rel)
    assert m["stance_time_s"] == pytest.approx((lo_b - td_b) * T_S, rel=rel)
    assert m["swing_time_s"] == pytest.approx((td_a - lo_a) * T_S, rel=rel)
    assert m["swing_stance_ratio"] == pytest.approx((td_a - lo_a) / (lo_b - td_b), rel=rel)
    assert m["double_support_fraction"] == pytest.approx(double / stride_time, rel=rel)
    # a stride is one stance and one swing of the same leg
    assert m["stance_time_s"] + m["swing_time_s"] == pytest.approx(m["stride_time_s"],
                                                                    rel=1e-12)


def test_slip_stance_and_swing_from_phase_durations(table1_gaits):
    """SLIP is time-reversible about its apex, so T1 = T3 and stance = 2 (T1 + T2)."""
    g = table1_gaits["slip"]
    t1, t2, t3 = g.phase_durations
    assert t1 == pytest.approx(t3, rel=1e-8)  # reversibility, to the solver tolerance
    assert g.metrics["stance_time_s"] == pytest.approx(2 * (t1 + t2) * T_S, rel=1e-8)
    assert g.metrics["swing_time_s"] == pytest.approx(2 * t1 * T_S, rel=1e-8)


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_length_metrics_against_simulated_touchdowns(table1_gaits, walks, name):
    m, steps = table1_gaits[name].metrics, walks[name]
    td = [s["touchdown_point"] for s in steps]
    step_length = td[1] - td[0]
    assert m["step_length_m"] == pytest.approx(step_length * L0, rel=1e-6)
    # the COM advance over a simulated step is the same distance
    assert m["step_length_m"] == pytest.approx(steps[0]["phases"][2]["end"][0], rel=1e-6)
    # same leg's consecutive touchdowns (steps 1 and 3)
    assert m["stride_length_m"] == pytest.approx(td[2] - td[0], rel=1e-6)
    assert m["walking_speed_mps"] == pytest.approx(
        step_length / steps[0]["phases"][2]["t1"] * math.sqrt(G * L0), rel=1e-6)


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_cop_and_com_metrics_against_simulation(table1_gaits, walks, name):
    m, steps = table1_gaits[name].metrics, walks[name]
    t, x, y, f, fd = leg_samples(steps[:2], "B")  # one complete stance of leg B
    # abs: SLIP's travel is 0 up to the gait's periodicity error (~1e-10, x(T) vs f_l(T))
    assert m["cop_distance_m"] == pytest.approx(f[-1] - f[0], rel=1e-6, abs=1e-9)
    # the mean COP speed as a time average of the simulated COP speed
    order = np.argsort(t, kind="stable")
    mean_fd = np.trapezoid(fd[order], t[order]) / (t[-1] - t[0])
    assert m["cop_mean_speed_mps"] == pytest.approx(mean_fd * math.sqrt(G * L0), rel=1e-5,
                                                    abs=1e-9)
    y1 = np.concatenate([ph["s"][2] for ph in steps[0]["phases"]])
    assert m["com_amplitude_m"] == pytest.approx((y1.max() - y1.min()) * L0, rel=1e-5)
    # GRF of leg B: F = k (1 - L) along the leg
    k = table1_gaits[name].stiffness
    length = np.hypot(x - f, y)
    force = k * (1 - length)
    fx, fy = force * (x - f) / length, force * y / length
    # a force error of the collocation itself: k times the leg-length error, at most
    # 3 x the largest state error the verification measured on this gait
    tol = dict(rel=1e-5, abs=3 * k * table1_gaits[name].verification["max_state_error"])
    assert m["peak_vertical_grf_bw"] == pytest.approx(fy.max(), **tol)
    assert m["peak_horizontal_grf_bw"] == pytest.approx(np.abs(fx).max(), **tol)
    assert m["peak_braking_grf_bw"] == pytest.approx(-fx.min(), **tol)
    assert m["peak_propulsive_grf_bw"] == pytest.approx(fx.max(), **tol)


def test_slip_has_fixed_pivot_and_vpp_factor_one(table1_gaits):
    """All SLIP leg lines pass through the foot: the VPP is the foot, gamma = 1."""
    g = table1_gaits["slip"]
    assert g.metrics["vpp_factor"] == pytest.approx(1.0, abs=1e-9)
    stance = leg_stance(g)
    assert vpp_point(stance) == pytest.approx([stance.f[0], 0.0], abs=1e-9)
    assert g.metrics["cop_distance_m"] == pytest.approx(0.0, abs=1e-9)  # periodicity error


@pytest.mark.parametrize("name", ["slipcop_mu0", "slipcop_mu1"], ids=["mu0", "mu1"])
def test_slipcop_vpp_factor_against_independent_least_squares(table1_gaits, walks, name):
    """gamma from the simulated stance, by an explicit sum over a uniform time grid."""
    g = table1_gaits[name]
    steps = walks[name]
    t, x, y, f, _ = leg_samples(steps[:2], "B")
    # apex over leg B: end of step 1
    apex = steps[0]["phases"][2]["end"]
    com = np.array([apex[0], apex[2]])
    tu = np.linspace(t[0], t[-1], 20001)
    order = np.argsort(t, kind="stable")
    xs, ys, fs = (np.interp(tu, t[order], v[order]) for v in (x, y, f))
    A, b = np.zeros((2, 2)), np.zeros(2)
    for xi, yi, fi in zip(xs, ys, fs):
        d = np.array([xi - fi, yi]) / math.hypot(xi - fi, yi)
        P = np.eye(2) - np.outer(d, d)
        A += P
        b += P @ np.array([fi, 0.0])
    vpp = np.linalg.solve(A, b)
    gamma = np.linalg.norm(vpp - com) / math.hypot(apex[0] - apex[4], apex[2])
    # uniform weights vs trapezoid over refined nodes: both O(h^2) quadratures
    assert g.metrics["vpp_factor"] == pytest.approx(gamma, rel=1e-4)
    assert vpp[1] < 0  # the virtual pivot lies under the ground (paper Fig. 3)
    assert g.metrics["vpp_factor"] > 1


def test_experimental_relations_at_known_values():
    # eq 7 at 1 m/s: 0.054 + 0.002; eq 10 at h = 1.7 m: 0.2584 m
    assert exp.com_amplitude_m(1.0) == pytest.approx(0.056, abs=1e-15)
    assert exp.cop_distance_m(1.7) == pytest.approx(0.2584, abs=1e-15)
    # stride 1.0 s with swing/stance 0.4: stance 1/1.4 s
    assert exp.cop_mean_speed_mps(1.7, 1.0) == pytest.approx(0.2584 * 1.4, abs=1e-15)


def test_errors_are_relative_to_the_experimental_references(table1_gaits):
    m = table1_gaits["slipcop_mu1"].metrics
    v = m["walking_speed_mps"]
    assert m["com_amplitude_rel_error"] == pytest.approx(
        m["com_amplitude_m"] / (0.054 * v + 0.002) - 1, rel=1e-12)
    assert m["swing_stance_rel_error"] == pytest.approx(m["swing_stance_ratio"] / 0.4 - 1)
    assert m["vpp_factor_rel_error"] == pytest.approx(m["vpp_factor"] / 1.8 - 1)
    assert m["cop_distance_rel_error"] == pytest.approx(m["cop_distance_m"] / 0.2584 - 1)
    assert m["walking_speed_rel_error"] == pytest.approx(
        v / (0.335 * math.sqrt(G * L0)) - 1, rel=1e-12)
    assert {e for e, _ in ERROR_METRICS} <= set(m)


def test_physical_scales_rescale_the_metrics():
    """A longer leg and other g: the non-dimensional gait is the same, so lengths scale
    with L0, times with sqrt(L0/g) and the body height enters only eq 10."""
    base = solve(load_config(TABLE1["slipcop_mu1"])).metrics
    L, g, h = 0.9, 9.7, 1.8
    scaled = solve(load_config(TABLE1["slipcop_mu1"], [
        f"physical.leg_length_m={L}", f"physical.gravity_mps2={g}",
        f"physical.body_height_m={h}"])).metrics
    ts = math.sqrt(L / g) / T_S
    assert scaled["step_length_m"] == pytest.approx(base["step_length_m"] * L, rel=1e-9)
    assert scaled["com_amplitude_m"] == pytest.approx(base["com_amplitude_m"] * L, rel=1e-9)
    assert scaled["stance_time_s"] == pytest.approx(base["stance_time_s"] * ts, rel=1e-9)
    assert scaled["walking_speed_mps"] == pytest.approx(base["walking_speed_mps"] * L / ts,
                                                        rel=1e-9)
    assert scaled["swing_stance_ratio"] == pytest.approx(base["swing_stance_ratio"], rel=1e-9)
    assert scaled["vpp_factor"] == pytest.approx(base["vpp_factor"], rel=1e-9)
    assert scaled["cop_distance_exp_m"] == pytest.approx(0.152 * h, rel=1e-12)


def test_metrics_are_saved_and_recomputed_from_the_files(table1_gaits, tmp_path):
    g = table1_gaits["slipcop_mu0"]
    assert set(g.metrics) == set(METRIC_NAMES)
    assert all(isinstance(v, float) and math.isfinite(v) for v in g.metrics.values())
    g.save(tmp_path)
    loaded = load_result(tmp_path)
    assert loaded.metrics == pytest.approx(g.metrics, rel=1e-12)
    # trajectory.csv keeps 12 significant digits
    again = gait_metrics(loaded)
    for key in METRIC_NAMES:
        assert again[key] == pytest.approx(g.metrics[key], rel=1e-7, abs=1e-10), key


def test_docs_define_every_metric():
    from conftest import ROOT

    text = (ROOT / "docs" / "metrics.md").read_text()
    missing = [n for n in METRIC_NAMES if f"`{n}`" not in text]
    assert not missing, f"docs/metrics.md does not define {missing}"
    # the reference table is generated from METRICS; regenerate it after a change
    assert metrics_reference() in text
