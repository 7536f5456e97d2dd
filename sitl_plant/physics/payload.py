"""Bodies attached to the vehicle with their own state: the Subsystem hook, seed 004's payload.

Seed 004 (004_cf4a66b9fcae3b79.txt, model section) splits the system into payload translation,
cable swing and quadrotor rotation, coupled through the cable tension.  That fits one protocol:
a Subsystem owns extra state, integrates it with its own derivative, and acts on the vehicle only
through a wrench (force NED at the centre of mass, torque FRD).  Its derivative sees the vehicle
state, the airframe (so it can compute thrust from rotor speeds, which a rigid-cable tension law
needs) and the environment.

dynamics.step()/step_n() never look for a subsystem.  A vehicle with a generic subsystem is
advanced by step_coupled(), a pure-Python RK4 over the joint state that
reuses the vehicle derivative of dynamics.py unchanged (the wrench is added to ExternalInput's
force and torque), so the core needs no rewrite when a payload model is added.  Ground contact is
applied to the vehicle as in dynamics.py, with the subsystem's force counted in the net vertical
force; a subsystem handles its own contact, if any.

The payload (CablePayload, step_n)
----------------------------------
Seed 004's cable-suspended point mass, past 004's always-taut cable (the parameters are
mavcore.model.payload.PayloadParams; docs/physics.md gives the equations and every constant).
The joint state is 23 floats: the vehicle's 17 (dynamics.py), then the payload's position and
velocity NED. With the attach point A = p + R(q) r_A (r_A = attach_frd_m, FRD from the centre
of mass), its velocity v_A = v + R(q) (omega x r_A), d = p_L - A, dist = |d|, u = d / dist:

    T = max(0, k (dist - l) + c u . (v_L - v_A))   if dist > l, else 0 (slack)
    m_l v_L' = -T u - D_l (v_L - v_wind) + Delta_v + m_l g e_z              (payload)
    vehicle: dynamics.py with F_ext += T u (NED) and tau_ext += r_A x R(q)^T (T u) (FRD)

The cable is a one-sided spring-damper (stiffness k, damping c): it pulls when longer than l,
never pushes. Slack, the payload flies ballistically; the re-tension is damped by c (the
``max(0, ...)`` keeps a fast-closing cable from pushing). Ground contact after each step, as
the vehicle's in dynamics.py: the vehicle's counts the cable's pull in its net vertical force;
the payload's (NED z >= 0) puts it on the ground, zeroes a downward velocity (inelastic: no
bounce) and, while the net vertical force presses it down, takes Coulomb friction MU_GROUND off
its horizontal speed, holding it when that stops it (static friction); it lifts off when the
cable pulls it up harder than its weight.

Stiff mode and RK4 at 1 kHz: for the seed004 airframe (m_Q 2.0 kg) and 004's payload (m_l
0.6 kg) the cable's axial mode has the reduced mass m_Q m_l / (m_Q + m_l) = 0.46 kg, so
omega = sqrt(k / m_red) = 104 rad/s (16.6 Hz, a 60 ms period: 60 steps) at k = 5000 N/m, and
the damping ratio c / (2 sqrt(k m_red)) = 0.21 at c = 20 N s/m (c / m_red = 43 1/s). omega h =
0.104 at h = 1 ms, far inside RK4's stability limit (2.8 on the imaginary axis); its per-step
amplitude error (omega h)^6 / 144 is 9e-9 and phase error (omega h)^5 / 120 is 1e-7 rad. The
static stretch m_l g / k is 1.2 mm. tests/test_physics_payload.py checks the resolution against
scipy's DOP853: positions within 1e-6 m after 1 s of swinging flight, and the energy of a taut
undamped pair within 1e-6 J over 2 s.

step_n uses the C accelerator (_fastdyn.step_n_payload: the same operations, so both agree to
rounding) when dynamics.BACKEND is "c", else py_step_n, the reference.
"""
from __future__ import annotations

import math
from typing import Callable, Protocol, Sequence, runtime_checkable

