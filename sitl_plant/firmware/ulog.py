"""The plant's flight log: one ULog file per armed flight, as PX4's logger writes it.

Format: PX4's ULog (docs.px4.io "ULog File Format"; reference reader pyulog, PX4/pyulog
``pyulog/core.py``): a 16-byte header (magic ``ULog\\x01\\x12\\x35``, version 1, start time in
µs), a flag-bits message, the definitions section (info 'I', formats 'F', initial parameters
'P'), then the data section (subscriptions 'A', data 'D', log messages 'L', parameter changes
'P'). Every timestamp is the plant's sim time in µs since boot, as PX4's hrt time.

What is logged and when, as PX4's logger (``src/modules/logger/logged_topics.cpp`` default
profile, ``logger.cpp`` SDLOG_MODE 0 "from arming to disarming"): the topics below at PX4's
default intervals, the parameters at arming and each change during the flight, info messages
sys_name, ver_sw, ver_hw, sys_uuid and the airframe, and every STATUSTEXT the vehicle sends
(failure injections and scenario faults included) as a log message. Two topics of our own carry
what no PX4 topic has: ``sim_truth`` (the physics state, not the estimate the firmware flies on)
and ``sim_disturbance`` (the environment's wind, force and torque inputs). Layout on the vehicle:
``<root>/log/YYYY-MM-DD/HH_MM_SS.ulg`` (UTC wall time at arming, as PX4 names its files when it
has a clock).

Cost: topics are packed with precompiled structs into a buffer that goes to the file in chunks
of at least CHUNK_BYTES (PX4 writes from a ring buffer in its own thread); the hot path per
lockstep period is two comparisons while armed (the next due time of any interval, the parameter
store's version) and one while disarmed; only a period in which topics are due (every 20 ms of
sim time: one lockstep period in two at 100 Hz, one in five at 250 Hz) packs them, with one
comparison per logging interval (docs/benchmarks.md has what it costs: the lockstep rows with
SDLOG_MODE -1 beside them). SDLOG_MODE -1 writes no log (PX4's "disabled"), read at arming.
"""
from __future__ import annotations

import logging
import math
import os
import struct
import time
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from mavcore.model.rotation import q_to_euler
from sitl_plant.firmware.telemetry import FLIGHT_SW_VERSION

if TYPE_CHECKING:
    from sitl_plant.simulator import Plant

log = logging.getLogger("sitl_plant.ulog")

MAGIC = b"ULog\x01\x12\x35"
VERSION = 1
CHUNK_BYTES = 64 * 1024
SYS_NAME = "PX4"          # what Flight Review and QGC read as the firmware family
VER_HW = "SITL_PLANT"

_CTYPES = {"uint64_t": "Q", "int64_t": "q", "uint32_t": "I", "int32_t": "i", "uint16_t": "H",
           "int16_t": "h", "uint8_t": "B", "int8_t": "b", "float": "f", "double": "d",
           "bool": "?", "char": "c"}
NAN = math.nan
NAN3 = (NAN, NAN, NAN)


class Topic:
    """One logged topic: its ULog format, its struct and its logging interval (µs)."""

    def __init__(self, name: str, fields: str, interval_us: int, sample: Callable):
        self.name = name
        self.fields = [f.strip() for f in fields.split(";") if f.strip()]
        code = "<"
        for f in self.fields:
            ftype, _fname = f.split(" ")
            if "[" in ftype:
                base, n = ftype[:-1].split("[")
                code += n + _CTYPES[base]
            else:
                code += _CTYPES[ftype]
        self.struct = struct.Struct(code)
        self.interval_us = interval_us
        self.sample = sample                 # (plant) -> tuple of values after the timestamp
        self.msg_id = 0

    @property
    def format(self) -> str:
        return f"{self.name}:" + "".join(f + ";" for f in self.fields)


def _nav_state(p: "Plant") -> int:
    """PX4 vehicle_status.nav_state (NAVIGATION_STATE_*) of the commander's mode."""
    return _NAV_STATE.get(p.commander.mode.name, 0)


_NAV_STATE = {"MANUAL": 0, "ALTCTL": 1, "POSCTL": 2, "AUTO_MISSION": 3, "AUTO_LOITER": 4,
              "AUTO_RTL": 5, "ACRO": 10, "TERMINATION": 13, "OFFBOARD": 14, "STABILIZED": 15,
              "AUTO_TAKEOFF": 17, "AUTO_LAND": 18, "AUTO_FOLLOW_TARGET": 19,
              "AUTO_PRECLAND": 20, "AUTO_READY": 4}


def _local_position(p):
    s = p.est
    x, v = s.pos_ned_m, s.vel_ned_m_s
    g = p.geo
    return (p.sim_us, True, True, True, True, *x, *v, q_to_euler(s.q_wxyz)[2],
            g.lat_deg, g.lon_deg, g.alt_m, -x[2], True)


