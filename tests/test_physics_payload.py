"""The Subsystem hook of sitl_plant/physics/payload.py (seed 004's payload is added later)."""
from __future__ import annotations

import pytest

from sitl_plant.physics import dynamics as dyn
from mavcore.model.airframe import load_airframe
from sitl_plant.physics.payload import NO_SUBSYSTEM, Subsystem, step_coupled
from mavcore.model.state import ExternalInput

MODEL = load_airframe("seed004")
DT = 1e-3


class ClockAndPull:
    """Test subsystem: its state is a clock (x' = 1) and it pulls the vehicle with a constant
    force and torque, so its effect equals the same ExternalInput on the plain step."""

    n_states = 1
    force = (0.3, -0.2, 4.0)
    torque = (0.01, 0.0, -0.02)

    def derivative(self, x_vehicle, x_sub, model, ext):
        return (1.0,), self.force, self.torque


def test_subsystems_satisfy_the_protocol():
    assert isinstance(NO_SUBSYSTEM, Subsystem) and isinstance(ClockAndPull(), Subsystem)


def test_no_subsystem_reproduces_the_plain_step_exactly():
    wind = ExternalInput(wind_ned_m_s=(2.0, 1.0, 0.0))
    s = s_ref = dyn.hover_state(MODEL)
    u = (0.6, 0.4, 0.5, 0.45)
    for _ in range(200):
        s, sub = step_coupled(s, (), u, DT, MODEL, NO_SUBSYSTEM, wind)
        s_ref = dyn.py_step_n(s_ref, u, DT, 1, MODEL, wind)
        assert sub == ()
    assert s == s_ref


def test_subsystem_wrench_and_state_are_integrated():
    pull = ClockAndPull()
    s = s_ref = dyn.hover_state(MODEL, (0.0, 0.0, -0.05))   # low: it will be pulled down
    sub = (0.0,)
    ext = ExternalInput(force_ned_n=pull.force, torque_frd_nm=pull.torque)
    u = (MODEL.hover_throttle,) * 4
    for _ in range(500):
        s, sub = step_coupled(s, sub, u, DT, MODEL, pull)
        s_ref = dyn.py_step_n(s_ref, u, DT, 1, MODEL, ext)
    assert sub[0] == pytest.approx(0.5, abs=1e-12)
    flat, flat_ref = dyn.flatten_state(s), dyn.flatten_state(s_ref)
    assert max(abs(a - b) for a, b in zip(flat, flat_ref)) < 1e-12
    assert s.pos_ned_m[2] == 0.0       # the pull counted in ground contact: it rests on the ground


def test_wrong_subsystem_state_length_is_rejected():
    with pytest.raises(ValueError):
        step_coupled(dyn.hover_state(MODEL), (0.0, 1.0), (0.5,) * 4, DT, MODEL, ClockAndPull())


# ---- seed 004's cable-suspended payload (CablePayload, payload.step_n) --------------------------
# The independent reference: the same equations written again with numpy (rotation matrix of
# mavcore.model.rotation, vector algebra) around dynamics.derivative, integrated by scipy's DOP853
# at rtol = atol = 1e-12 (as tests/test_physics_integrator.py does for the rigid body).

import dataclasses
import math
import random

import numpy as np
from scipy.integrate import solve_ivp

from mavcore.model.payload import PayloadParams, PayloadState
from mavcore.model.rotation import dcm, q_from_euler, q_normalize
from mavcore.model.state import VehicleState
from sitl_plant.physics import payload as P

G = dyn._G
OFFSET = PayloadParams(attach_frd_m=(0.03, -0.02, 0.06))   # exercises the cable's torque


def _ref_deriv(x, u, model, pp, ext, pf):
    """d/dt of the 23-float joint state, written independently of payload._cable."""
    x = np.asarray(x, float)
    p, v, q, w = x[0:3], x[3:6], x[6:10], x[10:13]
    p_l, v_l = x[17:20], x[20:23]
    r = np.array(dcm(tuple(q / np.linalg.norm(q))))
    a = np.array(pp.attach_frd_m)
    d = p_l - (p + r @ a)
    dist = np.linalg.norm(d)
    force = np.zeros(3)
    if dist > pp.cable_length_m:
        unit = d / dist
        tension = (pp.cable_stiffness_n_m * (dist - pp.cable_length_m)
                   + pp.cable_damping_n_s_m * unit @ (v_l - (v + r @ np.cross(w, a))))
        force = max(tension, 0.0) * unit
    torque = np.cross(a, r.T @ force)
    ext2 = ExternalInput(ext.wind_ned_m_s, tuple(np.add(ext.force_ned_n, force)),
                         tuple(np.add(ext.torque_frd_nm, torque)))
    dv = dyn.derivative(list(x[:17]), u, model, ext2)
    acc = (-force - pp.drag_n_s_m * (v_l - np.array(ext.wind_ned_m_s)) + np.array(pf)) \
        / pp.mass_kg + np.array([0.0, 0.0, G])
    return list(dv) + list(v_l) + list(acc)


