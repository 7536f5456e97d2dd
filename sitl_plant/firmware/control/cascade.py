"""The onboard cascade: parameters -> gains, and the wiring position -> attitude -> rate -> mixer.

This is the part PX4 keeps in its modules (mc_pos_control, mc_att_control, mc_rate_control,
control_allocator), not in the law libraries: converting parameters to gains, clamping dt,
deriving the velocity derivative, running the position law at its own rate, feeding the
mixer's saturation back to the rate integrator, the failsafe setpoint when a position setpoint
is unusable, and making sure no non-finite value reaches a motor. See docs/onboard-control.md.

Rates: the firmware calls one entry point per control tick (250 Hz by default). The position
law is re-evaluated once its accumulated dt reaches position_period_s (0.02 s = 50 Hz); between
evaluations the last attitude setpoint and collective are held, as PX4's attitude loop holds the
last vehicle_attitude_setpoint.

Backends: the attitude -> rate -> mixer tick (update_attitude, update_rates and the inner loop of
update_position) runs in C (_fastctl.c, the same arithmetic operation for operation) when that
extension is importable and SITL_PURE_PYTHON is not "1"; BACKEND says which one a new Cascade
uses by default and Cascade(backend="python") forces the pure-Python reference.  The C tick
works on the state and gain buffers of the Python law objects, so both see one state.  Its
status record is built only when read.
"""
from __future__ import annotations

import math
from array import array
from typing import Mapping, NamedTuple

from sitl_plant.accel import load_accelerator
from mavcore.model.state import MotorCommand, VehicleState

from .attitude import AttitudeController, AttitudeGains
from .mixer import Mixer, MixerOutput
from .params import resolve
from .position import G_M_S2, PositionController, PositionGains, PositionOutput
from mavcore.model.rotation import Quat, Vec3, yaw_of
from .rate import RateController, RateGains

# dt clamps of PX4's modules: mc_rate_control [0.125 ms, 20 ms], mc_pos_control [2 ms, 40 ms].
RATE_DT_MIN_S, RATE_DT_MAX_S = 0.000125, 0.02
POS_DT_MIN_S, POS_DT_MAX_S = 0.002, 0.04
_NAN3 = (math.nan, math.nan, math.nan)
_NAN4 = (math.nan, math.nan, math.nan, math.nan)

_fastctl = load_accelerator("sitl_plant.firmware.control._fastctl")   # None: the pure-Python reference

BACKEND = "c" if _fastctl is not None else "python"
BACKENDS: tuple[str, ...] = ("python", "c") if _fastctl is not None else ("python",)
# Cascade._out, written by the C tick: thrust, rates_sp[1:4], torque[4:7], mixer cmd[7:11],
# saturation positive[11:14] / negative[14:17], allocated torque[17:20], allocated thrust.
_OUT_LEN = 21


class ControlGains(NamedTuple):
    """Everything the cascade needs, derived once from parameters (see gains_from_params)."""

    rate: RateGains
    attitude: AttitudeGains
    position: PositionGains
    motor_idle: float
    veld_lp_hz: float


class CascadeStatus(NamedTuple):
    """Intermediate setpoints of the last update, for telemetry and tests (NaN = not run)."""

    position: PositionOutput | None
    q_sp_wxyz: Quat
    thrust_norm: float
    rates_sp_frd_rad_s: Vec3
    torque_norm_frd: Vec3
    mixer: MixerOutput | None


