"""Telemetry streams: PX4's default message set and rates per link, and the message builders.

Rates are PX4's defaults for the onboard (API) and normal (GCS) link modes
(src/modules/mavlink/mavlink_main.cpp configure_streams_to_default); field conventions are PX4's
streams/*.hpp.

Streams are scheduled in simulated time. When the simulation runs faster than real time
(speed factor or lockstep) each default stream is also capped at its nominal rate in wall time,
so a 100x lockstep run does not flood a ground station; a rate asked for with
SET_MESSAGE_INTERVAL is honoured in simulated time (a recorder gets every sample it asked for),
and the lockstep ODOMETRY is sent separately.
"""
from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Callable

from pymavlink.dialects.v20 import common as mavlink

from mavcore import fastcodec as mavfast

from sitl_plant.firmware.setpoints import AttitudeSetpoint, TrajectorySetpoint
from mavcore.model.rotation import rotate_ned_to_frd
from mavcore.px4_mode import Mode
from mavcore import standard_modes
from mavcore.wire import MSG_ID_COMPONENT_METADATA, MSG_ID_CURRENT_MODE

if TYPE_CHECKING:
    from sitl_plant.simulator import Plant

# message id -> (API link Hz, GCS link Hz); 0 = not streamed by default.
DEFAULT_RATES_HZ: dict[int, tuple[float, float]] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: (1, 1),
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: (5, 1),
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: (1, 1),
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: (5, 5),
    mavlink.MAVLINK_MSG_ID_ATTITUDE: (100, 15),
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: (50, 10),
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: (30, 1),
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: (50, 5),
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: (0.5, 0.5),
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: (5, 1),
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: (0.5, 0.5),
    mavlink.MAVLINK_MSG_ID_ODOMETRY: (30, 0),
    mavlink.MAVLINK_MSG_ID_HIGHRES_IMU: (50, 0),
    mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET: (10, 2),
    mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: (10, 1),
    mavlink.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS: (10, 0),
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: (10, 1),
    mavlink.MAVLINK_MSG_ID_VFR_HUD: (4, 4),
    mavlink.MAVLINK_MSG_ID_TIMESYNC: (10, 0),
    mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT: (1, 1),  # the RX_REJECT counter
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: (1, 1),  # PX4's mission manager, 1 Hz per link
    MSG_ID_CURRENT_MODE: (0.5, 0.5),                 # PX4 mavlink_main.cpp, every link
}

# AUTOPILOT_VERSION: only what is implemented.
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mavlink.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION
                | mavlink.MAV_PROTOCOL_CAPABILITY_FTP   # firmware/ftp.py
                | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                # the mission protocol, int and float, and the fence and rally lists
                # (sitl_plant/firmware/mission_protocol.py)
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
FLIGHT_SW_VERSION = (1 << 24) | (16 << 16) | (0 << 8) | 255   # reported as PX4 v1.16.0
SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
           | mavlink.MAV_SYS_STATUS_SENSOR_GPS)
PREARM_CHECK = mavlink.MAV_SYS_STATUS_PREARM_CHECK
INT16_MAX = 32767
UINT16_MAX = 65535


