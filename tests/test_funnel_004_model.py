"""Seed 004's funnel from e_px(0) = 0.25 m, on 004's own model of the payload loop.

004 designs and simulates the payload loop on e_v' = f + g u_p + Delta_v: the payload's
acceleration is its input. On that model its barrier-Lyapunov funnel is a guarantee, and this
test holds ftc_004's payload law (offboard/controllers/ftc004.py, Ftc004.payload_law, with its
FTDO) to it: 004's helix, its Delta_v = [0.2 sin 0.8t, 0.1 cos 0.6t, 0.15] N on the 0.6 kg
payload (scenario seed004_helix, "zup"), e_px(0) = 0.25 m, the loop sampled at 100 Hz and its
first command a period late, as over the link. Each axis's error stays inside +-kappa(t) at
every millisecond of the run.

On the plant's physics (payload hanging on an elastic cable below a vehicle with rotor lag)
the payload accelerates only after the cable, the vehicle and the rotors have: six
integrations from torque to payload position, and there no law keeps this funnel from one
period late (studies/payload_funnel_limit.py, tests/test_payload_harness.py); the link's
max violation is reported (docs/controllers/ftc004.md "Status", results-seed004.md).
"""
from __future__ import annotations

import math

import pytest

from helpers.payload_model import delta_v_004
from mavcore.model.airframe import load_airframe
from mavcore.model.trajectories import make_trajectory
from offboard.controllers import make_controller

ML_KG = 0.6
E0_M = (0.25, 0.0, 0.0)


def _disturbance(t: float) -> tuple[float, float, float]:
    """004's Delta_v / m_L in NED (m/s^2)."""
    return tuple(f / ML_KG for f in delta_v_004(t))


def _fly(name: str, duration_s: float = 25.0, rate_hz: int = 100, first_cmd_periods: int = 1,
         d0: float = 0.0):
    """(min over the run of kappa(t) - |e_i(t)| per axis, its times, max |a_cmd|)."""
    law = make_controller(name, load_airframe("seed004"))
    law.reset()
    traj = make_trajectory("helix", {"duration_s": duration_s})
    r0 = traj.sample(0.0)
    p = [r0.pos_ned_m[i] + E0_M[i] for i in range(3)]
    v = list(r0.vel_ned_m_s)                   # the trial reset: on the reference's velocity
    a_cmd = [0.0, 0.0, 0.0]                    # hanging still until the first command
    g_held = list(a_cmd)
    period_ms, h = 1000 // rate_hz, 1e-3
    margin, when, a_peak = [math.inf] * 3, [0.0] * 3, 0.0
    for ms in range(int(duration_s * 1000)):
        t = ms * h
        if ms % period_ms == 0:                # a sample: the law sees p, v at t
            ref = traj.sample(t)
            e = tuple(p[i] - ref.pos_ned_m[i] for i in range(3))
            ev = tuple(v[i] - ref.vel_ned_m_s[i] for i in range(3))
            d_hat = law.payload_obs.update(tuple(v), tuple(g_held), period_ms * h)
            cmd = law.payload_law(t, e, ev, ref.acc_ned_m_s2, d_hat)
            if ms >= first_cmd_periods * period_ms:
                a_cmd = list(cmd)
                a_peak = max(a_peak, max(abs(c) for c in cmd))
            g_held = list(a_cmd)               # the known part over the coming period
        ref = traj.sample(t)
        kappa = law.funnel.at(t)[0]
        for i in range(3):
            m = kappa - abs(p[i] - ref.pos_ned_m[i])
            if m < margin[i]:
                margin[i], when[i] = m, t
        d = _disturbance(t + 0.5 * h)
        for i in range(3):                     # exact for a constant acceleration over h
            acc = a_cmd[i] + d[i]
            p[i] += v[i] * h + 0.5 * acc * h * h
            v[i] += acc * h
        assert all(math.isfinite(x) for x in p + v), (name, t)
    return margin, when, a_peak


@pytest.mark.parametrize("name", ["ftc_004", "ftc_004_att"])
def test_ftc_keeps_004s_funnel_from_its_initial_error_on_004s_model(name):
    """Every axis inside +-kappa(t) throughout the 25 s helix, sampled at 100 Hz, first command
    10 ms late (measured: least margins x, y, z 5.2, 20.0, 20.0 mm for ftc_004, the x one at
    t = 13.4 s, near kappa_inf; 19.7, 19.6, 19.8 mm for ftc_004_att; |a_cmd| at most 2.4 and
    2.6 m/s^2; the same with the first command 0 or 2 periods late)."""
    margin, when, a_peak = _fly(name)
    assert min(margin) > 0.0, (margin, when)
    assert a_peak < 10.0, a_peak           # a physical command, not a wall of gain


def test_without_the_law_the_error_leaves_the_funnel():
    """The same model with the law's command never applied (first command after the run):
    the offset stays and kappa falls below it, so the check above can fail."""
    margin, when, _ = _fly("ftc_004", duration_s=3.0, first_cmd_periods=10 ** 6)
    assert margin[0] < -0.05, (margin, when)
