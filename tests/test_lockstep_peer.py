"""The minimal lockstep peer: its pure hover law, and its wire behaviour against a scripted plant."""
from __future__ import annotations

import math
import socket
import threading

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from sitl_plant.testing.lockstep_peer import (LOCKSTEP_CMD, HoverGains, LockstepPeer,
                                              hover_attitude_setpoint)


def _rotate(q, v):
    """v_ned = R(q) v_frd for q = (w, x, y, z)."""
    w, x, y, z = q
    r = ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
         (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
         (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))
    return tuple(sum(r[i][j] * v[j] for j in range(3)) for i in range(3))


def test_hover_at_reference_is_level_with_hover_thrust():
    sp = hover_attitude_setpoint((1.0, 2.0, -1.0), (0.0, 0.0, 0.0), (1.0, 2.0, -1.0), 0.0, 0.4)
    assert sp.q_wxyz == pytest.approx((1.0, 0.0, 0.0, 0.0), abs=1e-12)
    assert sp.thrust == pytest.approx(0.4)


@pytest.mark.parametrize("yaw_rad", [0.0, 1.0, -2.5, math.pi])
@pytest.mark.parametrize("err_ned", [(1.0, 0.0, 0.0), (0.0, -3.0, 0.5), (10.0, 10.0, -2.0)])
def test_thrust_axis_points_along_commanded_acceleration(yaw_rad, err_ned):
    gains = HoverGains()
    sp = hover_attitude_setpoint((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), err_ned, yaw_rad, 0.5, gains)
    assert math.fsum(c * c for c in sp.q_wxyz) == pytest.approx(1.0, abs=1e-12)
    thrust_dir_ned = _rotate(sp.q_wxyz, (0.0, 0.0, -1.0))
    # Horizontal thrust component points toward the position error.
    horiz = (thrust_dir_ned[0], thrust_dir_ned[1])
    assert horiz[0] * err_ned[0] + horiz[1] * err_ned[1] > 0.0
    tilt = math.acos(-thrust_dir_ned[2])
    assert tilt <= gains.tilt_max_rad + 1e-9
    # Body x axis keeps the commanded heading.
    fwd = _rotate(sp.q_wxyz, (1.0, 0.0, 0.0))
    assert math.atan2(fwd[1], fwd[0]) == pytest.approx(math.atan2(math.sin(yaw_rad),
                                                                  math.cos(yaw_rad)), abs=1e-9)


def test_thrust_is_clamped():
    low = hover_attitude_setpoint((0, 0, -5.0), (0, 0, 0), (0, 0, 0.0), 0.0, 0.5)
    high = hover_attitude_setpoint((0, 0, 0.0), (0, 0, 5.0), (0, 0, -10.0), 0.0, 0.5)
    # Falling is limited to a specific thrust of 0.2 g, i.e. 0.2 x hover throttle.
    assert low.thrust == pytest.approx(0.2 * 0.5)
    assert high.thrust == HoverGains().thrust_max


