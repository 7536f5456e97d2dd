"""Quadrotor rigid-body dynamics and the fixed-step RK4 physics step (pure, no I/O).

State x (17 floats, the order of VehicleState and of the state log): position NED (m), velocity
NED (m/s), attitude q = (w, x, y, z) body FRD -> NED, body rates FRD (rad/s), rotor speeds (rad/s).
Newton-Euler model, the one of seed 001 eq. (1) and seed 003 eq. (5) written with a quaternion:

    p' = v
    m v' = R(q) (0, 0, -T) + m g e_z - D_lin (v - v_wind) + F_ext          (NED, g = 9.80665)
    q' = 1/2 q (x) (0, omega)
    J omega' = tau_rotors + tau_ext - D_rot omega - omega x (J omega + h_r)  (FRD)
    Omega_i' = (Omega_cmd,i - Omega_i) / tau_motor

with T_i = k_thrust Omega_i^2, T = sum T_i, tau_rotors = E[1:4] (T_1..T_4) (allocation.py:
arms and the yaw drag torque Q_i = k_torque Omega_i^2), and h_r = J_r sum_i spin_i Omega_i e_z the
rotors' angular momentum (the gyroscopic term, seed 001 eq. (1) / seed 003 eq. (11), with the sign
from each rotor's real spin rather than the papers' Omega_1 - Omega_2 + Omega_3 - Omega_4).  The
reaction torque of rotor acceleration (J_r Omega_i') is neglected, as in the seeds.

Motor command u_i in [0, 1]: Omega_cmd = Omega_max sqrt(u), clamped to [Omega_min, Omega_max]
while u > 0, and 0 when u <= 0 (or NaN): motors stop when commanded 0, i.e. when disarmed.  The
steady thrust is then linear, T_i = u_i T_max (PX4 with THR_MDL_FAC = 0).

Ground contact (applied after each RK4 step; the ground is z_down = 0): when z >= 0 the vehicle is
put on the ground (z = 0) and a downward velocity is zeroed.  If the net vertical force there
(thrust, weight, drag, external force) also points down, the ground carries it (normal force N =
that net force): roll and pitch are levelled (landing gear) keeping the heading, the body rates
are zeroed, and Coulomb friction (MU_GROUND) takes up to MU_GROUND * N / m * dt off the
horizontal speed each step; when that stops it, the horizontal position is held too (static
friction), so a sliding landing stops and wind below mu*N cannot move a landed vehicle.  With net upward force nothing is held: that is take-off.

step()/step_n() use a C implementation of exactly this (sitl_plant/physics/_fastdyn.c) when it is
importable and SITL_PURE_PYTHON is not "1"; BACKEND says which one is active.  Both agree to
rounding (tests/test_physics_backends.py).
"""
from __future__ import annotations

import math
from typing import Callable, Sequence

from sitl_plant.accel import load_accelerator

from mavcore.model.airframe import GRAVITY_M_S2, Airframe
from mavcore.model.state import NO_EXTERNAL, ExternalInput, MotorCommand, VehicleState

MU_GROUND = 0.5          # Coulomb friction of landing gear on ground (rubber/plastic on grass)
N_STATE = 17
DEFAULT_DT_S = 1e-3      # 1 kHz physics
_G = GRAVITY_M_S2

Flat = list[float]


def coefficients(model: Airframe) -> tuple[float, ...]:
    """Model constants packed for the integrators (31 floats, cached on the Airframe).

    Layout: m, Ixx, Iyy, Izz, k_thrust, J_r, tau_motor, Omega_min, Omega_max, D_lin (3),
    D_rot (3), then per rotor: (tau_x, tau_y, tau_z per newton of thrust, spin).
    """
    try:
        return model._packed                                        # type: ignore[attr-defined]
    except AttributeError:
        pass
    c = [model.mass_kg, *model.inertia_kg_m2, model.k_thrust_n_s2, model.rotor_inertia_kg_m2,
         model.motor_tau_s, model.rotor_min_rad_s, model.rotor_max_rad_s,
         *model.drag_lin_n_s_m, *model.drag_rot_nm_s_rad]
    e = model.effectiveness_matrix()
    for i, r in enumerate(model.rotors):
        c += [e[1][i], e[2][i], e[3][i], float(r.spin)]
    packed = tuple(float(v) for v in c)
    object.__setattr__(model, "_packed", packed)   # frozen record: a cache, not a field
    return packed


def flatten_external(ext: ExternalInput) -> tuple[float, ...]:
    """(wind NED m/s, force NED N, torque FRD N*m) as 9 floats."""
    return (*ext.wind_ned_m_s, *ext.force_ned_n, *ext.torque_frd_nm)


