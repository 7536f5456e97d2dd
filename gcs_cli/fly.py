"""`gcs fly`, `gcs orbit`, `gcs follow`: fly PX4's manual modes from the keyboard, orbit a point,
follow a moving target, each with a live line of mode, altitude, speed and battery, and a clean
stop on exit (Hold, or Land with --land). docs/flight-modes.md.

- fly: MANUAL_CONTROL at 50 Hz from the keys (or a Linux joystick device, --gamepad), as
  QGroundControl's virtual joystick sends it (x pitch, y roll, z throttle 0..1000, r yaw);
  switches to the chosen manual mode once the input streams. It needs a terminal.
- orbit: MAV_CMD_DO_ORBIT (COMMAND_INT: radius with its sign for the direction, tangential
  speed, yaw behaviour, centre lat/lon, altitude AMSL; what is not given is NaN, "keep").
- follow: FOLLOW_TARGET at 5 Hz from a target the GCS moves (as QGroundControl sends its own
  GPS position), then AUTO.FOLLOW_TARGET.
"""
from __future__ import annotations

import math
import os
import select
import struct
import sys
import time

from gcs_cli.args import EXIT_INTERRUPTED, UsageError
from gcs_cli.connection import GcsError, PLANT_COMPID, Vehicle, mavlink
from mavcore.px4_mode import Mode

RATE_HZ = 50.0
HEARTBEAT_S = 1.0
KEY_HOLD_S = 0.35          # a key's deflection lasts this long without a repeat
DEFLECTION = 0.6
YAW_BEHAVIOURS = {"center": mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TO_CIRCLE_CENTER,
                  "initial": mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_INITIAL_HEADING,
                  "uncontrolled": mavlink.ORBIT_YAW_BEHAVIOUR_UNCONTROLLED,
                  "tangent": mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TANGENT_TO_CIRCLE,
                  "rc": mavlink.ORBIT_YAW_BEHAVIOUR_RC_CONTROLLED}
FLY_MODES = {"position": Mode.POSCTL, "altitude": Mode.ALTCTL, "stabilized": Mode.STABILIZED,
             "acro": Mode.ACRO, "manual": Mode.MANUAL}
# key -> (axis, sign); axes: 0 pitch, 1 roll, 2 throttle, 3 yaw
KEYS = {"w": (0, 1), "s": (0, -1), "d": (1, 1), "a": (1, -1), "i": (2, 1), "k": (2, -1),
        "l": (3, 1), "j": (3, -1)}
KEY_HELP = ("keys: w/s forward/back, a/d left/right, i/k up/down, j/l yaw, space centre, "
            "q quit (Hold), L land")
EARTH_R = 6371000.0
NO_TERMINAL = ("it reads the keyboard and stdin is not a terminal; fix: run it in a terminal "
               "(from a script: MAVSDK's ManualControl, or MANUAL_CONTROL with pymavlink)")