def gains_from_params(values: Mapping[str, float]) -> ControlGains:
    """Gains from a parameter mapping (PX4 names; missing ones take their defaults)."""
    v = resolve(values)
    rad = math.radians
    k = (v["MC_ROLLRATE_K"], v["MC_PITCHRATE_K"], v["MC_YAWRATE_K"])
    axes = ("ROLL", "PITCH", "YAW")

    def per_axis(suffix: str, scaled: bool) -> Vec3:
        return tuple(v[f"MC_{a}RATE_{suffix}"] * (k[i] if scaled else 1.0)
                     for i, a in enumerate(axes))  # type: ignore[return-value]

    rate = RateGains(p=per_axis("P", True), i=per_axis("I", True), d=per_axis("D", True),
                     ff=per_axis("FF", False),
                     int_lim=(v["MC_RR_INT_LIM"], v["MC_PR_INT_LIM"], v["MC_YR_INT_LIM"]),
                     dgyro_cutoff_hz=v["IMU_DGYRO_CUTOFF"])
    att = AttitudeGains(p=(v["MC_ROLL_P"], v["MC_PITCH_P"], v["MC_YAW_P"]),
                        yaw_weight=v["MC_YAW_WEIGHT"],
                        rate_max_frd_rad_s=(rad(v["MC_ROLLRATE_MAX"]), rad(v["MC_PITCHRATE_MAX"]),
                                            rad(v["MC_YAWRATE_MAX"])))
    xy_p, z_p = v["MPC_XY_P"], v["MPC_Z_P"]
    pos = PositionGains(
        pos_p=(xy_p, xy_p, z_p),
        vel_p=(v["MPC_XY_VEL_P_ACC"],) * 2 + (v["MPC_Z_VEL_P_ACC"],),
        vel_i=(v["MPC_XY_VEL_I_ACC"],) * 2 + (v["MPC_Z_VEL_I_ACC"],),
        vel_d=(v["MPC_XY_VEL_D_ACC"],) * 2 + (v["MPC_Z_VEL_D_ACC"],),
        vel_max_xy_m_s=v["MPC_XY_VEL_MAX"], vel_max_up_m_s=v["MPC_Z_VEL_MAX_UP"],
        vel_max_dn_m_s=v["MPC_Z_VEL_MAX_DN"], tilt_max_rad=rad(v["MPC_TILTMAX_AIR"]),
        thr_hover=v["MPC_THR_HOVER"], thr_min=v["MPC_THR_MIN"], thr_max=v["MPC_THR_MAX"],
        thr_xy_margin=v["MPC_THR_XY_MARG"])
    return ControlGains(rate, att, pos, v["MOT_IDLE"], v["MPC_VELD_LP"])


def _clamp_dt(dt_s: float, lo: float, hi: float) -> float:
    if not (dt_s == dt_s) or dt_s == math.inf:
        return hi if dt_s == math.inf else lo
    return lo if dt_s < lo else (hi if dt_s > hi else dt_s)


def _finite_or(v: float, fallback: float) -> float:
    return v if v - v == 0.0 else fallback


