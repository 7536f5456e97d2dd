"""Minimal, fast offboard lockstep peer for the plant's API link (tests and benchmarks).

Wire behaviour follows docs/architecture.md "Time" (lockstep): the peer binds the API remote port
(as MAVSDK's ``udpin`` does), sends HEARTBEAT as compid 191 (MAV_TYPE_ONBOARD_CONTROLLER, autopilot
INVALID), sends COMMAND_LONG 31011 (param1 = 1, param2 = period in µs), and then answers every
ODOMETRY(time_usec = t_k) with one SET_ATTITUDE_TARGET(time_boot_ms = t_k // 1000).  Optional arm
(MAV_CMD_COMPONENT_ARM_DISARM 400) and OFFBOARD (MAV_CMD_DO_SET_MODE 176, 1, 6, 0) commands are
sent at fixed periods, just before that period's setpoint, so two runs send the very same byte
stream in the very same order (the plant's state log is then byte-identical).

The control law (:func:`hover_attitude_setpoint`) is pure, plain floats, no I/O: a PD on NED
position giving a desired acceleration, turned into a thrust direction and an attitude by PX4's
``ControlMath::bodyzToAttitude`` (PX4 ``src/modules/mc_pos_control/PositionControl/ControlMath.cpp``,
reused from mavcore.model.control_math; Mellinger & Kumar, ICRA 2011, sec. IV).  It is not a law from the seed papers; it only needs to
move the vehicle reproducibly.

The per-period path is kept short on purpose: a plain UDP socket (``recvfrom``), the MAVLink
message id read from the raw MAVLink 2 header so that telemetry frames other than ODOMETRY,
COMMAND_ACK and STATUSTEXT are never decoded, ``MAVLink.decode`` (CRC checked) on the frames that
matter, and one pre-built SET_ATTITUDE_TARGET object whose fields are overwritten and re-packed.
"""
from __future__ import annotations

import argparse
import json
import math
import socket
import sys
import time
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink2

from mavcore.px4_mode import Mode
from mavcore.wire import CMD_LOCKSTEP, CMD_RESET, OFFBOARD_COMPID, PLANT_COMPID
from mavcore import signing
from mavcore.fastcodec import OdometryFrame, decode_odometry  # noqa: F401 (re-export)

from mavcore.model.airframe import GRAVITY_M_S2
from mavcore.model.control_math import bodyz_to_attitude

LOCKSTEP_CMD = CMD_LOCKSTEP     # MAV_CMD_USER_2, docs/architecture.md
# SET_ATTITUDE_TARGET type_mask: ignore the roll, pitch and yaw body rates.
ATT_MASK_IGNORE_RATES = (mavlink2.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                         | mavlink2.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                         | mavlink2.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE)
_ID_ODOMETRY = mavlink2.MAVLINK_MSG_ID_ODOMETRY
_ID_ACK = mavlink2.MAVLINK_MSG_ID_COMMAND_ACK
_ID_STATUSTEXT = mavlink2.MAVLINK_MSG_ID_STATUSTEXT
_ODOM_ID_LE = _ID_ODOMETRY.to_bytes(3, "little")     # msgid as in bytes 7..9 of the header
_WANTED = frozenset((_ID_ODOMETRY, _ID_ACK, _ID_STATUSTEXT))


class HoverGains(NamedTuple):
    """PD gains of the peer's position law and its limits."""

    kp_xy_1_s2: float = 1.5
    kd_xy_1_s: float = 2.0
    kp_z_1_s2: float = 4.0
    kd_z_1_s: float = 3.0
    tilt_max_rad: float = 0.5
    thrust_min: float = 0.05
    thrust_max: float = 0.95


class AttitudeSetpoint(NamedTuple):
    """Attitude (w, x, y, z; body FRD -> NED) and normalised collective thrust in [0, 1]."""

    q_wxyz: tuple[float, float, float, float]
    thrust: float


