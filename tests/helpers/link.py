"""pymavlink helpers for the link-level tests: commands with their acks, parameters, the
plant's HEARTBEAT and position, a takeoff to Hold. Every wait is bounded (conftest.MavPeer).
"""
from __future__ import annotations

import math
import struct
import time

from pymavlink import mavutil

MAV = mavutil.mavlink
NAN = math.nan
HOLD = 0x03040000            # AUTO_LOITER custom_mode (PX4 commander/px4_custom_mode.h)
TAKEOFF_ALT_M = 2.5          # MIS_TAKEOFF_ALT default


def command(peer, cmd: int, *params: float, target=(1, 1), timeout_s: float = 2.0):
    """COMMAND_LONG to target; the plant's COMMAND_ACK for it addressed to us, or None."""
    p = (list(params) + [0.0] * 7)[:7]
    peer.mav.command_long_send(*target, cmd, 0, *p)
    return peer.wait("COMMAND_ACK", timeout_s, lambda m: m.command == cmd,
                     src=(target[0], 1))


def request(peer, cmd: int, msg_type: str, *params: float, timeout_s: float = 2.0):
    """COMMAND_LONG to (1, 1) that should make the plant send msg_type (sent before or after
    the ack): (ack result or None, the message or None)."""
    p = (list(params) + [0.0] * 7)[:7]
    peer.mav.command_long_send(1, 1, cmd, 0, *p)
    ack = msg = None
    deadline = time.monotonic() + timeout_s
    while (ack is None or msg is None) and time.monotonic() < deadline:
        m = peer.wait(None, deadline - time.monotonic())
        if m is not None and m.get_type() == "COMMAND_ACK" and m.command == cmd:
            ack = m
        elif m is not None and m.get_type() == msg_type:
            msg = m
    return result(ack), msg


def result(ack) -> int | None:
    return None if ack is None else ack.result


def set_param(peer, name: str, value: float, int32: bool = False) -> None:
    """PARAM_SET (INT32 bytewise, as PX4) and wait for the echoed PARAM_VALUE."""
    wire = struct.unpack("<f", struct.pack("<i", int(value)))[0] if int32 else float(value)
    ptype = MAV.MAV_PARAM_TYPE_INT32 if int32 else MAV.MAV_PARAM_TYPE_REAL32
    peer.mav.param_set_send(1, 1, name.encode(), wire, ptype)
    echo = peer.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == name)
    assert echo is not None, f"PARAM_SET {name}: no PARAM_VALUE"
    got = struct.unpack("<i", struct.pack("<f", echo.param_value))[0] if int32 \
        else echo.param_value
    assert got == (int(value) if int32 else value), (name, value, got)


def heartbeat(peer, timeout_s: float = 2.5, predicate=lambda m: True, sysid: int = 1):
    return peer.wait("HEARTBEAT", timeout_s, predicate, src=(sysid, 1))


def armed(hb) -> bool:
    return bool(hb.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED)


def position(peer, predicate=lambda m: True, timeout_s: float = 2.0):
    return peer.wait("LOCAL_POSITION_NED", timeout_s, predicate)


def take_off(peer) -> None:
    """Arm, NAV_TAKEOFF with NaN altitude (MIS_TAKEOFF_ALT) and wait for Hold at altitude."""
    assert result(command(peer, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)) == 0, "arm"
    assert result(command(peer, MAV.MAV_CMD_NAV_TAKEOFF, *[NAN] * 7)) == 0, "takeoff"
    up = position(peer, lambda m: m.z < -(TAKEOFF_ALT_M - 0.3), timeout_s=15.0)
    assert up is not None, "did not climb to the takeoff altitude"
    assert heartbeat(peer, 5.0, lambda m: m.custom_mode == HOLD) is not None, "no Hold"


def reposition_north(api, north_m: float, yaw_rad: float = NAN):
    """DO_REPOSITION (COMMAND_LONG: p4 yaw, p5/p6 lat/lon deg, p7 AMSL; NaN keeps)."""
    home = api.wait("HOME_POSITION", 3.0)
    lat = home.latitude * 1e-7 + math.degrees(north_m / 6371000.0)
    return result(command(api, MAV.MAV_CMD_DO_REPOSITION, -1, 1, 0, yaw_rad, lat,
                          home.longitude * 1e-7, NAN))


def rate_hz_sim(msgs) -> float:
    """Rate of a list of messages in sim time, from their time_boot_ms."""
    span_s = (msgs[-1].time_boot_ms - msgs[0].time_boot_ms) * 1e-3
    return (len(msgs) - 1) / span_s
