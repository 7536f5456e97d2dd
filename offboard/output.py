"""From a law's command in physical units to the plant's normalised setpoint (pure).

Thrust is normalised with the offboard's own airframe model (thrust_n / max_total_thrust_n, which
may differ from the plant's: model mismatch), torques per axis by max_torque_frd_nm
(docs/onboard-control.md, torque mode). Nothing non-finite or out of range leaves: thrust is
clamped to 0..1 (NaN: hover), torques to -1..1 (NaN: 0), a quaternion is normalised (unusable:
level); `clamped` says whether anything had to be changed, so the node can count it.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from offboard.controllers import AttitudeCommand


class AttitudeOut(NamedTuple):
    q_wxyz: tuple[float, float, float, float]
    thrust_norm: float
    yaw_rate_ff_rad_s: float
    clamped: bool


class TorqueOut(NamedTuple):
    torque_norm_frd: tuple[float, float, float]
    thrust_norm: float
    clamped: bool


def normalise(cmd, model) -> AttitudeOut | TorqueOut:
    """cmd: AttitudeCommand or TorqueCommand; model: an Airframe (max_total_thrust_n,
    max_torque_frd_nm, hover_throttle)."""
    clamped = False
    thrust = cmd.thrust_n / model.max_total_thrust_n
    if not math.isfinite(thrust):
        thrust, clamped = model.hover_throttle, True
    elif not 0.0 <= thrust <= 1.0:
        thrust, clamped = min(1.0, max(0.0, thrust)), True
    if isinstance(cmd, AttitudeCommand):
        q = cmd.q_sp_wxyz
        norm = math.sqrt(sum(c * c for c in q)) if all(map(math.isfinite, q)) else 0.0
        if norm < 0.5:
            q, norm, clamped = (1.0, 0.0, 0.0, 0.0), 1.0, True
        yaw_ff = cmd.yaw_rate_ff_rad_s if math.isfinite(cmd.yaw_rate_ff_rad_s) else 0.0
        return AttitudeOut(tuple(c / norm for c in q), thrust, yaw_ff, clamped)
    torque = []
    for tau, tau_max in zip(cmd.torque_frd_nm, model.max_torque_frd_nm):
        u = tau / tau_max
        if not math.isfinite(u):
            u, clamped = 0.0, True
        elif not -1.0 <= u <= 1.0:
            u, clamped = min(1.0, max(-1.0, u)), True
        torque.append(u)
    return TorqueOut(tuple(torque), thrust, clamped)
