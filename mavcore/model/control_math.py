"""Thrust-vector geometry shared by the position controllers (PX4 ControlMath).

Source: PX4 `src/modules/mc_pos_control/PositionControl/ControlMath.cpp`: limitTilt,
bodyzToAttitude, thrustToAttitude and constrainXY, rewritten for plain floats; plus
thrust_vector_attitude, the tilt-limited attitude for a desired force that the offboard laws
and the studies use. Frames: NED for
world vectors; the thrust vector points along body -z (FRD), so body_z = -thrust/|thrust|.
"""
from __future__ import annotations

import math

from .rotation import Quat, Vec3, norm, q_from_dcm_columns, q_from_euler

_FLT_EPSILON = 1.1920929e-07  # PX4 compares squared norms against float32 epsilon


def limit_tilt(body_z: Vec3, max_angle_rad: float) -> Vec3:
    """Rotate unit vector body_z towards NED down (0, 0, 1) until their angle <= max_angle_rad."""
    bx, by, bz = body_z
    dot = max(-1.0, min(1.0, bz))
    angle = min(math.acos(dot), max_angle_rad)
    rx, ry = bx, by  # rejection of body_z from (0, 0, 1); its z part is 0
    n2 = rx * rx + ry * ry
    if n2 < _FLT_EPSILON:
        rx, ry, n2 = 1.0, 0.0, 1.0  # exactly parallel: any horizontal direction
    n = math.sqrt(n2)
    s = math.sin(angle) / n
    return (s * rx, s * ry, math.cos(angle))


def bodyz_to_attitude(body_z: Vec3, yaw_sp_rad: float) -> Quat:
    """Attitude (q_wxyz, FRD -> NED) whose body z axis is body_z (NED) with heading yaw_sp_rad."""
    zx, zy, zz = body_z
    n2 = zx * zx + zy * zy + zz * zz
    if n2 < _FLT_EPSILON:
        zx, zy, zz, n2 = 0.0, 0.0, 1.0, 1.0  # no direction: safe level attitude
    n = 1.0 / math.sqrt(n2)
    zx, zy, zz = zx * n, zy * n, zz * n
    # y_C: desired yaw direction rotated by pi/2 in the horizontal plane; body_x = y_C x body_z.
    cx, cy = -math.sin(yaw_sp_rad), math.cos(yaw_sp_rad)
    xx, xy, xz = cy * zz, -cx * zz, cx * zy - cy * zx
    if zz < 0.0:
        xx, xy, xz = -xx, -xy, -xz  # keep the nose to the front while upside down
    if abs(zz) < 1e-6:
        xx, xy, xz = 0.0, 0.0, 1.0  # thrust in the horizontal plane: yaw is undefined
    m = 1.0 / math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx * m, xy * m, xz * m
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
    return q_from_dcm_columns((xx, xy, xz), (yx, yy, yz), (zx, zy, zz))


def thrust_to_attitude(thr_sp_ned: Vec3, yaw_sp_rad: float) -> tuple[float, Quat]:
    """(collective thrust = |thr_sp| normalised, q_sp) for a thrust vector (PX4 thrustToAttitude)."""
    tx, ty, tz = thr_sp_ned
    q = bodyz_to_attitude((-tx, -ty, -tz), yaw_sp_rad)
    return math.sqrt(tx * tx + ty * ty + tz * tz), q


def thrust_vector_attitude(f_ned: Vec3, yaw_rad: float, max_tilt_rad: float) -> Quat:
    """Attitude whose body -z points along the desired force f_ned (NED), tilt-limited, with
    heading yaw_rad (PX4 bodyzToAttitude)."""
    n = norm(f_ned)
    if not n > 1e-9:
        return q_from_euler(0.0, 0.0, yaw_rad)
    bz = limit_tilt((-f_ned[0] / n, -f_ned[1] / n, -f_ned[2] / n), max_tilt_rad)
    return bodyz_to_attitude(bz, yaw_rad)


def constrain_xy(v0: tuple[float, float], v1: tuple[float, float],
                 max_norm: float) -> tuple[float, float]:
    """v0 + v1 limited to max_norm, keeping as much of v0 (the priority part) as possible."""
    sx, sy = v0[0] + v1[0], v0[1] + v1[1]
    if math.hypot(sx, sy) <= max_norm:
        return (sx, sy)
    n0 = math.hypot(v0[0], v0[1])
    if n0 >= max_norm:
        return (v0[0] / n0 * max_norm, v0[1] / n0 * max_norm)
    if math.hypot(v1[0] - v0[0], v1[1] - v0[1]) < 0.001:
        return (v0[0] / n0 * max_norm, v0[1] / n0 * max_norm)
    n1 = math.hypot(v1[0], v1[1])
    if n0 < 0.001:
        return (v1[0] / n1 * max_norm, v1[1] / n1 * max_norm)
    # Largest s >= 0 with |v0 + s u1| = max_norm, u1 = v1 / |v1| (PX4's quadratic solution).
    ux, uy = v1[0] / n1, v1[1] / n1
    m = ux * v0[0] + uy * v0[1]
    c = n0 * n0 - max_norm * max_norm
    s = -m + math.sqrt(m * m - c)
    return (v0[0] + ux * s, v0[1] + uy * s)
