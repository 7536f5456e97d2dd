"""A cable-suspended point-mass payload: its parameters, its state, and the cable's geometry.

Seed 004 (004_cf4a66b9fcae3b79.txt, "dynamics" section and the simulation parameter table: m_l
0.6 kg, l 0.8 m) models a quadrotor carrying a point-mass payload on a cable. The plant's physics
(sitl_plant/physics/payload.py) integrates it; the offboard's payload laws
(offboard/controllers/) control it; the wire (docs/architecture.md, "The payload on the wire")
carries its state. This module is what all three share: pure, no I/O.

Frames and units as mavcore/model/state.py: world NED (m), body FRD. The cable runs from the
attach point A (``attach_frd_m`` in the vehicle's body frame, from its centre of mass) to the
payload L.

Swing convention (one, project-wide): the cable's unit vector r = (p_L - p_A) / |p_L - p_A| (NED,
pointing from the vehicle down to the payload; hanging at rest r = (0, 0, 1)) is the down axis of
a "cable frame" with yaw 0 and Euler angles roll phi_L, pitch theta_L in the vehicle's ZYX
convention: r = (cos phi_L sin theta_L, -sin phi_L, cos phi_L cos theta_L). So theta_L > 0 swings
the payload north of the attach point and phi_L > 0 swings it west, as a vehicle pitched up
(theta > 0) or rolled right (phi > 0) points its body down axis. The swing rates are the Euler
rates (d phi_L / dt, d theta_L / dt).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from .rotation import q_from_euler
from .state import ZERO3, Quat, Vec3


class PayloadParams(NamedTuple):
    """What the payload and its cable are (SI units).

    mass_kg: the point mass; cable_length_m: the unstretched cable, attach point to payload;
    attach_frd_m: the attach point in the vehicle body frame FRD (m from the centre of mass);
    drag_n_s_m: linear aerodynamic drag of the payload on its air-relative velocity (N s/m);
    cable_stiffness_n_m, cable_damping_n_s_m: the cable as a one-sided spring-damper (it pulls
    when longer than cable_length_m, never pushes: a slack cable carries no force).
    """

    mass_kg: float = 0.6
    cable_length_m: float = 0.8
    attach_frd_m: Vec3 = ZERO3
    drag_n_s_m: float = 0.05
    cable_stiffness_n_m: float = 5000.0
    cable_damping_n_s_m: float = 20.0


class PayloadState(NamedTuple):
    """The payload's position (NED, m) and velocity (NED, m/s)."""

    pos_ned_m: Vec3
    vel_ned_m_s: Vec3


def cable_vector(attach_ned_m: Vec3, payload_ned_m: Vec3) -> tuple[Vec3, float]:
    """(unit vector from the attach point to the payload (NED), distance (m)); straight down
    when the two coincide."""
    dx = payload_ned_m[0] - attach_ned_m[0]
    dy = payload_ned_m[1] - attach_ned_m[1]
    dz = payload_ned_m[2] - attach_ned_m[2]
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d < 1e-9:
        return (0.0, 0.0, 1.0), 0.0
    return (dx / d, dy / d, dz / d), d


def swing_angles(r_ned: Vec3) -> tuple[float, float]:
    """(phi_L, theta_L) (rad) of the unit cable vector r_ned (module docstring)."""
    phi = math.asin(max(-1.0, min(1.0, -r_ned[1])))
    theta = math.atan2(r_ned[0], r_ned[2])
    return phi, theta


def swing_rates(r_ned: Vec3, r_dot_ned: Vec3) -> tuple[float, float]:
    """(d phi_L / dt, d theta_L / dt) (rad/s) of the unit cable vector r_ned moving at
    r_dot_ned (1/s); 0 where the convention is singular (the cable horizontal)."""
    cphi = math.sqrt(max(0.0, 1.0 - r_ned[1] * r_ned[1]))
    if cphi < 1e-9:
        return 0.0, 0.0
    phi_dot = -r_dot_ned[1] / cphi
    h2 = r_ned[0] * r_ned[0] + r_ned[2] * r_ned[2]
    theta_dot = (r_dot_ned[0] * r_ned[2] - r_ned[0] * r_dot_ned[2]) / h2
    return phi_dot, theta_dot


def cable_from_angles(phi_rad: float, theta_rad: float) -> Vec3:
    """The unit cable vector (NED) of the swing angles (inverse of swing_angles)."""
    c = math.cos(phi_rad)
    return (c * math.sin(theta_rad), -math.sin(phi_rad), c * math.cos(theta_rad))


def cable_quaternion(phi_rad: float, theta_rad: float) -> Quat:
    """q_wxyz of the cable frame (roll phi_rad, pitch theta_rad, yaw 0; ZYX): it rotates the
    frame's down axis (0, 0, 1) onto the cable vector."""
    return q_from_euler(phi_rad, theta_rad, 0.0)


def hanging_below(attach_ned_m: Vec3, params: PayloadParams, vel_ned_m_s: Vec3 = ZERO3,
                  r_ned: Vec3 = (0.0, 0.0, 1.0)) -> PayloadState:
    """The payload at the end of an unstretched cable along r_ned from attach_ned_m, moving at
    vel_ned_m_s; its static stretch (m g / k, millimetres) is left to the physics."""
    length = params.cable_length_m
    return PayloadState((attach_ned_m[0] + length * r_ned[0], attach_ned_m[1] + length * r_ned[1],
                         attach_ned_m[2] + length * r_ned[2]), tuple(vel_ned_m_s))


def attach_offset_ned(params: PayloadParams, yaw_rad: float = 0.0) -> Vec3:
    """The attach point's offset from the centre of mass (NED, m) of a level vehicle heading
    yaw_rad."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    a = params.attach_frd_m
    return (c * a[0] - s * a[1], s * a[0] + c * a[1], a[2])


def vehicle_above(payload_ned_m: Vec3, params: PayloadParams, yaw_rad: float = 0.0) -> Vec3:
    """Where a level vehicle heading yaw_rad is when its payload hangs at rest at
    payload_ned_m on the unstretched cable (NED, m)."""
    a = attach_offset_ned(params, yaw_rad)
    return (payload_ned_m[0] - a[0], payload_ned_m[1] - a[1],
            payload_ned_m[2] - params.cable_length_m - a[2])
