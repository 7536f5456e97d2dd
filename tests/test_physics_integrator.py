"""Fixed-step RK4 at 1 kHz against scipy's DOP853 at rtol = atol = 1e-12.

A 5 s aggressive manoeuvre in the air: piecewise-constant motor commands (10 ms each) that climb
while rolling and pitching +-0.5 rad and yawing at 2 rad/s; rotor lag, drag, the gyroscopic term
and a constant wind are active (seed001 has the largest rotor inertia, J_r = 6e-5 kg m^2).  The
command sequence is produced once by a PD law on the RK4 run at the segment starts (open-loop
doublets tumble a quadrotor within a second) and is then replayed to solve_ivp, which integrates
the same dynamics.derivative piecewise over the same intervals: the two runs see identical
inputs and differ only by their integrators.

RK4's error here is dominated by the rotor lag (dt / tau_motor = 0.05 for tau = 20 ms): about
2e-7 m after 5 s with 10 ms command updates, 9e-7 m with 50 ms ones (larger command steps excite
larger rotor transients).  The 1e-6 bound is the project requirement, not a fit to this run.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sitl_plant.physics import dynamics as dyn
from mavcore.model.airframe import load_airframe
from mavcore.model.allocation import thrusts_from_wrench
from mavcore.model.rotation import q_angle_between, q_from_euler
from mavcore.model.state import ExternalInput, VehicleState

DT = 1e-3
SEGMENT_S = 0.01     # a 100 Hz controller's command updates
DURATION_S = 5.0
WIND = ExternalInput(wind_ned_m_s=(3.0, -2.0, 0.5), force_ned_n=(0.1, 0.0, -0.05),
                     torque_frd_nm=(0.001, -0.002, 0.0005))


def _euler(q):
    w, x, y, z = q
    return (math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x)))))


def _command(model, s, t):
    """PD towards roll 0.5 sin(4.2 t), pitch 0.5 sin(5.7 t), yaw rate 2 rad/s, climbing."""
    roll, pitch = _euler(s.q_wxyz)
    target = (0.5 * math.sin(4.2 * t) - roll, 0.5 * math.sin(5.7 * t) - pitch)
    p, q, r = s.omega_frd_rad_s
    wn = 8.0
    ixx, iyy, izz = model.inertia_kg_m2
    torque = (ixx * (wn * wn * target[0] - 1.4 * wn * p),
              iyy * (wn * wn * target[1] - 1.4 * wn * q),
              izz * 3.0 * wn * (2.0 - r))
    thrust = 1.2 * model.weight_n / (math.cos(roll) * math.cos(pitch))
    t_i = thrusts_from_wrench(model.allocation_matrix(), (thrust, *torque))
    return tuple(min(1.0, max(0.02, f / model.max_thrust_per_rotor_n)) for f in t_i)


@pytest.mark.parametrize("name", ["seed001", "x500"])
def test_rk4_matches_dop853_over_aggressive_manoeuvre(name):
    model = load_airframe(name)
    w = model.hover_rotor_rad_s
    s0 = VehicleState((0.0, 0.0, -100.0), (1.0, 0.0, 0.0), q_from_euler(0.1, -0.05, 0.3),
                      (0.0, 0.0, 0.0), (w, w, w, w))
    steps_per_segment = round(SEGMENT_S / DT)

    s, cmds, peak_rate = s0, [], 0.0
    for k in range(round(DURATION_S / SEGMENT_S)):
        u = _command(model, s, k * SEGMENT_S)
        cmds.append(u)
        for _ in range(steps_per_segment):
            s = dyn.step(s, u, DT, model, WIND)
            peak_rate = max(peak_rate, *map(abs, s.omega_frd_rad_s[:2]))

    y = np.array(dyn.flatten_state(s0))
    for k, u in enumerate(cmds):
        sol = solve_ivp(lambda t, x: dyn.derivative(x, u, model, WIND),
                        (k * SEGMENT_S, (k + 1) * SEGMENT_S), y, method="DOP853",
                        rtol=1e-12, atol=1e-12)
        assert sol.success, sol.message
        y = sol.y[:, -1]
    ref = dyn.unflatten_state([float(v) for v in y])

    # The manoeuvre really is aggressive: it climbs, rolls/pitches at several rad/s and yaws.
    assert ref.pos_ned_m[2] < s0.pos_ned_m[2] - 5.0
    assert peak_rate > 2.0 and ref.omega_frd_rad_s[2] > 1.0
    assert max(u[0] for u in cmds) - min(u[0] for u in cmds) > 0.3
    assert math.dist(s.pos_ned_m, ref.pos_ned_m) < 1e-6
    assert q_angle_between(s.q_wxyz, ref.q_wxyz) < 1e-6
    assert math.dist(s.vel_ned_m_s, ref.vel_ned_m_s) < 1e-6
