"""MAVLink 2 message signing: key files, the signature block, and its checks.

A signed frame carries incompat flag 0x01 and 13 more bytes after the CRC: the link id (1 byte),
a 48-bit timestamp in 10 µs units since 2015-01-01 00:00 UTC, and the first 6 bytes of
SHA-256(secret key + the frame up to and including the timestamp) (MAVLink's "Message signing"
guide; pymavlink `MAVLink_message.sign_packet` and `MAVLink.check_signature`, which this
matches byte for byte).

The rules a receiver applies (`verify`), as pymavlink and MAVLink's C library do:

- a stream is (link id, sysid, compid); each stream's timestamps must increase: a frame whose
  timestamp is not newer than the last accepted one of its stream is refused (a replay);
- a new stream is accepted only if its timestamp is no more than one minute behind the
  receiver's own;
- the sender's next timestamp is at least every timestamp it has accepted, and never behind the
  wall clock (`Signing.timestamp`), so a restarted or idle sender is not refused as stale.

Unlike pymavlink's own check, the signature is checked before the stream's timestamp is
advanced, so a forged frame with a future timestamp cannot lock a stream out.

Key files are PX4's (`src/modules/mavlink/mavlink_sign_control.cpp`): the 32-byte secret, then
the 64-bit little-endian timestamp (40 bytes). A file of the 32-byte secret alone is also read
(the timestamp then starts at the wall clock), so `head -c 32 /dev/urandom > key` makes one.
MAVProxy's `signing setup PASSPHRASE` uses SHA-256 of the passphrase as the key
(`passphrase_key`).
"""
from __future__ import annotations

import hashlib
import os
import struct
import time
from pathlib import Path
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink

KEY_LEN = 32                  # MAVLINK_SECRET_KEY_LENGTH
RECORD_LEN = KEY_LEN + 8      # PX4's key file: the secret, then the uint64 timestamp
SIGNATURE_LEN = mavlink.MAVLINK_SIGNATURE_BLOCK_LEN   # 13: link id, 6 timestamp, 6 signature
IFLAG_SIGNED = mavlink.MAVLINK_IFLAG_SIGNED
EPOCH_2015_S = 1420070400     # the signing timestamp's epoch (Unix seconds)
NEW_STREAM_WINDOW = 6000 * 1000   # a new stream may be one minute (10 µs units) behind us

# Unsigned messages PX4 accepts on a signed link (mavlink_sign_control.cpp unsigned_messages):
# radio modems and traffic receivers cannot sign.
UNSIGNED_ACCEPTED = frozenset((mavlink.MAVLINK_MSG_ID_RADIO_STATUS,
                               mavlink.MAVLINK_MSG_ID_ADSB_VEHICLE,
                               mavlink.MAVLINK_MSG_ID_COLLISION))

_TS = struct.Struct("<Q")
_sha256 = hashlib.sha256


def now_timestamp() -> int:
    """The wall clock as a signing timestamp (10 µs units since 2015-01-01 UTC)."""
    return int((max(time.time(), EPOCH_2015_S) - EPOCH_2015_S) * 100_000)


class KeyFileError(ValueError):
    """A key file that cannot be used; the message names the file and the fix."""


class SigningKey(NamedTuple):
    secret: bytes
    timestamp: int   # the newest timestamp known to have been used with it (0: none)


def passphrase_key(passphrase: str) -> bytes:
    """MAVProxy's key for `signing setup PASSPHRASE` (modules/mavproxy_signing.py)."""
    return hashlib.sha256(passphrase.encode()).digest()


