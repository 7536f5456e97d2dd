"""The hot-path codecs of mavcore.fastcodec against pymavlink: byte-identical frames, the
same decoded fields, and None (-> pymavlink's path) for anything they do not handle."""
from __future__ import annotations

import math
import random

from pymavlink.dialects.v20 import common as mavlink

from mavcore import fastcodec as mavfast
from mavcore.link import Endpoint, Link


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def test_pack_odometry_is_byte_identical_to_pymavlink():
    rng = random.Random(7)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    template = mavfast.odometry_template(mavlink.MAV_FRAME_LOCAL_NED,
                                         mavlink.MAV_FRAME_BODY_FRD, 100)
    nan21 = [math.nan] + [0.0] * 20
    for i in range(300):
        mav.seq = i % 256
        vals = [rng.choice((0.0, rng.uniform(-50, 50))) for _ in range(13)]
        t_us = rng.randrange(0, 1 << 40)
        fields = (t_us, *vals)
        x, y, z, q1, q2, q3, q4, vx, vy, vz, wx, wy, wz = vals
        ref = mav.odometry_encode(t_us, mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_BODY_FRD,
                                  x, y, z, (q1, q2, q3, q4), vx, vy, vz, wx, wy, wz, nan21,
                                  nan21, 0, 0, 100).pack(mav)
        assert mavfast.pack_odometry(mav, template, fields) == ref
        back = mavfast.decode_odometry(ref)
        assert back is not None and back.time_usec == t_us


def _sat_frame(mav, **kw):
    args = dict(time_boot_ms=1234, target_system=1, target_component=1, type_mask=7,
                q=(0.9, 0.1, -0.2, 0.3), body_roll_rate=0.0, body_pitch_rate=0.0,
                body_yaw_rate=0.5, thrust=0.6)
    args.update(kw)
    return mav.set_attitude_target_encode(**args).pack(mav), args


def test_decode_set_attitude_target_matches_pymavlink():
    rng = random.Random(3)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=191)
    parser = mavlink.MAVLink(None)
    for _ in range(300):
        kw = dict(time_boot_ms=rng.randrange(1 << 32), type_mask=rng.randrange(256),
                  q=tuple(rng.choice((0.0, rng.uniform(-1, 1))) for _ in range(4)),
                  body_roll_rate=rng.uniform(-3, 3), body_pitch_rate=0.0,
                  body_yaw_rate=rng.choice((0.0, math.nan, 1.5)), thrust=rng.uniform(0, 1),
                  target_system=rng.choice((0, 1, 2)), target_component=rng.choice((0, 1)))
        frame, _ = _sat_frame(mav, **kw)
        ref = parser.decode(bytearray(frame))
        got = mavfast.decode_set_attitude_target(frame)
        assert got is not None and got.get_type() == ref.get_type()
        assert (got.get_srcSystem(), got.get_srcComponent()) == (1, 191)
        for name in ("time_boot_ms", "target_system", "target_component", "type_mask",
                     "body_roll_rate", "body_pitch_rate", "body_yaw_rate", "thrust"):
            assert _same(getattr(got, name), getattr(ref, name)), name
        assert all(_same(a, b) for a, b in zip(got.q, ref.q))


def test_pack_set_attitude_target_is_byte_identical_to_pymavlink():
    rng = random.Random(5)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=191)
    for i in range(300):
        mav.seq = (7 * i) % 256
        q = tuple(rng.choice((0.0, rng.uniform(-1, 1))) for _ in range(4))
        args = (rng.randrange(1 << 32), 1, 1, rng.choice((0, 7, 64, 128, 255)), q,
                rng.choice((0.0, 1.0)), 0.0, rng.uniform(-2, 2), rng.choice((0.0, 0.5, 1.0)))
        ref = mav.set_attitude_target_encode(*args).pack(mav)
        assert mavfast.pack_set_attitude_target(mav, *args) == ref


def test_decoders_refuse_what_they_do_not_handle():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=191)
    frame, _ = _sat_frame(mav)
    bad_crc = frame[:-1] + bytes((frame[-1] ^ 0xFF,))
    assert mavfast.decode_set_attitude_target(bad_crc) is None
    assert mavfast.decode_set_attitude_target(frame[:-3]) is None          # truncated
    assert mavfast.decode_set_attitude_target(frame + b"\x00") is None     # trailing byte
    hb = mav.heartbeat_encode(18, 8, 0, 0, 4).pack(mav)
    assert mavfast.decode_set_attitude_target(hb) is None
    assert mavfast.decode_odometry(frame) is None


def test_link_sequence_numbers_advance_per_message():
    rx = Link("rx", Endpoint("127.0.0.1", 0), Endpoint("127.0.0.1", 9), 255, 190)
    tx = Link("tx", Endpoint("127.0.0.1", 0), rx.bind, 1, 1)
    try:
        for _ in range(300):
            tx.send(tx.mav.heartbeat_encode(2, 12, 0, 0, 4))
        import select
        seqs = []
        while select.select([rx], [], [], 1.0)[0] and len(seqs) < 300:
            seqs += [data[4] for data, _ in rx.receive()]
        assert seqs == [i & 0xFF for i in range(300)]
    finally:
        rx.close()
        tx.close()


