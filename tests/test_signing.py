"""MAVLink 2 signing (mavcore/signing.py, the fast codecs, the link): the fast codecs' signed
frames are pymavlink's byte for byte and verify in pymavlink; the checks refuse a wrong key, a
replayed or stale timestamp and unsigned frames; key files read and write as PX4's."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavcore import fastcodec as mavfast
from mavcore import signing
from mavcore.link import Endpoint, Link

KEY = bytes(range(1, 33))


def _signing_pair(link_id: int = 3, key: bytes = KEY):
    """Two encoders of one sender with identical signing states (pymavlink's plain one), their
    timestamp the wall clock's now (taken per test: a receiver refuses a new stream more than a
    minute behind its own clock, and a test may run minutes after its module was imported)."""
    out = []
    stamp = signing.now_timestamp()
    for _ in range(2):
        mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=191)
        mav.signing.secret_key, mav.signing.sign_outgoing = key, True
        mav.signing.link_id, mav.signing.timestamp = link_id, stamp
        out.append(mav)
    return out


def _receiver(key: bytes = KEY):
    rx = signing.Parser(None)
    rx.signing = signing.Signing(key, link_id=0)
    return rx


def test_fast_set_attitude_target_signed_is_pymavlinks_frame():
    fast, ref = _signing_pair()
    stamp = fast.signing.timestamp
    for i in range(5):
        fast.seq = ref.seq = i
        q = (0.9, 0.1, -0.2, 0.3)
        frame = mavfast.pack_set_attitude_target(fast, 1234 + i, 1, 1, 7, q, 0.0, 0.0, 0.2, 0.6)
        want = ref.set_attitude_target_encode(1234 + i, 1, 1, 7, q, 0.0, 0.0, 0.2, 0.6).pack(ref)
        assert frame == want
        assert frame[2] & signing.IFLAG_SIGNED and frame[-13] == 3   # flag 0x01, link id
    assert fast.signing.timestamp == ref.signing.timestamp == stamp + 5


def test_fast_odometry_signed_is_pymavlinks_frame_and_decodes_in_pymavlink():
    fast, ref = _signing_pair(link_id=1)
    template = mavfast.odometry_template(mavlink.MAV_FRAME_LOCAL_NED,
                                         mavlink.MAV_FRAME_BODY_FRD, 100)
    fields = (10_000, 1.0, -2.0, -3.0, 1.0, 0.0, 0.0, 0.0, 0.1, 0.2, 0.3, 0.0, 0.0, 0.4)
    nan21 = [math.nan] + [0.0] * 20
    frame = mavfast.pack_odometry(fast, template, fields)
    want = ref.odometry_encode(10_000, mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_BODY_FRD,
                               1.0, -2.0, -3.0, (1.0, 0.0, 0.0, 0.0), 0.1, 0.2, 0.3, 0.0, 0.0,
                               0.4, nan21, nan21, 0, 0, 100).pack(ref)
    assert frame == want
    rx = mavlink.MAVLink(None)          # pymavlink's own check_signature verifies it
    rx.signing.secret_key = KEY
    msg = rx.decode(bytearray(frame))
    assert msg.get_type() == "ODOMETRY" and msg.time_usec == 10_000
    assert rx.signing.goodsig_count == 1
    # the fast decoder with the receiving link's signing state accepts it once: not replayed
    state = signing.Signing(KEY, link_id=0)
    assert mavfast.decode_odometry(frame, state).time_usec == 10_000
    assert mavfast.decode_odometry(frame, state) is None          # the same timestamp again
    assert mavfast.decode_odometry(frame) is None                 # signed, no key: pymavlink's
    assert mavfast.decode_odometry(frame, signing.Signing(bytes(32 * [7]), 0)) is None


def test_fast_decoder_with_a_key_refuses_unsigned_frames():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=191)
    frame = mavfast.pack_set_attitude_target(mav, 1, 1, 1, 7, (1, 0, 0, 0), 0, 0, 0, 0.5)
    assert mavfast.decode_set_attitude_target(frame) is not None
    assert mavfast.decode_set_attitude_target(frame, signing.Signing(KEY, 0)) is None


def test_verify_refuses_wrong_key_replay_and_stale_new_stream_and_takes_newer():
    mav, _ = _signing_pair()
    mav.signing.timestamp = signing.now_timestamp()
    rx = _receiver()
    first = mav.heartbeat_encode(2, 12, 0, 0, 4).pack(mav)
    second = mav.heartbeat_encode(2, 12, 0, 0, 4).pack(mav)
    assert rx.decode(bytearray(first)).get_type() == "HEARTBEAT"
    with pytest.raises(Exception):
        rx.decode(bytearray(first))                    # replay: timestamp not newer
    assert rx.decode(bytearray(second)).get_type() == "HEARTBEAT"
    assert not signing.verify(signing.Signing(bytes(32), 0), second)   # wrong key
    stale, _ = _signing_pair(link_id=9)                # a new stream over a minute behind
    stale.signing.timestamp = signing.now_timestamp() - 2 * signing.NEW_STREAM_WINDOW
    assert not signing.verify(rx.signing, stale.heartbeat_encode(2, 12, 0, 0, 4).pack(stale))


def test_a_forged_future_timestamp_does_not_lock_the_stream_out():
    mav, _ = _signing_pair()
    mav.signing.timestamp = signing.now_timestamp()
    forged, _ = _signing_pair(key=bytes(32 * [9]))
    forged.signing.timestamp = signing.now_timestamp() + 10**9
    rx = _receiver()
    assert not signing.verify(rx.signing, forged.heartbeat_encode(2, 12, 0, 0, 4).pack(forged))
    assert signing.verify(rx.signing, mav.heartbeat_encode(2, 12, 0, 0, 4).pack(mav))


def test_resign_makes_a_repeat_acceptable():
    state = signing.Signing(KEY, link_id=0)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=191)
    mav.signing = state
    frame = mavfast.pack_set_attitude_target(mav, 1, 1, 1, 7, (1, 0, 0, 0), 0, 0, 0, 0.5)
    rx = signing.Signing(KEY, link_id=0)
    assert signing.verify(rx, frame) and not signing.verify(rx, frame)
    again = signing.resign(state, frame)
    assert again[:-13] == frame[:-13] and signing.verify(rx, again)


def test_signing_timestamp_never_behind_the_wall_clock():
    state = signing.Signing(KEY, link_id=0, timestamp=5)
    assert state.timestamp >= signing.now_timestamp() - 100_000
    ahead = signing.now_timestamp() + 10**8
    state.timestamp = ahead
    assert state.timestamp == ahead


def test_link_counts_refused_frames_and_passes_allowed_unsigned(tmp_path):
    rx = Link("rx", Endpoint("127.0.0.1", 0), Endpoint("127.0.0.1", 9), 1, 1)
    refused = []
    rx.on_refused = lambda link, msg_id: refused.append(msg_id)
    rx.enable_signing(KEY, 0, allow_unsigned=lambda i: i in signing.UNSIGNED_ACCEPTED)
    plain = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    arm = plain.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(plain)
    radio = plain.radio_status_encode(1, 2, 3, 4, 5, 6, 7).pack(plain)
    assert rx.parse(arm) == [] and rx.parse(arm + radio)[-1].get_type() == "RADIO_STATUS"
    assert [m.get_type() for m in rx.parse(radio)] == ["RADIO_STATUS"]
    assert rx.signing_refused == 2 and refused == [mavlink.MAVLINK_MSG_ID_COMMAND_LONG] * 2
    signer, _ = _signing_pair()
    signer.signing.timestamp = signing.now_timestamp()
    assert rx.parse(signer.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
                    .pack(signer))[0].get_type() == "COMMAND_LONG"
    sent = rx.mav.heartbeat_encode(2, 12, 0, 0, 4).pack(rx.mav)
    assert sent[2] & signing.IFLAG_SIGNED and sent[-13] == 0
    rx.close()


def test_key_files_read_and_write_as_px4(tmp_path):
    path = tmp_path / "key"
    signing.write_key_file(path, signing.SigningKey(KEY, 123456))
    data = path.read_bytes()
    assert data == KEY + (123456).to_bytes(8, "little") and (path.stat().st_mode & 0o777) == 0o600
    assert signing.read_key_file(path) == (KEY, 123456)
    path.write_bytes(KEY)
    assert signing.read_key_file(path) == (KEY, 0)
    path.write_bytes(bytes(40))
    assert signing.read_key_file(path) is None            # blank: signing disabled, as PX4
    assert signing.read_key_file(tmp_path / "none", missing_ok=True) is None
    for bad, words in ((b"short", "has 5 bytes"), (None, "not found")):
        target = tmp_path / "bad"
        if bad is not None:
            target.write_bytes(bad)
        else:
            target = tmp_path / "missing"
        with pytest.raises(signing.KeyFileError, match=words):
            signing.read_key_file(target)
    assert signing.passphrase_key("abc").hex().startswith("ba7816bf")   # SHA-256, as MAVProxy


def test_a_signed_link_is_not_taken_over_by_a_sender_without_the_key():
    import socket
    import time
    link = Link("rx", Endpoint("127.0.0.1", 0), Endpoint("127.0.0.1", 9), 1, 1)
    link.enable_signing(KEY, 0)
    signer, _ = _signing_pair()
    signer.signing.timestamp = signing.now_timestamp()
    plain = mavlink.MAVLink(None, srcSystem=254, srcComponent=190)
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(3)]
    try:
        frames = (signer.heartbeat_encode(6, 8, 0, 0, 4).pack(signer),
                  plain.heartbeat_encode(6, 8, 0, 0, 4).pack(plain),
                  signer.heartbeat_encode(6, 8, 0, 0, 4).pack(signer))
        remotes = []
        for sock, frame in zip(socks, frames):
            sock.bind(("127.0.0.1", 0))
            sock.sendto(frame, ("127.0.0.1", link.bind.port))
            deadline = time.monotonic() + 2.0
            while not (got := link.receive()) and time.monotonic() < deadline:
                time.sleep(0.01)
            assert len(got) == 1, got
            link.parse(got[0][0])
            remotes.append(link.remote)
        first, _unsigned, last = (s.getsockname() for s in socks)
        assert remotes == [first, first, last]   # the unsigned sender was not adopted
        assert link.signing_refused == 1
        assert not signing.signed_by(signing.Signing(bytes(32), 0), frames[0])
    finally:
        for sock in socks:
            sock.close()
        link.close()
