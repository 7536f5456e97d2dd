"""Acceptance: malformed and hostile input on the API link is rejected, counted and survived.

Rules checked (docs/architecture.md "Bad input"; PX4 src/modules/mavlink/mavlink_receiver.cpp):
- frames that fail to parse or fail the CRC are dropped (a PING with a bad CRC gets no reply)
  and increment the RX_REJECT counter (NAMED_VALUE_INT at 1 Hz on every link, and
  SYS_STATUS.errors_comm);
- an unknown COMMAND_LONG is acked 3 UNSUPPORTED; a required parameter that is NaN is acked
  2 DENIED or 4 FAILED and changes nothing; a NaN attitude setpoint is rejected; all are counted;
- afterwards the plant still sends HEARTBEAT and answers PING.
All cases run against one plant, in order, and every failed expectation is reported together.
"""
from __future__ import annotations

import itertools
import math
import random
import struct

from pymavlink import mavutil

MAV = mavutil.mavlink
NAN = math.nan
REJECT_UPDATE_S = 3.0     # the counter is published at 1 Hz
_ping_seq = itertools.count(1000)


def reject_count(peer, newer_than: int = -1) -> int | None:
    """Latest RX_REJECT value greater than newer_than, or None within REJECT_UPDATE_S."""
    msg = peer.wait("NAMED_VALUE_INT", REJECT_UPDATE_S,
                    lambda m: m.name == "RX_REJECT" and m.value > newer_than)
    return None if msg is None else msg.value


def ping(peer, frame: bytes | None = None, timeout_s: float = 1.0):
    """Send a PING to all (0, 0), or frame instead if given; return the plant's reply or None."""
    seq = next(_ping_seq)
    msg = MAV.MAVLink_ping_message(seq, seq, 0, 0)
    peer.send_raw(frame(msg.pack(peer.mav)) if frame else msg.pack(peer.mav))
    return peer.wait("PING", timeout_s, lambda m: m.seq == seq and m.target_system == 255
                     and m.target_component == 190)


def frame_with_unknown_id(peer, msgid: int = 0xABCDE) -> bytes:
    """A well-formed MAVLink 2 frame whose message id no dialect defines (CRC extra 0)."""
    payload = b"\x01\x02\x03\x04"
    header = struct.pack("<BBBBBBBHB", 0xFD, len(payload), 0, 0, 0, 255, 190,
                         msgid & 0xFFFF, msgid >> 16)
    crc = mavutil.x25crc(header[1:] + payload)
    crc.accumulate(bytes([0]))
    return header + payload + struct.pack("<H", crc.crc)


def command(peer, cmd: int, *params: float, timeout_s: float = 2.0):
    """COMMAND_LONG to (1, 1); the plant's COMMAND_ACK for it, or None."""
    p = (list(params) + [0.0] * 7)[:7]
    peer.mav.command_long_send(1, 1, cmd, 0, *p)
    return peer.wait("COMMAND_ACK", timeout_s, lambda m: m.command == cmd)


def test_malformed_input_is_rejected_counted_and_survived(sitl_plant, mavlink_peer):
    peer = mavlink_peer(sitl_plant.api_url)
    problems: list[str] = []
    count = reject_count(peer)
    assert count is not None, "no NAMED_VALUE_INT RX_REJECT within 3 s"

    def expect_counted(case: str) -> None:
        nonlocal count
        newer = reject_count(peer, newer_than=count)
        if newer is None:
            problems.append(f"{case}: RX_REJECT did not rise above {count}")
        else:
            count = newer

    rng = random.Random(7)
    peer.send_raw(bytes(b for b in rng.randbytes(300) if b not in (0xFD, 0xFE)))
    expect_counted("garbage bytes")   # no start byte at all: nothing to parse as a frame
    # Streams may be parsed across datagrams (as PX4 does), so every broken frame below is
    # complete within its datagram or completed by zeros: no case leaks into the next one.
    tail_bytes = bytes(b for b in rng.randbytes(40) if b not in (0xFD, 0xFE))
    peer.send_raw(bytes([0xFD, 5, 0, 0]) + tail_bytes)
    expect_counted("start byte followed by garbage")

    full = MAV.MAVLink_ping_message(1, 1, 0, 0).pack(peer.mav)
    peer.send_raw(full[: len(full) // 2])
    peer.send_raw(bytes(300))
    expect_counted("truncated frame")
    if ping(peer, frame=lambda f: f[:-1] + bytes([f[-1] ^ 0xFF])) is not None:
        problems.append("a PING with a bad CRC was answered")
    expect_counted("bad CRC")

    peer.send_raw(frame_with_unknown_id(peer))
    if ping(peer) is None:   # unknown ids may be dropped or routed, but must not stall the parser
        problems.append("no PING reply after a frame with an unknown message id")

    ack = command(peer, 42600, 1, 0)        # MAV_CMD_DO_WINCH: no winch on a quadrotor
    if ack is None or ack.result != MAV.MAV_RESULT_UNSUPPORTED:
        problems.append(f"unknown command: ack {ack} (want result 3 UNSUPPORTED)")
    expect_counted("unknown command")

    ack = command(peer, MAV.MAV_CMD_COMPONENT_ARM_DISARM, NAN)
    if ack is None or ack.result not in (MAV.MAV_RESULT_DENIED, MAV.MAV_RESULT_FAILED):
        problems.append(f"ARM_DISARM p1=NaN: ack {ack} (want 2 DENIED or 4 FAILED)")
    heartbeat = peer.wait("HEARTBEAT", 2.0)
    if heartbeat is None or heartbeat.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED:
        problems.append(f"ARM_DISARM p1=NaN: heartbeat {heartbeat} (want disarmed)")
    expect_counted("ARM_DISARM with NaN")

    peer.mav.set_attitude_target_send(0, 1, 1, 0, [NAN, NAN, NAN, NAN], 0, 0, 0, 0.5)
    expect_counted("SET_ATTITUDE_TARGET with NaN quaternion")

    status = peer.wait("SYS_STATUS", 2.0)
    if status is None or status.errors_comm < count:
        problems.append(f"SYS_STATUS.errors_comm {status and status.errors_comm} "
                        f"(want the RX_REJECT count, >= {count})")
    if peer.wait("HEARTBEAT", 2.5) is None:
        problems.append("no HEARTBEAT after the malformed input")
    if ping(peer) is None:
        problems.append("no PING reply after the malformed input")
    assert not problems, "\n".join(problems)