def _energy(x, model, pp):
    """Kinetic + gravity (NED: -m g z) + cable spring energy (J)."""
    x = np.asarray(x, float)
    m, ml = model.mass_kg, pp.mass_kg
    w = x[10:13]
    r = np.array(dcm(tuple(x[6:10])))
    dist = np.linalg.norm(x[17:20] - (x[0:3] + r @ np.array(pp.attach_frd_m)))
    stretch = max(dist - pp.cable_length_m, 0.0)
    return (0.5 * m * x[3:6] @ x[3:6] + 0.5 * w @ (np.array(model.inertia_kg_m2) * w)
            + 0.5 * ml * x[20:23] @ x[20:23] - G * (m * x[2] + ml * x[19])
            + 0.5 * pp.cable_stiffness_n_m * stretch * stretch)


def _hanging(model, pp, swing_rad=0.0, alt_m=5.0, vel=(0.0, 0.0, 0.0)):
    """Vehicle at hover speed at alt_m, payload on the taut cable (static stretch) swung by
    swing_rad towards north."""
    s = dyn.hover_state(model, (0.0, 0.0, -alt_m))._replace(vel_ned_m_s=vel)
    a = pp.attach_frd_m
    ln = pp.cable_length_m + pp.mass_kg * G / pp.cable_stiffness_n_m
    pos = (a[0] + ln * math.sin(swing_rad), a[1], -alt_m + a[2] + ln * math.cos(swing_rad))
    return s, PayloadState(pos, vel)


def _free(model):
    """The airframe without drag (for the conservation checks)."""
    return dataclasses.replace(model, drag_lin_n_s_m=(0.0, 0.0, 0.0),
                               drag_rot_nm_s_rad=(0.0, 0.0, 0.0))


def test_cable_payload_satisfies_the_protocol_and_matches_step_coupled_in_the_air():
    sub = P.CablePayload(OFFSET, (0.2, 0.1, 0.15))
    assert isinstance(sub, Subsystem)
    wind = ExternalInput((1.0, -0.5, 0.2), (0.1, 0.0, -0.1), (0.0, 0.01, 0.0))
    s, pl = _hanging(MODEL, OFFSET, 0.3)
    u = (0.52, 0.5, 0.49, 0.51)
    xs = tuple(pl.pos_ned_m + pl.vel_ned_m_s)
    s_ref, pl_ref = s, pl
    for _ in range(300):
        s, xs = step_coupled(s, xs, u, DT, MODEL, sub, wind)
        s_ref, pl_ref = P.py_step_n(s_ref, pl_ref, u, DT, 1, MODEL, OFFSET, wind, sub.force_ned_n)
    assert s == s_ref and xs == pl_ref.pos_ned_m + pl_ref.vel_ned_m_s


def test_rk4_matches_dop853_with_a_swinging_payload():
    """Hover thrust, the payload swung 0.4 rad, offset attach point, wind, forces on both."""
    ext = ExternalInput((2.0, -1.0, 0.3), (0.1, 0.05, -0.1), (0.002, -0.001, 0.0))
    pf = (0.2, 0.1, 0.15)
    s, pl = _hanging(MODEL, OFFSET, 0.4, alt_m=20.0)
    u = (MODEL.hover_throttle * 1.3,) * 4     # about the pair's hover thrust
    n = 1000                                  # 1 s: the offset's torque tumbles it later
    got = P.py_step_n(s, pl, u, DT, n, MODEL, OFFSET, ext, pf)
    sol = solve_ivp(lambda t, x: _ref_deriv(x, u, MODEL, OFFSET, ext, pf), (0.0, n * DT),
                    P.flatten_joint(s, pl), method="DOP853", rtol=1e-12, atol=1e-12)
    ref = sol.y[:, -1]
    err = np.abs(np.array(P.flatten_joint(*got)) - ref)
    assert err[:3].max() < 1e-6 and err[17:20].max() < 1e-6     # positions (m)
    assert err.max() < 1e-5                                       # everything (rotor speeds too)
    rel0 = np.subtract(pl.pos_ned_m, s.pos_ned_m)
    assert np.abs(ref[17:20] - ref[0:3] - rel0).max() > 0.1      # it did swing