def _global_position(p):
    lat, lon, _alt = p.geo.to_global(p.est.pos_ned_m)
    return (p.sim_us, lat * 1e-7, lon * 1e-7, p.geo.alt_m - p.est.pos_ned_m[2])


def _rates_sp(p):
    try:
        r = p.onboard.cascade.status.rates_sp_frd_rad_s
    except AttributeError:
        r = NAN3
    return (*r, 0.0, 0.0, -p.attitude_target[1])


def _trajectory_sp(p):
    sp = p.trajectory_target
    return (*sp.pos_ned_m, *sp.vel_ned_m_s, *sp.acc_ned_m_s2, *NAN3, sp.yaw_rad,
            sp.yawspeed_rad_s)


def _vehicle_status(p):
    c = p.commander
    return (c.armed_at_us, 2 if c.armed else 1, _nav_state(p), c.failsafe, 1, 0, p.sysid)


def _battery(p):
    b = p.battery
    return (b.voltage_v, b.current_a, b.consumed_mah, b.remaining, True)


def _truth(p):
    s = p.state
    return (*s.pos_ned_m, *s.vel_ned_m_s, *s.q_wxyz, *s.omega_frd_rad_s, *s.rotor_rad_s)


def _disturbance(p):
    e = p.last_external
    return (*e.wind_ned_m_s, *e.force_ned_n, *e.torque_frd_nm)


def topics() -> list[Topic]:
    """The logged topics: PX4's names, fields and intervals of its default logging profile
    (src/modules/logger/logged_topics.cpp, add_default_topics) for what the plant has; the
    first field of each is its uint64_t timestamp. Where PX4 logs a topic at every update
    (sensor_combined, vehicle_status) the plant logs it at 20 and 200 ms; its own topics at
    20 ms, as PX4 SITL logs its ground truth (10-100 ms)."""
    return [
        Topic("vehicle_attitude", "uint64_t timestamp;uint64_t timestamp_sample;float[4] q;"
              "float[4] delta_q_reset;uint8_t quat_reset_counter", 50_000,
              lambda p: (p.sim_us, *p.est.q_wxyz, 0.0, 0.0, 0.0, 0.0, 0)),
        Topic("vehicle_local_position", "uint64_t timestamp;uint64_t timestamp_sample;"
              "bool xy_valid;bool z_valid;bool v_xy_valid;bool v_z_valid;float x;float y;"
              "float z;float vx;float vy;float vz;float heading;double ref_lat;double ref_lon;"
              "float ref_alt;float dist_bottom;bool dist_bottom_valid", 100_000, _local_position),
        Topic("vehicle_global_position", "uint64_t timestamp;uint64_t timestamp_sample;"
              "double lat;double lon;float alt", 200_000, _global_position),
        Topic("vehicle_angular_velocity", "uint64_t timestamp;uint64_t timestamp_sample;"
              "float[3] xyz", 20_000, lambda p: (p.sim_us, *p.est.omega_frd_rad_s)),
        Topic("sensor_combined", "uint64_t timestamp;float[3] gyro_rad;uint32_t "
              "gyro_integral_dt;int32_t accelerometer_timestamp_relative;"
              "float[3] accelerometer_m_s2;uint32_t accelerometer_integral_dt", 20_000,
              lambda p: (*p.est.omega_frd_rad_s, p.control_dt_us, 0, *p.specific_force_frd,
                         p.control_dt_us)),
        Topic("actuator_motors", "uint64_t timestamp;uint64_t timestamp_sample;"
              "uint16_t reversible_flags;float[12] control", 100_000,
              lambda p: (p.sim_us, 0, *p.motor_cmd, *(NAN,) * 8)),
        Topic("actuator_outputs", "uint64_t timestamp;uint32_t noutputs;float[16] output",
              100_000, lambda p: (4, *(1000.0 + 1000.0 * u if p.commander.armed else 900.0
                                       for u in p.motor_cmd), *(0.0,) * 12)),
        Topic("vehicle_attitude_setpoint", "uint64_t timestamp;float yaw_sp_move_rate;"
              "float[4] q_d;float[3] thrust_body", 50_000,
              lambda p: (0.0, *p.attitude_target[0], 0.0, 0.0, -p.attitude_target[1])),
        Topic("vehicle_rates_setpoint", "uint64_t timestamp;float roll;float pitch;float yaw;"
              "float[3] thrust_body", 20_000, _rates_sp),
        Topic("trajectory_setpoint", "uint64_t timestamp;float[3] position;float[3] velocity;"
              "float[3] acceleration;float[3] jerk;float yaw;float yawspeed", 200_000,
              _trajectory_sp),
        Topic("vehicle_status", "uint64_t timestamp;uint64_t armed_time;uint8_t arming_state;"
              "uint8_t nav_state;bool failsafe;uint8_t vehicle_type;uint8_t hil_state;"
              "uint8_t system_id", 200_000, _vehicle_status),
        Topic("battery_status", "uint64_t timestamp;float voltage_v;float current_a;"
              "float discharged_mah;float remaining;bool connected", 200_000, _battery),
        Topic("sim_truth", "uint64_t timestamp;float[3] position_ned_m;"
              "float[3] velocity_ned_m_s;float[4] q_wxyz;float[3] rates_frd_rad_s;"
              "float[4] rotor_speed_rad_s", 20_000, _truth),
        Topic("sim_disturbance", "uint64_t timestamp;float[3] wind_ned_m_s;"
              "float[3] force_ned_n;float[3] torque_frd_nm", 20_000, _disturbance),
    ]


