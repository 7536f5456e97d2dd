"""Manual input and the manual modes' setpoints, as PX4's manual_control module and its flight
tasks (pure: no I/O).

Input: MANUAL_CONTROL (a joystick: QGroundControl, MAVSDK's ManualControl plugin, `gcs fly`)
and RC_CHANNELS_OVERRIDE (an RC transmitter over MAVLink: MAVProxy's `rc`), scaled as PX4's
src/modules/mavlink/mavlink_receiver.cpp (handle_message_manual_control: pitch = x / 1000,
roll = y / 1000, throttle = z / 1000 * 2 - 1, yaw = r / 1000) and src/modules/sensors/rc_update
(RC_MAP_*, RCn_MIN/MAX/TRIM/REV/DZ; throttle from MIN to MAX). COM_RC_IN_MODE picks which
source counts (0 RC only, 1 MAVLink joystick only, 2 and 3 either, 4 none).

Sticks are PX4's manual_control_setpoint: roll, pitch, yaw in -1..1 (pitch > 0 stick forward,
roll > 0 right, yaw > 0 clockwise), throttle -1..1 (-1 stick down).

Setpoints per mode (src/modules/flight_mode_manager/tasks/ManualPosition, ManualAltitude,
Utility/StickYaw, src/modules/mc_att_control (stabilized) and mc_rate_control (acro)):
- POSCTL: sticks command a velocity in the heading frame (MPC_VEL_MANUAL, MPC_Z_VEL_MAX_UP/DN,
  with MPC_HOLD_DZ and the expo MPC_XY_MAN_EXPO / MPC_Z_MAN_EXPO); centred sticks brake and
  hold the position and altitude;
- ALTCTL: the throttle commands the climb rate as in POSCTL (centred: hold altitude), roll and
  pitch a tilt (as an acceleration of g tan(MPC_MAN_TILT_MAX) at full stick);
- STABILIZED and MANUAL (the same on a multicopter): roll and pitch a tilt up to
  MPC_MAN_TILT_MAX, the throttle the collective thrust through PX4's hover-rescaled curve
  (MPC_MANTHR_MIN, MPC_THR_HOVER, MPC_THR_MAX);
- ACRO: body rates with super expo (MC_ACRO_*_MAX, MC_ACRO_EXPO*, MC_ACRO_SUPEXPO*), the
  throttle straight to thrust.
The yaw stick is a yaw rate (MPC_MAN_Y_MAX, MPC_YAW_EXPO) in every mode but ACRO.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from mavcore.model.airframe import GRAVITY_M_S2
from mavcore.model.rotation import q_from_euler, yaw_of
from mavcore.model.state import VehicleState
from mavcore.px4_mode import Mode
from sitl_plant.firmware.setpoints import NAN, AttitudeSetpoint, RatesSetpoint, \
    TrajectorySetpoint

SOURCE_MAVLINK = "MANUAL_CONTROL"
SOURCE_RC = "RC_CHANNELS_OVERRIDE"
THROTTLE_LOW = -0.8          # PX4 Commander: _is_throttle_low
THROTTLE_ABOVE_CENTER = 0.2  # PX4 Commander: _is_throttle_above_center
LOCK_SPEED_M_S = 0.3         # braking: below this speed the position is locked


class ManualInput(NamedTuple):
    """PX4's manual_control_setpoint: sticks in -1..1, throttle -1 (down) .. 1 (up)."""

    roll: float = 0.0
    pitch: float = 0.0
    throttle: float = -1.0
    yaw: float = 0.0
    buttons: int = 0
    source: str = SOURCE_MAVLINK


def accepts(source: str, com_rc_in_mode: int) -> bool:
    """Whether COM_RC_IN_MODE takes input from source (PX4 manual_control's selector)."""
    if com_rc_in_mode == 0:
        return source == SOURCE_RC
    if com_rc_in_mode == 1:
        return source == SOURCE_MAVLINK
    return com_rc_in_mode in (2, 3)


def from_manual_control(x: float, y: float, z: float, r: float, buttons: int = 0) -> ManualInput:
    """MANUAL_CONTROL as PX4 scales it; ValueError for a field outside MAVLink's range."""
    for name, v, lo in (("x", x, -1000), ("y", y, -1000), ("z", z, -1000), ("r", r, -1000)):
        if not lo <= v <= 1000:
            raise ValueError(f"MANUAL_CONTROL.{name} = {v} outside -1000..1000")
    return ManualInput(roll=y / 1000.0, pitch=x / 1000.0,
                       throttle=max(-1.0, min(1.0, z / 1000.0 * 2.0 - 1.0)),
                       yaw=r / 1000.0, buttons=buttons, source=SOURCE_MAVLINK)


