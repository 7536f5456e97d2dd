"""Fast encoding and decoding of the messages the lockstep hot path carries every period:
ODOMETRY (plant -> offboard) and SET_ATTITUDE_TARGET (offboard -> plant).

pymavlink's generic MAVLink.decode and message.pack build Python objects field by field, which
for ODOMETRY's 42 covariance floats is most of their ~6-10 µs. Here framing, CRC (x25 with
crc_extra: pymavlink's x25crc) and the payload layout (the message class's struct and field
order) are still pymavlink's own; only the generic object construction is skipped. The frames
are byte-identical to pymavlink's (tests/test_mavfast.py). Any frame this does not handle
(another message, a bad CRC, a signature it cannot accept) returns None and goes through
pymavlink as usual.

Signing (mavcore/signing.py): an encoder whose `mav.signing.sign_outgoing` is set gets signed
frames (incompat flag 0x01, the signature block with its link id and next timestamp), as
pymavlink would pack them. A decoder given a link's signing state with a key accepts only
frames signed with it (`signing.verify`: signature, stream timestamp); an unsigned frame then
returns None, and pymavlink's parser applies the link's unsigned-message policy and counts it.
"""
from __future__ import annotations

import math
import operator
import struct
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink2

from mavcore import signing as _signing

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
_new = tuple.__new__


def _header_ok(frame: bytes, msg_id: int, signed: bool) -> bool:
    """A MAVLink 2 frame of msg_id, signed or not as asked, filling the whole datagram (header
    check only)."""
    return (len(frame) >= 12 and frame[0] == 0xFD and bool(frame[2] & 0x01) == signed and
            frame[7] == (msg_id & 0xFF) and frame[8] == msg_id >> 8 and
            frame[9] == 0 and len(frame) == 12 + frame[1] + (13 if signed else 0))


def skippable(datagram: bytes, wanted_ids) -> bool:
    """True if datagram is exactly one MAVLink 2 frame (signed or not) whose message id is not
    in wanted_ids: a reader that only handles wanted_ids may drop it without decoding. Anything
    else (MAVLink 1, several frames, a malformed header) is not skippable: parse it."""
    n = len(datagram)
    return (n >= 12 and datagram[0] == 0xFD and
            n == 12 + datagram[1] + (13 if datagram[2] & 0x01 else 0) and
            (datagram[7] | datagram[8] << 8 | datagram[9] << 16) not in wanted_ids)


def _payload(frame: bytes, msg_id: int, crc_extra: bytes, size: int,
             signing=None) -> bytes | None:
    """The payload of one MAVLink 2 frame of msg_id, zero-filled back to size bytes (MAVLink 2
    trims trailing zeros) and cut to it (extension fields dropped); None if the datagram is not
    exactly one such frame or its CRC (x25 with crc_extra) fails. Without a key in signing the
    frame must be unsigned; with one, signed with that key (module docstring)."""
    keyed = signing is not None and signing.secret_key is not None
    if not _header_ok(frame, msg_id, keyed):
        return None
    n = frame[1]
    if mavlink2.x25crc(frame[1:10 + n] + crc_extra).crc != frame[10 + n] | frame[11 + n] << 8:
        return None
    if keyed and not _signing.verify(signing, frame):
        return None
    payload = frame[10:10 + n]
    return payload + bytes(size - n) if n < size else payload[:size]


def source(frame: bytes) -> tuple[int, int]:
    """(sysid, compid) of a MAVLink 2 frame."""
    return frame[5], frame[6]


def decode_odometry(frame: bytes, signing=None) -> OdometryFrame | None:
    """The ODOMETRY fields of one MAVLink 2 frame; None if not one, its CRC fails or (with a
    key in signing, the link's signing state) it is not validly signed."""
    payload = _payload(frame, ODOMETRY_ID, _EXTRA, _SIZE, signing)
    return None if payload is None else _new(OdometryFrame, _GET(_UNPACK_FROM(payload)))


# ---- ODOMETRY, encoding (the plant's lockstep state message) ------------------------------
_ODOM_PACK = _ODOM.unpacker.pack
_ODOM_SLOTS = [_wire_index(_ODOM, f, i) for f, i in _FIELDS]
_HEADER = struct.Struct("<BBBBBBBHB")
_CRC = struct.Struct("<H")


def odometry_template(frame_id: int, child_frame_id: int, quality: int) -> list:
    """Wire-order payload values with everything but the 14 state fields filled: both
    covariances 'unknown' (first element NaN, the rest 0, as PX4), estimator type 0, reset
    counter 0."""
    values: list = [0] * len(_ODOM.unpacker.unpack(bytes(_SIZE)))
    for name, value in (("frame_id", frame_id), ("child_frame_id", child_frame_id),
                        ("quality", quality)):
        values[_wire_index(_ODOM, name)] = value
    for name in ("pose_covariance", "velocity_covariance"):
        start = _wire_index(_ODOM, name)
        values[start:start + 21] = [math.nan] + [0.0] * 20
    return values


class OdometryMessage(NamedTuple):
    """Stands in for pymavlink's ODOMETRY message where only .pack(mav) is needed (Link.send,
    defer): pack_odometry of these 14 fields (OdometryFrame's order) on template."""

    template: list
    fields: tuple

    def pack(self, mav) -> bytes:
        return pack_odometry(mav, self.template, self.fields)


def pack_odometry(mav, template: list, fields: tuple) -> bytes:
    """One ODOMETRY frame from mav (its seq, sysid, compid, signing), byte-identical to
    mav.odometry_encode(...).pack(mav); fields are OdometryFrame's 14 values in its order.
    Does not advance mav.seq (the caller's Link.send_frame does)."""
    values = template
    for slot, value in zip(_ODOM_SLOTS, fields):
        values[slot] = value
    return _frame(mav, ODOMETRY_ID, _EXTRA, _ODOM_PACK(*values))