class LiveLine:
    """The one-line status: mode, altitude above home, ground speed, battery."""

    def __init__(self, vehicle: Vehicle, out=sys.stdout):
        self.vehicle, self.out = vehicle, out
        self.mode, self.alt, self.speed, self.battery = "-", math.nan, math.nan, None
        self.tty = out.isatty()
        self._next_s = 0.0
        self.texts: list[str] = []

    def take(self, msg) -> None:
        t = msg.get_type()
        if msg.get_srcComponent() != PLANT_COMPID:
            return
        if t == "HEARTBEAT":
            mode = Mode.from_custom_mode(msg.custom_mode) \
                if msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED else None
            self.mode = mode.label if mode else "unknown"
        elif t == "GLOBAL_POSITION_INT":
            self.alt = msg.relative_alt * 1e-3
            self.speed = math.hypot(msg.vx, msg.vy) * 0.01
        elif t == "SYS_STATUS":
            self.battery = msg.battery_remaining
        elif t == "STATUSTEXT":
            text, whole = self.vehicle.texts.add_message(msg)
            if whole:
                self.texts.append(text)
                self._print(f"vehicle: {text}", newline=True)

    def pump(self, timeout_s: float = 0.0) -> None:
        conn = self.vehicle.conn
        end = time.monotonic() + timeout_s
        while True:
            msg = conn.recv_match(blocking=timeout_s > 0,
                                  timeout=max(0.0, end - time.monotonic()) or None)
            if msg is None:
                break
            self.take(msg)
            if time.monotonic() >= end:
                break
        self.show()

    def text(self) -> str:
        bat = "-" if self.battery is None or self.battery < 0 else f"{self.battery} %"
        alt = "-" if math.isnan(self.alt) else f"{self.alt:.1f} m"
        spd = "-" if math.isnan(self.speed) else f"{self.speed:.1f} m/s"
        return f"mode {self.mode:<20} alt {alt:>8}  speed {spd:>9}  battery {bat}"

    def show(self, force: bool = False) -> None:
        now = time.monotonic()
        if force or now >= self._next_s:
            self._next_s = now + (0.1 if self.tty else 1.0)
            self._print(self.text(), newline=not self.tty)

    def _print(self, text: str, newline: bool) -> None:
        if self.tty:
            self.out.write("\r\x1b[2K" + text + ("\n" if newline else ""))
        else:
            self.out.write(text + "\n")
        self.out.flush()

    def done(self) -> None:
        if self.tty:
            self.out.write("\n")
            self.out.flush()


def _heartbeat(vehicle: Vehicle) -> None:
    vehicle.conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                    mavlink.MAV_STATE_ACTIVE)


def _set_mode(vehicle: Vehicle, mode: Mode) -> None:
    from gcs_cli.action import _check
    _check(vehicle, f"mode {mode.label}", vehicle.command(
        mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode.main,
        mode.sub))


RCL_EXCEPT_AUTO = 2   # COM_RCL_EXCEPT bit 1: no manual control loss failsafe in auto modes


def _stop(vehicle: Vehicle, land: bool, manual: bool = False) -> str:
    """The clean stop: Hold (Land with --land). Returns what was done. manual: the manual
    input stops here too, which PX4 takes as manual control loss in Hold unless COM_RCL_EXCEPT
    excepts the auto modes (failsafe.cpp): then it says so."""
    if land:
        vehicle.command(mavlink.MAV_CMD_NAV_LAND)
        return "landing"
    vehicle.command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                    Mode.AUTO_LOITER.main, Mode.AUTO_LOITER.sub)
    if manual:
        from gcs_cli import param
        try:
            excepted = int(param.get(vehicle, "COM_RCL_EXCEPT")) & RCL_EXCEPT_AUTO
        except GcsError:
            excepted = 0
        if not excepted:
            return ("holding; the manual input ends, so after COM_RC_LOSS_T the vehicle takes "
                    "NAV_RCL_ACT (PX4's manual control loss; `gcs param set COM_RCL_EXCEPT 2` "
                    "keeps Hold)")
    return "holding"


def _home(vehicle: Vehicle):
    """The vehicle's HOME_POSITION: streamed (0.5 Hz) or asked for, without waiting for the
    ack (the answer may come before it)."""
    home = vehicle.recv("HOME_POSITION", 1.0)
    for confirmation in range(3):
        if home is not None:
            break
        vehicle.send_command(mavlink.MAV_CMD_REQUEST_MESSAGE,
                             mavlink.MAVLINK_MSG_ID_HOME_POSITION, confirmation=confirmation)
        home = vehicle.recv("HOME_POSITION", 2.0)
    if home is None:
        raise GcsError("the vehicle sent no HOME_POSITION; fix: wait for its position and "
                       "try again")
    return home


def _offset(home, north_m: float, east_m: float) -> tuple[int, int]:
    """(lat degE7, lon degE7) north_m / east_m from home (flat earth, as the plant)."""
    lat = home.latitude * 1e-7 + math.degrees(north_m / EARTH_R)
    lon = home.longitude * 1e-7 + math.degrees(
        east_m / (EARTH_R * math.cos(math.radians(home.latitude * 1e-7))))
    return int(round(lat * 1e7)), int(round(lon * 1e7))