from . import dynamics as _dyn
from mavcore.model.airframe import Airframe
from mavcore.model.payload import PayloadParams, PayloadState
from mavcore.model.rotation import rotate_frd_to_ned
from mavcore.model.state import NO_EXTERNAL, ZERO3, ExternalInput, MotorCommand, Vec3, VehicleState

Flat = list[float]


@runtime_checkable
class Subsystem(Protocol):
    """A body coupled to the vehicle: its own state plus a wrench on the vehicle."""

    n_states: int     # length of the subsystem state vector

    def derivative(self, x_vehicle: Sequence[float], x_sub: Sequence[float], model: Airframe,
                   ext: ExternalInput) -> tuple[Sequence[float], Vec3, Vec3]:
        """(d x_sub / dt, force on the vehicle NED (N), torque on the vehicle FRD (N*m)).

        x_vehicle is the flat 17-float vehicle state (dynamics.flatten_state order).
        """
        ...


class NoSubsystem:
    """The no-op subsystem: no state, no wrench (a vehicle without payload)."""

    n_states = 0

    def derivative(self, x_vehicle: Sequence[float], x_sub: Sequence[float], model: Airframe,
                   ext: ExternalInput) -> tuple[Sequence[float], Vec3, Vec3]:
        return (), ZERO3, ZERO3


NO_SUBSYSTEM = NoSubsystem()


def _with_wrench(e: Sequence[float], force_ned_n: Vec3, torque_frd_nm: Vec3) -> list[float]:
    return [e[0], e[1], e[2],
            e[3] + force_ned_n[0], e[4] + force_ned_n[1], e[5] + force_ned_n[2],
            e[6] + torque_frd_nm[0], e[7] + torque_frd_nm[1], e[8] + torque_frd_nm[2]]