class StreamSet:
    """Per-link stream schedule: interval in µs of sim time per message id."""

    def __init__(self, api_link: bool):
        col = 0 if api_link else 1
        self.interval_us: dict[int, int] = {
            mid: int(1e6 / hz[col]) for mid, hz in DEFAULT_RATES_HZ.items() if hz[col] > 0}
        self.defaults = dict(self.interval_us)
        self.next_sim_us: dict[int, int] = {mid: 0 for mid in self.interval_us}
        self.next_wall_s: dict[int, float] = {mid: 0.0 for mid in self.interval_us}
        self._next_min_us = 0            # due() returns [] at once before this sim time ...
        self._next_wall_gate_s = 0.0     # ... and this wall time (streams held by the cap)
        self._gate_cap = False
        # Rates asked for by SET_MESSAGE_INTERVAL, and HEARTBEAT, are not capped in wall time:
        # PX4 in lockstep sends its heartbeat once per second of its own (simulated) clock,
        # and a client that asked for a rate records every sample of it.
        self.requested: set[int] = {mavlink.MAVLINK_MSG_ID_HEARTBEAT}

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL as PX4's MavlinkReceiver::set_message_interval
        (src/modules/mavlink/mavlink_receiver.cpp): HEARTBEAT is refused (it stays at 1 Hz
        whatever a client asks), as is a message we have no stream for; an interval below
        -1e-5 µs stops the stream, one within +-1e-5 µs restores the default rate, any other
        sets it (at most 1 kHz here). False (acked FAILED) when refused."""
        if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT or msg_id not in BUILDERS:
            return False
        if interval_us < -1e-5:
            self.interval_us.pop(msg_id, None)
            self.requested.discard(msg_id)
            return True
        if interval_us <= 1e-5:
            if msg_id in self.defaults:
                self.interval_us[msg_id] = self.defaults[msg_id]
            else:            # no default stream: the default rate is off
                self.interval_us.pop(msg_id, None)
            self.requested.discard(msg_id)
        else:
            self.interval_us[msg_id] = max(int(interval_us), 1000)
            self.requested.add(msg_id)
        self.next_sim_us.setdefault(msg_id, 0)
        self.next_wall_s.setdefault(msg_id, 0.0)
        self._next_min_us, self._next_wall_gate_s = 0, 0.0
        return True

    def restart_requested(self, sim_us: int) -> None:
        """The rates a client asked for (SET_MESSAGE_INTERVAL; HEARTBEAT aside) start again
        from sim_us, the plant's trial reset, their first sample one interval later: a
        recorder's samples then fall at the same times after every reset, whatever happened
        before it (a take-off at a wall-timed pace, other trials), so what it computes from
        them is repeatable. (Not at sim_us itself: whether the streams are looked at again
        before the next period depends on when the reset's command arrived.)"""
        for mid in self.requested:
            if mid != mavlink.MAVLINK_MSG_ID_HEARTBEAT and mid in self.interval_us:
                self.next_sim_us[mid] = sim_us + self.interval_us[mid]
        self._next_min_us, self._next_wall_gate_s = 0, 0.0

    def due(self, sim_us: int, wall_s: float, cap_wall: bool) -> list[int]:
        """Message ids to send now. A default stream is due once sim time reaches its next
        slot and, when cap_wall, also wall time (nominal rate in wall time); requested streams
        only wait for sim time."""
        if sim_us < self._next_min_us and wall_s < self._next_wall_gate_s and \
                cap_wall == self._gate_cap:   # the common case in lockstep: nothing due yet
            return []
        out = []
        requested, next_sim, next_wall = self.requested, self.next_sim_us, self.next_wall_s
        min_sim, min_wall = 1 << 62, math.inf
        for mid, interval in self.interval_us.items():
            ns = next_sim[mid]
            if sim_us >= ns:
                if not cap_wall or mid in requested or wall_s >= next_wall[mid]:
                    nxt = ns + interval  # keep the average rate exact
                    ns = next_sim[mid] = nxt if nxt > sim_us else sim_us + interval
                    next_wall[mid] = wall_s + interval * 0.9e-6
                    out.append(mid)
                else:   # due in sim time, held back by the wall-time cap: gate on wall time
                    min_wall = min(min_wall, next_wall[mid])
                    continue
            if ns < min_sim:
                min_sim = ns
        self._next_min_us, self._next_wall_gate_s, self._gate_cap = min_sim, min_wall, cap_wall
        return out


# ---- builders: (plant, mav) -> message ------------------------------------------------------
def _heartbeat(p: "Plant", mav):
    c = p.commander
    base = c.mode.base_mode(c.armed)
    if c.mode is Mode.OFFBOARD and not isinstance(p.offboard_sp, (AttitudeSetpoint,
                                                                  TrajectorySetpoint)):
        # rates-only (or torque) offboard: attitude not controlled (HEARTBEAT.hpp)
        base &= ~mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
    return mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4,
                                base, c.mode.custom_mode,
                                c.system_status(p.view()), 3)


def _sys_status(p: "Plant", mav):
    healthy = SENSORS & ~p.failed_sensor_bits
    view = p.view()
    if not p.commander.arming_problem(view) or p.commander.armed:
        healthy |= PREARM_CHECK
    b = p.battery
    return mav.sys_status_encode(SENSORS | PREARM_CHECK, SENSORS | PREARM_CHECK, healthy,
                                 int(min(1000, p.load_permille)), int(b.voltage_v * 1000),
                                 int(b.current_a * 100), int(b.remaining * 100), 0,
                                 min(p.rx_rejected, UINT16_MAX), 0, 0, 0, 0)


def _system_time(p: "Plant", mav):
    return mav.system_time_encode(int(time.time() * 1e6), p.time_boot_ms)