class Cascade:
    """Holds the four laws and runs them; pure (no I/O, no clock: time comes in as dt)."""

    def __init__(self, mixer: Mixer, gains: ControlGains, position_period_s: float = 0.02,
                 backend: str | None = None) -> None:
        """backend: "c" or "python" for the attitude/rate/mixer tick (None = BACKEND)."""
        self.mixer = mixer
        self.rate = RateController(gains.rate)
        self.attitude = AttitudeController(gains.attitude)
        self.position = PositionController(gains.position)
        self.position_period_s = position_period_s
        self._gains = gains
        mixer.idle = gains.motor_idle
        self.backend = BACKEND if backend is None else backend
        if self.backend not in BACKENDS:
            raise ValueError(f"backend {self.backend!r} not available (have {BACKENDS})")
        self._out = array("d", [0.0] * _OUT_LEN)
        # The tick holds views of the laws' buffers: rate, attitude and mixer are not to be
        # replaced on a live Cascade (their set_gains / reset / idle setter are the interface).
        self._tick = None if self.backend == "python" else _fastctl.Tick(
            self.attitude._pack, self.rate._gpack, self.rate._state, mixer._pack, self._out)
        self._tick_q_sp: Quat = _NAN4
        self._tick_pos_out: PositionOutput | None = None
        self.reset()

    @classmethod
    def for_airframe(cls, airframe, values: Mapping[str, float] | None = None,
                     position_period_s: float = 0.02, backend: str | None = None) -> "Cascade":
        """Cascade for an Airframe: PX4 defaults < airframe [params] < values (e.g. PARAM_SET)."""
        merged = dict(airframe.params)
        merged.update(values or {})
        gains = gains_from_params(merged)
        return cls(Mixer.from_airframe(airframe, gains.motor_idle), gains, position_period_s,
                   backend)

    @property
    def gains(self) -> ControlGains:
        return self._gains

    def set_gains(self, gains: ControlGains) -> None:
        """Apply new gains (e.g. after PARAM_SET) without resetting integrators."""
        self._gains = gains
        self.rate.set_gains(gains.rate)
        self.attitude.set_gains(gains.attitude)
        self.position.set_gains(gains.position)
        self.mixer.idle = gains.motor_idle

    def reset(self) -> None:
        """Reset every integrator and filter (disarm, MAV_CMD_USER_1 reset, mode change)."""
        self.rate.reset()
        self.attitude.reset()
        self.position.reset()
        self._pos_accum_s = math.inf   # first update_position evaluates at once
        self._prev_vel: Vec3 | None = None
        self._vel_dot = [0.0, 0.0, 0.0]
        self._held_q: Quat = (1.0, 0.0, 0.0, 0.0)
        self._held_thrust = 0.0
        self._held_yawspeed = 0.0
        self._pos_out: PositionOutput | None = None
        self._status: CascadeStatus | None = CascadeStatus(
            None, (1.0, 0.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), None)

    @property
    def status(self) -> CascadeStatus:
        """Intermediate setpoints of the last update (built on first read after a C tick)."""
        st = self._status
        if st is None:
            o = self._out
            mix = MixerOutput((o[7], o[8], o[9], o[10]),
                              (o[11] != 0.0, o[12] != 0.0, o[13] != 0.0),
                              (o[14] != 0.0, o[15] != 0.0, o[16] != 0.0),
                              (o[17], o[18], o[19]), o[20])
            st = self._status = CascadeStatus(self._tick_pos_out, self._tick_q_sp, o[0],
                                              (o[1], o[2], o[3]), (o[4], o[5], o[6]), mix)
        return st

    @property
    def attitude_target(self) -> tuple[Quat, float]:
        """(q_sp_wxyz, thrust_norm) of the last update: status' two fields, without building it."""
        st = self._status
        if st is None:
            return self._tick_q_sp, self._out[0]
        return st.q_sp_wxyz, st.thrust_norm

    # -- entry points ------------------------------------------------------------------------

    def update_position(self, pos_sp_ned_m: Vec3, vel_sp_ned_m_s: Vec3, acc_sp_ned_m_s2: Vec3,
                        yaw_sp_rad: float, yawspeed_sp_rad_s: float, state: VehicleState,
                        dt_s: float, landed: bool = False) -> MotorCommand:
        """Position/velocity/acceleration setpoints (NED, NaN = uncontrolled) -> motors."""
        dt = _clamp_dt(dt_s, RATE_DT_MIN_S, RATE_DT_MAX_S)
        self._pos_accum_s += dt
        if self._pos_accum_s >= self.position_period_s - 1e-9:
            pdt = _clamp_dt(self._pos_accum_s, POS_DT_MIN_S, POS_DT_MAX_S)
            self._pos_accum_s = 0.0
            self._run_position(pos_sp_ned_m, vel_sp_ned_m_s, acc_sp_ned_m_s2, yaw_sp_rad,
                               yawspeed_sp_rad_s, state, pdt)
        return self._attitude_and_rates(self._held_q, self._held_thrust, self._held_yawspeed,
                                        state, dt, landed, self._pos_out)

    def update_attitude(self, q_sp_wxyz: Quat, thrust_norm: float, yaw_rate_ff_rad_s: float,
                        state: VehicleState, dt_s: float, landed: bool = False) -> MotorCommand:
        """Attitude setpoint (FRD -> NED) + collective thrust in [0, 1] -> motors."""
        self._pos_accum_s = math.inf   # a later position setpoint re-evaluates at once
        dt = _clamp_dt(dt_s, RATE_DT_MIN_S, RATE_DT_MAX_S)
        return self._attitude_and_rates(q_sp_wxyz, thrust_norm, yaw_rate_ff_rad_s, state, dt,
                                        landed, None)

    def update_rates(self, rates_sp_frd_rad_s: Vec3, thrust_norm: float, state: VehicleState,
                     dt_s: float, landed: bool = False) -> MotorCommand:
        """Body-rate setpoint (FRD, rad/s) + collective thrust in [0, 1] -> motors."""
        self._pos_accum_s = math.inf
        dt = _clamp_dt(dt_s, RATE_DT_MIN_S, RATE_DT_MAX_S)
        tick = self._tick
        if tick is not None:
            self._status = None
            self._tick_q_sp, self._tick_pos_out = _NAN4, None
            return tick.rates(rates_sp_frd_rad_s, thrust_norm, state.omega_frd_rad_s, dt, landed)
        return self._rates(rates_sp_frd_rad_s, thrust_norm, state, dt, landed, None, _NAN4)

    def update_torque(self, torque_norm_frd: Vec3, thrust_norm: float) -> MotorCommand:
        """Torque mode (SET_ACTUATOR_CONTROL_TARGET): normalised torque + thrust -> motors."""
        self._pos_accum_s = math.inf
        out = self.mixer.mix(thrust_norm, torque_norm_frd)
        self._status = CascadeStatus(None, _NAN4, out.thrust_allocated_norm, _NAN3,
                                     torque_norm_frd, out)  # type: ignore[arg-type]
        return _safe(out.motor_cmd, self.mixer.idle)

    # -- internals -------------------------------------------------------------------------

    def _velocity_derivative(self, vel: Vec3, dt: float) -> Vec3:
        prev = self._prev_vel
        fc = self._gains.veld_lp_hz
        alpha = 1.0 if fc <= 0.0 else 1.0 - math.exp(-2.0 * math.pi * fc * dt)
        vd = self._vel_dot
        if prev is not None:
            for i in range(3):
                raw = (vel[i] - prev[i]) / dt
                if raw - raw == 0.0:
                    vd[i] += alpha * (raw - vd[i])
        self._prev_vel = vel
        return (vd[0], vd[1], vd[2])

    def _run_position(self, pos_sp: Vec3, vel_sp: Vec3, acc_sp: Vec3, yaw_sp: float,
                      yawspeed_sp: float, state: VehicleState, dt: float) -> None:
        vel = state.vel_ned_m_s
        vdot = self._velocity_derivative(vel, dt)
        yaw = yaw_of(state.q_wxyz)
        args = (state.pos_ned_m, vel, vdot, _finite_or(yaw, 0.0))
        out = self.position.update(*args, pos_sp, vel_sp, acc_sp, yaw_sp, yawspeed_sp, dt)
        if not out.valid:
            out = self.position.update(*args, *_failsafe_setpoint(vel), math.nan, 0.0, dt)
        if out.valid:
            self._held_q, self._held_thrust = out.q_sp_wxyz, out.thrust_norm
            self._held_yawspeed = out.yawspeed_sp_rad_s
        else:
            # Not even the failsafe is computable (state not finite): level, just below hover.
            self._held_q, self._held_thrust = (1.0, 0.0, 0.0, 0.0), 0.9 * self.position.hover_thrust
            self._held_yawspeed = 0.0
        self._pos_out = out

    def _attitude_and_rates(self, q_sp: Quat, thrust_norm: float, yaw_ff: float,
                            state: VehicleState, dt: float, landed: bool,
                            pos_out: PositionOutput | None) -> MotorCommand:
        tick = self._tick
        if tick is not None:
            self._status = None
            self._tick_q_sp, self._tick_pos_out = q_sp, pos_out
            return tick.attitude(q_sp, thrust_norm, yaw_ff, state.q_wxyz, state.omega_frd_rad_s,
                                 dt, landed)
        rates_sp = self.attitude.update(q_sp, state.q_wxyz, yaw_ff)
        return self._rates(rates_sp, thrust_norm, state, dt, landed, pos_out, q_sp)

    def _rates(self, rates_sp: Vec3, thrust_norm: float, state: VehicleState, dt: float,
               landed: bool, pos_out: PositionOutput | None, q_sp: Quat) -> MotorCommand:
        rates_sp = tuple(_finite_or(r, 0.0) for r in rates_sp)  # type: ignore[assignment]
        torque = self.rate.update(rates_sp, state.omega_frd_rad_s, dt, landed)
        torque = tuple(_finite_or(t, 0.0) for t in torque)  # type: ignore[assignment]
        thrust = min(1.0, max(0.0, _finite_or(thrust_norm, 0.0)))
        out = self.mixer.mix(thrust, torque)
        self.rate.set_saturation(out.saturation_positive, out.saturation_negative)
        self._status = CascadeStatus(pos_out, q_sp, thrust, rates_sp, torque, out)
        return _safe(out.motor_cmd, self.mixer.idle)