# ---- gcs fly ---------------------------------------------------------------------------------
class Sticks:
    """Stick deflections from key presses, each decaying to centre after KEY_HOLD_S (keyboards
    repeat a held key), the throttle kept where it was put (centre: hold altitude)."""

    def __init__(self, throttle: float = 0.5):
        self.axes = [0.0, 0.0, throttle, 0.0]
        self.until = [0.0, 0.0, math.inf, 0.0]

    def key(self, ch: str, now: float) -> None:
        if ch == " ":
            self.axes = [0.0, 0.0, 0.5, 0.0]
            return
        axis, sign = KEYS[ch]
        if axis == 2:   # throttle: steps of 0.1, stays
            self.axes[2] = min(1.0, max(0.0, self.axes[2] + 0.1 * sign))
            return
        self.axes[axis] = DEFLECTION * sign
        self.until[axis] = now + KEY_HOLD_S

    def manual_control(self, now: float) -> tuple[int, int, int, int]:
        for i in (0, 1, 3):
            if now >= self.until[i]:
                self.axes[i] = 0.0
        x, y, z, r = self.axes
        return int(x * 1000), int(y * 1000), int(z * 1000), int(r * 1000)


JS_EVENT = struct.Struct("IhBB")   # Linux joystick API: time, value, type, number


def gamepad_event(sticks: Sticks, data: bytes) -> None:
    """Apply Linux joystick events (linux/joystick.h, js_event) to sticks: axis 0 yaw,
    1 throttle (up = negative), 3 roll, 4 pitch (up = negative): a mode-2 gamepad."""
    for off in range(0, len(data) - JS_EVENT.size + 1, JS_EVENT.size):
        _t, value, etype, number = JS_EVENT.unpack_from(data, off)
        if not etype & 0x02:   # JS_EVENT_AXIS
            continue
        v = value / 32767.0
        if number == 0:
            sticks.axes[3] = v
        elif number == 1:
            sticks.axes[2] = (1.0 - v) * 0.5
        elif number == 3:
            sticks.axes[1] = v
        elif number == 4:
            sticks.axes[0] = -v
        for i in (0, 1, 3):
            sticks.until[i] = math.inf


def fly(vehicle: Vehicle, mode_name: str, land: bool, duration_s: float | None,
        gamepad: str | None, stdin=sys.stdin) -> int:
    import termios
    import tty
    if not stdin.isatty():
        raise UsageError(NO_TERMINAL)
    pad = None
    if gamepad:
        try:
            pad = os.open(gamepad, os.O_RDONLY | os.O_NONBLOCK)
        except OSError as exc:
            raise UsageError(f"--gamepad {gamepad}: {exc.strerror}; fix: give the joystick "
                             "device, e.g. /dev/input/js0") from None
    mode = FLY_MODES[mode_name]
    sticks = Sticks()
    line = LiveLine(vehicle)
    fd = stdin.fileno()
    saved = termios.tcgetattr(fd)
    period = 1.0 / RATE_HZ
    how = "holding"
    code = 0
    print(KEY_HELP, flush=True)
    try:
        tty.setcbreak(fd)
        start = time.monotonic()
        next_send = next_hb = start
        switched = False
        while duration_s is None or time.monotonic() - start < duration_s:
            now = time.monotonic()
            ready, _, _ = select.select([fd] + ([pad] if pad is not None else []), [], [],
                                        max(0.0, next_send - now))
            now = time.monotonic()
            if fd in ready:
                keys = os.read(fd, 64).decode(errors="ignore")
                if "q" in keys or "\x1b" in keys and len(keys) == 1:
                    break
                if "L" in keys:
                    land = True
                    break
                for ch in keys:
                    if ch in KEYS or ch == " ":
                        sticks.key(ch, now)
            if pad is not None and pad in ready:
                try:
                    gamepad_event(sticks, os.read(pad, JS_EVENT.size * 16))
                except BlockingIOError:
                    pass
            if now >= next_send:
                vehicle.conn.mav.manual_control_send(vehicle.sysid,
                                                     *sticks.manual_control(now), 0)
                next_send += period
                if next_send < now:
                    next_send = now + period
            if now >= next_hb:
                _heartbeat(vehicle)
                next_hb = now + HEARTBEAT_S
            if not switched and now - start > 0.5:   # the input streams: take the mode
                switched = True
                _set_mode(vehicle, mode)
            line.pump()
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)
        if pad is not None:
            os.close(pad)
        line.done()
        how = _stop(vehicle, land, manual=True)
    print(f"fly: stopped, {how}", flush=True)
    return code