def flatten_state(s: VehicleState) -> Flat:
    """VehicleState -> 17 floats (pos, vel, q, omega, rotors)."""
    return [*s.pos_ned_m, *s.vel_ned_m_s, *s.q_wxyz, *s.omega_frd_rad_s, *s.rotor_rad_s]


def unflatten_state(x: Sequence[float]) -> VehicleState:
    """17 floats -> VehicleState."""
    return VehicleState((x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8], x[9]),
                        (x[10], x[11], x[12]), (x[13], x[14], x[15], x[16]))


def _omega_cmd(u: float, w_min: float, w_max: float) -> float:
    if u > 0.0:                                       # False for NaN: a bad command stops it
        w = w_max * math.sqrt(u) if u < 1.0 else w_max
        return w if w > w_min else w_min
    return 0.0


def rotor_commands(motor_cmd: MotorCommand, c: Sequence[float]) -> tuple[float, ...]:
    """Commanded rotor speeds (rad/s) for normalised commands u (see module docstring)."""
    u1, u2, u3, u4 = motor_cmd
    return (_omega_cmd(u1, c[7], c[8]), _omega_cmd(u2, c[7], c[8]),
            _omega_cmd(u3, c[7], c[8]), _omega_cmd(u4, c[7], c[8]))


def _deriv(x: Sequence[float], oc: Sequence[float], c: Sequence[float],
           e: Sequence[float]) -> Flat:
    """dx/dt for flat state x, commanded rotor speeds oc, packed model c, flat external e."""
    (_, _, _, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, r1, r2, r3, r4) = x
    (m, ixx, iyy, izz, kt, jr, tau, _, _, dlx, dly, dlz, drx, dry, drz,
     ax1, ay1, az1, s1, ax2, ay2, az2, s2, ax3, ay3, az3, s3, ax4, ay4, az4, s4) = c
    t1 = kt * r1 * r1
    t2 = kt * r2 * r2
    t3 = kt * r3 * r3
    t4 = kt * r4 * r4
    thrust = t1 + t2 + t3 + t4
    # Body z axis in NED (third column of R(q)); thrust acts along -z_FRD.
    bx = 2.0 * (qx * qz + qw * qy)
    by = 2.0 * (qy * qz - qw * qx)
    bz = 1.0 - 2.0 * (qx * qx + qy * qy)
    acc_n = (-thrust * bx - dlx * (vx - e[0]) + e[3]) / m
    acc_e = (-thrust * by - dly * (vy - e[1]) + e[4]) / m
    acc_d = (-thrust * bz - dlz * (vz - e[2]) + e[5]) / m + _G
    tx = ax1 * t1 + ax2 * t2 + ax3 * t3 + ax4 * t4 + e[6] - drx * wx
    ty = ay1 * t1 + ay2 * t2 + ay3 * t3 + ay4 * t4 + e[7] - dry * wy
    tz = az1 * t1 + az2 * t2 + az3 * t3 + az4 * t4 + e[8] - drz * wz
    lx = ixx * wx
    ly = iyy * wy
    lz = izz * wz + jr * (s1 * r1 + s2 * r2 + s3 * r3 + s4 * r4)
    return [vx, vy, vz, acc_n, acc_e, acc_d,
            0.5 * (-qx * wx - qy * wy - qz * wz),
            0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy - qx * wz + qz * wx),
            0.5 * (qw * wz + qx * wy - qy * wx),
            (tx - (wy * lz - wz * ly)) / ixx,
            (ty - (wz * lx - wx * lz)) / iyy,
            (tz - (wx * ly - wy * lx)) / izz,
            (oc[0] - r1) / tau, (oc[1] - r2) / tau, (oc[2] - r3) / tau, (oc[3] - r4) / tau]


def derivative(x: Sequence[float], u: MotorCommand, model: Airframe,
               ext: ExternalInput = NO_EXTERNAL) -> Flat:
    """dx/dt of the flat 17-float state for motor commands u in [0, 1] (no ground contact)."""
    c = coefficients(model)
    return _deriv(x, rotor_commands(u, c), c, flatten_external(ext))


def _rk4(x: Flat, oc: Sequence[float], c: Sequence[float], e: Sequence[float],
         h: float) -> Flat:
    hh = 0.5 * h
    k1 = _deriv(x, oc, c, e)
    k2 = _deriv([a + hh * b for a, b in zip(x, k1)], oc, c, e)
    k3 = _deriv([a + hh * b for a, b in zip(x, k2)], oc, c, e)
    k4 = _deriv([a + h * b for a, b in zip(x, k3)], oc, c, e)
    h6 = h / 6.0
    return [a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]


