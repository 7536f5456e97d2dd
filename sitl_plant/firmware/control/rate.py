"""Body-rate PID controller with feed-forward (PX4 `src/lib/rate_control/rate_control.cpp`).

Law, per FRD axis i (PX4 RateControl::update / updateIntegral):

    e_i   = omega_sp_i - omega_i                                   (rad/s)
    tau_i = P_i e_i + I_state_i - D_i * d(omega_i)/dt + FF_i omega_sp_i    (normalised torque)
    I_state_i += f_i * I_i * e_i * dt,  f_i = max(0, 1 - (e_i / 400 deg/s)^2)
    I_state_i clamped to +-INT_LIM_i; the step is skipped when non-finite

Anti-windup as PX4: when the mixer reported the axis saturated in the positive (negative)
direction on the previous step, only errors that reduce the demand are integrated. The
integrator is frozen while `landed` is true. The derivative acts on the measurement (no setpoint
kick).

Deviations from PX4, on purpose:
- PX4 receives the angular acceleration from the sensors module (`vehicle_angular_velocity`,
  low-passed at IMU_DGYRO_CUTOFF). Here the controller differentiates the measured rate itself
  with the same first-order low-pass, so the class needs nothing but rates and dt.
- The output is clamped to [-1, 1] (PX4 leaves clipping to the control allocator; clamping here
  keeps the value meaningful as a normalised torque for logging and the torque-mode mapping).
Torque unit: 1 = the airframe's max_torque_frd_nm on that axis (see docs/onboard-control.md).
"""
from __future__ import annotations

import math
from array import array
from typing import NamedTuple

Vec3 = tuple[float, float, float]
Bool3 = tuple[bool, bool, bool]

_I_FACTOR_RATE_RAD_S = math.radians(400.0)  # PX4's constant: I gain fades for large errors


class RateGains(NamedTuple):
    """Gains of the rate loop, per FRD axis (roll, pitch, yaw), MC_*RATE_K already applied.

    p: normalised torque per rad/s; i: per rad; d: per rad/s^2; ff: per rad/s;
    int_lim: integrator limit (normalised torque); dgyro_cutoff_hz: D-term low-pass (0 = off).
    """

    p: Vec3
    i: Vec3
    d: Vec3
    ff: Vec3
    int_lim: Vec3
    dgyro_cutoff_hz: float = 30.0


# Layouts of the two array('d') a RateController owns; the C tick (_fastctl.c) works on the same
# buffers in place, so whichever backend ran, the state below is the one state.
#   gains pack: p[0:3], i[3:6], d[6:9], ff[9:12], int_lim[12:15], dgyro_cutoff_hz, i_factor
#   state: integrator[0:3], accel[3:6], prev_rate[6:9], has_prev, sat_pos[10:13], sat_neg[13:16]
GAINS_LEN, STATE_LEN = 17, 16
_ZERO_STATE = array("d", [0.0] * STATE_LEN)


class RateController:
    """Pure rate controller: setters, update(), reset(); no clock, no parameter lookup."""

    __slots__ = ("_g", "_gpack", "_state")

    def __init__(self, gains: RateGains) -> None:
        self._gpack = array("d", [0.0] * GAINS_LEN)
        self._state = array("d", _ZERO_STATE)
        self.set_gains(gains)

    @property
    def gains(self) -> RateGains:
        return self._g

    def set_gains(self, gains: RateGains) -> None:
        self._g = gains
        # In place: the C tick holds a view of this buffer.
        self._gpack[:] = array("d", (*gains.p, *gains.i, *gains.d, *gains.ff, *gains.int_lim,
                                     gains.dgyro_cutoff_hz, _I_FACTOR_RATE_RAD_S))

    def set_saturation(self, positive: Bool3, negative: Bool3) -> None:
        """Saturation reported by the mixer for the previous output (PX4 setSaturationStatus)."""
        s = self._state
        s[10], s[11], s[12] = positive
        s[13], s[14], s[15] = negative

    @property
    def saturation(self) -> tuple[Bool3, Bool3]:
        """(positive, negative) saturation flags last reported by the mixer."""
        s = self._state
        return ((s[10] != 0.0, s[11] != 0.0, s[12] != 0.0),
                (s[13] != 0.0, s[14] != 0.0, s[15] != 0.0))

    @property
    def integrator(self) -> Vec3:
        """Integrator state (normalised torque), FRD."""
        s = self._state
        return (s[0], s[1], s[2])

    @property
    def angular_accel_frd_rad_s2(self) -> Vec3:
        """Low-passed derivative of the measured rate used by the D term (rad/s^2)."""
        s = self._state
        return (s[3], s[4], s[5])

    def reset(self) -> None:
        """Zero the integrator, the derivative filter and the saturation flags (PX4
        resetIntegral on disarm/reset)."""
        self._state[:] = _ZERO_STATE

    def update(self, rates_sp_frd_rad_s: Vec3, rates_frd_rad_s: Vec3, dt_s: float,
               landed: bool = False) -> Vec3:
        """Normalised torque (roll, pitch, yaw) in [-1, 1] for a rate setpoint and measurement.

        rates_sp_frd_rad_s, rates_frd_rad_s: body rates in FRD (rad/s); dt_s > 0 (s);
        landed: freeze the integrator (PX4 does not integrate on the ground).
        """
        g = self._g
        s = self._state
        if s[9] == 0.0 or dt_s <= 0.0:
            s[6], s[7], s[8] = rates_frd_rad_s
            s[9] = 1.0
        fc = g.dgyro_cutoff_hz
        # First-order low-pass on the differentiated gyro, exact discretisation of 1/(tau s + 1).
        alpha = 1.0 if fc <= 0.0 or dt_s <= 0.0 else 1.0 - math.exp(-2.0 * math.pi * fc * dt_s)
        inv_dt = 1.0 / dt_s if dt_s > 0.0 else 0.0
        out = [0.0, 0.0, 0.0]
        for i in range(3):
            sp = rates_sp_frd_rad_s[i]
            r = rates_frd_rad_s[i]
            raw = (r - s[6 + i]) * inv_dt
            if raw == raw:  # skip NaN so one bad sample cannot poison the filter state
                s[3 + i] += alpha * (raw - s[3 + i])
            err = sp - r
            u = g.p[i] * err + s[i] - g.d[i] * s[3 + i] + g.ff[i] * sp
            # NaN passes through unclamped so the caller's non-finite guard can see it.
            out[i] = u if u != u else (1.0 if u > 1.0 else (-1.0 if u < -1.0 else u))
            if not landed:
                if s[10 + i] and err > 0.0:
                    err = 0.0
                if s[13 + i] and err < 0.0:
                    err = 0.0
                f = err / _I_FACTOR_RATE_RAD_S
                f = 1.0 - f * f
                if f > 0.0:
                    nxt = s[i] + f * g.i[i] * err * dt_s
                    if math.isfinite(nxt):
                        lim = g.int_lim[i]
                        s[i] = lim if nxt > lim else (-lim if nxt < -lim else nxt)
        s[6], s[7], s[8] = rates_frd_rad_s
        return (out[0], out[1], out[2])
