"""Rotor layout, spin directions and the control-effectiveness (mixer) matrices.

Frames: body FRD (x forward, y right, z down), rotors in the body x-y plane, thrust along -z_FRD.
A rotor i at (x_i, y_i) with thrust T_i >= 0 gives the body torque r_i x (0, 0, -T_i) =
(-y_i T_i, x_i T_i, 0), and its aerodynamic drag torque Q_i = k_torque*omega_i^2 =
(k_torque/k_thrust) T_i acts on the body about z opposite to the rotor's spin.  Spin is recorded
as `spin = +1` for a rotor turning clockwise seen from above (angular velocity along +z_FRD) and
`-1` for counter-clockwise, so the yaw torque is -spin_i * (k_torque/k_thrust) * T_i: the CCW rotors
push the nose right (positive FRD yaw), as in PX4 (ActuatorEffectivenessRotors: CCW has km > 0).

Motor order (the index of MotorCommand and of VehicleState.rotor_rad_s):

`x` (PX4 quad-x, `ROMFS/.../4001_quad_x`): 1 front-right CCW, 2 rear-left CCW, 3 front-left CW,
    4 rear-right CW; rotors at (+-a, +-a) with a = arm/sqrt(2).
`+` (seed convention): 1 front CW, 2 right CCW, 3 rear CW, 4 left CCW.  Both seeds that give a
    mixer use this order: seed 000 section 2 (allocation matrix) and seed 001 eq. (8) write
        u_phi   ~ w4^2 - w2^2        (roll from the left/right pair)
        u_theta ~ w1^2 - w3^2 (001)  (pitch from the front/rear pair; 000 writes w3^2 - w1^2
                                      because its pitch axis points left, z up)
        u_psi   ~ w1^2 - w2^2 + w3^2 - w4^2   (yaw about z up, so 1 and 3 spin CW from above)
    In FRD that is tau_x = l (T4 - T2), tau_y = l (T1 - T3), tau_z = c (-T1 + T2 - T3 + T4).

Effectiveness: [T_total N, tau_x, tau_y, tau_z N*m (FRD)] = E [T_1 .. T_4 N].  Its inverse is the
allocation (mixer) matrix used by the firmware; every row layout here is the same 4-vector.
"""
from __future__ import annotations

import math
from typing import Literal, NamedTuple

Geometry = Literal["+", "x"]
Vec4 = tuple[float, float, float, float]
Matrix4 = tuple[Vec4, Vec4, Vec4, Vec4]

GEOMETRIES: tuple[str, ...] = ("+", "x")


class RotorSpec(NamedTuple):
    """One rotor: position in body FRD (m) and spin (+1 CW from above, -1 CCW)."""

    x_frd_m: float
    y_frd_m: float
    spin: int


def rotor_layout(geometry: Geometry, arm_length_m: float) -> tuple[RotorSpec, ...]:
    """The four rotors in motor order for `geometry` ('+' or 'x'), arm = centre-to-hub (m)."""
    if geometry == "+":
        l = arm_length_m
        return (RotorSpec(l, 0.0, +1), RotorSpec(0.0, l, -1),
                RotorSpec(-l, 0.0, +1), RotorSpec(0.0, -l, -1))
    if geometry == "x":
        a = arm_length_m / math.sqrt(2.0)
        return (RotorSpec(a, a, -1), RotorSpec(-a, -a, -1),
                RotorSpec(a, -a, +1), RotorSpec(-a, a, +1))
    raise ValueError(f"unknown rotor geometry {geometry!r}; use one of {GEOMETRIES}")


def effectiveness_matrix(geometry: Geometry, arm_length_m: float,
                         torque_per_thrust_m: float) -> Matrix4:
    """E such that [T N, tau_x, tau_y, tau_z N*m FRD] = E @ rotor thrusts (N).

    torque_per_thrust_m = k_torque / k_thrust (m): drag torque per newton of thrust.
    """
    rotors = rotor_layout(geometry, arm_length_m)
    return ((1.0, 1.0, 1.0, 1.0),
            tuple(-r.y_frd_m for r in rotors),                         # type: ignore[return-value]
            tuple(r.x_frd_m for r in rotors),
            tuple(-r.spin * torque_per_thrust_m for r in rotors))


def invert4(m: Matrix4) -> Matrix4:
    """Inverse of a 4x4 matrix by Gauss-Jordan with partial pivoting; ValueError if singular."""
    a = [list(row) + [1.0 if i == j else 0.0 for j in range(4)] for i, row in enumerate(m)]
    scale = max(abs(v) for row in m for v in row) or 1.0
    for col in range(4):
        piv = max(range(col, 4), key=lambda r: abs(a[r][col]))
        if abs(a[piv][col]) <= 1e-12 * scale:
            raise ValueError("effectiveness matrix is singular")
        a[col], a[piv] = a[piv], a[col]
        p = a[col][col]
        a[col] = [v / p for v in a[col]]
        for r in range(4):
            if r != col and a[r][col] != 0.0:
                f = a[r][col]
                a[r] = [v - f * w for v, w in zip(a[r], a[col])]
    return tuple(tuple(row[4:]) for row in a)                          # type: ignore[return-value]


def allocation_matrix(geometry: Geometry, arm_length_m: float,
                      torque_per_thrust_m: float) -> Matrix4:
    """A = E^-1: rotor thrusts (N) = A @ [T N, tau_x, tau_y, tau_z N*m FRD]."""
    return invert4(effectiveness_matrix(geometry, arm_length_m, torque_per_thrust_m))


def mat4_vec(m: Matrix4, v: Vec4) -> Vec4:
    """m @ v for a 4x4 matrix and a 4-vector."""
    return tuple(r[0] * v[0] + r[1] * v[1] + r[2] * v[2] + r[3] * v[3]
                 for r in m)                                           # type: ignore[return-value]


def wrench_from_thrusts(effectiveness: Matrix4, thrusts_n: Vec4) -> Vec4:
    """[T N, tau_x, tau_y, tau_z N*m FRD] produced by rotor thrusts (N, motor order)."""
    return mat4_vec(effectiveness, thrusts_n)


def thrusts_from_wrench(allocation: Matrix4, wrench: Vec4) -> Vec4:
    """Rotor thrusts (N, motor order, unclipped: may be negative or above T_max) for a wrench."""
    return mat4_vec(allocation, wrench)
