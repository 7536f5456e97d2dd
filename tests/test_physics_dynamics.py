"""Unit and property tests of the rigid-body model (sitl_plant/physics/dynamics.py).

Each runs on the active backend (step/step_n) unless it checks the derivative itself.
"""
from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys

import pytest

from sitl_plant.physics import dynamics as dyn
from mavcore.model.airframe import GRAVITY_M_S2, list_airframes, load_airframe
from mavcore.model.rotation import q_angle_between, q_from_euler, q_norm, rotate_frd_to_ned
from mavcore.model.state import ExternalInput, VehicleState

DT = 1e-3
X500 = load_airframe("x500")


def quat_to_yaw(q):
    w, x, y, z = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _no_drag(model):
    return dataclasses.replace(model, drag_lin_n_s_m=(0.0, 0.0, 0.0),
                               drag_rot_nm_s_rad=(0.0, 0.0, 0.0))


@pytest.mark.parametrize("name", list_airframes())
def test_hover_equilibrium_holds_for_each_airframe(name):
    model = load_airframe(name)
    s0 = dyn.hover_state(model, (1.0, -2.0, -10.0), yaw_rad=0.7)
    u = (model.hover_throttle,) * 4
    s = dyn.step_n(s0, u, DT, 2000, model)
    assert max(abs(a - b) for a, b in zip(s.pos_ned_m, s0.pos_ned_m)) < 1e-9
    assert max(map(abs, s.vel_ned_m_s)) < 1e-9
    assert max(map(abs, s.omega_frd_rad_s)) < 1e-9
    assert q_angle_between(s.q_wxyz, s0.q_wxyz) < 1e-9
    assert max(abs(w - model.hover_rotor_rad_s) for w in s.rotor_rad_s) < 1e-6


def test_free_fall_is_exact_parabola_without_drag():
    model = _no_drag(X500)
    s = dyn.step_n(VehicleState.at_rest((0.0, 0.0, -100.0)), (0.0,) * 4, DT, 2000, model)
    # RK4 integrates a constant acceleration exactly, so only rounding remains.
    assert s.pos_ned_m[2] == pytest.approx(-100.0 + 0.5 * GRAVITY_M_S2 * 2.0 ** 2, abs=1e-9)
    assert s.vel_ned_m_s[2] == pytest.approx(GRAVITY_M_S2 * 2.0, abs=1e-9)
    assert s.pos_ned_m[:2] == (0.0, 0.0)


def test_free_fall_with_drag_tends_to_terminal_speed():
    model = dataclasses.replace(X500, drag_lin_n_s_m=(0.2, 0.2, 2.0))
    s = dyn.step_n(VehicleState.at_rest((0.0, 0.0, -1000.0)), (0.0,) * 4, DT, 10000, model)
    assert s.vel_ned_m_s[2] == pytest.approx(model.weight_n / 2.0, rel=1e-3)


def test_rests_on_ground_and_cannot_sink():
    s = VehicleState.at_rest()
    lowest = 0.0
    for u in ((0.0,) * 4, (0.05,) * 4, (0.9 * X500.hover_throttle,) * 4):
        for _ in range(500):
            s = dyn.step(s, u, DT, X500)
            lowest = max(lowest, s.pos_ned_m[2])
    assert lowest == 0.0
    assert s.vel_ned_m_s == (0.0, 0.0, 0.0)


def test_dropped_vehicle_lands_levels_and_stops():
    q_tilted = q_from_euler(0.2, -0.1, 1.0)
    s = VehicleState((0.0, 0.0, -1.0), (1.0, 0.5, 0.0), q_tilted, (0.3, -0.2, 0.5), (0.0,) * 4)
    yaw_at_touchdown = None
    for _ in range(2000):
        prev, s = s, dyn.step(s, (0.0,) * 4, DT, X500)
        assert s.pos_ned_m[2] <= 0.0
        if yaw_at_touchdown is None and s.pos_ned_m[2] == 0.0:
            yaw_at_touchdown = quat_to_yaw(prev.q_wxyz)
    assert s.pos_ned_m[2] == 0.0
    assert max(map(abs, s.vel_ned_m_s)) < 1e-6 and max(map(abs, s.omega_frd_rad_s)) < 1e-6
    w, x, y, z = s.q_wxyz
    assert x == 0.0 and y == 0.0
    # The ground levels roll and pitch but keeps the heading (one step of ~0.5 rad/s yaw rate).
    assert 2.0 * math.atan2(z, w) == pytest.approx(yaw_at_touchdown, abs=1e-3)