# ---- gcs orbit, gcs follow -------------------------------------------------------------------
def _watch(vehicle: Vehicle, line: LiveLine, duration_s: float | None, tick=None) -> int:
    """The live line until duration_s (None: until Ctrl-C), with tick() every 0.2 s."""
    start = time.monotonic()
    next_hb = start
    try:
        while duration_s is None or time.monotonic() - start < duration_s:
            if time.monotonic() >= next_hb:
                _heartbeat(vehicle)
                next_hb += HEARTBEAT_S
            if tick is not None:
                tick(time.monotonic() - start)
            line.pump(0.2)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    finally:
        line.done()
    return 0


def orbit(vehicle: Vehicle, radius_m: float, speed_m_s: float | None, yaw: str | None,
          north_m: float | None, east_m: float | None, alt_m: float | None, land: bool,
          duration_s: float | None) -> int:
    from gcs_cli.action import ActionError
    home = _home(vehicle)
    if north_m is None and east_m is None:
        lat_e7 = lon_e7 = 0x7FFFFFFF   # INT32_MAX: keep (MAVLink's "not used" for x / y)
    else:
        lat_e7, lon_e7 = _offset(home, north_m or 0.0, east_m or 0.0)
    alt = math.nan if alt_m is None else home.altitude * 1e-3 + alt_m
    vehicle.conn.mav.command_int_send(
        vehicle.sysid, PLANT_COMPID, mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_CMD_DO_ORBIT, 0, 0,
        radius_m, math.nan if speed_m_s is None else speed_m_s,
        math.nan if yaw is None else YAW_BEHAVIOURS[yaw], math.nan, lat_e7, lon_e7, alt)
    ack = vehicle.recv("COMMAND_ACK", 3.0, lambda m: m.command == mavlink.MAV_CMD_DO_ORBIT)
    if ack is None:
        raise GcsError("no COMMAND_ACK for DO_ORBIT: is the vehicle running and connected?")
    if ack.result != mavlink.MAV_RESULT_ACCEPTED:
        from gcs_cli.action import _check
        _check(vehicle, "orbit", ack.result)
        raise ActionError("orbit refused")
    print(f"orbit: accepted, radius {radius_m:g} m "
          f"({'clockwise' if radius_m > 0 else 'counter-clockwise'})", flush=True)
    line = LiveLine(vehicle)
    code = _watch(vehicle, line, duration_s)
    print(f"orbit: stopped, {_stop(vehicle, land)}", flush=True)
    return code


def follow(vehicle: Vehicle, north_m: float, east_m: float, speed_m_s: float,
           heading_deg: float, land: bool, duration_s: float | None) -> int:
    home = _home(vehicle)
    hdg = math.radians(heading_deg)
    vn, ve = speed_m_s * math.cos(hdg), speed_m_s * math.sin(hdg)
    state = {"next": 0.0}

    def send_target(t: float) -> None:
        if t < state["next"]:
            return
        state["next"] = t + 0.2
        lat_e7, lon_e7 = _offset(home, north_m + vn * t, east_m + ve * t)
        vehicle.conn.mav.follow_target_send(
            int(time.monotonic() * 1000), 1 | 2, lat_e7, lon_e7, home.altitude * 1e-3,
            [vn, ve, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0], 0)
    send_target(0.0)
    _set_mode(vehicle, Mode.AUTO_FOLLOW_TARGET)
    print(f"follow: following a target from N{north_m:g} E{east_m:g} at {speed_m_s:g} m/s, "
          f"heading {heading_deg:g} deg", flush=True)
    line = LiveLine(vehicle)
    code = _watch(vehicle, line, duration_s, send_target)
    print(f"follow: stopped, {_stop(vehicle, land)}", flush=True)
    return code