def _failsafe_setpoint(vel: Vec3) -> tuple[Vec3, Vec3, Vec3]:
    """PX4 mc_pos_control failsafe: stop horizontally and vertically if the velocity is known,
    otherwise hold zero horizontal acceleration and sink gently (0.3 m/s^2 down)."""
    nan = math.nan
    vxy_ok = vel[0] - vel[0] == 0.0 and vel[1] - vel[1] == 0.0
    vz_ok = vel[2] - vel[2] == 0.0
    vsp = (0.0 if vxy_ok else nan, 0.0 if vxy_ok else nan, 0.0 if vz_ok else nan)
    asp = (nan if vxy_ok else 0.0, nan if vxy_ok else 0.0, nan if vz_ok else 0.3)
    return (nan, nan, nan), vsp, asp


def _safe(cmd: MotorCommand, idle: float) -> MotorCommand:
    """Last line of defence: a motor command is always four finite numbers in [0, 1]."""
    return tuple(idle if not (c - c == 0.0) else (0.0 if c < 0.0 else (1.0 if c > 1.0 else c))
                 for c in cmd)  # type: ignore[return-value]


__all__ = ["BACKEND", "BACKENDS", "Cascade", "CascadeStatus", "ControlGains", "gains_from_params", "G_M_S2",
           "RATE_DT_MIN_S", "RATE_DT_MAX_S", "POS_DT_MIN_S", "POS_DT_MAX_S"]