def step_coupled(state: VehicleState, sub_state: Sequence[float], motor_cmd: MotorCommand,
                 dt_s: float, model: Airframe, subsystem: Subsystem,
                 ext: ExternalInput = NO_EXTERNAL) -> tuple[VehicleState, tuple[float, ...]]:
    """One RK4 step of dt_s (s) of vehicle + subsystem; returns (vehicle state, subsystem state).

    With NO_SUBSYSTEM this reproduces dynamics.py_step_n(..., n=1, ...) exactly.
    """
    _dyn._check_step_args(dt_s, 1)
    if len(sub_state) != subsystem.n_states:
        raise ValueError(f"sub_state has {len(sub_state)} values, the subsystem "
                         f"declares {subsystem.n_states}")
    c = _dyn.coefficients(model)
    e = _dyn.flatten_external(ext)
    oc = _dyn.rotor_commands(motor_cmd, c)
    nv = _dyn.N_STATE

    def joint(x: list[float]) -> list[float]:
        xv, xs = x[:nv], x[nv:]
        dxs, force, torque = subsystem.derivative(xv, xs, model, ext)
        return _dyn._deriv(xv, oc, c, _with_wrench(e, force, torque)) + list(dxs)

    h = dt_s
    x0 = x = _dyn.flatten_state(state) + [float(v) for v in sub_state]
    k1 = joint(x)
    k2 = joint([a + 0.5 * h * b for a, b in zip(x, k1)])
    k3 = joint([a + 0.5 * h * b for a, b in zip(x, k2)])
    k4 = joint([a + h * b for a, b in zip(x, k3)])
    h6 = h / 6.0
    x = [a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
    xv, xs = x[:nv], x[nv:]
    _, force, torque = subsystem.derivative(xv, xs, model, ext)
    _dyn._normalise_and_contact(xv, x0, c, _with_wrench(e, force, torque), dt_s)
    return _dyn.unflatten_state(xv), tuple(xs)


# ---- seed 004's cable-suspended point-mass payload ----------------------------------------------

N_PAYLOAD = 6            # payload position NED (m), velocity NED (m/s)
N_JOINT = _dyn.N_STATE + N_PAYLOAD   # 23: the joint state of vehicle + payload
N_PCOEFF = 8


def payload_coefficients(p: PayloadParams) -> tuple[float, ...]:
    """PayloadParams packed for the integrators (8 floats): m_l, l, attach FRD (3), drag,
    stiffness, damping."""
    return (float(p.mass_kg), float(p.cable_length_m), *(float(v) for v in p.attach_frd_m),
            float(p.drag_n_s_m), float(p.cable_stiffness_n_m), float(p.cable_damping_n_s_m))


def _cable(x: Sequence[float], pc: Sequence[float]) -> tuple[float, float, float,
                                                              float, float, float]:
    """The cable's pull on the vehicle for the joint state x: (force NED (N) at the attach
    point, the torque it makes about the centre of mass, FRD (N m)); zeros when slack
    (module docstring, "The payload"). With the attach point at the centre of mass the
    rotation drops out (the same floats: the general form adds exact zeros)."""
    ax, ay, az = pc[2], pc[3], pc[4]
    at_cm = ax == 0.0 and ay == 0.0 and az == 0.0
    if at_cm:
        dx = x[17] - x[0]
        dy = x[18] - x[1]
        dz = x[19] - x[2]
    else:
        qw, qx, qy, qz = x[6], x[7], x[8], x[9]
        wx, wy, wz = x[10], x[11], x[12]
        r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
        r01 = 2.0 * (qx * qy - qw * qz)
        r02 = 2.0 * (qx * qz + qw * qy)
        r10 = 2.0 * (qx * qy + qw * qz)
        r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
        r12 = 2.0 * (qy * qz - qw * qx)
        r20 = 2.0 * (qx * qz - qw * qy)
        r21 = 2.0 * (qy * qz + qw * qx)
        r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
        dx = x[17] - (x[0] + (r00 * ax + r01 * ay + r02 * az))
        dy = x[18] - (x[1] + (r10 * ax + r11 * ay + r12 * az))
        dz = x[19] - (x[2] + (r20 * ax + r21 * ay + r22 * az))
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not dist > pc[1]:                   # slack (or NaN): no force
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    inv = 1.0 / dist
    ux = dx * inv
    uy = dy * inv
    uz = dz * inv
    if at_cm:
        d_dot = ux * (x[20] - x[3]) + uy * (x[21] - x[4]) + uz * (x[22] - x[5])
    else:
        cx = wy * az - wz * ay             # omega x r_A (FRD), rotated into NED below
        cy = wz * ax - wx * az
        cz = wx * ay - wy * ax
        d_dot = (ux * (x[20] - (x[3] + (r00 * cx + r01 * cy + r02 * cz)))
                 + uy * (x[21] - (x[4] + (r10 * cx + r11 * cy + r12 * cz)))
                 + uz * (x[22] - (x[5] + (r20 * cx + r21 * cy + r22 * cz))))
    tension = pc[6] * (dist - pc[1]) + pc[7] * d_dot
    if not tension > 0.0:                  # a cable never pushes
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    fx = tension * ux
    fy = tension * uy
    fz = tension * uz
    if at_cm:
        return fx, fy, fz, 0.0, 0.0, 0.0
    bx = r00 * fx + r10 * fy + r20 * fz    # R^T f (FRD)
    by = r01 * fx + r11 * fy + r21 * fz
    bz = r02 * fx + r12 * fy + r22 * fz
    return fx, fy, fz, ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


def _joint_deriv(x: Sequence[float], oc: Sequence[float], c: Sequence[float],
                 e: Sequence[float], pc: Sequence[float], pf: Sequence[float]) -> Flat:
    """d/dt of the 23-float joint state (vehicle as dynamics._deriv with the cable's wrench
    added to its external force and torque; payload: gravity, drag on its air-relative
    velocity, the external force pf and the cable)."""
    fx, fy, fz, tx, ty, tz = _cable(x, pc)
    ev = (e[0], e[1], e[2], e[3] + fx, e[4] + fy, e[5] + fz, e[6] + tx, e[7] + ty, e[8] + tz)
    d = _dyn._deriv(x[:17], oc, c, ev)
    inv_m, drag = 1.0 / pc[0], pc[5]
    d += [x[20], x[21], x[22],
          (-fx - drag * (x[20] - e[0]) + pf[0]) * inv_m,
          (-fy - drag * (x[21] - e[1]) + pf[1]) * inv_m,
          (-fz - drag * (x[22] - e[2]) + pf[2]) * inv_m + _dyn._G]
    return d


def joint_derivative(x: Sequence[float], u, model: Airframe, params: PayloadParams,
                     ext: ExternalInput = NO_EXTERNAL, payload_force_ned_n: Vec3 = ZERO3) -> Flat:
    """dx/dt of the flat 23-float joint state for motor commands u (no ground contact)."""
    c = _dyn.coefficients(model)
    return _joint_deriv(x, _dyn.rotor_commands(u, c), c, _dyn.flatten_external(ext),
                        payload_coefficients(params), payload_force_ned_n)


def _payload_contact(x: Flat, prev: Sequence[float], f_down_cable: float, e: Sequence[float],
                     pc: Sequence[float], pf: Sequence[float], dt: float) -> None:
    """The payload's ground contact, in place (module docstring): f_down_cable is the cable's
    force on the payload along NED z (N) after the step."""
    if x[19] < 0.0:
        return
    x[19] = 0.0
    if x[22] > 0.0:
        x[22] = 0.0                        # inelastic: it does not bounce
    m_l = pc[0]
    f_down = f_down_cable - pc[5] * (x[22] - e[2]) + pf[2] + m_l * _dyn._G
    if f_down >= 0.0:                      # pressed onto the ground: Coulomb friction
        dv = _dyn.MU_GROUND * f_down / m_l * dt
        vh = math.sqrt(x[20] * x[20] + x[21] * x[21])
        if vh <= dv:                       # static friction holds it
            x[17] = prev[17]
            x[18] = prev[18]
            x[20] = 0.0
            x[21] = 0.0
        else:
            k = (vh - dv) / vh
            x[20] *= k
            x[21] *= k


def _contacts(x: Flat, prev: Sequence[float], c: Sequence[float], e: Sequence[float],
              pc: Sequence[float], pf: Sequence[float], dt: float) -> None:
    """After a joint RK4 step: the cable's wrench at the new state, the vehicle's quaternion
    renormalised and its ground contact with that wrench counted (dynamics.py), then the
    payload's ground contact."""
    fx, fy, fz, tx, ty, tz = _cable(x, pc)
    ev = (e[0], e[1], e[2], e[3] + fx, e[4] + fy, e[5] + fz, e[6] + tx, e[7] + ty, e[8] + tz)
    _dyn._normalise_and_contact(x, prev, c, ev, dt)
    _payload_contact(x, prev, -fz, e, pc, pf, dt)


def _rk4_joint(x: Flat, oc, c, e, pc, pf, h: float) -> Flat:
    hh = 0.5 * h
    k1 = _joint_deriv(x, oc, c, e, pc, pf)
    k2 = _joint_deriv([a + hh * b for a, b in zip(x, k1)], oc, c, e, pc, pf)
    k3 = _joint_deriv([a + hh * b for a, b in zip(x, k2)], oc, c, e, pc, pf)
    k4 = _joint_deriv([a + h * b for a, b in zip(x, k3)], oc, c, e, pc, pf)
    h6 = h / 6.0
    return [a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]


def flatten_joint(state: VehicleState, payload: PayloadState) -> Flat:
    return _dyn.flatten_state(state) + [*payload.pos_ned_m, *payload.vel_ned_m_s]


def unflatten_joint(x: Sequence[float]) -> tuple[VehicleState, PayloadState]:
    return (_dyn.unflatten_state(x), PayloadState((x[17], x[18], x[19]), (x[20], x[21], x[22])))


def py_step_n(state: VehicleState, payload: PayloadState, motor_cmd: MotorCommand, dt_s: float,
              n: int, model: Airframe, params: PayloadParams, ext: ExternalInput = NO_EXTERNAL,
              payload_force_ned_n: Vec3 = ZERO3) -> tuple[VehicleState, PayloadState]:
    """Pure-Python reference of step_n (always available, whatever dynamics.BACKEND is)."""
    _dyn._check_step_args(dt_s, n)
    c = _dyn.coefficients(model)
    e = _dyn.flatten_external(ext)
    oc = _dyn.rotor_commands(motor_cmd, c)
    pc = payload_coefficients(params)
    pf = tuple(float(v) for v in payload_force_ned_n)
    x = flatten_joint(state, payload)
    for _ in range(n):
        prev, x = x, _rk4_joint(x, oc, c, e, pc, pf, dt_s)
        _contacts(x, prev, c, e, pc, pf, dt_s)
    return unflatten_joint(x)


_PACKED: list = [None, ()]   # the last params c_step_n packed, and payload_coefficients of them


def c_step_n(state: VehicleState, payload: PayloadState, motor_cmd: MotorCommand, dt_s: float,
             n: int, model: Airframe, params: PayloadParams, ext: ExternalInput = NO_EXTERNAL,
             payload_force_ned_n: Vec3 = ZERO3) -> tuple[VehicleState, PayloadState]:
    """C accelerator of step_n (_fastdyn.step_n_payload); ImportError if it is not built."""
    fast = _dyn._fastdyn
    if fast is None:
        raise ImportError("sitl_plant.physics._fastdyn is not built "
                          "(python setup.py build_ext --inplace)")
    last = _PACKED
    if params is not last[0]:   # one scenario's params, every step: an identity check
        last[:] = [params, payload_coefficients(params)]
    return fast.step_n_payload(state, payload, motor_cmd, dt_s, n, _dyn.coefficients(model), ext,
                               last[1], payload_force_ned_n, VehicleState,
                               PayloadState, _dyn.MU_GROUND, _dyn._G)


BACKENDS: dict[str, Callable[..., tuple[VehicleState, PayloadState]]] = {"python": py_step_n}
if _dyn._fastdyn is not None:
    BACKENDS["c"] = c_step_n
BACKEND = _dyn.BACKEND
step_n = BACKENDS[BACKEND]
"""n RK4 steps of dt_s (s) of vehicle + payload with the same motor command, external input on
the vehicle (its wind also blows on the payload) and external force on the payload (NED, N);
each step renormalises the quaternion and applies both ground contacts. Returns (vehicle state,
payload state); n = 0 returns them unchanged. The backend chosen at import (py_step_n or
c_step_n, the same signature), bound directly: this is per-chunk hot code."""


def resting_below(state: VehicleState, params: PayloadParams) -> PayloadState:
    """The payload at rest on the ground (z = 0) right below the attach point of a vehicle in
    state (the cable slack when the vehicle stands on the ground)."""
    a = rotate_frd_to_ned(state.q_wxyz, params.attach_frd_m)
    return PayloadState((state.pos_ned_m[0] + a[0], state.pos_ned_m[1] + a[1], 0.0), ZERO3)


class CablePayload:
    """Seed 004's payload as a Subsystem (6 states: position, velocity NED) for step_coupled:
    the same derivative as py_step_n (which adds the payload's ground contact)."""

    n_states = N_PAYLOAD

    def __init__(self, params: PayloadParams, force_ned_n: Vec3 = ZERO3) -> None:
        self.params = params
        self.pc = payload_coefficients(params)
        self.force_ned_n = tuple(float(v) for v in force_ned_n)

    def derivative(self, x_vehicle, x_sub, model, ext):
        x = list(x_vehicle) + list(x_sub)
        fx, fy, fz, tx, ty, tz = _cable(x, self.pc)
        inv_m, drag, pf, w = 1.0 / self.pc[0], self.pc[5], self.force_ned_n, ext.wind_ned_m_s
        return ((x[20], x[21], x[22],
                 (-fx - drag * (x[20] - w[0]) + pf[0]) * inv_m,
                 (-fy - drag * (x[21] - w[1]) + pf[1]) * inv_m,
                 (-fz - drag * (x[22] - w[2]) + pf[2]) * inv_m + _dyn._G),
                (fx, fy, fz), (tx, ty, tz))