# ---- the subcommands -------------------------------------------------------------------------
def _connect(args) -> Vehicle:
    from gcs_cli.connection import connect
    return connect(args.connect, timeout_s=args.timeout)


def cmd_fly(args) -> int:
    if not sys.stdin.isatty():   # before connecting: nothing flies
        raise UsageError(NO_TERMINAL)
    return fly(_connect(args), args.mode, args.land, args.duration, args.gamepad)


def cmd_orbit(args) -> int:
    if args.radius == 0 or not math.isfinite(args.radius):
        raise UsageError(f"--radius {args.radius:g}: give a radius in metres, > 0 clockwise, "
                         "< 0 counter-clockwise")
    return orbit(_connect(args), args.radius, args.speed, args.yaw, args.north, args.east,
                 args.altitude, args.land, args.duration)


def cmd_follow(args) -> int:
    return follow(_connect(args), args.north, args.east, args.speed, args.heading, args.land,
                  args.duration)


def add_flight_mode_commands(sub, common) -> None:
    def stop_options(p):
        p.add_argument("--duration", type=float, metavar="S",
                       help="stop after S seconds (default: at q or Ctrl-C)")
        p.add_argument("--land", action="store_true", help="land at the end (default: Hold)")

    p = sub.add_parser("fly", parents=[common], help="fly a manual mode from the keyboard "
                       "(MANUAL_CONTROL at 50 Hz; a terminal is needed)",
                       description=KEY_HELP)
    p.add_argument("--mode", choices=sorted(FLY_MODES), default="position",
                   help="manual mode to fly (default position)")
    p.add_argument("--gamepad", metavar="DEV", help="also read a Linux joystick device "
                   "(e.g. /dev/input/js0; mode-2 sticks)")
    stop_options(p)
    p.set_defaults(fn=cmd_fly)

    p = sub.add_parser("orbit", parents=[common], help="orbit a point (MAV_CMD_DO_ORBIT)")
    p.add_argument("--radius", type=float, required=True, metavar="M",
                   help="radius; > 0 clockwise, < 0 counter-clockwise")
    p.add_argument("--speed", type=float, metavar="M/S", help="tangential speed (default: "
                   "the vehicle's current orbit speed, 1 m/s at first)")
    p.add_argument("--yaw", choices=sorted(YAW_BEHAVIOURS), help="yaw behaviour (default: "
                   "front to the centre)")
    p.add_argument("--north", type=float, metavar="M", help="centre, metres north of home "
                   "(default: where the vehicle is)")
    p.add_argument("--east", type=float, metavar="M", help="centre, metres east of home")
    p.add_argument("--altitude", type=float, metavar="M", help="altitude above home "
                   "(default: the current one)")
    stop_options(p)
    p.set_defaults(fn=cmd_orbit)

    p = sub.add_parser("follow", parents=[common], help="follow a target the GCS moves "
                       "(FOLLOW_TARGET, AUTO.FOLLOW_TARGET)")
    p.add_argument("--north", type=float, default=0.0, metavar="M",
                   help="the target's start, metres north of home (default 0)")
    p.add_argument("--east", type=float, default=0.0, metavar="M",
                   help="the target's start, metres east of home (default 0)")
    p.add_argument("--speed", type=float, default=1.0, metavar="M/S",
                   help="the target's speed (default 1)")
    p.add_argument("--heading", type=float, default=0.0, metavar="DEG",
                   help="the target's course, degrees from north (default 0)")
    stop_options(p)
    p.set_defaults(fn=cmd_follow)
