"""The one rotation module: quaternions, rotation matrices and 3-vectors on plain float tuples.

Convention, as mavcore.model.state states it: q = (w, x, y, z), Hamilton, rotating body FRD
vectors into NED (v_ned = R(q) v_frd); Euler angles are aerospace Z-Y-X (yaw, then pitch, then
roll), R = Rz(psi) Ry(theta) Rx(phi), as PX4's Eulerf.

Names: a function that makes, combines or converts quaternions is q_* (q_mul, q_conj,
q_normalize, q_from_euler, q_to_euler, q_from_dcm, ...); one that reads a quantity off a
quaternion is named for the quantity (yaw_of, dcm, dcm_z, world_z_in_body); rotating a vector
names its frames (rotate_frd_to_ned, rotate_ned_to_frd). Matrices (Mat3) are tuples of rows.

Plain floats, no numpy: the onboard control laws call these every tick, and tuple arithmetic is
several times faster than numpy for 3- and 4-vectors. The q_* helpers mirror the PX4 `matrix`
library operations the controllers use (Quaternion(src, dst), dcm_z(), canonical(),
Quaternion(Dcm)); the integrators inline what they need.
"""
from __future__ import annotations

import math

from .state import Quat, Vec3

Mat3 = tuple[Vec3, Vec3, Vec3]   # rows


# ---- 3-vectors and matrices ---------------------------------------------------------------------
def cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a: Vec3) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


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


# ---- quaternions --------------------------------------------------------------------------------
def q_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product a * b (apply b first, then a, when both rotate frames into a parent)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def q_conj(q: Quat) -> Quat:
    """Conjugate (the inverse rotation for a unit quaternion)."""
    return (q[0], -q[1], -q[2], -q[3])


def q_norm(q: Quat) -> float:
    """Euclidean norm of q (1 for a valid attitude)."""
    return math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])


def q_normalize(q: Quat) -> Quat:
    """Unit quaternion; a zero or non-finite input gives identity (safe level)."""
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not (n > 1e-12) or n == math.inf:
        return (1.0, 0.0, 0.0, 0.0)
    inv = 1.0 / n
    return (w * inv, x * inv, y * inv, z * inv)


def q_canonical(q: Quat) -> Quat:
    """The one of q, -q with w >= 0 (PX4 Quaternion::canonical(): the shorter rotation)."""
    if q[0] < 0.0 or (q[0] == 0.0 and (q[1] < 0.0 or (q[1] == 0.0 and (
            q[2] < 0.0 or (q[2] == 0.0 and q[3] < 0.0))))):
        return (-q[0], -q[1], -q[2], -q[3])
    return q


def q_from_axis_angle(axis_frd: Vec3, angle_rad: float) -> Quat:
    """Rotation by angle_rad (right hand) about axis_frd (need not be unit, must be non-zero)."""
    ax, ay, az = axis_frd
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if not n > 0.0:
        raise ValueError("rotation axis must be non-zero")
    s = math.sin(0.5 * angle_rad) / n
    return (math.cos(0.5 * angle_rad), ax * s, ay * s, az * s)


def q_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Quat:
    """Aerospace Z-Y-X Euler angles (yaw, then pitch, then roll) to q, as PX4's Eulerf."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return (cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def q_to_euler(q: Quat) -> Vec3:
    """ZYX Euler angles (roll, pitch, yaw) in rad of a unit quaternion (pitch clamped)."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return (roll, pitch, yaw_of(q))


def yaw_of(q: Quat) -> float:
    """Heading (rad, from north, ZYX convention) of a unit quaternion."""
    w, x, y, z = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def q_angle_between(a: Quat, b: Quat) -> float:
    """Smallest rotation angle (rad, in [0, pi]) taking a to b; q and -q count as equal."""
    # atan2 form rather than 2*acos(|w|): accurate for tiny angles, where acos loses half the
    # digits; the ratio is scale-free, so a and b need not be exactly unit.
    w, x, y, z = q_mul(q_conj(a), b)
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