class RcChannels:
    """The latest RC_CHANNELS_OVERRIDE values per channel and their mapping to sticks."""

    def __init__(self) -> None:
        self.pulses_us: dict[int, int] = {}

    def override(self, values) -> bool:
        """Take the 18 channel values of one RC_CHANNELS_OVERRIDE; 0 and UINT16_MAX leave a
        channel as it was (MAVLink: "release" / "ignore"). True if any value was taken."""
        taken = False
        for i, v in enumerate(values, start=1):
            if v in (0, 65535):
                continue
            if not 800 <= v <= 2200:
                raise ValueError(f"RC_CHANNELS_OVERRIDE chan{i}_raw = {v} us outside "
                                 "800..2200")
            self.pulses_us[i] = int(v)
            taken = True
        return taken

    def sticks(self, params) -> ManualInput:
        def channel(name: str, throttle: bool = False) -> float:
            ch = int(params[name])
            if ch == 0:
                return -1.0 if throttle else 0.0
            lo, hi = params[f"RC{ch}_MIN"] if ch <= 8 else 1000.0, \
                params[f"RC{ch}_MAX"] if ch <= 8 else 2000.0
            trim = params[f"RC{ch}_TRIM"] if ch <= 8 else 1500.0
            rev = params[f"RC{ch}_REV"] if ch <= 8 else 1.0
            dz = params[f"RC{ch}_DZ"] if ch <= 8 else 10.0
            pulse = self.pulses_us.get(ch, lo if throttle else trim)
            if throttle:   # PX4 rc_update: the throttle from MIN to MAX -> -1..1
                v = (pulse - lo) / max(1.0, hi - lo) * 2.0 - 1.0
            elif pulse > trim + dz:
                v = (pulse - trim - dz) / max(1.0, hi - trim - dz)
            elif pulse < trim - dz:
                v = (pulse - trim + dz) / max(1.0, trim - dz - lo)
            else:
                v = 0.0
            return max(-1.0, min(1.0, v * rev))
        return ManualInput(roll=channel("RC_MAP_ROLL"), pitch=channel("RC_MAP_PITCH"),
                           throttle=channel("RC_MAP_THROTTLE", True), yaw=channel("RC_MAP_YAW"),
                           source=SOURCE_RC)


# ---- PX4's math (src/lib/mathlib/math/Functions.hpp) -------------------------------------
def deadzone(v: float, dz: float) -> float:
    if abs(v) <= dz:
        return 0.0
    return (v - math.copysign(dz, v)) / (1.0 - dz) if dz < 1.0 else 0.0


def expo(v: float, e: float) -> float:
    v = max(-1.0, min(1.0, v))
    return (1.0 - e) * v + e * v * v * v


def expo_deadzone(v: float, e: float, dz: float) -> float:
    return expo(deadzone(v, dz), e)


def superexpo(v: float, e: float, g: float) -> float:
    v = max(-1.0, min(1.0, v))
    return expo(v, e) * (1.0 - g) / (1.0 - abs(v) * g)


def throttle_curve(throttle: float, p, hover: float) -> float:
    """Stabilized thrust from the throttle stick (PX4 MPC_THR_CURVE 0: rescale to hover):
    stick down MPC_MANTHR_MIN, centred the hover thrust, up MPC_THR_MAX."""
    t = (max(-1.0, min(1.0, throttle)) + 1.0) * 0.5
    lo, hi = p["MPC_MANTHR_MIN"], p["MPC_THR_MAX"]
    if t < 0.5:
        return lo + (hover - lo) * t * 2.0
    return hover + (hi - hover) * (t - 0.5) * 2.0


def yaw_rate(inp: ManualInput, p) -> float:
    """The yaw stick as a yaw rate (rad/s; PX4 StickYaw: MPC_MAN_Y_MAX, MPC_YAW_EXPO)."""
    return expo_deadzone(inp.yaw, p["MPC_YAW_EXPO"], p["MPC_HOLD_DZ"]) * \
        math.radians(p["MPC_MAN_Y_MAX"])