def hover_attitude_setpoint(pos_ned_m, vel_ned_m_s, pos_ref_ned_m, yaw_ref_rad: float,
                            hover_throttle: float, gains: HoverGains = HoverGains()
                            ) -> AttitudeSetpoint:
    """PD position hold -> attitude + normalised thrust (pure, plain floats).

    pos_ned_m, vel_ned_m_s, pos_ref_ned_m: NED (m, m/s); yaw_ref_rad from north.
    hover_throttle: normalised thrust that balances gravity (thrust is linear in the command,
    mavcore/model/state.py), so thrust = hover_throttle * |a_thrust| / g.
    """
    g = gains
    ax = g.kp_xy_1_s2 * (pos_ref_ned_m[0] - pos_ned_m[0]) - g.kd_xy_1_s * vel_ned_m_s[0]
    ay = g.kp_xy_1_s2 * (pos_ref_ned_m[1] - pos_ned_m[1]) - g.kd_xy_1_s * vel_ned_m_s[1]
    az = g.kp_z_1_s2 * (pos_ref_ned_m[2] - pos_ned_m[2]) - g.kd_z_1_s * vel_ned_m_s[2]
    # Specific thrust the rotors must give (NED): t = a - g_ned; keep it pointing up.
    tz = min(az - GRAVITY_M_S2, -0.2 * GRAVITY_M_S2)
    # Tilt limit: scale the horizontal part so that atan(|t_xy| / |t_z|) <= tilt_max.
    txy = math.hypot(ax, ay)
    txy_max = -tz * math.tan(g.tilt_max_rad)
    if txy > txy_max:
        ax *= txy_max / txy
        ay *= txy_max / txy
    norm = math.sqrt(ax * ax + ay * ay + tz * tz)
    # Body z (down) opposes the thrust; PX4's bodyzToAttitude adds the heading.
    q = bodyz_to_attitude((-ax / norm, -ay / norm, -tz / norm), yaw_ref_rad)
    thrust = hover_throttle * norm / GRAVITY_M_S2
    thrust = min(max(thrust, g.thrust_min), g.thrust_max)
    return AttitudeSetpoint(q, thrust)


# The fast ODOMETRY decode is shared with the offboard node (mavcore/fastcodec.py).
OdometrySample = OdometryFrame


class PeerReport(NamedTuple):
    """What one lockstep run measured.  Times in seconds, costs in µs per period."""

    periods: int
    period_us: int
    first_time_usec: int         # t_0: sim time of the first lockstep ODOMETRY answered
    sim_s: float
    wall_s: float
    periods_per_s: float
    rtf: float                   # simulated seconds per wall second
    peer_us_per_period: float    # time spent in the peer's own code (decode + law + encode/send)
    wait_us_per_period: float    # time blocked in recvfrom (plant + kernel)
    decode_us: float
    law_us: float
    encode_send_us: float
    frames_skipped: int          # frames not decoded (telemetry other than ODOMETRY/ACK/TEXT)
    acks: tuple                  # (command, result) in arrival order
    final_pos_ned_m: tuple


class LockstepError(RuntimeError):
    """The plant denied lockstep, timed out, or left lockstep during a run."""


