"""Fast decoding of the one message the lockstep hot path reads every period: ODOMETRY.

pymavlink's generic MAVLink.decode builds a Python object field by field, which for ODOMETRY's
42 covariance floats is most of its ~10 µs. Here framing, CRC (x25 with crc_extra) and the
payload layout are still pymavlink's own (x25crc, the message class's unpacker and field order);
only that generic construction is skipped (about 2 µs). Any frame this does not handle (signed,
another message, a bad CRC) returns None and goes through pymavlink as usual.
"""
from __future__ import annotations

import operator
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink2

ODOMETRY_ID = mavlink2.MAVLINK_MSG_ID_ODOMETRY


class OdometryFrame(NamedTuple):
    """ODOMETRY as PX4 sends it: pose in LOCAL_NED, velocity and rates in BODY_FRD."""

    time_usec: int
    x: float
    y: float
    z: float
    q1: float
    q2: float
    q3: float
    q4: float
    vx: float
    vy: float
    vz: float
    rollspeed: float
    pitchspeed: float
    yawspeed: float


def _wire_index(msgtype, name: str, element: int = 0) -> int:
    """Index of field `name` (array element) in msgtype.unpacker's tuple (wire order)."""
    idx = 0
    for field, length in zip(msgtype.ordered_fieldnames, msgtype.lengths):
        if field == name:
            return idx + element
        idx += length
    raise KeyError(name)


_ODOM = mavlink2.MAVLink_odometry_message
_FIELDS = [(f, 0) for f in ("time_usec", "x", "y", "z")] + [("q", i) for i in range(4)] + \
    [(f, 0) for f in ("vx", "vy", "vz", "rollspeed", "pitchspeed", "yawspeed")]
_GET = operator.itemgetter(*(_wire_index(_ODOM, f, i) for f, i in _FIELDS))
_EXTRA = bytes((_ODOM.crc_extra,))
_SIZE = _ODOM.unpacker.size
_UNPACK_FROM = _ODOM.unpacker.unpack_from
_ZEROS = bytes(_SIZE)
_new = tuple.__new__


def is_odometry(frame: bytes) -> bool:
    """An unsigned MAVLink 2 ODOMETRY frame filling the whole datagram (header check only)."""
    return (len(frame) >= 12 and frame[0] == 0xFD and not frame[2] & 0x01 and
            frame[7] == (ODOMETRY_ID & 0xFF) and frame[8] == ODOMETRY_ID >> 8 and
            frame[9] == 0 and len(frame) == 12 + frame[1])


def source(frame: bytes) -> tuple[int, int]:
    """(sysid, compid) of a MAVLink 2 frame."""
    return frame[5], frame[6]


def decode_odometry(frame: bytes) -> OdometryFrame | None:
    """The ODOMETRY fields of one unsigned MAVLink 2 frame; None if not one or its CRC fails."""
    n = len(frame) - 12
    if n < 0 or frame[0] != 0xFD or frame[1] != n or frame[2] & 0x01:
        return None
    if mavlink2.x25crc(frame[1:10 + n] + _EXTRA).crc != frame[10 + n] | frame[11 + n] << 8:
        return None
    payload = frame[10:10 + n] + _ZEROS if n < _SIZE else frame[10:10 + n]  # v2 trims zeros
    return _new(OdometryFrame, _GET(_UNPACK_FROM(payload)))
