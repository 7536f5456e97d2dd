"""Rotation helpers and the one place where z-up paper frames meet NED / FRD.

Our frames (sitl_plant/physics/state.py): world NED, body FRD, q_wxyz FRD -> NED, Euler angles
ZYX, R = Rz(psi) Ry(theta) Rx(phi) (the plant's quat_from_euler / q_to_euler).

The seeds write their models z-up. We read their world frame as NWU (x north, y west, z up)
with body FLU, so one fixed matrix T = diag(1, -1, -1) takes each into ours:

    v_zup = T v_ned,   R_zup = T R_ned T,   (phi, theta, psi)_zup = (phi, -theta, -psi)_ned

(T Rx(a) T = Rx(a), T Ry(a) T = Ry(-a), T Rz(a) T = Rz(-a)). Laws whose equations depend on the
direction of gravity (000's u_z, 003 eqs. 15-33) convert here; attitude-channel equations of the
form I phi'' = u_phi + ... keep their form in FRD.

Plain floats (no numpy): these run every control tick.
"""
from __future__ import annotations

import math

from mavcore.model.control_math import bodyz_to_attitude, limit_tilt
from mavcore.model.rotation import (q_from_dcm_columns, q_from_euler, q_mul,
                                              q_conj, q_to_euler, yaw_of)

from .base import Quat, Vec3

Mat3 = tuple[Vec3, Vec3, Vec3]   # rows


def ned_to_zup(v: Vec3) -> Vec3:
    """NED (or FRD) vector -> the seeds' z-up frame (NWU, or FLU for body vectors)."""
    return (v[0], -v[1], -v[2])


zup_to_ned = ned_to_zup   # T is its own inverse


def euler_zup_to_ned(phi: float, theta: float, psi: float) -> Vec3:
    """ZYX Euler angles of a z-up (NWU/FLU) attitude -> the same attitude's NED/FRD angles."""
    return (phi, -theta, -psi)


euler_ned_to_zup = euler_zup_to_ned   # also its own inverse


def rot(q: Quat) -> Mat3:
    """Rotation matrix R(q) (rows), FRD -> NED."""
    w, x, y, z = q
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def transpose(m: Mat3) -> Mat3:
    return ((m[0][0], m[1][0], m[2][0]), (m[0][1], m[1][1], m[2][1]),
            (m[0][2], m[1][2], m[2][2]))


def matmul(a: Mat3, b: Mat3) -> Mat3:
    return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3))
                 for i in range(3))  # type: ignore[return-value]


def matvec(a: Mat3, v: Vec3) -> Vec3:
    return (a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
            a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
            a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2])


def vee_skew(m: Mat3) -> Vec3:
    """vee((M - M^T) / 2): the axial vector of the skew part of M."""
    return (0.5 * (m[2][1] - m[1][2]), 0.5 * (m[0][2] - m[2][0]), 0.5 * (m[1][0] - m[0][1]))


def cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a: Vec3) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def q_from_rot(m: Mat3) -> Quat:
    """Quaternion of a rotation matrix given by rows."""
    c = transpose(m)
    return q_from_dcm_columns(c[0], c[1], c[2])


def euler_rates(phi: float, theta: float, omega_frd: Vec3) -> Vec3:
    """ZYX Euler-angle rates (rad/s) from body rates (FRD, rad/s); cos(theta) kept off 0."""
    p, q, r = omega_frd
    ct = math.cos(theta)
    ct = math.copysign(max(abs(ct), 1e-3), ct)
    sp, cp = math.sin(phi), math.cos(phi)
    ratio = (sp * q + cp * r) / ct
    return (p + ratio * math.sin(theta), cp * q - sp * r, ratio)


def thrust_vector_attitude(f_ned: Vec3, yaw_rad: float, max_tilt_rad: float) -> Quat:
    """Attitude whose body -z points along the desired force f_ned (NED), tilt-limited, with
    heading yaw_rad (PX4 bodyzToAttitude)."""
    n = norm(f_ned)
    if not n > 1e-9:
        return q_from_euler(0.0, 0.0, yaw_rad)
    bz = limit_tilt((-f_ned[0] / n, -f_ned[1] / n, -f_ned[2] / n), max_tilt_rad)
    return bodyz_to_attitude(bz, yaw_rad)


__all__ = ["ned_to_zup", "zup_to_ned", "euler_zup_to_ned", "euler_ned_to_zup", "rot",
           "transpose", "matmul", "matvec", "vee_skew", "cross", "dot", "norm", "q_from_rot",
           "euler_rates", "thrust_vector_attitude", "q_from_euler", "q_to_euler", "q_mul",
           "q_conj", "yaw_of", "Mat3"]