class _ScriptedPlant(threading.Thread):
    """Acts the plant's side of docs/architecture.md lockstep on a socket, records what it gets."""

    def __init__(self, peer_port: int, period_us: int, periods: int) -> None:
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(3.0)
        self.peer = ("127.0.0.1", peer_port)
        self.mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        self.period_us, self.periods = period_us, periods
        self.received: list = []
        self.error: Exception | None = None

    def _odom(self, t_us: int) -> None:
        z = -1e-3 * ((t_us - 5_000_000) // self.period_us)
        msg = self.mav.odometry_encode(t_us, 1, 12, 0.0, 0.0, z, [1, 0, 0, 0], 0, 0, 0, 0, 0, 0,
                                       [math.nan] * 21, [math.nan] * 21)
        self.sock.sendto(msg.pack(self.mav), self.peer)

    def _next(self):
        while True:
            data = self.sock.recv(2048)
            msgs = self.mav.parse_buffer(data) or []
            self.received.extend(msgs)
            if msgs:
                return msgs[-1]

    def run(self) -> None:
        try:
            hb = self.mav.heartbeat_encode(2, 12, 0, 0, 3, 3)
            self.sock.sendto(hb.pack(self.mav), self.peer)
            while True:
                msg = self._next()
                if msg.get_type() == "COMMAND_LONG" and msg.command == LOCKSTEP_CMD:
                    break
            ack = self.mav.command_ack_encode(LOCKSTEP_CMD, 0)
            self.sock.sendto(ack.pack(self.mav), self.peer)
            t_us = 5_000_000
            for _ in range(self.periods):
                self._odom(t_us)
                while True:
                    msg = self._next()
                    if msg.get_type() == "SET_ATTITUDE_TARGET":
                        assert msg.time_boot_ms == t_us // 1000
                        break
                t_us += self.period_us
        except Exception as exc:  # reported to the test thread
            self.error = exc


def test_peer_answers_each_odometry_and_sends_commands_at_fixed_periods():
    with LockstepPeer() as peer:
        plant = _ScriptedPlant(peer.port, 4000, 60)
        plant.start()
        assert peer.enable(4000) == 0
        rep = peer.run(60, 4000, 0.5, arm_at_s=0.1)
        plant.join(5.0)
    assert plant.error is None
    assert rep.periods == 60 and rep.sim_s == pytest.approx(0.24)
    names = [m.get_type() for m in plant.received]
    sps = [m for m in plant.received if m.get_type() == "SET_ATTITUDE_TARGET"]
    assert len(sps) == 60
    assert all(m.type_mask == 0x07 and 0.0 <= m.thrust <= 1.0 for m in sps)
    assert all(m.get_srcComponent() == 191 for m in plant.received)
    cmds = [(i, m.command) for i, m in enumerate(plant.received) if m.get_type() == "COMMAND_LONG"]
    # Arm at period ceil(0.1 s / 4 ms) = 25 and OFFBOARD one period later, each just before
    # that period's setpoint.
    arm_i = next(i for i, c in cmds if c == 400)
    mode_i = next(i for i, c in cmds if c == 176)
    assert names[:arm_i].count("SET_ATTITUDE_TARGET") == 25
    assert names[:mode_i].count("SET_ATTITUDE_TARGET") == 26
    mode = plant.received[mode_i]
    assert (mode.param1, mode.param2, mode.param3) == (1.0, 6.0, 0.0)
    assert rep.final_pos_ned_m[2] == pytest.approx(-0.059, rel=1e-6)  # the last ODOMETRY seen


def test_fast_odometry_decode_matches_pymavlink_and_checks_crc():
    from sitl_plant.testing.lockstep_peer import decode_odometry

    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    msg = mav.odometry_encode(123_456_789, 1, 12, 1.5, -2.25, -3.0, [1, 0, 0, 0], 0.1, -0.2, 0.3,
                              0, 0, 0, [math.nan] * 21, [math.nan] * 21)
    frame = bytes(msg.pack(mav))
    ref = mavlink2.MAVLink(None).decode(bytearray(frame))
    got = decode_odometry(frame)
    assert got is not None
    assert got == (ref.time_usec, ref.x, ref.y, ref.z, *ref.q, ref.vx, ref.vy, ref.vz,
                   ref.rollspeed, ref.pitchspeed, ref.yawspeed)
    # MAVLink 2 trims trailing zeros: a frame with zero covariances and ids is shorter.
    short = bytes(mav.odometry_encode(42, 0, 0, 0.5, 0, 0, [1, 0, 0, 0], 0, 0, 0, 0, 0, 0,
                                      [0.0] * 21, [0.0] * 21).pack(mav))
    assert len(short) < len(frame)
    assert decode_odometry(short) == (42, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                      0.0, 0.0, 0.0)
    corrupt = bytearray(frame)
    corrupt[20] ^= 0x01
    assert decode_odometry(bytes(corrupt)) is None
    hb = bytes(mav.heartbeat_encode(2, 12, 0, 0, 3).pack(mav))
    assert decode_odometry(hb) is None
