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