def _normalise_and_contact(x: Flat, prev: Sequence[float], c: Sequence[float],
                           e: Sequence[float], dt: float) -> None:
    """Renormalise q of x in place, then apply ground contact (module docstring); prev is the
    state before the step (a vehicle held by the ground keeps its heading and, if static
    friction holds, its horizontal position from there)."""
    n = math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9])
    x[6] /= n
    x[7] /= n
    x[8] /= n
    x[9] /= n
    if x[2] < 0.0:
        return
    x[2] = 0.0
    if x[5] > 0.0:
        x[5] = 0.0
    kt = c[4]
    thrust = kt * x[13] * x[13] + kt * x[14] * x[14] + kt * x[15] * x[15] + kt * x[16] * x[16]
    bz = 1.0 - 2.0 * (x[7] * x[7] + x[8] * x[8])
    f_down = -thrust * bz - c[11] * (x[5] - e[2]) + e[5] + c[0] * _G
    if f_down >= 0.0:
        qw, qx, qy, qz = prev[6], prev[7], prev[8], prev[9]
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        x[6] = math.cos(0.5 * yaw)
        x[7] = 0.0
        x[8] = 0.0
        x[9] = math.sin(0.5 * yaw)
        x[10] = 0.0
        x[11] = 0.0
        x[12] = 0.0
        dv = MU_GROUND * f_down / c[0] * dt
        vh = math.sqrt(x[3] * x[3] + x[4] * x[4])
        if vh <= dv:                  # static friction holds: no horizontal motion this step
            x[0] = prev[0]
            x[1] = prev[1]
            x[3] = 0.0
            x[4] = 0.0
        else:
            k = (vh - dv) / vh
            x[3] *= k
            x[4] *= k


def _check_step_args(dt_s: float, n: int) -> None:
    if not (dt_s > 0.0 and math.isfinite(dt_s)):
        raise ValueError(f"dt_s must be a positive finite number of seconds, got {dt_s!r}")
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n!r}")


def py_step_n(state: VehicleState, motor_cmd: MotorCommand, dt_s: float, n: int,
              model: Airframe, ext: ExternalInput = NO_EXTERNAL) -> VehicleState:
    """Pure-Python reference of step_n (always available, whatever BACKEND is)."""
    _check_step_args(dt_s, n)
    c = coefficients(model)
    e = flatten_external(ext)
    oc = rotor_commands(motor_cmd, c)
    x = flatten_state(state)
    for _ in range(n):
        prev, x = x, _rk4(x, oc, c, e, dt_s)
        _normalise_and_contact(x, prev, c, e, dt_s)
    return unflatten_state(x)


_fastdyn = load_accelerator("sitl_plant.physics._fastdyn")   # None: the pure-Python reference

BACKEND = "c" if _fastdyn is not None else "python"


def c_step_n(state: VehicleState, motor_cmd: MotorCommand, dt_s: float, n: int,
             model: Airframe, ext: ExternalInput = NO_EXTERNAL) -> VehicleState:
    """C accelerator of step_n; ImportError if the extension is not built."""
    if _fastdyn is None:
        raise ImportError("sitl_plant.physics._fastdyn is not built "
                          "(python setup.py build_ext --inplace)")
    return _fastdyn.step_n(state, motor_cmd, dt_s, n, coefficients(model), ext, VehicleState,
                           MU_GROUND, _G)


BACKENDS: dict[str, Callable[..., VehicleState]] = {"python": py_step_n}
if _fastdyn is not None:
    BACKENDS["c"] = c_step_n
_step_n_impl = BACKENDS[BACKEND]


def step_n(state: VehicleState, motor_cmd: MotorCommand, dt_s: float, n: int,
           model: Airframe, ext: ExternalInput = NO_EXTERNAL) -> VehicleState:
    """n RK4 steps of dt_s seconds with the same motor command and external input.

    motor_cmd: 4 normalised commands in [0, 1], motor order of mavcore.model.allocation.
    Each step renormalises the quaternion and applies ground contact.  n = 0 returns the state.
    """
    return _step_n_impl(state, motor_cmd, dt_s, n, model, ext)


def step(state: VehicleState, motor_cmd: MotorCommand, dt_s: float, model: Airframe,
         ext: ExternalInput = NO_EXTERNAL) -> VehicleState:
    """One RK4 step of dt_s seconds (1 kHz = 1e-3 by default in the plant); see step_n."""
    return _step_n_impl(state, motor_cmd, dt_s, 1, model, ext)


def hover_state(model: Airframe, pos_ned_m: tuple[float, float, float] = (0.0, 0.0, -10.0),
                yaw_rad: float = 0.0) -> VehicleState:
    """Level, motionless state at pos_ned_m with all rotors at hover speed (an equilibrium)."""
    w = model.hover_rotor_rad_s
    return VehicleState.at_rest(pos_ned_m, yaw_rad, (w, w, w, w))