def _gps_raw_int(p: "Plant", mav):
    lat, lon, alt_mm = p.geo.to_global(p.est.pos_ned_m)
    v = p.est.vel_ned_m_s
    gs = math.hypot(v[0], v[1])
    cog = int(math.degrees(math.atan2(v[1], v[0])) % 360 * 100) if gs > 0.1 else UINT16_MAX
    fix = mavlink.GPS_FIX_TYPE_NO_GPS if p.gps_failed else mavlink.GPS_FIX_TYPE_3D_FIX
    return mav.gps_raw_int_encode(p.time_usec, fix, lat, lon, alt_mm, 80, 120, int(gs * 100),
                                  cog, 0 if p.gps_failed else 14)


_ATTITUDE = mavlink.MAVLink_attitude_message
_LOCAL_POSITION_NED = mavlink.MAVLink_local_position_ned_message


def _attitude(p: "Plant", mav):
    r, pi, y = p.euler_rad
    w = p.est.omega_frd_rad_s
    # FastMessage: packed as attitude_encode(...) would be (a GCS records this at 50 Hz)
    return mavfast.FastMessage(_ATTITUDE, (p.time_boot_ms, r, pi, y, w[0], w[1], w[2]))


def _attitude_quaternion(p: "Plant", mav):
    q, w = p.est.q_wxyz, p.est.omega_frd_rad_s
    return mav.attitude_quaternion_encode(p.time_boot_ms, q[0], q[1], q[2], q[3],
                                          w[0], w[1], w[2])


def _local_position_ned(p: "Plant", mav):
    x, v = p.est.pos_ned_m, p.est.vel_ned_m_s
    return mavfast.FastMessage(_LOCAL_POSITION_NED,
                               (p.time_boot_ms, x[0], x[1], x[2], v[0], v[1], v[2]))


def _global_position_int(p: "Plant", mav):
    lat, lon, alt_mm = p.geo.to_global(p.est.pos_ned_m)
    v = p.est.vel_ned_m_s
    hdg = int(math.degrees(p.euler_rad[2]) % 360 * 100)
    return mav.global_position_int_encode(p.time_boot_ms, lat, lon, alt_mm,
                                          int((p.missions.runner.home_ned[2] -  # above home
                                               p.est.pos_ned_m[2]) * 1000), int(v[0] * 100),
                                          int(v[1] * 100), int(v[2] * 100), hdg)


def _home_position(p: "Plant", mav):
    return p.missions.home_message(mav)     # DO_SET_HOME moves it (sitl_plant/mission_system.py)


def _extended_sys_state(p: "Plant", mav):
    c = p.commander
    if p.landed:
        landed = mavlink.MAV_LANDED_STATE_ON_GROUND
    elif c.mode is Mode.AUTO_TAKEOFF:
        landed = mavlink.MAV_LANDED_STATE_TAKEOFF
    elif c.mode is Mode.AUTO_LAND or (c.mode is Mode.AUTO_RTL and p.navigator.rtl_phase
                                      == "land"):
        landed = mavlink.MAV_LANDED_STATE_LANDING
    else:
        landed = mavlink.MAV_LANDED_STATE_IN_AIR
    return mav.extended_sys_state_encode(mavlink.MAV_VTOL_STATE_UNDEFINED, landed)


def _battery_status(p: "Plant", mav):
    b = p.battery
    volts = [int(b.voltage_v * 1000)] + [UINT16_MAX] * 9
    return mav.battery_status_encode(0, mavlink.MAV_BATTERY_FUNCTION_ALL,
                                     mavlink.MAV_BATTERY_TYPE_LIPO, INT16_MAX, volts,
                                     int(b.current_a * 100), int(b.consumed_mah), -1,
                                     int(b.remaining * 100))


_ODOM_TEMPLATE = mavfast.odometry_template(mavlink.MAV_FRAME_LOCAL_NED,
                                           mavlink.MAV_FRAME_BODY_FRD, 100)


def odometry(p: "Plant", mav):
    """ODOMETRY as PX4 streams it: pose in LOCAL_NED, velocity and rates in BODY_FRD,
    covariances unknown, quality 100 (also the lockstep state message). Packed by mavfast,
    byte for byte as pymavlink's odometry_encode would (tests/test_mavfast.py)."""
    s = p.est
    q = s.q_wxyz
    v = rotate_ned_to_frd(q, s.vel_ned_m_s)
    return mavfast.OdometryMessage(_ODOM_TEMPLATE, (p.sim_us, *s.pos_ned_m, *q, *v,
                                                    *s.omega_frd_rad_s))


def odometry_frame(p: "Plant", mav) -> bytes:
    """odometry(p, mav) packed (the lockstep sends one every period)."""
    return odometry(p, mav).pack(mav)


