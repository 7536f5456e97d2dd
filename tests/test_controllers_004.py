"""Seed 004's payload laws, pure: the FTDO's fixed-time convergence, the funnel's transform and
violation report, and the laws flying the pure rigid-cable model of tests/helpers/payload_model.py
(seed004 airframe, 0.6 kg on 0.8 m). The laws on the plant's payload physics:
tests/test_payload_harness.py."""
from __future__ import annotations

import math

import pytest

from helpers.payload_model import fly
from mavcore.model.airframe import load_airframe
from offboard.controllers import make_controller
from offboard.controllers.ftdo import Ftdo, first_order_settling_bound
from offboard.controllers.funnel import Funnel, FunnelMonitor, transform, transform_log
from studies.harness import FunctionTrajectory

AF = load_airframe("seed004")


# ---- FTDO ----------------------------------------------------------------------------------
def _ftdo_convergence_time(d_hat0: float, tol: float = 0.01, duration_s: float = 6.0) -> float:
    """x_dot = G + Delta, G = -x, Delta = 0.5 + 0.2 sin 2t, sampled at 100 Hz; the time after
    which |Delta_hat - Delta| stays below tol * 0.5 (s)."""
    obs = Ftdo(1, beta1=3.0, beta2=3.0, gamma=1.0, mu=1.0)
    obs.reset([d_hat0])
    x, h, dt = 0.0, 1e-4, 0.01
    last_bad = 0.0
    obs.update([x], [0.0], dt)
    for k in range(1, int(duration_s / dt) + 1):
        g_int = []
        for j in range(int(dt / h)):            # the true channel, integrated finely
            t = (k - 1) * dt + j * h
            x += h * (-x + 0.5 + 0.2 * math.sin(2.0 * t))
        t = k * dt
        est = obs.update([x], [-x], dt)[0]      # G over the interval ~ -x (held)
        if abs(est - (0.5 + 0.2 * math.sin(2.0 * t))) > tol * 0.5:
            last_bad = t
    return last_bad


def test_ftdo_converges_in_fixed_time_from_very_different_initial_errors():
    """Initial estimate errors 1x and 100x the disturbance's mean: both settle (to 2 %) within
    the stated 3 s, and their times differ far less than the initial errors do (measured here:
    0.13 s and 1.45 s; at 0.1x the error is gone within the first 10 ms sample)."""
    t_small = _ftdo_convergence_time(0.5 + 0.5, tol=0.02)
    t_big = _ftdo_convergence_time(0.5 + 50.0, tol=0.02)
    assert 0.0 < t_small < 3.0 and 0.0 < t_big < 3.0, (t_small, t_big)
    assert t_big / t_small < 20.0, (t_small, t_big)   # initial errors 100x apart


def test_ftdo_first_order_bound_is_polyakovs():
    # alpha1 = 1/2, alpha2 = 3/2: 1/(b1/2) + 1/(b2/2)
    assert first_order_settling_bound(2.0, 4.0, 1.0) == pytest.approx(1.0 + 0.5)


# ---- funnel --------------------------------------------------------------------------------
def test_funnel_is_004s():
    f = Funnel()
    assert f.at(0.0)[0] == pytest.approx(0.3)
    assert f.at(100.0)[0] == pytest.approx(0.02)
    k, kd, kdd = f.at(1.0)
    assert kd == pytest.approx(-0.8 * (k - 0.02)) and kdd == pytest.approx(0.64 * (k - 0.02))


def test_transform_derivatives_match_finite_differences():
    f = Funnel()
    e = lambda t: 0.2 * math.cos(1.3 * t) * math.exp(-0.5 * t)   # stays inside kappa(t)
    h = 1e-5
    for t in (0.1, 0.7, 2.0):
        ed = (e(t + h) - e(t - h)) / (2 * h)
        edd = (e(t + h) - 2 * e(t) + e(t - h)) / h ** 2
        xi = lambda s: transform(e(s), 0.0, *f.at(s)).xi
        tr = transform(e(t), ed, *f.at(t))
        assert tr.xi_dot == pytest.approx((xi(t + h) - xi(t - h)) / (2 * h), rel=1e-5)
        xidd = (xi(t + h) - 2 * xi(t) + xi(t - h)) / h ** 2
        assert tr.a * edd + tr.m == pytest.approx(xidd, rel=1e-3)


