"""Position -> velocity -> acceleration -> thrust-vector controller (PX4 PositionControl).

Source: PX4 `src/modules/mc_pos_control/PositionControl/PositionControl.cpp` (update,
_positionControl, _velocityControl, _accelerationControl, _inputValid) with MPC_ACC_DECOUPLE = 1,
and ControlMath (control_math.py). Units are PX4's: the velocity PID gains are in acceleration
units (m/s^2 per m/s, per m, per m/s^2), thrust is normalised (1 = max total thrust) and the
acceleration is mapped to thrust through the hover thrust: T = a_z * T_h / g - T_h (NED, z down).

Setpoints are NED with NaN = "not controlled" per component, priority position > velocity >
acceleration: a finite position adds a P correction to the velocity setpoint, a finite velocity
adds a PID correction to the acceleration setpoint, and a NaN term simply drops out
(ControlMath::addIfNotNan). A setpoint is valid when every axis has at least one finite term, x
and y come in pairs, and the state used by each controlled term is finite.

Saturation, as PX4: vertical thrust is prioritised while keeping MPC_THR_XY_MARG of horizontal
thrust, the tilt is limited to MPC_TILTMAX_AIR, the vertical integrator is frozen while the
thrust is at MPC_THR_MIN/MAX, and the horizontal integrator uses tracking anti-windup
(Rundqwist 1990, as cited by PX4) with gain 2 / MPC_XY_VEL_P_ACC.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from mavcore.model.airframe import GRAVITY_M_S2 as G_M_S2  # PX4 CONSTANTS_ONE_G
from mavcore.model.control_math import constrain_xy, limit_tilt, thrust_to_attitude
from mavcore.model.rotation import Quat, Vec3

_NAN = math.nan


class PositionGains(NamedTuple):
    """Gains and limits, NED axes (x, y, z); PX4 names in brackets.

    pos_p: 1/s [MPC_XY_P, MPC_XY_P, MPC_Z_P]; vel_p: 1/s [MPC_*_VEL_P_ACC];
    vel_i: 1/s^2 [MPC_*_VEL_I_ACC]; vel_d: dimensionless [MPC_*_VEL_D_ACC];
    vel_max_xy_m_s [MPC_XY_VEL_MAX], vel_max_up_m_s [MPC_Z_VEL_MAX_UP],
    vel_max_dn_m_s [MPC_Z_VEL_MAX_DN]; tilt_max_rad [MPC_TILTMAX_AIR];
    thr_hover, thr_min, thr_max, thr_xy_margin: normalised [MPC_THR_HOVER/MIN/MAX/XY_MARG].
    """

    pos_p: Vec3
    vel_p: Vec3
    vel_i: Vec3
    vel_d: Vec3
    vel_max_xy_m_s: float
    vel_max_up_m_s: float
    vel_max_dn_m_s: float
    tilt_max_rad: float
    thr_hover: float
    thr_min: float
    thr_max: float
    thr_xy_margin: float = 0.3


class PositionOutput(NamedTuple):
    """Result of one position-control update.

    valid: False when the setpoint combination or the needed state was unusable (other fields
    are then not to be flown); thrust_norm: collective thrust in [0, 1] (1 = max total thrust);
    q_sp_wxyz: attitude setpoint FRD -> NED; thr_sp_ned: thrust vector (normalised, NED);
    acc_sp_ned_m_s2, vel_sp_ned_m_s: the internal setpoints after the cascade (NaN where
    uncontrolled); yaw_sp_rad, yawspeed_sp_rad_s: heading setpoint and its feed-forward.
    """

    valid: bool
    thrust_norm: float
    q_sp_wxyz: Quat
    thr_sp_ned: Vec3
    acc_sp_ned_m_s2: Vec3
    vel_sp_ned_m_s: Vec3
    yaw_sp_rad: float
    yawspeed_sp_rad_s: float


def _fin(v: float) -> float:
    """v if finite else NaN (PX4 treats +-inf like NaN: PX4_ISFINITE)."""
    return v if v - v == 0.0 else _NAN


def _add_if_not_nan(sp: float, add: float) -> float:
    if sp == sp:
        return sp + add if add == add else sp
    return add


def _finite(v: float) -> bool:
    return v - v == 0.0


class PositionController:
    """Pure position/velocity controller: set_gains(), update(), reset(); no clock."""

    __slots__ = ("_g", "_vel_int", "_hover")

    def __init__(self, gains: PositionGains) -> None:
        self._g = gains
        self._hover = gains.thr_hover
        self._vel_int = [0.0, 0.0, 0.0]

    @property
    def gains(self) -> PositionGains:
        return self._g

    def set_gains(self, gains: PositionGains) -> None:
        """New gains; the hover thrust change is absorbed by the integrator (updateHoverThrust)."""
        if gains.thr_hover != self._hover:
            self.update_hover_thrust(gains.thr_hover)
        self._g = gains

    @property
    def hover_thrust(self) -> float:
        return self._hover

    @property
    def velocity_integral(self) -> Vec3:
        """Velocity-loop integrator (m/s^2, NED)."""
        return (self._vel_int[0], self._vel_int[1], self._vel_int[2])

    def update_hover_thrust(self, hover_new: float, acc_sp_z_m_s2: float = 0.0) -> None:
        """Change the hover thrust keeping the same output thrust (PX4 updateHoverThrust)."""
        if hover_new > 1e-6:
            self._vel_int[2] += ((acc_sp_z_m_s2 - G_M_S2) * self._hover / hover_new + G_M_S2
                                 - acc_sp_z_m_s2)
            self._hover = hover_new

    def reset(self) -> None:
        """Zero the velocity integrator (PX4 resetIntegral)."""
        self._vel_int = [0.0, 0.0, 0.0]

    def update(self, pos_ned_m: Vec3, vel_ned_m_s: Vec3, acc_ned_m_s2: Vec3, yaw_rad: float,
               pos_sp_ned_m: Vec3, vel_sp_ned_m_s: Vec3, acc_sp_ned_m_s2: Vec3,
               yaw_sp_rad: float, yawspeed_sp_rad_s: float, dt_s: float) -> PositionOutput:
        """One update. State: position (m), velocity (m/s), velocity derivative (m/s^2) in NED
        and heading (rad). Setpoints in NED with NaN = not controlled; yaw NaN = keep the
        current heading; yawspeed NaN = 0. dt_s: time since the last update (s)."""
        pos = (_fin(pos_ned_m[0]), _fin(pos_ned_m[1]), _fin(pos_ned_m[2]))
        vel = (_fin(vel_ned_m_s[0]), _fin(vel_ned_m_s[1]), _fin(vel_ned_m_s[2]))
        vdot = (_fin(acc_ned_m_s2[0]), _fin(acc_ned_m_s2[1]), _fin(acc_ned_m_s2[2]))
        psp = (_fin(pos_sp_ned_m[0]), _fin(pos_sp_ned_m[1]), _fin(pos_sp_ned_m[2]))
        vsp = [_fin(vel_sp_ned_m_s[0]), _fin(vel_sp_ned_m_s[1]), _fin(vel_sp_ned_m_s[2])]
        asp = [_fin(acc_sp_ned_m_s2[0]), _fin(acc_sp_ned_m_s2[1]), _fin(acc_sp_ned_m_s2[2])]
        yawspeed = yawspeed_sp_rad_s if _finite(yawspeed_sp_rad_s) else 0.0
        yaw_sp = yaw_sp_rad if _finite(yaw_sp_rad) else yaw_rad
        if not _input_valid(pos, vel, vdot, psp, vsp, asp):
            return PositionOutput(False, 0.0, (1.0, 0.0, 0.0, 0.0), (_NAN, _NAN, _NAN),
                                  (asp[0], asp[1], asp[2]), (vsp[0], vsp[1], vsp[2]),
                                  yaw_sp, yawspeed)
        self._position_control(pos, psp, vsp)
        thr = self._velocity_control(vel, vdot, vsp, asp, dt_s)
        valid = all(_finite(a) for a in asp) and all(_finite(t) for t in thr)
        if not _finite(yaw_sp):
            yaw_sp = 0.0
        thrust_norm, q_sp = thrust_to_attitude(thr, yaw_sp) if valid else (0.0, (1.0, 0.0, 0.0, 0.0))
        return PositionOutput(valid, thrust_norm, q_sp, thr, (asp[0], asp[1], asp[2]),
                              (vsp[0], vsp[1], vsp[2]), yaw_sp, yawspeed)

    # -- the three stages, in PX4's order -------------------------------------------------

    def _position_control(self, pos: Vec3, psp: Vec3, vsp: list[float]) -> None:
        g = self._g
        kp = g.pos_p
        vp = [(psp[i] - pos[i]) * kp[i] for i in range(3)]  # NaN where uncontrolled
        for i in range(3):
            vsp[i] = _add_if_not_nan(vsp[i], vp[i])
            if vp[i] != vp[i]:
                vp[i] = 0.0
        # Horizontal limit keeps the part that drives towards the position setpoint first.
        if vsp[0] == vsp[0]:
            vsp[0], vsp[1] = constrain_xy((vp[0], vp[1]), (vsp[0] - vp[0], vsp[1] - vp[1]),
                                          g.vel_max_xy_m_s)
        if vsp[2] == vsp[2]:
            vsp[2] = min(max(vsp[2], -g.vel_max_up_m_s), g.vel_max_dn_m_s)

    def _velocity_control(self, vel: Vec3, vdot: Vec3, vsp: list[float], asp: list[float],
                          dt_s: float) -> Vec3:
        g = self._g
        vi = self._vel_int
        err = [vsp[i] - vel[i] for i in range(3)]
        for i in range(3):
            asp[i] = _add_if_not_nan(asp[i], err[i] * g.vel_p[i] + vi[i] - vdot[i] * g.vel_d[i])
        tx, ty, tz = self._acceleration_control(asp)
        thr_min, thr_max = max(g.thr_min, 1e-3), g.thr_max
        # Vertical anti-windup: stop integrating into a thrust limit.
        if (tz >= -thr_min and err[2] >= 0.0) or (tz <= -thr_max and err[2] <= 0.0):
            err[2] = 0.0
        # Prioritise vertical thrust, keep a horizontal margin.
        xy_norm = math.hypot(tx, ty)
        alloc_xy = min(xy_norm, g.thr_xy_margin)
        tz_max2 = thr_max * thr_max - alloc_xy * alloc_xy
        tz = max(tz, -math.sqrt(tz_max2)) if tz_max2 > 0.0 else 0.0
        xy_max2 = thr_max * thr_max - tz * tz
        xy_max = math.sqrt(xy_max2) if xy_max2 > 0.0 else 0.0
        if xy_norm > xy_max:
            tx, ty = tx / xy_norm * xy_max, ty / xy_norm * xy_max
        # Tracking anti-windup in the horizontal plane.
        k = G_M_S2 / self._hover
        px, py = tx * k, ty * k
        ax, ay = asp[0], asp[1]
        lx, ly = (px, py) if ax * ax + ay * ay > px * px + py * py else (ax, ay)
        arw = 2.0 / g.vel_p[0] if g.vel_p[0] > 0.0 else 0.0
        err[0] -= arw * (ax - lx)
        err[1] -= arw * (ay - ly)
        for i in range(3):
            e = err[i]
            if e == e:
                vi[i] += e * g.vel_i[i] * dt_s
        vi[2] = max(-G_M_S2, min(G_M_S2, vi[2]))
        return (tx, ty, tz)

    def _acceleration_control(self, asp: list[float]) -> Vec3:
        g = self._g
        # Tilt from the horizontal acceleration against standard gravity (MPC_ACC_DECOUPLE=1).
        bx, by, bz = -asp[0], -asp[1], G_M_S2
        n = math.sqrt(bx * bx + by * by + bz * bz)
        body_z = limit_tilt((bx / n, by / n, bz / n), g.tilt_max_rad)
        hover = self._hover
        collective = asp[2] * (hover / G_M_S2) - hover
        collective /= body_z[2]
        collective = min(collective, -max(g.thr_min, 1e-3))
        return (body_z[0] * collective, body_z[1] * collective, body_z[2] * collective)


def _input_valid(pos: Vec3, vel: Vec3, vdot: Vec3, psp: Vec3, vsp: list[float],
                 asp: list[float]) -> bool:
    """PX4 PositionControl::_inputValid (all inputs already have non-finite mapped to NaN)."""
    for i in range(3):
        if psp[i] != psp[i] and vsp[i] != vsp[i] and asp[i] != asp[i]:
            return False
    if (psp[0] == psp[0]) != (psp[1] == psp[1]) or (vsp[0] == vsp[0]) != (vsp[1] == vsp[1]) \
            or (asp[0] == asp[0]) != (asp[1] == asp[1]):
        return False
    for i in range(3):
        if psp[i] == psp[i] and pos[i] != pos[i]:
            return False
        if vsp[i] == vsp[i] and (vel[i] != vel[i] or vdot[i] != vdot[i]):
            return False
    return True