def test_takes_off_only_when_thrust_exceeds_weight():
    rest = VehicleState.at_rest()
    below = dyn.step_n(rest, (0.95 * X500.hover_throttle,) * 4, DT, 1000, X500)
    above = dyn.step_n(rest, (1.2 * X500.hover_throttle,) * 4, DT, 1000, X500)
    assert below.pos_ned_m[2] == 0.0
    assert above.pos_ned_m[2] < -0.1 and above.vel_ned_m_s[2] < 0.0


def test_quaternion_stays_unit_in_aggressive_manoeuvre():
    s = dyn.hover_state(X500)
    cmds = [(1.0, 0.1, 0.9, 0.2), (0.2, 1.0, 0.1, 0.8), (0.9, 0.9, 0.1, 0.1)]
    for k in range(3000):
        s = dyn.step(s, cmds[(k // 200) % 3], DT, X500)
        assert abs(q_norm(s.q_wxyz) - 1.0) < 1e-14


def test_torque_free_rotation_preserves_angular_momentum_and_energy():
    model = _no_drag(load_airframe("seed001"))     # asymmetric inertia: a real tumbling test
    s0 = VehicleState((0.0, 0.0, -1e4), (0.0,) * 3, q_from_euler(0.3, 0.2, -0.4),
                      (2.0, -1.0, 3.0), (0.0,) * 4)
    inertia = model.inertia_kg_m2

    def momentum_ned(s):
        return rotate_frd_to_ned(s.q_wxyz, tuple(i * w for i, w in zip(inertia, s.omega_frd_rad_s)))

    def energy(s):
        return 0.5 * sum(i * w * w for i, w in zip(inertia, s.omega_frd_rad_s))

    s = dyn.step_n(s0, (0.0,) * 4, DT, 3000, model)
    l0, l1 = momentum_ned(s0), momentum_ned(s)
    assert max(abs(a - b) for a, b in zip(l0, l1)) < 1e-9 * math.dist(l0, (0, 0, 0))
    assert math.dist(l1, (0, 0, 0)) == pytest.approx(math.dist(l0, (0, 0, 0)), rel=1e-10)
    assert energy(s) == pytest.approx(energy(s0), rel=1e-9)
    assert s.omega_frd_rad_s != s0.omega_frd_rad_s                 # it really tumbled


def test_steady_thrust_is_linear_in_command_and_zero_stops_motors():
    s = dyn.hover_state(X500)
    for u in (0.25, 0.5, 1.0):
        r = dyn.step_n(s, (u,) * 4, DT, 1000, X500).rotor_rad_s[0]
        assert X500.k_thrust_n_s2 * r * r == pytest.approx(u * X500.max_thrust_per_rotor_n,
                                                            rel=1e-9)
    assert dyn.step_n(s, (1e-6,) * 4, DT, 1000, X500).rotor_rad_s[0] == pytest.approx(
        X500.rotor_min_rad_s, rel=1e-9)
    assert dyn.step_n(s, (0.0,) * 4, DT, 1000, X500).rotor_rad_s[0] < 1e-10
    assert dyn.step_n(s, (math.nan,) * 4, DT, 1000, X500).rotor_rad_s[0] < 1e-10


def test_rotor_lag_is_first_order_with_motor_tau():
    model = X500
    s = VehicleState.at_rest((0.0, 0.0, -100.0))
    n = round(model.motor_tau_s / DT)
    r = dyn.step_n(s, (1.0,) * 4, DT, n, model).rotor_rad_s[0]
    assert r / model.rotor_max_rad_s == pytest.approx(1.0 - math.exp(-1.0), abs=1e-6)


def test_wind_drags_the_vehicle_downwind():
    model = load_airframe("seed002")
    wind = ExternalInput(wind_ned_m_s=(4.0, -2.0, 0.0))
    d = dyn.derivative(dyn.flatten_state(dyn.hover_state(model)), (model.hover_throttle,) * 4,
                       model, wind)
    assert d[3] == pytest.approx(model.drag_lin_n_s_m[0] * 4.0 / model.mass_kg, rel=1e-12)
    assert d[4] == pytest.approx(-model.drag_lin_n_s_m[1] * 2.0 / model.mass_kg, rel=1e-12)


def test_torque_signs_follow_the_documented_motor_order():
    model = _no_drag(load_airframe("seed000"))       # '+': 1 front, 2 right, 3 rear, 4 left
    w = model.hover_rotor_rad_s
    x = dyn.flatten_state(dyn.hover_state(model))

    def alpha(rotors):
        x2 = x[:13] + list(rotors)
        return dyn.derivative(x2, (model.hover_throttle,) * 4, model)[10:13]

    assert alpha((w, w, w, 1.1 * w))[0] > 0.0          # left rotor up: right wing down
    assert alpha((1.1 * w, w, w, w))[1] > 0.0          # front rotor up: nose up
    assert alpha((w, 1.1 * w, w, 1.1 * w))[2] > 0.0    # CCW pair faster: nose right


def test_gyroscopic_term_matches_rotor_angular_momentum():
    model = _no_drag(load_airframe("seed001"))
    no_jr = dataclasses.replace(model, rotor_inertia_kg_m2=0.0)
    w, dw, p = model.hover_rotor_rad_s, 20.0, 1.5
    x = [0.0, 0.0, -5.0, 0, 0, 0, 1.0, 0, 0, 0, p, 0.0, 0.0, w + dw, w - dw, w + dw, w - dw]
    u = (0.5,) * 4
    d = dyn.derivative(x, u, model)
    d0 = dyn.derivative(x, u, no_jr)
    h_z = model.rotor_inertia_kg_m2 * 4.0 * dw      # rotors 1 and 3 spin CW (+z FRD)
    # J w' = -w x (0, 0, h_z) = (0, p h_z, 0) for w = (p, 0, 0).
    assert d[11] - d0[11] == pytest.approx(p * h_z / model.inertia_kg_m2[1], rel=1e-9)
    assert d[10] == d0[10] and d[12] == d0[12]


def test_step_n_equals_repeated_step():
    s1 = s2 = dyn.hover_state(X500)
    u = (0.7, 0.5, 0.6, 0.55)
    for _ in range(50):
        s1 = dyn.step(s1, u, DT, X500)
    s2 = dyn.step_n(s2, u, DT, 50, X500)
    assert s1 == s2
    assert dyn.step_n(s1, u, DT, 0, X500) == s1


@pytest.mark.parametrize("bad_dt", [0.0, -1e-3, math.inf, math.nan])
def test_bad_time_step_is_rejected(bad_dt):
    for impl in dyn.BACKENDS.values():
        with pytest.raises(ValueError):
            impl(dyn.hover_state(X500), (0.5,) * 4, bad_dt, 1, X500)


def test_env_var_forces_pure_python_backend():
    env = dict(os.environ, SITL_PURE_PYTHON="1")
    out = subprocess.run([sys.executable, "-c", "from sitl_plant.physics import dynamics as d;"
                          "print(d.BACKEND, sorted(d.BACKENDS))"],
                         env=env, capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.split() == ["python", "['python']"]


def test_ground_friction_holds_against_wind_but_not_against_a_strong_push():
    rest = VehicleState.at_rest()
    windy = ExternalInput(wind_ned_m_s=(8.0, -5.0, 0.0), torque_frd_nm=(0.01, -0.02, 0.05))
    held = dyn.step_n(rest, (0.05,) * 4, DT, 1000, X500, windy)
    assert held == rest._replace(rotor_rad_s=held.rotor_rad_s)
    # A horizontal push above mu * m * g slides it, with the net force of (F - mu m g).
    push = ExternalInput(force_ned_n=(2.0 * dyn.MU_GROUND * X500.weight_n, 0.0, 0.0))
    slid = dyn.step_n(rest, (0.0,) * 4, DT, 1000, _no_drag(X500), push)
    assert slid.vel_ned_m_s[0] == pytest.approx(dyn.MU_GROUND * GRAVITY_M_S2, rel=1e-6)
    assert slid.pos_ned_m[2] == 0.0 and slid.vel_ned_m_s[1] == 0.0