class LockstepPeer:
    """Offboard peer on a plain UDP socket; bind it, then :meth:`enable` and :meth:`run`."""

    def __init__(self, bind_port: int = 0, plant_addr: tuple[str, int] | None = None,
                 sysid: int = 1, compid: int = OFFBOARD_COMPID,
                 target: tuple[int, int] = (1, PLANT_COMPID),
                 bind_host: str = "127.0.0.1", signing_key: bytes | None = None) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((bind_host, bind_port))
        self.port = self.sock.getsockname()[1]
        self.plant_addr = plant_addr     # learnt from the first datagram when None
        self.mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        if signing_key is not None:   # sign everything, accept only the plant's signed frames
            self.mav = signing.Parser(None, srcSystem=sysid, srcComponent=compid)
            self.mav.robust_parsing = True
            self.mav.signing = signing.Signing(signing_key, link_id=0)
        self.target = target
        self.statustexts: list[str] = []
        self.acks: list[tuple[int, int]] = []
        self.last_odom = None
        self.skipped = 0
        self._hb = mavlink2.MAVLink_heartbeat_message(
            mavlink2.MAV_TYPE_ONBOARD_CONTROLLER, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0,
            mavlink2.MAV_STATE_ACTIVE, 3)
        self._sp = mavlink2.MAVLink_set_attitude_target_message(
            0, target[0], target[1], ATT_MASK_IGNORE_RATES, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
            0.0)

    def close(self) -> None:
        self.sock.close()

    def __enter__(self) -> "LockstepPeer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- small I/O helpers -------------------------------------------------------------------
    def _send(self, msg) -> None:
        if self.plant_addr is None:
            self._recv(5.0)           # the plant sends to us (heartbeats) even before we speak
        self.sock.sendto(msg.pack(self.mav), self.plant_addr)

    def _recv(self, timeout_s: float):
        """Receive one datagram and return its decoded wanted message, or None."""
        self.sock.settimeout(timeout_s)
        try:
            data, addr = self.sock.recvfrom(2048)
        except socket.timeout:
            return None
        if self.plant_addr is None:
            self.plant_addr = addr
        return self._decode(data)

    def _decode(self, data: bytes):
        # MAVLink 2 header: 0xFD len incompat compat seq sysid compid msgid(3, LE).
        if len(data) < 12 or data[0] != 0xFD:
            return None
        msgid = data[7] | (data[8] << 8) | (data[9] << 16)
        if msgid not in _WANTED:
            self.skipped += 1
            return None
        try:
            msg = self.mav.decode(bytearray(data))
        except mavlink2.MAVError:
            return None
        if msgid == _ID_ACK:
            self.acks.append((msg.command, msg.result))
        elif msgid == _ID_STATUSTEXT:
            self.statustexts.append(msg.text)
        return msg

    def heartbeat(self) -> None:
        self._send(self._hb)

    def command_long(self, command: int, *params: float) -> None:
        p = list(params) + [0.0] * (7 - len(params))
        self._send(mavlink2.MAVLink_command_long_message(
            self.target[0], self.target[1], command, 0, *p))

    def wait_ack(self, command: int, timeout_s: float = 2.0) -> int | None:
        """Wait for COMMAND_ACK of `command`; return its result, or None on timeout."""
        deadline = time.monotonic() + timeout_s
        seen = len(self.acks)
        while time.monotonic() < deadline:
            self._recv(max(1e-3, deadline - time.monotonic()))
            for cmd, result in self.acks[seen:]:
                if cmd == command:
                    return result
            seen = len(self.acks)
        return None

    def collect(self, duration_s: float) -> list[tuple[float, object]]:
        """Decode every frame received for duration_s of wall time: [(monotonic_s, msg)]."""
        out = []
        deadline = time.monotonic() + duration_s
        while (remaining := deadline - time.monotonic()) > 0:
            self.sock.settimeout(remaining)
            try:
                data = self.sock.recv(2048)
            except socket.timeout:
                break
            now = time.monotonic()
            for msg in self.mav.parse_buffer(data) or ():
                if msg.get_msgId() == _ID_STATUSTEXT:
                    self.statustexts.append(msg.text)
                out.append((now, msg))
        return out

    # -- lockstep ----------------------------------------------------------------------------
    def enable(self, period_us: int = 10000, timeout_s: float = 3.0) -> int | None:
        """Send HEARTBEAT and the lockstep enable command; return the ack result (MAV_RESULT).

        Retries the command every 0.5 s until acked (UDP may drop it before the plant is up).
        ODOMETRY received before the ack is real-time telemetry and is dropped; :meth:`run`
        starts from the first ODOMETRY after it (t_k, docs/architecture.md).
        """
        deadline = time.monotonic() + timeout_s
        self.last_odom = None
        while time.monotonic() < deadline:
            self.heartbeat()
            self.command_long(LOCKSTEP_CMD, 1.0, float(period_us))
            result = self.wait_ack(LOCKSTEP_CMD, min(0.5, max(1e-3, deadline - time.monotonic())))
            if result is not None:
                return result
        return None

    def disable(self) -> None:
        self.command_long(LOCKSTEP_CMD, 0.0, 0.0)

    def run(self, periods: int, period_us: int, hover_throttle: float, ref_ned_m=(0.0, 0.0, -1.0),
            step_at_s: float | None = None, step_ned_m=(0.5, 0.0, 0.0), arm_at_s: float | None = None,
            timeout_s: float = 2.0, gains: HoverGains = HoverGains(),
            reset_at_start: bool = False) -> PeerReport:
        """Answer `periods` lockstep ODOMETRY frames; return the measured :class:`PeerReport`.

        Reference: hold ref_ned_m (NED, m), moved by step_ned_m from sim time step_at_s on (sim
        time since the first lockstep ODOMETRY).  With arm_at_s, arm at the first period with
        t >= arm_at_s and switch to OFFBOARD one period later.  With reset_at_start, send the
        reset command (31010: at rest at the origin) just before the first setpoint.  Everything
        that is sent depends only on the received ODOMETRY, so equal plants give equal bytes.
        """
        sock, mav, sp, addr = self.sock, self.mav, self._sp, self.plant_addr
        sock.settimeout(timeout_s)
        perf = time.perf_counter_ns
        odom = self.last_odom or self._wait_odometry(timeout_s)
        t0_us = odom.time_usec
        last_t = -1
        arm_k = None if arm_at_s is None else int(math.ceil(arm_at_s * 1e6 / period_us))
        hb_every = max(1, 1_000_000 // period_us)      # one HEARTBEAT per simulated second
        ref_a = tuple(ref_ned_m)
        ref_b = ref_a if step_at_s is None else tuple(r + d for r, d in zip(ref_a, step_ned_m))
        step_us = math.inf if step_at_s is None else step_at_s * 1e6
        t_dec = t_law = t_enc = t_wait = 0
        k = 0
        wall0 = time.perf_counter()
        while k < periods:
            if odom is not None and odom.time_usec > last_t:
                a = perf()
                t_k = odom.time_usec
                rel = t_k - t0_us
                ref = ref_b if rel >= step_us else ref_a
                spt = hover_attitude_setpoint((odom.x, odom.y, odom.z), (odom.vx, odom.vy, odom.vz),
                                              ref, 0.0, hover_throttle, gains)
                b = perf()
                if k % hb_every == 0:
                    self.heartbeat()
                if k == 0 and reset_at_start:
                    self.command_long(CMD_RESET, 0.0, 0.0, 0.0, 0.0)
                if k == arm_k:
                    self.command_long(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
                elif arm_k is not None and k == arm_k + 1:
                    self.command_long(mavlink2.MAV_CMD_DO_SET_MODE,
                                      float(mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
                                      float(Mode.OFFBOARD.main), float(Mode.OFFBOARD.sub))
                sp.time_boot_ms = t_k // 1000
                sp.q = spt.q_wxyz
                sp.thrust = spt.thrust
                sock.sendto(sp.pack(mav), addr)
                c = perf()
                t_law += b - a
                t_enc += c - b
                last_t = t_k
                self.last_odom = odom
                k += 1
                if k == periods:
                    break
            a = perf()
            try:
                data = sock.recv(2048)
            except socket.timeout:
                raise LockstepError(f"no ODOMETRY after period {k} within {timeout_s} s; "
                                    f"plant said {self.statustexts[-3:]}") from None
            b = perf()
            if data[7:10] == _ODOM_ID_LE and data[6] == PLANT_COMPID:   # not the payload's
                odom = decode_odometry(data, mav.signing)
            else:
                odom = None
                self._decode(data)
            t_wait += b - a
            t_dec += perf() - b
        wall = time.perf_counter() - wall0
        sim = periods * period_us * 1e-6
        lo = self.last_odom
        n = max(periods, 1)
        return PeerReport(periods, period_us, t0_us, sim, wall, periods / wall, sim / wall,
                          (t_dec + t_law + t_enc) / n / 1e3, t_wait / n / 1e3, t_dec / n / 1e3,
                          t_law / n / 1e3, t_enc / n / 1e3, self.skipped, tuple(self.acks),
                          (lo.x, lo.y, lo.z))

    def confirm(self, timeout_s: float = 2.0):
        """Wait for the ODOMETRY after the last answered one: the plant has advanced that period.

        Then the plant waits for the next setpoint, so stopping it now ends its state log at a
        well-defined step.
        """
        last = self.last_odom.time_usec if self.last_odom is not None else -1
        return self._wait_odometry(timeout_s, after_us=last)

    def _wait_odometry(self, timeout_s: float, after_us: int = -1):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self._recv(max(1e-3, deadline - time.monotonic()))
            if msg is not None and msg.get_msgId() == _ID_ODOMETRY and msg.time_usec > after_us \
                    and msg.get_srcComponent() == PLANT_COMPID:
                return msg
        raise LockstepError(f"no ODOMETRY after t = {after_us} us within {timeout_s} s")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sitl_plant.testing.lockstep_peer",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--bind", type=int, default=14540, help="API remote port to bind (udpin)")
    ap.add_argument("--plant", default=None, help="HOST:PORT of the plant's api_bind; default: "
                    "learnt from the first datagram received")
    ap.add_argument("--period-us", type=int, default=10000)
    ap.add_argument("--periods", type=int, default=1000)
    ap.add_argument("--hover-throttle", type=float, default=None,
                    help="default: from --airframe via mavcore.model.airframe")
    ap.add_argument("--airframe", default="x500")
    ap.add_argument("--arm-at-s", type=float, default=None)
    ap.add_argument("--step-at-s", type=float, default=None)
    ap.add_argument("--json", action="store_true", help="print the report as one JSON line")
    args = ap.parse_args(argv)
    hover = args.hover_throttle
    if hover is None:
        from mavcore.model.airframe import load_airframe
        hover = load_airframe(args.airframe).hover_throttle
    plant = None
    if args.plant:
        host, port = args.plant.rsplit(":", 1)
        plant = (host, int(port))
    with LockstepPeer(args.bind, plant) as peer:
        result = peer.enable(args.period_us)
        if result != mavlink2.MAV_RESULT_ACCEPTED:
            print(f"lockstep enable failed: ack result {result}", file=sys.stderr)
            return 1
        rep = peer.run(args.periods, args.period_us, hover, step_at_s=args.step_at_s,
                       arm_at_s=args.arm_at_s)
        peer.disable()
    if args.json:
        print(json.dumps(rep._asdict()))
    else:
        print(f"{rep.periods} periods of {rep.period_us} us: {rep.periods_per_s:.0f} periods/s, "
              f"sim/wall {rep.rtf:.1f}x; peer {rep.peer_us_per_period:.1f} us/period "
              f"(decode {rep.decode_us:.1f}, law {rep.law_us:.1f}, encode+send "
              f"{rep.encode_send_us:.1f}), waiting {rep.wait_us_per_period:.1f} us/period")
    return 0


if __name__ == "__main__":
    sys.exit(main())