def test_log_transform_derivatives_match_finite_differences_and_it_is_continued_by_its_tangent():
    f = Funnel()
    e = lambda t: 0.2 * math.cos(1.3 * t) * math.exp(-0.5 * t)
    h = 1e-5
    for t in (0.1, 0.7, 2.0):
        ed = (e(t + h) - e(t - h)) / (2 * h)
        edd = (e(t + h) - 2 * e(t) + e(t - h)) / h ** 2
        xi = lambda s: transform_log(e(s), 0.0, *f.at(s), inside=0.99).xi
        tr = transform_log(e(t), ed, *f.at(t), inside=0.99)
        assert tr.xi_dot == pytest.approx((xi(t + h) - xi(t - h)) / (2 * h), rel=1e-5)
        assert tr.a * edd + tr.m == pytest.approx((xi(t + h) - 2 * xi(t) + xi(t - h)) / h ** 2,
                                                  rel=1e-3)
    k = 0.3
    edge = transform_log(0.9 * k, 0.0, k, 0.0, 0.0, inside=0.9)
    out = transform_log(1.5 * k, 0.0, k, 0.0, 0.0, inside=0.9)
    assert edge.a == pytest.approx(1.0 / (1.0 - 0.81)) and out.a == edge.a   # bounded gain
    assert out.xi == pytest.approx(edge.xi + edge.a * 0.6 * k)
    assert transform_log(1e-4, 0.0, k, 0.0, 0.0).xi == pytest.approx(1e-4, rel=1e-6)


def test_transform_is_the_error_near_the_centre_and_grows_at_the_wall():
    assert transform(1e-4, 0.0, 0.3, 0.0, 0.0).xi == pytest.approx(1e-4, rel=1e-6)
    assert transform(0.299, 0.0, 0.3, 0.0, 0.0).xi > 40.0
    assert math.isfinite(transform(5.0, 3.0, 0.3, -0.2, 0.1).m)   # outside: clipped, finite


def test_monitor_reports_every_update_outside_the_funnel():
    m = FunnelMonitor()
    m.observe((0.1, 0.0, 0.0), 0.3)
    m.observe((0.35, -0.32, 0.0), 0.3)
    m.observe((0.0, 0.0, -0.3), 0.3)
    r = m.report()
    assert r.updates == 3 and r.violations == (1, 1, 1) and r.violated
    assert r.max_excess_m == pytest.approx((0.05, 0.02, 0.0))


# ---- the laws on the pure model ------------------------------------------------------------
HOVER = FunctionTrajectory(lambda t: (0.0, 0.0, -1.0))


@pytest.mark.parametrize("name, rate_hz", [("ftc_004", 250), ("ftc_004_att", 100)])
def test_payload_step_settles(name, rate_hz):
    """A 10 cm / 5 cm payload offset from a hover: it settles and stays finite. (bsmc_004 and
    bsmc_004_att are tuned on the plant's payload physics, with its rotor lag, and tested there:
    tests/test_payload_harness.py.)"""
    law = make_controller(name, AF)
    run = fly(law, AF, HOVER, 5.0, rate_hz, e0=(0.1, 0.0, 0.05))
    assert run.finite
    final = max(max(abs(c) for c in e) for e in run.e[-rate_hz:])
    assert final < 0.03, final


# ---- the fixes on the plant's physics (issue 13) -------------------------------------------
def test_reaching_law_boundary_layer_is_linear_inside_and_004s_outside():
    """k1 sig^1/2(s) is k1 s / sqrt(bl) inside |s| < bl (no infinite slope at s = 0) and
    004's term outside; bl = 0 is 004's law everywhere."""
    from offboard.controllers.ftc004 import ftntsm
    args = (0.0, 0.0, 1.4, 0.5, 0.1, 1.0, 0.0, 0.0)     # h = 0: s = e_dot, only k1
    for s in (1e-4, 0.01, 0.03):
        assert ftntsm(0.0, s, *args, bl=0.04)[1] == pytest.approx(-s / math.sqrt(0.04))
        assert ftntsm(0.0, s, *args)[1] == pytest.approx(-math.sqrt(s))
    assert ftntsm(0.0, 0.09, *args, bl=0.04)[1] == pytest.approx(-0.3)
    assert ftntsm(0.0, -0.09, *args, bl=0.04)[1] == pytest.approx(0.3)


