"""Plain-float quaternion and rotation helpers for the onboard control laws (no numpy: hot loop).

Convention (as sitl_plant.physics.state): q_wxyz = (w, x, y, z), Hamilton product, rotating body
FRD vectors into NED, v_ned = R(q) v_frd. These mirror the PX4 `matrix` library operations the
controllers use (Quaternion(src, dst), dcm_z(), canonical(), Quaternion(Dcm)), written out with
scalars because tuple arithmetic is several times faster than numpy for 3- and 4-vectors.
The generic operations (product, conjugate, from Euler angles, angle between) are the physics' own helpers,
re-exported here under short names.
"""
from __future__ import annotations

import math

from sitl_plant.physics.quaternion import quat_angle_between as rotation_angle  # noqa: F401
from sitl_plant.physics.quaternion import quat_conj as q_conj  # noqa: F401
from sitl_plant.physics.quaternion import quat_from_euler as q_from_euler  # noqa: F401
from sitl_plant.physics.quaternion import quat_mul as q_mul  # noqa: F401
from sitl_plant.physics.state import Quat, Vec3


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


def dcm_z(q: Quat) -> Vec3:
    """Third column of R(q): the body z axis (FRD down) expressed in NED."""
    w, x, y, z = q
    return (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))


def world_z_in_body(q: Quat) -> Vec3:
    """Third row of R(q): the NED z axis expressed in body FRD (PX4 q.inversed().dcm_z())."""
    w, x, y, z = q
    return (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))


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
