"""The one place where z-up paper frames meet NED / FRD.

Our frames (mavcore.model.state): world NED, body FRD, q_wxyz FRD -> NED, Euler angles ZYX,
R = Rz(psi) Ry(theta) Rx(phi) (mavcore.model.rotation's q_from_euler / q_to_euler, where every
rotation, matrix and vector helper lives).

The seeds write their models z-up. We read their world frame as NWU (x north, y west, z up)
with body FLU, so one fixed matrix T = diag(1, -1, -1) takes each into ours:

    v_zup = T v_ned,   R_zup = T R_ned T,   (phi, theta, psi)_zup = (phi, -theta, -psi)_ned

(T Rx(a) T = Rx(a), T Ry(a) T = Ry(-a), T Rz(a) T = Rz(-a)). Laws whose equations depend on the
direction of gravity (000's u_z, 003 eqs. 15-33) convert here; attitude-channel equations of the
form I phi'' = u_phi + ... keep their form in FRD.

Plain floats (no numpy): these run every control tick.
"""
from __future__ import annotations

from .base import Vec3


def ned_to_zup(v: Vec3) -> Vec3:
    """NED (or FRD) vector -> the seeds' z-up frame (NWU, or FLU for body vectors)."""
    return (v[0], -v[1], -v[2])


zup_to_ned = ned_to_zup   # T is its own inverse


def euler_zup_to_ned(phi: float, theta: float, psi: float) -> Vec3:
    """ZYX Euler angles of a z-up (NWU/FLU) attitude -> the same attitude's NED/FRD angles."""
    return (phi, -theta, -psi)


euler_ned_to_zup = euler_zup_to_ned   # also its own inverse


__all__ = ["ned_to_zup", "zup_to_ned", "euler_zup_to_ned", "euler_ned_to_zup"]