def read_key_file(path: str | Path, missing_ok: bool = False) -> SigningKey | None:
    """The key in path (40 bytes as PX4 writes it, or the 32-byte secret alone). None when
    the key is all zeros with timestamp 0 (PX4: signing disabled), or, with missing_ok, when
    the file does not exist or is empty (not provisioned yet). Raises KeyFileError naming the
    fix."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        if missing_ok:
            return None
        raise KeyFileError(f"signing key file {str(p)!r} not found: make one with "
                           f"`head -c 32 /dev/urandom > {p}` and give every process the same "
                           "file") from None
    except OSError as exc:
        raise KeyFileError(f"cannot read signing key file {str(p)!r}: {exc.strerror}; "
                           "fix its permissions or give another file") from None
    if not data and missing_ok:
        return None
    if len(data) not in (KEY_LEN, RECORD_LEN):
        raise KeyFileError(f"signing key file {str(p)!r} has {len(data)} bytes: a key is "
                           f"{KEY_LEN} bytes (or {RECORD_LEN}: key and timestamp, as PX4 writes "
                           f"it); make one with `head -c 32 /dev/urandom > {p}`")
    secret = data[:KEY_LEN]
    timestamp = _TS.unpack(data[KEY_LEN:])[0] if len(data) == RECORD_LEN else 0
    if timestamp == 0 and not any(secret):
        return None
    return SigningKey(secret, timestamp)


def write_key_file(path: str | Path, key: SigningKey) -> None:
    """Write key as PX4 does (secret + uint64 timestamp, mode 0600), atomically."""
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        os.write(fd, bytes(key.secret) + _TS.pack(key.timestamp))
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, p)


class Signing(mavlink.MAVLinkSigning):
    """pymavlink's signing state whose timestamp never falls behind the wall clock (MAVProxy
    raises it every 10 s for the same reason: modules/mavproxy_signing.py idle_task), so a
    receiver's "new stream within one minute" rule holds however long a link was idle."""

    def __init__(self, secret: bytes, link_id: int, timestamp: int = 0,
                 streams: dict | None = None, allow_unsigned=None):
        super().__init__()
        self.secret_key = bytes(secret)
        self.link_id = link_id
        self.sign_outgoing = True
        self.allow_unsigned_callback = allow_unsigned
        if streams is not None:   # shared by the links of one process (PX4: global streams)
            self.stream_timestamps = streams
        self._timestamp = max(timestamp, now_timestamp())

    @property
    def timestamp(self) -> int:   # type: ignore[override]
        now = now_timestamp()
        if now > self._timestamp:
            self._timestamp = now
        return self._timestamp

    @timestamp.setter
    def timestamp(self, value: int) -> None:
        self._timestamp = value


def signature_block(signing, signed_part: bytes) -> bytes:
    """The 13 bytes that follow the CRC of signed_part (a frame with IFLAG_SIGNED set), from
    signing's link id and next timestamp; advances the timestamp (pymavlink's sign_packet)."""
    stamp = signing.timestamp
    head = struct.pack("<BQ", signing.link_id, stamp)[:7]
    signing.timestamp = stamp + 1
    return head + _sha256(signing.secret_key + signed_part + head).digest()[:6]


def resign(signing, frame: bytes) -> bytes:
    """frame (a signed one) with a fresh signature block: the same message sent again is not a
    replay (a receiver refuses a timestamp it has seen)."""
    if not frame[0] == 0xFD or not frame[2] & IFLAG_SIGNED or signing.secret_key is None:
        return frame
    body = frame[:-SIGNATURE_LEN]
    return body + signature_block(signing, body)


def verify(signing, frame) -> bool:
    """True if frame (one whole signed MAVLink 2 frame) carries a valid signature under
    signing.secret_key with a timestamp its stream has not seen; on success the stream's
    timestamp and the own timestamp are advanced (module docstring)."""
    if _sha256(signing.secret_key + frame[:-6]).digest()[:6] != frame[-6:]:
        return False
    stamp = int.from_bytes(frame[-12:-6], "little")
    key = (frame[-13], frame[5], frame[6])   # link id, sysid, compid
    streams = signing.stream_timestamps
    last = streams.get(key)
    own = signing.timestamp
    if last is not None:
        if stamp <= last:
            return False
    elif stamp + NEW_STREAM_WINDOW < own:
        return False
    streams[key] = stamp
    if stamp > own:
        signing.timestamp = stamp
    return True


def signed_by(signing, datagram: bytes) -> bool:
    """True if the first frame of datagram is signed with signing's key (the signature only:
    no timestamp rule, no state changed). Cheap enough to ask of a datagram from a new
    address before a link adopts it as its peer."""
    n = len(datagram)
    if n < 25 or datagram[0] != 0xFD or not datagram[2] & IFLAG_SIGNED:
        return False
    end = 12 + datagram[1] + SIGNATURE_LEN
    return end <= n and \
        _sha256(signing.secret_key + datagram[:end - 6]).digest()[:6] == datagram[end - 6:end]


class Parser(mavlink.MAVLink):
    """pymavlink's parser with `verify` as its signature check."""

    def check_signature(self, msgbuf, srcSystem, srcComponent) -> bool:   # noqa: N803
        return verify(self.signing, msgbuf)
