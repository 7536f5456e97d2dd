"""baseline_pid: PX4-like cascaded PID position controller with feed-forward -> AttitudeCommand.

Source: PX4 ``src/modules/mc_pos_control/PositionControl/PositionControl.cpp`` (as summarised in
docs/onboard-control.md, "Position controller"): P on position -> velocity setpoint (plus the
reference velocity), PID on velocity -> acceleration setpoint (plus the reference acceleration),
D on the measured velocity derivative; thrust vector f = m (a_sp - g e3) in NED, attitude from
its direction (PX4 bodyzToAttitude) with the reference heading, tilt-limited. Gains are PX4's
MPC_* defaults (acceleration units, so they carry over between airframes) except the horizontal
ones, tuned for tracking (PX4's are set for stick flying, ~1 rad/s): MPC_XY_P 0.95 -> 1.5,
MPC_XY_VEL_P_ACC 1.8 -> 3.0, MPC_XY_VEL_D_ACC 0.2 -> 0 (D acts on the *measured* velocity
derivative, so on a reference that accelerates it takes back part of the acceleration
feed-forward: a lag). Default 1 m circle (x500, calm, one iteration, in the harness): RMSE
0.194 m with PX4's gains, 0.092 m with D = 0 alone, 0.040 m tuned; baseline_se3 0.042 m.
Stiffer (2.0 / 4.0: 0.023 m) overshoots a 1 m step by 90 % on seed000's slow attitude loop;
1.5 / 3.0 keeps it at 10 % (the law is also the offboard's hold law, offboard/node.py).

Not a seed law: the baseline every seed law is compared against. Deviations from PX4: the
collective is |f| in newtons (the offboard node normalises it with its airframe model instead of
MPC_THR_HOVER), there is no velocity-setpoint limit beyond ``vel_max_m_s`` and no thrust
margin logic; the integrator is clamped to +-``int_lim_m_s2``.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .base import (G_M_S2, AttitudeCommand, Gains, Law, ModelParams, ReferenceSample,
                   VehicleEstimate, clamp, clean_estimate, clean_reference, dt_or)
from mavcore.model.control_math import thrust_vector_attitude


@dataclasses.dataclass(frozen=True)
class PidGains(Gains):
    xy_pos_p_1_s: float = 1.5         # MPC_XY_P (PX4 0.95; tuned, see the module docstring)
    z_pos_p_1_s: float = 1.0          # MPC_Z_P
    xy_vel_p_1_s: float = 3.0         # MPC_XY_VEL_P_ACC (PX4 1.8; tuned)
    xy_vel_i_1_s2: float = 0.4        # MPC_XY_VEL_I_ACC
    xy_vel_d: float = 0.0             # MPC_XY_VEL_D_ACC (PX4 0.2; tuned: 0, see the docstring)
    z_vel_p_1_s: float = 4.0          # MPC_Z_VEL_P_ACC
    z_vel_i_1_s2: float = 2.0         # MPC_Z_VEL_I_ACC
    z_vel_d: float = 0.0              # MPC_Z_VEL_D_ACC
    vel_max_m_s: float = 12.0         # MPC_XY_VEL_MAX (applied per axis)
    int_lim_m_s2: float = G_M_S2      # PX4 bounds the vertical integrator to +-g
    vel_d_lp_hz: float = 5.0          # MPC_VELD_LP
    tilt_max_rad: float = math.radians(45.0)   # MPC_TILTMAX_AIR
    ff_acc: float = 1.0               # weight of the reference acceleration feed-forward


class BaselinePid:
    """PX4-like position -> velocity -> acceleration cascade (NED)."""

    name = "baseline_pid"
    mode = "attitude"

    def __init__(self, model: ModelParams, gains: PidGains) -> None:
        self.model, self.gains = model, gains
        self.reset()

    def reset(self) -> None:
        self._int = [0.0, 0.0, 0.0]
        self._prev_vel: tuple[float, float, float] | None = None
        self._vel_dot = [0.0, 0.0, 0.0]

    def accel_setpoint(self, est: VehicleEstimate, ref: ReferenceSample, dt: float) -> list[float]:
        """Acceleration setpoint (NED, m/s^2) of the position and velocity loops."""
        g = self.gains
        kp = (g.xy_pos_p_1_s, g.xy_pos_p_1_s, g.z_pos_p_1_s)
        kv = (g.xy_vel_p_1_s, g.xy_vel_p_1_s, g.z_vel_p_1_s)
        ki = (g.xy_vel_i_1_s2, g.xy_vel_i_1_s2, g.z_vel_i_1_s2)
        kd = (g.xy_vel_d, g.xy_vel_d, g.z_vel_d)
        v = est.vel_ned_m_s
        alpha = 1.0 - math.exp(-2.0 * math.pi * g.vel_d_lp_hz * dt)
        if self._prev_vel is not None:
            for i in range(3):
                self._vel_dot[i] += alpha * ((v[i] - self._prev_vel[i]) / dt - self._vel_dot[i])
        self._prev_vel = v
        acc = [0.0, 0.0, 0.0]
        for i in range(3):
            vsp = clamp(ref.vel_ned_m_s[i] + kp[i] * (ref.pos_ned_m[i] - est.pos_ned_m[i]),
                        -g.vel_max_m_s, g.vel_max_m_s)
            ev = vsp - v[i]
            self._int[i] = clamp(self._int[i] + ki[i] * ev * dt, -g.int_lim_m_s2, g.int_lim_m_s2)
            acc[i] = (g.ff_acc * ref.acc_ned_m_s2[i] + kv[i] * ev + self._int[i]
                      - kd[i] * self._vel_dot[i])
        return acc

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> AttitudeCommand:
        est, ref, dt = clean_estimate(est), clean_reference(ref), dt_or(dt_s)
        a = self.accel_setpoint(est, ref, dt)
        m = self.model.mass_kg
        f = (m * a[0], m * a[1], m * (a[2] - G_M_S2))
        q_sp = thrust_vector_attitude(f, ref.yaw_rad, self.gains.tilt_max_rad)
        thrust = clamp(math.sqrt(f[0] ** 2 + f[1] ** 2 + f[2] ** 2), 0.0,
                       self.model.max_total_thrust_n)
        return AttitudeCommand(thrust, q_sp, ref.yaw_rate_rad_s)


def from_gains(model_airframe: Any, **gains: Any) -> BaselinePid:
    return BaselinePid(ModelParams.of(model_airframe), PidGains.build(**gains))


LAWS = (Law("baseline_pid", 3, from_gains),)
