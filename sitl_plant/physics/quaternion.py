"""Quaternion helpers on plain float tuples (w, x, y, z), Hamilton convention, body FRD -> NED.

The convention is the one stated in sitl_plant.physics.state: v_ned = R(q) v_frd.  These helpers
are used off the hot path (tests, resets, telemetry); the integrators inline what they need.
"""
from __future__ import annotations

import math

from .state import Quat, Vec3


def quat_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product a * b (apply b first, then a, when both rotate frames into a parent)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def quat_conj(q: Quat) -> Quat:
    """Conjugate (the inverse rotation for a unit quaternion)."""
    return (q[0], -q[1], -q[2], -q[3])


def quat_norm(q: Quat) -> float:
    """Euclidean norm of q (1 for a valid attitude)."""
    return math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])


def quat_normalize(q: Quat) -> Quat:
    """q scaled to unit norm; raises ValueError for a zero quaternion."""
    n = quat_norm(q)
    if not n > 0.0:
        raise ValueError(f"cannot normalise quaternion {q!r}")
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def rotate_frd_to_ned(q: Quat, v_frd: Vec3) -> Vec3:
    """R(q) v: a body FRD vector expressed in NED."""
    w, x, y, z = q
    vx, vy, vz = v_frd
    # v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z): fewer products than building R.
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


def rotate_ned_to_frd(q: Quat, v_ned: Vec3) -> Vec3:
    """R(q)^T v: a NED vector expressed in body FRD."""
    return rotate_frd_to_ned(quat_conj(q), v_ned)


def quat_from_axis_angle(axis_frd: Vec3, angle_rad: float) -> Quat:
    """Rotation by angle_rad (right hand) about axis_frd (need not be unit, must be non-zero)."""
    ax, ay, az = axis_frd
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if not n > 0.0:
        raise ValueError("rotation axis must be non-zero")
    s = math.sin(0.5 * angle_rad) / n
    return (math.cos(0.5 * angle_rad), ax * s, ay * s, az * s)


def quat_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Quat:
    """Aerospace Z-Y-X Euler angles (yaw, then pitch, then roll) to q, as PX4's Eulerf."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return (cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def quat_angle_between(a: Quat, b: Quat) -> float:
    """Smallest rotation angle (rad, in [0, pi]) taking a to b; q and -q count as equal."""
    # atan2 form rather than 2*acos(|w|): accurate for tiny angles, where acos loses half the
    # digits; the ratio is scale-free, so a and b need not be exactly unit.
    w, x, y, z = quat_mul(quat_conj(a), b)
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))