def test_energy_is_conserved_without_damping_and_decreases_with_it():
    """Rotors off, no drag, an elastic cable: the pair falls freely, the payload whirling round
    the tumbling vehicle on the taut cable; kinetic + gravity + spring energy stays constant.
    With the cable's damping on it only decreases."""
    model = _free(MODEL)
    q0 = q_from_euler(0.2, -0.1, 0.3)
    s0 = VehicleState((0.0, 0.0, -50.0), (0.0, 0.0, 0.0), q0, (0.5, -0.3, 0.8), (0.0,) * 4)
    a = np.array(dcm(q0)) @ np.array(OFFSET.attach_frd_m)
    pl0 = PayloadState(tuple(np.array(s0.pos_ned_m) + a + (0.8045, 0.0, 0.0)), (0.0, 5.0, 0.3))
    for damping in (0.0, OFFSET.cable_damping_n_s_m):
        pp = OFFSET._replace(drag_n_s_m=0.0, cable_damping_n_s_m=damping)
        s, pl = s0, pl0
        energies, slack = [], 0
        for _ in range(400):
            s, pl = P.py_step_n(s, pl, (0.0,) * 4, DT, 5, model, pp)
            x = P.flatten_joint(s, pl)
            energies.append(_energy(x, model, pp))
            slack += P._cable(x, P.payload_coefficients(pp))[0] == 0.0
        e0 = _energy(P.flatten_joint(s0, pl0), model, pp)
        assert slack == 0                                # taut all along (smooth dynamics)
        assert pl.pos_ned_m[2] > pl0.pos_ned_m[2] + 15.0  # 2 s of free fall
        if damping == 0.0:
            assert max(abs(e - e0) for e in energies) < 1e-6
        else:
            assert energies[-1] < e0 - 3e-3              # damping took energy out
            assert all(b <= a + 1e-9 for a, b in zip(energies, energies[1:]))


def test_energy_through_slack_and_re_tension_is_not_gained():
    """A payload tossed off a freely falling vehicle goes slack, jerks the cable taut, bounces
    back: with the elastic cable the energy is kept up to RK4's error at the kinks (the tension
    switches on inside a step), with the damped one it only drops."""
    model = _free(MODEL)
    s0 = VehicleState((0.0, 0.0, -50.0), (0.0, 0.0, 0.0), q_from_euler(0.2, -0.1, 0.3),
                      (0.5, -0.3, 0.8), (0.0,) * 4)
    pl0 = PayloadState((0.3, 0.2, -49.2), (1.5, -1.0, 2.0))
    for damping in (0.0, 20.0):
        pp = OFFSET._replace(drag_n_s_m=0.0, cable_damping_n_s_m=damping)
        s, pl = P.py_step_n(s0, pl0, (0.0,) * 4, DT, 2000, model, pp)
        drift = _energy(P.flatten_joint(s, pl), model, pp) - _energy(P.flatten_joint(s0, pl0),
                                                                     model, pp)
        if damping == 0.0:
            assert abs(drift) < 0.01          # J, of 2.4 J kinetic
        else:
            assert drift < -0.5


def test_horizontal_momentum_of_the_pair_is_conserved_without_drag():
    model = _free(MODEL)
    pp = OFFSET._replace(drag_n_s_m=0.0)
    s, pl = _hanging(model, pp, 0.5, alt_m=30.0, vel=(1.0, -0.5, 0.0))
    s = s._replace(q_wxyz=q_from_euler(0.1, 0.05, 0.0), rotor_rad_s=(0.0,) * 4)

    def momentum(s, pl):
        return np.array(s.vel_ned_m_s[:2]) * model.mass_kg + np.array(pl.vel_ned_m_s[:2]) * pp.mass_kg

    p0 = momentum(s, pl)
    for _ in range(20):
        s, pl = P.step_n(s, pl, (0.0,) * 4, DT, 50, model, pp)
        assert np.abs(momentum(s, pl) - p0).max() < 1e-9
    assert abs(pl.vel_ned_m_s[0] - 1.0) > 0.05        # the swing did exchange momentum