def _highres_imu(p: "Plant", mav):
    a, w = p.specific_force_frd, p.est.omega_frd_rad_s
    alt = p.geo.alt_mm * 1e-3 - p.est.pos_ned_m[2]
    pressure_hpa = 1013.25 * (1.0 - 2.25577e-5 * alt) ** 5.25588
    return mav.highres_imu_encode(p.time_usec, a[0], a[1], a[2], w[0], w[1], w[2],
                                  0.21, 0.0, 0.42, pressure_hpa, 0.0, alt, 25.0, 0x1FFF)


def _attitude_target(p: "Plant", mav):
    q, thrust = p.attitude_target
    return mav.attitude_target_encode(p.time_boot_ms, 0, q, 0.0, 0.0, 0.0, thrust)


def _position_target(p: "Plant", mav):
    sp = p.trajectory_target
    x, v, a = sp.pos_ned_m, sp.vel_ned_m_s, sp.acc_ned_m_s2
    return mav.position_target_local_ned_encode(p.time_boot_ms, mavlink.MAV_FRAME_LOCAL_NED, 0,
                                                *x, *v, *a, sp.yaw_rad, sp.yawspeed_rad_s)


def _actuator_output_status(p: "Plant", mav):
    u = list(p.motor_cmd) + [0.0] * 28
    return mav.actuator_output_status_encode(p.time_usec, 4, u)


def _servo_output_raw(p: "Plant", mav):
    pwm = [int(1000 + 1000 * u) if p.commander.armed else 900 for u in p.motor_cmd]
    return mav.servo_output_raw_encode(p.time_usec & 0xFFFFFFFF, 0, *pwm, 0, 0, 0, 0)


def _vfr_hud(p: "Plant", mav):
    v = p.est.vel_ned_m_s
    gs = math.hypot(v[0], v[1])
    throttle = int(100 * sum(p.motor_cmd) / 4)
    return mav.vfr_hud_encode(gs, gs, int(math.degrees(p.euler_rad[2]) % 360), throttle,
                              p.geo.alt_mm * 1e-3 - p.est.pos_ned_m[2], -v[2])


def _timesync(p: "Plant", mav):
    return mav.timesync_encode(0, p.time_usec * 1000)


def _named_value_int(p: "Plant", mav):
    return mav.named_value_int_encode(p.time_boot_ms, b"RX_REJECT", p.rx_rejected)


def _autopilot_version(p: "Plant", mav):
    return mav.autopilot_version_encode(CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8,
                                        [0] * 8, [0] * 8, 0x26ac, 0x11,
                                        0x5349544c00000000 + p.sysid)


def _component_metadata(p: "Plant", mav):
    """COMPONENT_METADATA as PX4's (streams/COMPONENT_METADATA.hpp): the general metadata file
    on the vehicle's FTP and its CRC."""
    from mavcore.component_metadata import MAVLink_component_metadata_message, file_crc
    from sitl_plant.firmware.ftp import GENERAL_METADATA
    data = p.files.ftp.metadata_file(GENERAL_METADATA)
    return MAVLink_component_metadata_message(p.time_boot_ms, file_crc(data),
                                              "mftp://" + GENERAL_METADATA)


# Sent only when asked for (MAV_CMD_REQUEST_MESSAGE), never streamed: PX4's get_size() 0, so
# SET_MESSAGE_INTERVAL of them is refused as for any message without a stream.
ON_REQUEST: dict[int, Callable] = {MSG_ID_COMPONENT_METADATA: _component_metadata}

BUILDERS: dict[int, Callable] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: _heartbeat,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: _sys_status,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: _system_time,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: _gps_raw_int,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: _attitude,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: _attitude_quaternion,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: _local_position_ned,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: _global_position_int,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: _home_position,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: _extended_sys_state,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: _battery_status,
    mavlink.MAVLINK_MSG_ID_ODOMETRY: odometry,
    mavlink.MAVLINK_MSG_ID_HIGHRES_IMU: _highres_imu,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET: _attitude_target,
    mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: _position_target,
    mavlink.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS: _actuator_output_status,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: _servo_output_raw,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: _vfr_hud,
    mavlink.MAVLINK_MSG_ID_TIMESYNC: _timesync,
    mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT: _named_value_int,
    mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION: _autopilot_version,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: lambda p, mav: p.missions.current_message(mav),
    MSG_ID_CURRENT_MODE: lambda p, mav: standard_modes.current_mode(
        p.commander.mode, p.commander.intended_mode),
}