def test_deferred_messages_arrive_batched_in_order_and_before_an_immediate_send():
    import select
    rx = Link("rx", Endpoint("127.0.0.1", 0), Endpoint("127.0.0.1", 9), 255, 190)
    tx = Link("gcs", Endpoint("127.0.0.1", 0), rx.bind, 1, 1)
    try:
        for i in range(5):
            tx.defer(tx.mav.named_value_int_encode(i, b"N", i))
        assert not select.select([rx], [], [], 0.05)[0], "deferred frames were sent at once"
        tx.send(tx.mav.heartbeat_encode(2, 12, 0, 0, 4))     # flushes the batch first
        datagrams = []
        while select.select([rx], [], [], 0.5)[0] and len(datagrams) < 2:
            datagrams += [d for d, _ in rx.receive()]
        assert len(datagrams) == 2
        batch = rx.parser.parse_buffer(datagrams[0])
        assert [m.value for m in batch] == [0, 1, 2, 3, 4]
        assert [m.get_seq() for m in batch] == [0, 1, 2, 3, 4]
        alone = rx.parse(datagrams[1])
        assert alone[0].get_type() == "HEARTBEAT" and alone[0].get_seq() == 5
        for i in range(200):                 # a long batch is split under the MTU
            tx.defer(tx.mav.named_value_int_encode(i, b"N", i))
        tx.flush()
        sizes = []
        while select.select([rx], [], [], 0.5)[0]:
            sizes += [len(d) for d, _ in rx.receive()]
        assert sum(sizes) > 1500 and max(sizes) <= 1200
    finally:
        rx.close()
        tx.close()


def test_fast_message_is_byte_identical_to_pymavlink():
    rng = random.Random(11)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    for i in range(200):
        mav.seq = i % 256
        t = rng.randrange(1 << 32)
        vals = [rng.choice((0.0, rng.uniform(-100, 100), math.nan)) for _ in range(6)]
        ref = mav.attitude_encode(t, *vals).pack(mav)
        assert mavfast.FastMessage(mavlink.MAVLink_attitude_message, (t, *vals)).pack(mav) == ref
        ref = mav.local_position_ned_encode(t, *vals).pack(mav)
        assert mavfast.FastMessage(mavlink.MAVLink_local_position_ned_message,
                                   (t, *vals)).pack(mav) == ref
    # reordered wire layout (uint8 fields after the floats) and a refused array message
    ref = mav.rc_channels_override_encode(1, 1, *range(1000, 1018)).pack(mav)
    got = mavfast.FastMessage(mavlink.MAVLink_rc_channels_override_message,
                              (1, 1, *range(1000, 1018))).pack(mav)
    assert got == ref
    import pytest
    with pytest.raises(TypeError):
        mavfast.FastMessage(mavlink.MAVLink_odometry_message, ()).pack(mav)


def test_skippable_only_drops_single_unwanted_mavlink2_frames():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    hb = mav.heartbeat_encode(2, 12, 0, 0, 4).pack(mav)
    att = mav.attitude_encode(1, 0.1, 0.2, 0.3, 0, 0, 0).pack(mav)
    wanted = {mavlink.MAVLINK_MSG_ID_HEARTBEAT}
    assert mavfast.skippable(att, wanted)
    assert not mavfast.skippable(hb, wanted)
    assert not mavfast.skippable(att + hb, wanted)        # a batch: parse it
    assert not mavfast.skippable(att[:-1], wanted)        # malformed: parse it (and reject)
    assert not mavfast.skippable(b"\xfe" + att[1:], wanted)  # not MAVLink 2: parse it


def test_fast_message_on_a_signing_link_is_pymavlinks_signed_frame():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    mav.signing.secret_key = bytes(range(32))
    mav.signing.sign_outgoing = True
    frame = mavfast.FastMessage(mavlink.MAVLink_attitude_message, (5, 0.1, 0.2, 0.3, 0, 0, 0)
                                ).pack(mav)
    assert frame[2] & 0x01 and len(frame) == 12 + frame[1] + 13    # signed: 13-byte signature


def test_plant_odometry_builder_packs_as_pymavlink():
    """The plant's ODOMETRY (stream and lockstep) is pymavlink's odometry_encode, byte for
    byte, for a real plant state."""
    from types import SimpleNamespace

    from sitl_plant.firmware.telemetry import odometry, odometry_frame
    from mavcore.model.rotation import rotate_ned_to_frd
    from mavcore.model.state import VehicleState
    est = VehicleState.at_rest((1.5, -2.0, -3.0), 0.7)._replace(vel_ned_m_s=(0.3, -0.2, 0.1),
                                                                 omega_frd_rad_s=(0.01, 0.02, 0.3))
    p = SimpleNamespace(est=est, sim_us=123_456_789)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    nan21 = [math.nan] + [0.0] * 20
    ref = mav.odometry_encode(p.sim_us, mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_BODY_FRD,
                              *est.pos_ned_m, est.q_wxyz,
                              *rotate_ned_to_frd(est.q_wxyz, est.vel_ned_m_s),
                              *est.omega_frd_rad_s, nan21, nan21, 0, 0, 100).pack(mav)
    assert odometry(p, mav).pack(mav) == ref == odometry_frame(p, mav)
