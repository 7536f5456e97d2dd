"""Seed 002 laws (offboard/controllers/backstepping002.py) on the plant's physics via the attitude
harness (studies/attitude_harness.py): stability per condition, PF tracking, fault tolerance."""
from __future__ import annotations

import math

import numpy as np
import pytest

from studies.attitude_harness import (AttitudeTest, axis_metrics, recovery_time_s,
                                      simulate_attitude)
from offboard.controllers import make_controller
from mavcore.model.trajectories.attitude import hold
from offboard.controllers.base import ReferenceSample, VehicleEstimate
from mavcore.model.rotation import q_from_euler
from offboard.controllers.pf_estimator import ParticleDisturbanceEstimator, PfConfig
from studies.harness import simulate
from mavcore.model.airframe import load_airframe

AF = load_airframe("seed002")
LAWS_002 = ("backstepping_002", "smb_002", "smb_pf_002", "smb_ft_002")
WITH_ESTIMATE = ("smb_pf_002", "smb_ft_002")
GUST_T_S, GUST_NM, FAULT_T_S, BIAS_RAD = 5.0, 0.5, 10.0, 0.2   # seed002_gust.toml
DURATION_S = 12.0
ROLL_STEP = AttitudeTest("step", 0)


def _tail(res, axis: int, from_s: float) -> list[float]:
    return [e for t, e in zip(res.t_s, res.error(axis)) if t >= from_s]


@pytest.mark.parametrize("law", LAWS_002)
@pytest.mark.parametrize("condition", ("calm", "gust", "fault"))
def test_roll_step_is_stable_under_each_condition(law, condition):
    res = simulate_attitude(make_controller(law, AF), ROLL_STEP, condition, DURATION_S)
    assert not res.diverged
    tail = _tail(res, 0, DURATION_S - 1.0)
    # settled: the error no longer moves over the last second (bounded, not oscillating)
    assert max(tail) - min(tail) < 0.01, (law, condition)
    if condition == "calm":
        assert res.axes[0].settling_time_s < 3.0
        assert abs(tail[-1]) < 0.004
    if condition == "gust" and law in WITH_ESTIMATE:   # d_hat fed forward rejects the gust
        assert abs(tail[-1]) < 0.004
    if condition == "gust" and law not in WITH_ESTIMATE:
        # no estimate: a proportional-type law keeps a steady error ~ d / (I * stiffness)
        assert 0.05 < abs(tail[-1]) < 0.6
    for axis in (1, 2):   # the other channels stay near 0
        assert max(abs(e) for e in res.error(axis)) < 0.05


def test_pitch_and_yaw_steps_settle_within_torque_limits():
    for axis in (1, 2):
        res = simulate_attitude(make_controller("smb_pf_002", AF), AttitudeTest("step", axis),
                                "calm", 4.0)
        assert res.axes[axis].settling_time_s < 2.0
        lim = AF.max_torque_frd_nm[axis]
        assert max(abs(x[axis]) for x in res.torque_cmd_frd_nm) <= lim + 1e-12


def test_sinusoid_is_tracked():
    res = simulate_attitude(make_controller("smb_pf_002", AF), AttitudeTest("sine", 0), "calm",
                            5.0)
    late = _tail(res, 0, 3.0)
    assert math.sqrt(sum(e * e for e in late) / len(late)) < 0.02   # 10 % of 0.2 rad


def test_closed_loop_pf_tracks_the_gust_step():
    """d_hat of the roll channel within 10 % of the 0.5 N m gust 0.1 s after it starts (a tenth
    of the closed-loop settling time) and for the rest of the run."""
    res = simulate_attitude(make_controller("smb_pf_002", AF), ROLL_STEP, "gust", 7.0)
    late = [d[0] for t, d in zip(res.t_s, res.d_hat_frd_nm) if t >= GUST_T_S + 0.1]
    early = [d[0] for t, d in zip(res.t_s, res.d_hat_frd_nm) if 2.0 <= t < GUST_T_S]
    assert all(abs(d - GUST_NM) < 0.1 * GUST_NM for d in late)
    assert all(abs(d) < 0.05 for d in early)


def _rigid_body_run(rb: bool, gyro_noise_rad_s: float):
    """Euler's equations of seed002 with a known 0.5 N m roll step at 1 s, noisy gyro."""
    inertia, k = np.array(AF.inertia_kg_m2), np.full(3, 0.01)
    est = ParticleDisturbanceEstimator(tuple(inertia), tuple(k),
                                       PfConfig(rao_blackwellized=rb, actuator_tau_s=0.0))
    rng = np.random.default_rng(7)
    w, dt, out = np.zeros(3), 0.004, []
    for i in range(750):
        t = i * dt
        d = np.array([GUST_NM if t >= 1.0 else 0.0, 0.0, 0.0])
        tau = np.array([-0.3 * w[0], 0.05 * math.sin(t), 0.0])
        for _ in range(4):
            w = w + dt / 4 * (tau - np.cross(w, inertia * w) - k * w + d) / inertia
        e = est.update(tuple(w + gyro_noise_rad_s * rng.standard_normal(3)), tuple(tau), dt)
        out.append((t, e))
    return out