def _equilibrium(d):
    """The pair at rest under a constant force m_L d on the payload: the cable along
    g e3 + d, the vehicle above the payload on it."""
    from mavcore.model.payload import PayloadState
    from offboard.controllers.base import VehicleEstimate
    n = math.sqrt(d[0] ** 2 + d[1] ** 2 + (9.80665 + d[2]) ** 2)
    r = (d[0] / n, d[1] / n, (9.80665 + d[2]) / n)
    pl = (0.0, 0.0, -1.0)
    veh = tuple(pl[i] - 0.8 * r[i] for i in range(3))
    est = VehicleEstimate(0.0, veh, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                          PayloadState(pl, (0.0, 0.0, 0.0)))
    return est, pl


def test_the_payload_disturbance_is_compensated_as_a_force_on_the_payload():
    """Fix 2: a force Delta_F = m_L d on the payload is balanced by the vehicle force
    u_Q = (m_Q + m_L)(a - g e3) - Delta_F (sum of the two bodies' equations, the tension
    internal). The cascade turns a_cmd = a - d into the cable force m_L(a_cmd - g e3) and the
    vehicle force from it as for the rigid pair, (m_Q + m_L)(a - d - g e3): the observer's
    m_Q d (its share on the vehicle) is added back. At the equilibrium (a = 0) the vehicle force
    is exactly -(m_Q + m_L) g e3 - m_L d, along and across the cable."""
    from mavcore.model.payload import PayloadParams
    from mavcore.model.trajectories.base import ReferenceSample
    from offboard.controllers.base import G_M_S2, ModelParams
    from offboard.controllers.ftc004 import FtcGains
    from offboard.controllers.payload_cascade import PayloadCascade

    d = (0.4, -0.3, -0.25)

    class Held(PayloadCascade):      # the payload loop's a_cmd = a_d - d_hat, no feedback
        def payload_accel(self, t, e, ev, ref, geo, dt):
            return tuple(ref.acc_ned_m_s2[i] - d[i] for i in range(3))

        def swing_accel(self, eq, eqd, rdd_d, geo, dt):
            assert max(abs(c) for c in eq) < 1e-12      # r_d is the measured cable
            return rdd_d

        def payload_disturbance(self):
            return d

    model = ModelParams.of(AF)
    law = Held(model, FtcGains(), PayloadParams())
    est, pl = _equilibrium(d)
    ref = ReferenceSample(0.0, pl, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, 0.0, 0.0, 0.0)
    est, ref, dt, geo = law._prepare(est, ref, 0.01)
    u_q = law._thrust_vector(est, ref, geo, dt)
    mq, ml = model.mass_kg, 0.6
    want = (-ml * d[0], -ml * d[1], -(mq + ml) * G_M_S2 - ml * d[2])
    assert u_q == pytest.approx(want, abs=1e-9)
    # without the observer's share the vehicle would push (m_Q + m_L) d: 4.3 x too much
    law.payload_disturbance = lambda: (0.0, 0.0, 0.0)
    law.rd_filter.reset()
    u0 = law._thrust_vector(est, ref, geo, dt)
    assert u0[0] == pytest.approx(-(mq + ml) * d[0], abs=1e-9)