def _msg(kind: bytes, body: bytes) -> bytes:
    return struct.pack("<Hc", len(body), kind) + body


def _kv(type_and_name: str, value: bytes) -> bytes:
    key = type_and_name.encode()
    return struct.pack("<B", len(key)) + key + value


def param_entry(name: str, ptype: str, value: float) -> bytes:
    """A 'P' message: INT32 parameters as int32_t, REAL32 as float (as PX4 logs them)."""
    if ptype == "INT32":
        return _msg(b"P", _kv(f"int32_t {name}", struct.pack("<i", int(value))))
    return _msg(b"P", _kv(f"float {name}", struct.pack("<f", value)))


def info_entry(key: str, value: "str | int") -> bytes:
    """An 'I' message: a string as char[n], an int as uint32_t (ver_sw_release)."""
    if isinstance(value, int):
        return _msg(b"I", _kv(f"uint32_t {key}", struct.pack("<I", value)))
    data = value.encode()
    return _msg(b"I", _kv(f"char[{len(data)}] {key}", data))


def log_entry(level: int, timestamp_us: int, text: str) -> bytes:
    """An 'L' message; level is the ASCII digit of syslog's severity, as PX4 writes it."""
    return _msg(b"L", struct.pack("<BQ", ord("0") + min(max(level, 0), 7), timestamp_us)
                + text.encode(errors="replace"))


class ULogFile:
    """One open .ulg: the header and definitions at open, buffered data, flushed in chunks."""

    def __init__(self, path: Path, start_us: int, info: dict[str, "str | int"],
                 params: list[tuple[str, str, float]], log_topics: list[Topic]):
        self.path = path
        self.file = open(path, "wb")
        self.buf = bytearray()
        self.buf += MAGIC + bytes([VERSION]) + struct.pack("<Q", start_us)
        self.buf += _msg(b"B", bytes(16) + bytes(24))      # flag bits: no flags, no appended
        for key, value in info.items():
            self.buf += info_entry(key, value)
        for t in log_topics:
            self.buf += _msg(b"F", t.format.encode())
        for name, ptype, value in params:
            self.buf += param_entry(name, ptype, value)
        for i, t in enumerate(log_topics):
            t.msg_id = i
            self.buf += _msg(b"A", struct.pack("<BH", 0, i) + t.name.encode())
        self._data_head = [struct.pack("<HcH", t.struct.size + 2, b"D", t.msg_id)
                           for t in log_topics]

    def data(self, topic: Topic, timestamp_us: int, values: tuple) -> None:
        buf = self.buf
        buf += self._data_head[topic.msg_id]
        buf += topic.struct.pack(timestamp_us, *values)
        if len(buf) >= CHUNK_BYTES:
            self.flush()

    def raw(self, message: bytes) -> None:
        self.buf += message

    def flush(self) -> None:
        if self.buf:
            self.file.write(self.buf)
            self.buf.clear()

    def close(self) -> None:
        self.flush()
        self.file.close()


def log_path(root: Path, wall_s: float | None = None) -> Path:
    """``root/log/YYYY-MM-DD/HH_MM_SS.ulg`` of the UTC time wall_s (default now); a second flight
    in the same second gets ``HH_MM_SS_1.ulg``, and so on."""
    t = time.gmtime(time.time() if wall_s is None else wall_s)
    day = root / "log" / time.strftime("%Y-%m-%d", t)
    day.mkdir(parents=True, exist_ok=True)
    stem = time.strftime("%H_%M_%S", t)
    path, n = day / f"{stem}.ulg", 0
    while path.exists():
        n += 1
        path = day / f"{stem}_{n}.ulg"
    return path


class _Due:
    """The topics of one logging interval: due together, on one grid of sim time from arming
    (one comparison per interval, not per topic); each as (data header, pack, sample)."""

    __slots__ = ("interval_us", "next_us", "items")

    def __init__(self, interval_us: int, items: list):
        self.interval_us = interval_us
        self.next_us = 0
        self.items = items