@pytest.mark.parametrize("rb", (True, False))
def test_pf_tracks_a_known_step_disturbance(rb):
    out = _rigid_body_run(rb, 0.002)
    after = [e.d_hat_frd_nm[0] for t, e in out if t >= 1.1]
    assert abs(np.mean(after) - GUST_NM) < 0.01
    assert float(np.sqrt(np.mean((np.array(after) - GUST_NM) ** 2))) < 0.05
    r = out[-1][1].r_nm2[0]
    expected_r = (AF.inertia_kg_m2[0] * 0.002 * math.sqrt(2) / 0.004) ** 2   # noise of y
    if rb:   # the adaptive R finds the pseudo-measurement noise (within a factor 3)
        assert expected_r / 3 < r < expected_r * 3


def test_fault_tolerant_law_recovers_the_bias_faster():
    """0.2 rad roll sensor bias at 10 s: time until the *true* roll error stays below 0.02 rad."""
    times = {}
    for law in ("smb_pf_002", "smb_ft_002"):
        res = simulate_attitude(make_controller(law, AF), ROLL_STEP, "fault", DURATION_S)
        times[law] = recovery_time_s(res, 0, FAULT_T_S, 0.1 * BIAS_RAD)
    assert times["smb_ft_002"] < times["smb_pf_002"]
    assert times["smb_ft_002"] < 2.0          # 002: "near zero within 2 seconds"
    assert times["smb_pf_002"] == math.inf    # without it the true roll keeps the bias


def test_torque_sign_convention():
    """z1 = eta - eta_d > 0 must give a restoring (negative) torque on that channel."""
    for law in LAWS_002:
        ctrl = make_controller(law, AF)
        for axis in range(3):
            ang = [0.0, 0.0, 0.0]
            ang[axis] = 0.1
            est = VehicleEstimate(0.0, (0.0, 0.0, -10.0), (0.0, 0.0, 0.0),
                                  q_from_euler(*ang), (0.0, 0.0, 0.0))
            ctrl.reset()
            cmd = ctrl.update_attitude(est, hold(0.0, (0.0, 0.0, 0.0), 14.7), 0.004)
            assert cmd.torque_frd_nm[axis] < 0.0, (law, axis)


@pytest.mark.parametrize("law", ("backstepping_002", "smb_pf_002"))
def test_position_outer_loop_holds_a_hover_setpoint(law):
    ref = ReferenceSample(0.0, (1.0, -0.5, -10.0), (0.0,) * 3, (0.0,) * 3, (0.0,) * 3,
                          (0.0,) * 3, 0.0, 0.0, 0.0)
    start = ref._replace(pos_ned_m=(0.0, 0.0, -10.0))
    res = simulate(make_controller(law, AF), lambda t: ref if t > 0.0 else start, "seed002",
                   "calm", 0, 8.0, control_rate_hz=250.0)
    assert not res.diverged
    p = res.pos_ned_m[-1]
    assert math.dist(p, ref.pos_ned_m) < 0.1


def test_roll_bias_fault_is_the_plants():
    """The "fault" condition's 0.2 rad roll bias (seed002_gust [[fault]] at 10 s) is the plant's
    fault model (firmware/sensors.py): the estimate the law flies on is the true attitude until
    10 s, from then on rotated by 0.2 rad about body x (roll + 0.2, pitch and yaw kept)."""
    res = simulate_attitude(make_controller("backstepping_002", AF), ROLL_STEP, "fault", 10.5)
    before = [(m, a) for t, m, a in zip(res.t_s, res.euler_meas_rad, res.euler_true_rad)
              if t < FAULT_T_S]
    after = [(m, a) for t, m, a in zip(res.t_s, res.euler_meas_rad, res.euler_true_rad)
             if t >= FAULT_T_S]
    assert len(before) == 2500 and len(after) == 125
    assert all(m == a for m, a in before)
    for m, a in after:
        assert m[0] - a[0] == pytest.approx(BIAS_RAD, abs=1e-12)
        assert m[1:] == pytest.approx(a[1:], abs=1e-12)


def test_metrics_helpers():
    # error of a step response: overshoot to +10 % at t = 1, settles (2 % band) after t = 2
    t = [0.01 * k for k in range(400)]
    err = [-0.2 * math.exp(-3 * x) if x < 0.5 else (0.02 if x < 2.0 else 0.001) for x in t]
    m = axis_metrics(t, err, [0.0] * len(t), 0.0, math.inf, 0.2)
    assert m.overshoot_pct == pytest.approx(10.0)
    assert m.settling_time_s == pytest.approx(2.0)
