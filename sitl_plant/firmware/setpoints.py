"""Setpoint records the firmware passes to its control cascade (frames and units in names)."""
from __future__ import annotations

import math
from typing import NamedTuple

from mavcore.model.state import Quat, Vec3

NAN = math.nan
NAN3: Vec3 = (NAN, NAN, NAN)


class TrajectorySetpoint(NamedTuple):
    """Position/velocity/acceleration in NED; NaN components are not controlled (as PX4)."""

    pos_ned_m: Vec3 = NAN3
    vel_ned_m_s: Vec3 = NAN3
    acc_ned_m_s2: Vec3 = NAN3
    yaw_rad: float = NAN
    yawspeed_rad_s: float = NAN


class AttitudeSetpoint(NamedTuple):
    q_wxyz: Quat
    thrust_norm: float            # collective, 0..1 of max total thrust
    yaw_rate_ff_rad_s: float = 0.0


class RatesSetpoint(NamedTuple):
    rates_frd_rad_s: Vec3
    thrust_norm: float


class TorqueSetpoint(NamedTuple):
    """Torque mode: normalised torques (-1..1 of the airframe's max per axis), thrust 0..1."""

    torque_norm_frd: Vec3
    thrust_norm: float


Setpoint = TrajectorySetpoint | AttitudeSetpoint | RatesSetpoint | TorqueSetpoint
