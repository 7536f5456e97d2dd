"""Typed records shared by the physics, environment and firmware.

Conventions, stated once for the whole project:

- World frame: NED (x north, y east, z down), metres, origin at home on the ground (z = 0).
- Body frame: FRD (x forward, y right, z down), origin at the centre of mass.
- Attitude quaternion q_wxyz = (w, x, y, z), Hamilton convention, rotating body FRD vectors into
  NED: v_ned = R(q) v_frd.  This is PX4's and MAVLink's convention (ATTITUDE_QUATERNION q1..q4).
- Angular velocity omega_frd_rad_s is the body rate in FRD (p, q, r).
- Rotor speeds are in rad/s, motor order as documented in mavcore.model.allocation.

These are NamedTuples rather than dataclasses: they are typed and immutable, a misspelt field
raises, and they stay cheap in the 1 kHz loop (tuple construction, no __dict__).
"""
from __future__ import annotations

from typing import NamedTuple

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Rotors = tuple[float, float, float, float]

ZERO3: Vec3 = (0.0, 0.0, 0.0)
IDENTITY_Q: Quat = (1.0, 0.0, 0.0, 0.0)


class VehicleState(NamedTuple):
    """Full rigid-body + rotor state of the simulated quadrotor (17 scalars)."""

    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    q_wxyz: Quat
    omega_frd_rad_s: Vec3
    rotor_rad_s: Rotors

    @classmethod
    def at_rest(cls, pos_ned_m: Vec3 = ZERO3, yaw_rad: float = 0.0,
                rotor_rad_s: Rotors = (0.0, 0.0, 0.0, 0.0)) -> "VehicleState":
        """Level, motionless state at pos_ned_m with heading yaw_rad (rad, from north)."""
        import math

        half = 0.5 * yaw_rad
        return cls(pos_ned_m, ZERO3, (math.cos(half), 0.0, 0.0, math.sin(half)), ZERO3,
                   rotor_rad_s)


class ExternalInput(NamedTuple):
    """Environment acting on the vehicle over one step (held constant over the step).

    wind_ned_m_s: air velocity in NED (m/s); drag acts on the air-relative velocity.
    force_ned_n: additive force disturbance in NED (N).
    torque_frd_nm: additive torque disturbance in body FRD (N*m).
    """

    wind_ned_m_s: Vec3 = ZERO3
    force_ned_n: Vec3 = ZERO3
    torque_frd_nm: Vec3 = ZERO3


NO_EXTERNAL = ExternalInput()

# Motor command: four normalised commands in [0, 1], one per rotor in allocation order.
# Steady-state rotor thrust is linear in the command: T_i = u_i * T_max (see dynamics.py).
MotorCommand = tuple[float, float, float, float]
