"""AttitudeReference: the attitude-level reference of laws that can be driven by attitude alone.

Seed 002 (002_012cba0d8ba4afb8.txt, "simulation validation") tests its attitude loop with step
and sinusoidal attitude commands while hovering; laws that support it expose
``update_attitude(est, att_ref, dt_s) -> TorqueCommand`` beside the position-level ``update``.

Angles are ZYX Euler angles of body FRD -> NED (roll phi, pitch theta, yaw psi from north), the
plant's convention (offboard/controllers/frames.py). Rates and accelerations are of the Euler
angles (not body rates): that is what 002's state x = [phi, phi_dot, theta, theta_dot, psi,
psi_dot] uses.
"""
from __future__ import annotations

from typing import NamedTuple

Vec3 = tuple[float, float, float]
ZERO3: Vec3 = (0.0, 0.0, 0.0)


class AttitudeReference(NamedTuple):
    """Desired attitude at t_s (s): Euler angles (rad), their rates (rad/s) and accelerations
    (rad/s^2), ZYX, body FRD -> NED; collective thrust (N, along body -z)."""

    t_s: float
    euler_rad: Vec3
    rates_rad_s: Vec3
    acc_rad_s2: Vec3
    thrust_n: float


def hold(t_s: float, euler_rad: Vec3, thrust_n: float) -> AttitudeReference:
    """A constant attitude (zero rate and acceleration)."""
    return AttitudeReference(t_s, euler_rad, ZERO3, ZERO3, thrust_n)


__all__ = ["AttitudeReference", "hold"]
