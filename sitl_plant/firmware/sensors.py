"""Sensor and actuator faults: what the firmware (and every telemetry stream) measures.

Faults come from two places: a scenario's scheduled `[[fault]]` entries (times in scenario time,
e.g. seed 002's 0.2 rad roll bias at t = 10 s) and MAV_CMD_INJECT_FAILURE as PX4 handles it
(src/modules/simulation/simulator_mavlink/SimulatorMavlink.cpp, commander/failure_detector/
FailureInjector.cpp, battery_simulator/BatterySimulator.cpp). Pure: no I/O.

Each channel carries at most one fault: type "bias" (add value), "drift" (add value * time since
onset), "scale" (multiply by value), "stuck" (hold the value at onset, or `value` when given for
a scenario fault), or "off" (no data: NaN, which the firmware treats as a missing sensor).
Channels: roll, pitch, yaw (attitude estimate, rad), gyro_x/y/z (rad/s), accel_x/y/z (m/s^2),
pos_n/e/d (m), baro, gps (whole receiver), battery, motor_1..4 (command scale or off).

MAV_CMD_INJECT_FAILURE mapping (unit, type -> channels):
- GYRO/ACCEL: OFF -> off, STUCK -> stuck, WRONG -> bias of WRONG_GYRO_BIAS_RAD_S /
  WRONG_ACCEL_BIAS_M_S2 on each axis; OK clears.
- GPS: OFF -> no fix (no global/local position), WRONG -> position offset WRONG_GPS_OFFSET_M
  north; OK clears.
- MOTOR: OFF -> command 0, WRONG -> loss of effectiveness (command scaled by
  WRONG_MOTOR_SCALE), STUCK -> command held; instance 0 = all motors, N = motor N; OK clears.
- BATTERY (instance 0 only): OFF -> forced empty, OK clears.
Every other unit or type is UNSUPPORTED, as PX4 sends no ack for them.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from mavcore.model.rotation import q_from_euler, q_mul
from mavcore.model.state import VehicleState

WRONG_GYRO_BIAS_RAD_S = 0.2
WRONG_ACCEL_BIAS_M_S2 = 1.0
WRONG_GPS_OFFSET_M = 10.0
WRONG_MOTOR_SCALE = 0.5

UNIT_GYRO, UNIT_ACCEL, UNIT_GPS, UNIT_BATTERY, UNIT_MOTOR = 0, 1, 4, 100, 101
TYPE_OK, TYPE_OFF, TYPE_STUCK, TYPE_WRONG = 0, 1, 2, 4
NAN = math.nan


class ChannelFault(NamedTuple):
    type: str
    value: float
    since_s: float
    until_s: float = math.inf
    held: float = NAN        # the value at onset, for "stuck"


def _apply(f: ChannelFault | None, x: float, t: float) -> float:
    if f is None or not f.since_s <= t < f.until_s:
        return x
    kind = f.type
    if kind == "bias":
        return x + f.value
    if kind == "drift":
        return x + f.value * (t - f.since_s)
    if kind == "scale":
        return x * f.value
    if kind == "stuck":
        return f.held if math.isfinite(f.held) else f.value
    return NAN  # off


class SensorFaults:
    def __init__(self) -> None:
        self.channels: dict[str, ChannelFault] = {}
        self.scheduled: list = []     # scenario faults, applied as scenario time passes

    def schedule(self, faults, t0_s: float) -> None:
        """Scenario faults (sitl_plant.environment.Fault) relative to scenario start t0_s (s):
        replaces the pending schedule. Faults already started are not touched: a trial restart
        (ClosedLoop.restart) clears every channel first, injected and scheduled alike."""
        self.scheduled = [(t0_s + f.time_s, f) for f in faults]

    def update(self, t_s: float, truth: VehicleState) -> list[str]:
        """Start scheduled faults that are due; returns their descriptions."""
        started = []
        while self.scheduled and self.scheduled[0][0] <= t_s:
            onset, f = self.scheduled.pop(0)
            held = self._truth(f.channel, truth)
            self.channels[f.channel] = ChannelFault(f.type, f.value, onset,
                                                    onset + f.duration_s, held)
            started.append(f"{f.channel} {f.type} {f.value:g} {f.unit}")
        return started

    @property
    def active(self) -> bool:
        return bool(self.channels)

    def set(self, channel: str, kind: str, value: float, t_s: float, truth=None) -> None:
        held = self._truth(channel, truth) if truth is not None else NAN
        self.channels[channel] = ChannelFault(kind, value, t_s, math.inf, held)

    def clear(self, prefix: str) -> None:
        for key in [k for k in self.channels if k.startswith(prefix)]:
            del self.channels[key]

    @staticmethod
    def _truth(channel: str, s: VehicleState | None) -> float:
        if s is None:
            return NAN
        idx = {"gyro_x": 0, "gyro_y": 1, "gyro_z": 2}.get(channel)
        if idx is not None:
            return s.omega_frd_rad_s[idx]
        idx = {"pos_n": 0, "pos_e": 1, "pos_d": 2}.get(channel)
        if idx is not None:
            return s.pos_ned_m[idx]
        return NAN

    # ---- what the firmware sees --------------------------------------------------------------
    def measure(self, s: VehicleState, t: float) -> VehicleState:
        """The estimate the firmware uses and reports: truth with the active faults applied."""
        if not self.channels:
            return s
        c = self.channels.get
        if "gps" in self.channels and self.channels["gps"].type == "bias":
            pos = (s.pos_ned_m[0] + self.channels["gps"].value, s.pos_ned_m[1], s.pos_ned_m[2])
        else:
            pos = s.pos_ned_m
        pos = (_apply(c("pos_n"), pos[0], t), _apply(c("pos_e"), pos[1], t),
               _apply(c("pos_d"), pos[2], t))
        w = s.omega_frd_rad_s
        omega = (_apply(c("gyro_x"), w[0], t), _apply(c("gyro_y"), w[1], t),
                 _apply(c("gyro_z"), w[2], t))
        q = s.q_wxyz
        d_att = tuple(_apply(c(k), 0.0, t) for k in ("roll", "pitch", "yaw"))
        if any(v != 0.0 for v in d_att):
            # An attitude-estimate fault: the estimate is rotated by the bias in body axes.
            d = tuple(0.0 if math.isnan(v) else v for v in d_att)
            q = q_mul(q, q_from_euler(*d))
        return VehicleState(pos, s.vel_ned_m_s, q, omega, s.rotor_rad_s)

    def accel(self, f_frd, t: float):
        c = self.channels.get
        if not any(k.startswith("accel") for k in self.channels):
            return f_frd
        return (_apply(c("accel_x"), f_frd[0], t), _apply(c("accel_y"), f_frd[1], t),
                _apply(c("accel_z"), f_frd[2], t))

    def motors(self, cmd, t: float):
        if not any(k.startswith("motor") for k in self.channels):
            return cmd
        out = []
        for i, u in enumerate(cmd):
            f = self.channels.get(f"motor_{i + 1}")
            if f is not None and f.since_s <= t < f.until_s:
                u = 0.0 if f.type == "off" else (f.held if f.type == "stuck" and
                                                  math.isfinite(f.held) else
                                                  _apply(f, u, t))
            out.append(min(1.0, max(0.0, u)))
        return tuple(out)

    @property
    def gps_off(self) -> bool:
        f = self.channels.get("gps")
        return f is not None and f.type == "off"

    @property
    def battery_empty(self) -> bool:
        return "battery" in self.channels

    def health_bits_failed(self) -> int:
        """MAV_SYS_STATUS_SENSOR bits of failed sensors (gyro 1, accel 2, GPS 32)."""
        bits = 0
        if any(k.startswith("gyro") for k in self.channels):
            bits |= 1
        if any(k.startswith("accel") for k in self.channels):
            bits |= 2
        if "gps" in self.channels:
            bits |= 32
        return bits

    # ---- MAV_CMD_INJECT_FAILURE --------------------------------------------------------------
    def inject(self, unit: int, kind: int, instance: int, t_s: float, truth: VehicleState,
               motor_cmd=None) -> tuple[bool, str]:
        """Apply a PX4 failure injection; (supported, description)."""
        if unit in (UNIT_GYRO, UNIT_ACCEL):
            name = "gyro" if unit == UNIT_GYRO else "accel"
            if instance not in (0, 1):
                return False, f"{name} instance {instance} does not exist"
            if kind == TYPE_OK:
                self.clear(name)
                return True, f"{name} ok"
            bias = WRONG_GYRO_BIAS_RAD_S if unit == UNIT_GYRO else WRONG_ACCEL_BIAS_M_S2
            spec = {TYPE_OFF: ("off", 0.0), TYPE_STUCK: ("stuck", 0.0),
                    TYPE_WRONG: ("bias", bias)}.get(kind)
            if spec is None:
                return False, f"{name} failure type {kind} not simulated"
            for axis in "xyz":
                self.set(f"{name}_{axis}", spec[0], spec[1], t_s, truth)
            return True, f"{name} {spec[0]}"
        if unit == UNIT_GPS:
            if kind == TYPE_OK:
                self.clear("gps")
                return True, "gps ok"
            if kind == TYPE_OFF:
                self.set("gps", "off", 0.0, t_s)
                return True, "gps off"
            if kind == TYPE_WRONG:
                self.set("gps", "bias", WRONG_GPS_OFFSET_M, t_s)
                return True, f"gps wrong ({WRONG_GPS_OFFSET_M:g} m north)"
            return False, f"gps failure type {kind} not simulated"
        if unit == UNIT_MOTOR:
            motors = range(1, 5) if instance == 0 else [instance] if 1 <= instance <= 4 else []
            if not motors:
                return False, f"motor instance {instance} does not exist"
            if kind == TYPE_OK:
                for m in motors:
                    self.clear(f"motor_{m}")
                return True, "motor ok"
            spec = {TYPE_OFF: ("off", 0.0), TYPE_WRONG: ("scale", WRONG_MOTOR_SCALE),
                    TYPE_STUCK: ("stuck", 0.0)}.get(kind)
            if spec is None:
                return False, f"motor failure type {kind} not simulated"
            for m in motors:
                held = motor_cmd[m - 1] if motor_cmd is not None else NAN
                self.channels[f"motor_{m}"] = ChannelFault(spec[0], spec[1], t_s, math.inf,
                                                            held)
            return True, f"motor {instance or 'all'} {spec[0]}"
        if unit == UNIT_BATTERY:
            if instance != 0:
                return False, "battery failures take instance 0 (as PX4)"
            if kind == TYPE_OK:
                self.clear("battery")
                return True, "battery ok"
            if kind == TYPE_OFF:
                self.set("battery", "off", 0.0, t_s)
                return True, "battery forced empty"
            return False, f"battery failure type {kind} not simulated"
        return False, f"failure unit {unit} not simulated"