def test_ftc_keeps_the_vertical_parts_of_tension_and_thrust_while_the_cascade_lags():
    """t_vertical: the tension command's vertical part is F_d's while the cable is off r_d;
    f_vertical: the thrust's vertical part is u_Q's while the body is tilted off b3_d (the
    projections lose (1 - cos) of the weight: the z sag of a hard manoeuvre)."""
    from mavcore.model.payload import PayloadParams
    from mavcore.model.trajectories.base import ReferenceSample
    from offboard.controllers.base import ModelParams
    from offboard.controllers.ftc004 import FtcGains
    from offboard.controllers.payload_cascade import PayloadCascade

    class Still(PayloadCascade):     # hover command; the swing loop asks for nothing
        def payload_accel(self, t, e, ev, ref, geo, dt):
            return (0.0, 0.0, 0.0)

        def swing_accel(self, eq, eqd, rdd_d, geo, dt):
            return (0.0, 0.0, 0.0)

    model, pm = ModelParams.of(AF), PayloadParams()
    c, s = math.cos(0.15), math.sin(0.15)                 # cable 0.3 rad off the vertical
    r = (math.sin(0.3), 0.0, math.cos(0.3))
    from mavcore.model.payload import PayloadState
    from offboard.controllers.base import VehicleEstimate
    pl = (0.0, 0.0, -1.0)
    veh = tuple(pl[i] - 0.8 * r[i] for i in range(3))
    est = VehicleEstimate(0.0, veh, (0.0,) * 3, (c, 0.0, s, 0.0), (0.0,) * 3,
                          PayloadState(pl, (0.0,) * 3))   # body pitched 0.3 rad
    ref = ReferenceSample(0.0, pl, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, 0.0, 0.0, 0.0)
    out = {}
    for flag in (0.0, 1.0):
        law = Still(model, FtcGains(t_vertical=flag, f_vertical=flag), pm)
        e, rf, dt, geo = law._prepare(est, ref, 0.01)
        law.rd_filter.x = [0.0, 0.0, 1.0]                 # r_d (hanging) != r: the cable lags
        f, _ = law._thrust_and_attitude(e, rf, dt, geo)
        out[flag] = (f * geo["b3"][2], law.last_u_q[2], f)
    ml, mq, g = pm.mass_kg, model.mass_kg, 9.80665
    # the tension T_d with T_d r_z = m_L g: the pair's whole weight in u_Q's vertical part
    assert out[1.0][1] == pytest.approx(-(mq + ml) * g, rel=1e-9)
    assert out[1.0][0] == pytest.approx(-out[1.0][1], rel=1e-9)   # thrust carries it all
    assert out[0.0][0] < 0.95 * (mq + ml) * g                      # the projections do not


def test_ftc_keeps_its_torques_within_the_collectives_headroom():
    """tau_headroom: the torques scaled (direction kept) so that the mix u_i = T + 1/2 sum
    +-tau_j stays within [0, 1] at the collective T (no rotor saturates, so the mixer never cuts
    the collective: the z sag of torque mode), T capped at 1 - tau_headroom; 0 leaves both."""
    from mavcore.model.payload import PayloadParams
    from offboard.controllers.base import ModelParams
    from offboard.controllers.ftc004 import Ftc004, FtcGains

    model = ModelParams.of(AF)
    fm, tm = model.max_total_thrust_n, model.max_torque_frd_nm
    law = Ftc004(model, FtcGains(tau_headroom=0.2), PayloadParams())
    tau = (0.5 * tm[0], -tm[1], 0.1 * tm[2])
    f, out = law._thrust_priority(0.75 * fm, tau)
    assert f == pytest.approx(0.75 * fm)
    need = 0.5 * sum(abs(out[i]) / tm[i] for i in range(3))
    assert need == pytest.approx(0.25, rel=1e-9)                       # 1 - T exactly
    assert out[0] / tau[0] == pytest.approx(out[1] / tau[1]) == pytest.approx(out[2] / tau[2])
    f, out = law._thrust_priority(0.95 * fm, tau)                      # collective capped
    assert f == pytest.approx(0.8 * fm)
    assert 0.5 * sum(abs(out[i]) / tm[i] for i in range(3)) == pytest.approx(0.2, rel=1e-9)
    small = (0.01 * tm[0], 0.0, 0.0)
    assert law._thrust_priority(0.5 * fm, small) == (pytest.approx(0.5 * fm), small)
    off = Ftc004(model, FtcGains(tau_headroom=0.0), PayloadParams())
    assert off._thrust_priority(0.95 * fm, tau) == (0.95 * fm, tau)