class FlightLogger:
    """Logs each armed flight of a plant as one .ulg under root (SDLOG_MODE 0)."""

    def __init__(self, plant: "Plant", root: Path):
        self.p = plant
        self.root = Path(root)
        self.topics = topics()
        self.current: ULogFile | None = None
        self._param_version = -1
        self._params: dict[str, float] = {}
        self.files: list[Path] = []      # every log written by this process, oldest first
        self._next_us = 0                # the earliest next_us of the intervals
        self._due: list[_Due] = []
        self._armed = False

    def _params_now(self) -> list[tuple[str, str, float]]:
        store = self.p.params
        return [(n, store.defs[n].type, store.values[n]) for n in store.names]

    def start(self) -> None:
        p = self.p
        path = log_path(self.root)
        info = {"sys_name": SYS_NAME, "ver_hw": VER_HW, "ver_sw": "sitl-plant",
                "ver_sw_release": FLIGHT_SW_VERSION, "sys_uuid": f"SITL{p.sysid:04d}",
                "airframe": p.airframe.name, "sys_mcu": "sim", "time_ref_utc": "0",
                "sim_scenario": str(p.scenario.name)}
        params = self._params_now()
        try:
            self.current = ULogFile(path, p.sim_us, info, params, self.topics)
        except OSError as exc:
            log.error("cannot write flight log %s: %s", path, exc)
            self.current = None
            return
        self._params = {n: v for n, _t, v in params}
        self._param_version = p.params.version
        heads = self.current._data_head
        self._due = [_Due(iv, [(heads[t.msg_id], t.struct.pack, t.sample) for t in self.topics
                               if t.interval_us == iv])
                     for iv in sorted({t.interval_us for t in self.topics})]
        for d in self._due:
            d.next_us = p.sim_us
        self._next_us = p.sim_us
        self.files.append(path)
        log.info("flight log %s", path)

    def stop(self) -> None:
        if self.current is not None:
            self.sample(force=True)
            self.current.close()
            log.info("flight log closed: %s (%d bytes)", self.current.path,
                     self.current.path.stat().st_size)
            self.current = None

    def text(self, severity: int, text: str) -> None:
        """A STATUSTEXT the vehicle sent: an 'L' message of the open log."""
        if self.current is not None:
            self.current.raw(log_entry(severity, self.p.sim_us, text))

    def update(self) -> None:
        """After each advance: open at arming (unless SDLOG_MODE is -1, read then, as PX4's
        logger reads it), close at disarming, log what is due."""
        p = self.p
        armed = p.commander.armed
        if armed != self._armed:
            self._armed = armed
            if not armed:
                self.stop()
            elif p.params.values["SDLOG_MODE"] >= 0:
                self.start()
            return
        if self.current is not None and (p.sim_us >= self._next_us
                                         or p.params.version != self._param_version):
            self.sample()

    def sample(self, force: bool = False) -> None:
        p, f = self.p, self.current
        now = p.sim_us
        if p.params.version != self._param_version:
            self._param_version = p.params.version
            for name, ptype, value in self._params_now():
                if self._params.get(name) != value:
                    self._params[name] = value
                    f.raw(param_entry(name, ptype, value))
        buf = f.buf                          # ULogFile.data, inlined: the hot loop
        next_us = None
        for d in self._due:
            due = d.next_us
            if now >= due or force:   # on a fixed grid of sim time from arming
                if now >= due:
                    due = d.next_us = now - (now - due) % d.interval_us + d.interval_us
                for head, pack, sample in d.items:
                    buf += head
                    buf += pack(now, *sample(p))
            if next_us is None or due < next_us:
                next_us = due
        self._next_us = next_us
        if len(buf) >= CHUNK_BYTES:
            f.flush()

    def close(self) -> None:
        self.stop()


class ScenarioTap:
    """The plant's scenario, remembering the last environment input it gave (for
    sim_disturbance) without a hook in the closed loop: every attribute is the scenario's."""

    def __init__(self, scenario, plant):
        self._scenario = scenario
        self._plant = plant
        self.is_empty = scenario.is_empty    # read every chunk: not through __getattr__

    def sample(self, *args):
        ext = self._scenario.sample(*args)
        self._plant.last_external = ext
        return ext

    def sample_with_payload(self, *args):
        ext, force = self._scenario.sample_with_payload(*args)
        self._plant.last_external = ext
        return ext, force

    def __getattr__(self, name):
        return getattr(self._scenario, name)


def default_root(instance: int) -> Path:
    """The vehicle root directory of an instance when --root is not given:
    ``$XDG_STATE_HOME/sitl-plant/rootfs/N`` (``~/.local/state/sitl-plant/rootfs/N``), as PX4
    SITL keeps one rootfs per instance."""
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local",
                                                            "state")
    return Path(base) / "sitl-plant" / "rootfs" / str(instance)
