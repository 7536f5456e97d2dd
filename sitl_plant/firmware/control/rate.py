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
from typing import NamedTuple

Vec3 = tuple[float, float, float]
Bool3 = tuple[bool, bool, bool]

_I_FACTOR_RATE_RAD_S = math.radians(400.0)  # PX4's constant: I gain fades for large errors
_NO_SAT: Bool3 = (False, False, False)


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


class RateController:
    """Pure rate controller: setters, update(), reset(); no clock, no parameter lookup."""

    __slots__ = ("_g", "_int", "_sat_pos", "_sat_neg", "_prev_rate", "_accel")

    def __init__(self, gains: RateGains) -> None:
        self._g = gains
        self._sat_pos: Bool3 = _NO_SAT
        self._sat_neg: Bool3 = _NO_SAT
        self._int = [0.0, 0.0, 0.0]
        self._prev_rate: Vec3 | None = None
        self._accel = [0.0, 0.0, 0.0]

    @property
    def gains(self) -> RateGains:
        return self._g

    def set_gains(self, gains: RateGains) -> None:
        self._g = gains

    def set_saturation(self, positive: Bool3, negative: Bool3) -> None:
        """Saturation reported by the mixer for the previous output (PX4 setSaturationStatus)."""
        self._sat_pos = positive
        self._sat_neg = negative

    @property
    def integrator(self) -> Vec3:
        """Integrator state (normalised torque), FRD."""
        return (self._int[0], self._int[1], self._int[2])

    @property
    def angular_accel_frd_rad_s2(self) -> Vec3:
        """Low-passed derivative of the measured rate used by the D term (rad/s^2)."""
        return (self._accel[0], self._accel[1], self._accel[2])

    def reset(self) -> None:
        """Zero the integrator and the derivative filter (PX4 resetIntegral on disarm/reset)."""
        self._int = [0.0, 0.0, 0.0]
        self._prev_rate = None
        self._accel = [0.0, 0.0, 0.0]
        self._sat_pos = _NO_SAT
        self._sat_neg = _NO_SAT

    def update(self, rates_sp_frd_rad_s: Vec3, rates_frd_rad_s: Vec3, dt_s: float,
               landed: bool = False) -> Vec3:
        """Normalised torque (roll, pitch, yaw) in [-1, 1] for a rate setpoint and measurement.

        rates_sp_frd_rad_s, rates_frd_rad_s: body rates in FRD (rad/s); dt_s > 0 (s);
        landed: freeze the integrator (PX4 does not integrate on the ground).
        """
        g = self._g
        prev = self._prev_rate
        acc = self._accel
        if prev is None or dt_s <= 0.0:
            self._prev_rate = rates_frd_rad_s
            prev = rates_frd_rad_s
        fc = g.dgyro_cutoff_hz
        # First-order low-pass on the differentiated gyro, exact discretisation of 1/(tau s + 1).
        alpha = 1.0 if fc <= 0.0 or dt_s <= 0.0 else 1.0 - math.exp(-2.0 * math.pi * fc * dt_s)
        inv_dt = 1.0 / dt_s if dt_s > 0.0 else 0.0
        out = [0.0, 0.0, 0.0]
        integ = self._int
        for i in range(3):
            sp = rates_sp_frd_rad_s[i]
            r = rates_frd_rad_s[i]
            raw = (r - prev[i]) * inv_dt
            if raw == raw:  # skip NaN so one bad sample cannot poison the filter state
                acc[i] += alpha * (raw - acc[i])
            err = sp - r
            u = g.p[i] * err + integ[i] - g.d[i] * acc[i] + g.ff[i] * sp
            # NaN passes through unclamped so the caller's non-finite guard can see it.
            out[i] = u if u != u else (1.0 if u > 1.0 else (-1.0 if u < -1.0 else u))
            if not landed:
                if self._sat_pos[i] and err > 0.0:
                    err = 0.0
                if self._sat_neg[i] and err < 0.0:
                    err = 0.0
                f = err / _I_FACTOR_RATE_RAD_S
                f = 1.0 - f * f
                if f > 0.0:
                    nxt = integ[i] + f * g.i[i] * err * dt_s
                    if math.isfinite(nxt):
                        lim = g.int_lim[i]
                        integ[i] = lim if nxt > lim else (-lim if nxt < -lim else nxt)
        self._prev_rate = rates_frd_rad_s
        return (out[0], out[1], out[2])