def q_from_two_vectors(src: Vec3, dst: Vec3) -> Quat:
    """Shortest rotation taking direction src onto dst (PX4 Quaternion(src, dst), eps 1e-5)."""
    sx, sy, sz = src
    dx, dy, dz = dst
    cx, cy, cz = sy * dz - sz * dy, sz * dx - sx * dz, sx * dy - sy * dx
    dot = sx * dx + sy * dy + sz * dz
    if math.sqrt(cx * cx + cy * cy + cz * cz) < 1e-5 and dot < 0.0:
        # Opposite vectors: any axis orthogonal to src; pick it as PX4 does, from the smallest
        # component of |src|, so the corner case is deterministic.
        ax, ay, az = abs(sx), abs(sy), abs(sz)
        if ax < ay:
            c = (0.0, sz, -sy) if ax < az else (sy, -sx, 0.0)
        else:
            c = (-sz, 0.0, sx) if ay < az else (sy, -sx, 0.0)
        return q_normalize((0.0, c[0], c[1], c[2]))
    w = dot + math.sqrt((sx * sx + sy * sy + sz * sz) * (dx * dx + dy * dy + dz * dz))
    return q_normalize((w, cx, cy, cz))


def q_from_dcm_columns(bx: Vec3, by: Vec3, bz: Vec3) -> Quat:
    """Quaternion of the rotation whose matrix columns are bx, by, bz (PX4 Quaternion(Dcm))."""
    r00, r10, r20 = bx
    r01, r11, r21 = by
    r02, r12, r22 = bz
    t = r00 + r11 + r22
    if t > 0.0:
        t = math.sqrt(1.0 + t)
        w = 0.5 * t
        t = 0.5 / t
        return (w, (r21 - r12) * t, (r02 - r20) * t, (r10 - r01) * t)
    if r00 > r11 and r00 > r22:
        t = math.sqrt(1.0 + r00 - r11 - r22)
        x = 0.5 * t
        t = 0.5 / t
        return ((r21 - r12) * t, x, (r10 + r01) * t, (r02 + r20) * t)
    if r11 > r22:
        t = math.sqrt(1.0 - r00 + r11 - r22)
        y = 0.5 * t
        t = 0.5 / t
        return ((r02 - r20) * t, (r10 + r01) * t, y, (r21 + r12) * t)
    t = math.sqrt(1.0 - r00 - r11 + r22)
    z = 0.5 * t
    t = 0.5 / t
    return ((r10 - r01) * t, (r02 + r20) * t, (r21 + r12) * t, z)


def q_from_dcm(m: Mat3) -> Quat:
    """Quaternion of a rotation matrix given by rows."""
    c = transpose(m)
    return q_from_dcm_columns(c[0], c[1], c[2])


# ---- rotating vectors, reading R(q) -------------------------------------------------------------
def dcm(q: Quat) -> Mat3:
    """Rotation matrix R(q) (rows), FRD -> NED."""
    w, x, y, z = q
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def dcm_z(q: Quat) -> Vec3:
    """Third column of R(q): the body z axis (FRD down) expressed in NED."""
    w, x, y, z = q
    return (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))


def world_z_in_body(q: Quat) -> Vec3:
    """Third row of R(q): the NED z axis expressed in body FRD (PX4 q.inversed().dcm_z())."""
    w, x, y, z = q
    return (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))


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
    return rotate_frd_to_ned(q_conj(q), v_ned)


# ---- kinematics ---------------------------------------------------------------------------------
def euler_rates(phi: float, theta: float, omega_frd: Vec3) -> Vec3:
    """ZYX Euler-angle rates (rad/s) from body rates (FRD, rad/s); cos(theta) kept off 0."""
    p, q, r = omega_frd
    ct = math.cos(theta)
    ct = math.copysign(max(abs(ct), 1e-3), ct)
    sp, cp = math.sin(phi), math.cos(phi)
    ratio = (sp * q + cp * r) / ct
    return (p + ratio * math.sin(theta), cp * q - sp * r, ratio)