def _frame(mav, msg_id: int, crc_extra: bytes, payload: bytes) -> bytes:
    """A MAVLink 2 frame around payload, as pymavlink's MAVLink_message._pack: signed (flag
    0x01 and the signature block; mav.signing's timestamp advances) when mav signs."""
    n = len(payload)
    while n > 1 and payload[n - 1] == 0:   # MAVLink 2 trims trailing zero bytes
        n -= 1
    signing = mav.signing
    signed = signing.sign_outgoing
    body = _HEADER.pack(0xFD, n, _signing.IFLAG_SIGNED if signed else 0, 0, mav.seq,
                        mav.srcSystem, mav.srcComponent, msg_id & 0xFFFF,
                        msg_id >> 16) + payload[:n]
    frame = body + _CRC.pack(mavlink2.x25crc(body[1:] + crc_extra).crc)
    return frame + _signing.signature_block(signing, frame) if signed else frame


# ---- SET_ATTITUDE_TARGET, decoding (the offboard's per-period setpoint) --------------------
SET_ATTITUDE_TARGET_ID = mavlink2.MAVLINK_MSG_ID_SET_ATTITUDE_TARGET
_SAT = mavlink2.MAVLink_set_attitude_target_message


class AttitudeTargetFrame(NamedTuple):
    """SET_ATTITUDE_TARGET's fields under pymavlink's names, plus the frame's source; answers
    get_type / get_srcSystem / get_srcComponent as a pymavlink message does, so the plant's
    handler takes either."""

    time_boot_ms: int
    target_system: int
    target_component: int
    type_mask: int
    q: tuple
    body_roll_rate: float
    body_pitch_rate: float
    body_yaw_rate: float
    thrust: float
    src_system: int
    src_component: int

    def get_type(self) -> str:
        return "SET_ATTITUDE_TARGET"

    def get_srcSystem(self) -> int:   # noqa: N802 (pymavlink's name)
        return self.src_system

    def get_srcComponent(self) -> int:   # noqa: N802
        return self.src_component


_SAT_EXTRA = bytes((_SAT.crc_extra,))
_SAT_SIZE = _SAT.unpacker.size
_SAT_UNPACK_FROM = _SAT.unpacker.unpack_from
_SAT_IDX = {name: _wire_index(_SAT, name) for name in (
    "time_boot_ms", "target_system", "target_component", "type_mask", "body_roll_rate",
    "body_pitch_rate", "body_yaw_rate", "thrust")}
_SAT_Q = _wire_index(_SAT, "q")


def decode_set_attitude_target(frame: bytes, signing=None) -> AttitudeTargetFrame | None:
    """SET_ATTITUDE_TARGET from one MAVLink 2 frame; None if not one, its CRC fails or (with a
    key in signing) it is not validly signed (the caller then hands the datagram to pymavlink,
    which refuses or decodes it)."""
    payload = _payload(frame, SET_ATTITUDE_TARGET_ID, _SAT_EXTRA, _SAT_SIZE, signing)
    if payload is None:
        return None
    v = _SAT_UNPACK_FROM(payload)
    i = _SAT_IDX
    return AttitudeTargetFrame(v[i["time_boot_ms"]], v[i["target_system"]],
                               v[i["target_component"]], v[i["type_mask"]],
                               v[_SAT_Q:_SAT_Q + 4], v[i["body_roll_rate"]],
                               v[i["body_pitch_rate"]], v[i["body_yaw_rate"]], v[i["thrust"]],
                               frame[5], frame[6])


_SAT_PACK = _SAT.unpacker.pack


def pack_set_attitude_target(mav, time_boot_ms: int, target_system: int,
                             target_component: int, type_mask: int, q_wxyz, body_roll_rate: float,
                             body_pitch_rate: float, body_yaw_rate: float,
                             thrust: float) -> bytes:
    """mav.set_attitude_target_encode(...).pack(mav), byte for byte (signed when mav signs; the
    thrust_body extension left out, as pymavlink packs it). Does not advance mav.seq."""
    return _frame(mav, SET_ATTITUDE_TARGET_ID, _SAT_EXTRA, _SAT_PACK(
        time_boot_ms, q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3], body_roll_rate,
        body_pitch_rate, body_yaw_rate, thrust, target_system, target_component, type_mask))


# ---- any fixed-size message without arrays, encoding (the streams a GCS asks for at 50 Hz) ----
class FastMessage(NamedTuple):
    """Stands in for a pymavlink message where only .pack(mav) is needed (Link.send / defer):
    msgtype's fields in its declared order, packed as msgtype(...).pack(mav) would."""

    msgtype: type
    values: tuple

    def pack(self, mav) -> bytes:
        t = self.msgtype
        order = _WIRE_ORDER.get(t)
        if order is None:
            order = _WIRE_ORDER[t] = _wire_order(t)
        v = self.values
        return _frame(mav, t.id, bytes((t.crc_extra,)), t.unpacker.pack(*[v[i] for i in order]))


_WIRE_ORDER: dict = {}


def _wire_order(msgtype) -> list[int]:
    if any(n != 1 for n in msgtype.lengths):
        raise TypeError(f"{msgtype.msgname}: FastMessage handles no array fields")
    names = list(msgtype.fieldnames)
    if len(msgtype.ordered_fieldnames) != len(names):   # extension fields: not handled
        raise TypeError(f"{msgtype.msgname}: FastMessage handles no extension fields")
    return [names.index(n) for n in msgtype.ordered_fieldnames]