def test_a_tossed_payload_flies_ballistically_then_the_cable_catches_it():
    pp = PayloadParams(drag_n_s_m=0.0)
    s, pl = _hanging(MODEL, pp, 0.0, alt_m=10.0)
    u = (MODEL.hover_throttle,) * 4
    v0 = -3.0                                            # tossed up at 3 m/s
    pl = pl._replace(vel_ned_m_s=(0.2, 0.0, v0))
    z0 = pl.pos_ned_m[2]
    t, peak_tension, caught = 0.0, 0.0, None
    while t < 1.5:
        s, pl = P.step_n(s, pl, u, DT, 1, MODEL, pp)
        t += DT
        x = P.flatten_joint(s, pl)
        f = P._cable(x, P.payload_coefficients(pp))
        tension = math.sqrt(f[0] ** 2 + f[1] ** 2 + f[2] ** 2)
        if caught is None and tension == 0.0:
            # slack: the vehicle's state does not enter; an exact parabola (RK4 is exact here)
            assert pl.pos_ned_m[2] == pytest.approx(z0 + v0 * t + 0.5 * G * t * t, abs=1e-9)
            assert pl.pos_ned_m[0] == pytest.approx(0.2 * t, abs=1e-9)
        elif caught is None:
            caught = t
        peak_tension = max(peak_tension, tension)
        assert all(math.isfinite(v) for v in x)
    # back down past its start at about 2 v0 / g = 0.61 s, and caught then
    assert caught == pytest.approx(-2.0 * v0 / G, abs=0.05)
    # bounded: under the momentum m_l |v| stopped over the cable's damped period (~ 40 ms)
    assert 10.0 < peak_tension < 200.0
    f = P._cable(P.flatten_joint(s, pl), P.payload_coefficients(pp))
    assert f[2] > 0.0                                    # hanging again


