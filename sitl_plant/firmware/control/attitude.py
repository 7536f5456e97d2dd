"""Quaternion attitude controller with reduced-attitude prioritisation (PX4 AttitudeControl).

Source: PX4 `src/modules/mc_att_control/AttitudeControl/AttitudeControl.cpp` (the law without
the optional reference model, i.e. PX4 with MC_REF_FF = 0), which implements
D. Brescianini, M. Hehn, R. D'Andrea, "Nonlinear quadrocopter attitude control", ETH Zurich
technical report, 2013, section 3 (tilt prioritised over yaw: q_d = q_red * q_yaw).

Law (symbols as PX4's code):
    e_z, e_z_d   = body z axis of q and q_d in NED
    q_red        = Quaternion(e_z, e_z_d) * q        (desired attitude reached by tilting only)
    q_dyaw       = canonical(q_red^-1 * q_d)        (remaining pure yaw rotation)
    q_d'         = q_red * (cos(w acos(q_dyaw_w)), 0, 0, sin(w asin(q_dyaw_z)))   w = MC_YAW_WEIGHT
    q_e          = q^-1 * q_d'
    omega_sp     = K (.) 2 * canonical(q_e).xyz  + yawspeed_ff * (world z in body)
    omega_sp_i   clamped to +-rate_max_i
with K = (MC_ROLL_P, MC_PITCH_P, MC_YAW_P / MC_YAW_WEIGHT) so the yaw gain is independent of the
weight, as PX4's setProportionalGain does. canonical() picks the shorter of q, -q, so antipodal
setpoints give the same output.
"""
from __future__ import annotations

import math
from array import array
from typing import NamedTuple

from mavcore.model.rotation import (Quat, Vec3, dcm_z, q_canonical, q_conj, q_from_two_vectors, q_mul,
                   q_normalize, world_z_in_body)

PACK_LEN = 7


class AttitudeGains(NamedTuple):
    """p: (roll, pitch, yaw) rad/s per rad of error; yaw_weight in [0, 1];
    rate_max_frd_rad_s: body rate limits (rad/s)."""

    p: Vec3
    yaw_weight: float
    rate_max_frd_rad_s: Vec3


class AttitudeController:
    """Pure attitude law: set_gains(), update(), reset(); no state besides the gains."""

    __slots__ = ("_kp", "_yaw_w", "_rate_max", "_g", "_pack")

    def __init__(self, gains: AttitudeGains) -> None:
        # kp[0:3], yaw weight, rate_max[4:7]: the derived gains as the C tick (_fastctl.c)
        # reads them; rewritten in place by set_gains because the tick holds a view of it.
        self._pack = array("d", [0.0] * PACK_LEN)
        self.set_gains(gains)

    @property
    def gains(self) -> AttitudeGains:
        return self._g

    def set_gains(self, gains: AttitudeGains) -> None:
        self._g = gains
        w = min(1.0, max(0.0, gains.yaw_weight))
        self._yaw_w = w
        kyaw = gains.p[2] / w if w > 1e-4 else gains.p[2]
        self._kp = (gains.p[0], gains.p[1], kyaw)
        self._rate_max = gains.rate_max_frd_rad_s
        self._pack[:] = array("d", (*self._kp, w, *self._rate_max))

    def reset(self) -> None:
        """Nothing to reset (kept for the common law interface)."""

    def update(self, q_sp_wxyz: Quat, q_wxyz: Quat, yaw_rate_ff_rad_s: float = 0.0) -> Vec3:
        """Body-rate setpoint (FRD, rad/s) that turns attitude q_wxyz towards q_sp_wxyz.

        q_sp_wxyz, q_wxyz: body FRD -> NED attitudes (normalised here, as PX4 does for q_d);
        yaw_rate_ff_rad_s: feed-forward rotation rate about the NED down axis (rad/s; NaN = 0).
        """
        q = q_normalize(q_wxyz)
        qd = q_normalize(q_sp_wxyz)
        e_z = dcm_z(q)
        e_z_d = dcm_z(qd)
        q_red = q_from_two_vectors(e_z, e_z_d)
        if abs(q_red[1]) > 1.0 - 1e-5 or abs(q_red[2]) > 1.0 - 1e-5:
            # Thrust axes exactly opposite: full attitude control already yields the correct
            # combination of roll and pitch (PX4's comment on the same corner case).
            q_red = qd
        else:
            q_red = q_mul(q_red, q)
        q_dyaw = q_canonical(q_mul(q_conj(q_red), qd))
        cw = min(1.0, max(-1.0, q_dyaw[0]))
        sz = min(1.0, max(-1.0, q_dyaw[3]))
        w = self._yaw_w
        qd_w = q_mul(q_red, (math.cos(w * math.acos(cw)), 0.0, 0.0, math.sin(w * math.asin(sz))))
        qe = q_canonical(q_mul(q_conj(q), qd_w))
        kp = self._kp
        rx = 2.0 * qe[1] * kp[0]
        ry = 2.0 * qe[2] * kp[1]
        rz = 2.0 * qe[3] * kp[2]
        if yaw_rate_ff_rad_s == yaw_rate_ff_rad_s and math.isfinite(yaw_rate_ff_rad_s):
            zx, zy, zz = world_z_in_body(q)
            rx += zx * yaw_rate_ff_rad_s
            ry += zy * yaw_rate_ff_rad_s
            rz += zz * yaw_rate_ff_rad_s
        lx, ly, lz = self._rate_max
        return (lx if rx > lx else (-lx if rx < -lx else rx),
                ly if ry > ly else (-ly if ry < -ly else ry),
                lz if rz > lz else (-lz if rz < -lz else rz))
