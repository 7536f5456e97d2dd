"""Mission items and the mission steps (command, start, the items reached) the mission link
tests share."""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from gcs_cli.mission_transfer import WireItem
from mavcore.geo import DEFAULT_HOME, Geo

GEO = Geo(*DEFAULT_HOME)
NAN = math.nan
REL = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


def wp(n: float, e: float, alt: float = 2.0, hold: float = 0.0,
       cmd: int = mavlink.MAV_CMD_NAV_WAYPOINT) -> WireItem:
    lat, lon, _ = GEO.to_global((n, e, 0.0))
    return WireItem(REL, cmd, 1, hold, 0.0, 0.0, NAN, lat, lon, alt)


def takeoff(alt: float = 2.0) -> WireItem:
    return WireItem(REL, mavlink.MAV_CMD_NAV_TAKEOFF, 1, 0.0, 0.0, 0.0, NAN, 0, 0, alt)


def land(n: float, e: float) -> WireItem:
    return wp(n, e, 0.0, cmd=mavlink.MAV_CMD_NAV_LAND)


def _command(peer, command: int, *params: float) -> int:
    p = list(params) + [0.0] * (7 - len(params))
    for _ in range(3):
        peer.mav.command_long_send(1, 1, command, 0, *p)
        ack = peer.wait("COMMAND_ACK", 2.0, lambda m: m.command == command)
        if ack is not None:
            return ack.result
    raise AssertionError(f"no COMMAND_ACK for {command}")


def _start(peer) -> None:
    assert _command(peer, mavlink.MAV_CMD_MISSION_START, 0) == mavlink.MAV_RESULT_ACCEPTED
    assert _command(peer, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == \
        mavlink.MAV_RESULT_ACCEPTED


def _reached(peer, last: int, timeout_s: float = 30.0, before=()) -> list[int]:
    """The items reached until last, in order; the vehicle repeats the newest one at 1 Hz, so
    one already seen (or in before) is not counted again."""
    seen: list[int] = []
    while last not in seen:
        msg = peer.wait("MISSION_ITEM_REACHED", timeout_s,
                        lambda m: m.seq not in seen and m.seq not in before)
        assert msg is not None, f"reached so far {seen}"
        seen.append(msg.seq)
    return seen