def test_payload_rests_on_the_ground_lifts_off_and_lands_without_bouncing():
    pp = PayloadParams()
    s = VehicleState.at_rest()
    pl = P.resting_below(s, pp)
    assert pl == PayloadState((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    wind = ExternalInput(wind_ned_m_s=(3.0, 0.0, 0.0))   # 0.15 N on it, under mu m_l g = 2.9 N
    s, pl = P.step_n(s, pl, (0.0,) * 4, DT, 1000, MODEL, pp, wind)
    assert pl == PayloadState((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert s.pos_ned_m == (0.0, 0.0, 0.0)
    up = (0.75,) * 4                                     # climbs with the payload
    lifted_at = None
    for k in range(3000):
        s, pl = P.step_n(s, pl, up, DT, 1, MODEL, pp, wind)
        assert pl.pos_ned_m[2] <= 0.0
        if lifted_at is None and pl.pos_ned_m[2] < 0.0:
            lifted_at = k
            # the cable is taut when it lifts: the vehicle is a cable length above it
            assert -s.pos_ned_m[2] > pp.cable_length_m
    assert lifted_at is not None and pl.pos_ned_m[2] < -1.0
    # cut the motors: both fall; the payload lands first and stops dead (inelastic)
    for _ in range(3000):
        s, pl = P.step_n(s, pl, (0.0,) * 4, DT, 1, MODEL, pp)
        assert pl.pos_ned_m[2] <= 0.0
    assert pl.pos_ned_m[2] == 0.0 and pl.vel_ned_m_s == (0.0, 0.0, 0.0)
    assert s.pos_ned_m[2] == 0.0


def test_extreme_inputs_stay_finite():
    rng = random.Random(4)
    for _ in range(30):
        q = q_normalize(tuple(rng.uniform(-1, 1) for _ in range(4)))
        s = VehicleState(tuple(rng.uniform(-20, 0) for _ in range(3)),
                         tuple(rng.uniform(-30, 30) for _ in range(3)), q,
                         tuple(rng.uniform(-20, 20) for _ in range(3)),
                         tuple(rng.uniform(0, MODEL.rotor_max_rad_s) for _ in range(4)))
        pl = PayloadState(tuple(rng.uniform(-25, 5) for _ in range(3)),
                          tuple(rng.uniform(-60, 60) for _ in range(3)))
        u = tuple(rng.choice((0.0, 1.0, float("nan"), 5.0, -1.0)) for _ in range(4))
        ext = ExternalInput(tuple(rng.uniform(-30, 30) for _ in range(3)),
                            tuple(rng.uniform(-50, 50) for _ in range(3)),
                            tuple(rng.uniform(-1, 1) for _ in range(3)))
        s, pl = P.step_n(s, pl, u, DT, 300, MODEL, OFFSET, ext, (40.0, -40.0, 40.0))
        assert all(math.isfinite(v) for v in P.flatten_joint(s, pl))
        assert pl.pos_ned_m[2] <= 0.0 and s.pos_ned_m[2] <= 0.0


needs_c = pytest.mark.skipif("c" not in P.BACKENDS,
                             reason="C extension sitl_plant.physics._fastdyn not built")


@needs_c
def test_c_payload_derivative_agrees_at_random_states():
    c = dyn.coefficients(MODEL)
    pc = P.payload_coefficients(OFFSET)
    rng = random.Random(11)
    for _ in range(300):
        q = q_normalize(tuple(rng.uniform(-1, 1) for _ in range(4)))
        x = ([rng.uniform(-5, 5) for _ in range(6)] + list(q)
             + [rng.uniform(-10, 10) for _ in range(3)]
             + [rng.uniform(0, MODEL.rotor_max_rad_s) for _ in range(4)]
             + [rng.uniform(-5, 5) for _ in range(6)])   # taut and slack alike
        oc = [rng.uniform(0, MODEL.rotor_max_rad_s) for _ in range(4)]
        e = [rng.uniform(-5, 5) for _ in range(9)]
        pf = [rng.uniform(-1, 1) for _ in range(3)]
        ref = P._joint_deriv(x, oc, c, e, pc, pf)
        fast = dyn._fastdyn.derivative_payload(x, oc, c, e, pc, pf, dyn._G)
        assert ref == fast


@needs_c
def test_c_and_python_payload_steps_agree_through_ground_lift_off_slack_and_landing():
    s_py = s_c = VehicleState.at_rest(yaw_rad=0.4)
    pl_py = pl_c = P.resting_below(s_py, OFFSET)
    wind = ExternalInput((2.0, -1.5, 0.3), (0.2, -0.1, 0.4), (0.01, -0.02, 0.005))
    pf = (0.2, 0.1, 0.15)
    worst, lifted, landed = 0.0, False, False
    for u, steps in [((0.3,) * 4, 300), ((0.8,) * 4, 1200), ((0.8, 0.7, 0.75, 0.65), 200),
                     ((0.9, 0.4, 0.85, 0.45), 200), ((0.0,) * 4, 400), ((0.9,) * 4, 300),
                     ((0.0,) * 4, 2000)]:
        for _ in range(steps // 50):
            s_py, pl_py = P.py_step_n(s_py, pl_py, u, DT, 50, MODEL, OFFSET, wind, pf)
            s_c, pl_c = P.c_step_n(s_c, pl_c, u, DT, 50, MODEL, OFFSET, wind, pf)
            worst = max(worst, max(abs(a - b) for a, b in zip(P.flatten_joint(s_py, pl_py),
                                                            P.flatten_joint(s_c, pl_c))))
            lifted |= pl_py.pos_ned_m[2] < -0.5
            landed |= lifted and pl_py.pos_ned_m[2] == 0.0
    assert lifted and landed
    assert worst < 1e-12
    assert type(s_c) is VehicleState and type(pl_c) is PayloadState


@needs_c
def test_c_payload_step_validates_inputs():
    s, pl = _hanging(MODEL, OFFSET)
    with pytest.raises(ValueError):
        P.c_step_n(s, PayloadState((0.0, 0.0), (0.0, 0.0, 0.0)), (0.5,) * 4, DT, 1, MODEL, OFFSET)
    with pytest.raises(ValueError):
        P.c_step_n(s, pl, (0.5,) * 4, 0.0, 1, MODEL, OFFSET)
    with pytest.raises(ValueError):
        P.c_step_n(s, pl, (0.5,) * 4, DT, -1, MODEL, OFFSET)
    assert P.c_step_n(s, pl, (0.5,) * 4, DT, 0, MODEL, OFFSET) == (s, pl)