class ManualFlight:
    """The setpoints of POSCTL, ALTCTL, STABILIZED, MANUAL and ACRO from the sticks."""

    def __init__(self, params):
        self.params = params
        self.yaw_sp = 0.0
        self.pos_lock: tuple[float, float] | None = None
        self.alt_lock: float | None = None

    def enter(self, state: VehicleState) -> None:
        self.yaw_sp = yaw_of(state.q_wxyz)
        self.pos_lock = (state.pos_ned_m[0], state.pos_ned_m[1])
        self.alt_lock = state.pos_ned_m[2]

    def _yaw(self, inp: ManualInput, dt_s: float) -> float:
        rate = yaw_rate(inp, self.params)
        self.yaw_sp = math.remainder(self.yaw_sp + rate * dt_s, math.tau)
        return rate

    def _climb(self, inp: ManualInput, state: VehicleState) -> tuple[float, float]:
        """(down position or NaN, down velocity or NaN) from the throttle stick."""
        p = self.params
        t = expo_deadzone(inp.throttle, p["MPC_Z_MAN_EXPO"], p["MPC_HOLD_DZ"])
        if t != 0.0:
            self.alt_lock = None
            return NAN, -t * (p["MPC_Z_VEL_MAX_UP"] if t > 0 else p["MPC_Z_VEL_MAX_DN"])
        if self.alt_lock is None:
            if abs(state.vel_ned_m_s[2]) > LOCK_SPEED_M_S:
                return NAN, 0.0
            self.alt_lock = state.pos_ned_m[2]
        return self.alt_lock, 0.0

    def setpoint(self, mode: Mode, inp: ManualInput, state: VehicleState, landed: bool,
                 dt_s: float, hover_thrust: float):
        p = self.params
        if mode is Mode.ACRO:
            g = p["MC_ACRO_SUPEXPO"], p["MC_ACRO_SUPEXPOY"]
            e = p["MC_ACRO_EXPO"], p["MC_ACRO_EXPO_Y"]
            rates = (superexpo(inp.roll, e[0], g[0]) * math.radians(p["MC_ACRO_R_MAX"]),
                     -superexpo(inp.pitch, e[0], g[0]) * math.radians(p["MC_ACRO_P_MAX"]),
                     superexpo(inp.yaw, e[1], g[1]) * math.radians(p["MC_ACRO_Y_MAX"]))
            if landed and inp.throttle <= THROTTLE_LOW:
                return None
            return RatesSetpoint(rates, (inp.throttle + 1.0) * 0.5)
        yawspeed = self._yaw(inp, dt_s)
        if mode in (Mode.STABILIZED, Mode.MANUAL):
            tilt = math.radians(p["MPC_MAN_TILT_MAX"])
            thrust = throttle_curve(inp.throttle, p, hover_thrust)
            if landed and inp.throttle <= THROTTLE_LOW:
                self.yaw_sp = yaw_of(state.q_wxyz)
                return None
            q = q_from_euler(inp.roll * tilt, -inp.pitch * tilt, self.yaw_sp)
            return AttitudeSetpoint(q, thrust, yawspeed)
        down, vd = self._climb(inp, state)
        if landed and not vd < 0.0:     # on the ground until the throttle asks to climb
            self.enter(state)
            return None
        c, s = math.cos(self.yaw_sp), math.sin(self.yaw_sp)
        if mode is Mode.ALTCTL:
            k = GRAVITY_M_S2 * math.tan(math.radians(p["MPC_MAN_TILT_MAX"]))
            fx = expo_deadzone(inp.pitch, p["MPC_XY_MAN_EXPO"], p["MPC_HOLD_DZ"]) * k
            fy = expo_deadzone(inp.roll, p["MPC_XY_MAN_EXPO"], p["MPC_HOLD_DZ"]) * k
            acc = (c * fx - s * fy, s * fx + c * fy, NAN)
            return TrajectorySetpoint((NAN, NAN, down), (NAN, NAN, vd), acc, self.yaw_sp,
                                      yawspeed)
        # POSCTL
        vmax = p["MPC_VEL_MANUAL"]
        fx = expo_deadzone(inp.pitch, p["MPC_XY_MAN_EXPO"], p["MPC_HOLD_DZ"]) * vmax
        fy = expo_deadzone(inp.roll, p["MPC_XY_MAN_EXPO"], p["MPC_HOLD_DZ"]) * vmax
        if fx or fy:
            self.pos_lock = None
            vel = (c * fx - s * fy, s * fx + c * fy)
            return TrajectorySetpoint((NAN, NAN, down), (vel[0], vel[1], vd), yaw_rad=self.yaw_sp,
                                      yawspeed_rad_s=yawspeed)
        if self.pos_lock is None:   # centred: brake, then hold where the vehicle stopped
            v = state.vel_ned_m_s
            if math.hypot(v[0], v[1]) > LOCK_SPEED_M_S:
                return TrajectorySetpoint((NAN, NAN, down), (0.0, 0.0, vd), yaw_rad=self.yaw_sp,
                                          yawspeed_rad_s=yawspeed)
            self.pos_lock = (state.pos_ned_m[0], state.pos_ned_m[1])
        return TrajectorySetpoint((self.pos_lock[0], self.pos_lock[1], down), (0.0, 0.0, vd),
                                  yaw_rad=self.yaw_sp, yawspeed_rad_s=yawspeed)
