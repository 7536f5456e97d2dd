"""The mission protocol on the wire, against a real plant: lossy transfers through the seeded
UDP impairment relay `sitl-impair` (mavcore/impair.py; as MAVSDK's mission_transfer_lossy
test drops messages), and PX4's answers to malformed
uploads, each leaving the stored mission intact (sitl_plant/firmware/mission_protocol.py)."""
from __future__ import annotations

import math
import os
import threading
import time

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from gcs_cli.mission_transfer import WireItem, download, upload
from mavcore.geo import DEFAULT_HOME, Geo
from helpers.link import request
from mavcore.impair import Impairment, ImpairProxy

os.environ.setdefault("MAVLINK20", "1")
GEO = Geo(*DEFAULT_HOME)
NAN = math.nan


def wp(n: float, e: float, alt: float = 5.0, hold: float = 0.0) -> WireItem:
    lat, lon, _ = GEO.to_global((n, e, 0.0))
    return WireItem(mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_WAYPOINT, 1,
                    hold, 0.0, 0.0, NAN, lat, lon, alt)


GOOD = [wp(5, 0), wp(5, 5, hold=1.0), wp(0, 5)]


def keys(items):
    return [i.key() for i in items]


@pytest.mark.parametrize("loss", [0.1, 0.3])
def test_lossy_transfer_completes_with_the_same_items(sitl_plant, mavlink_peer, loss):
    items = [wp(2.0 * k, -1.0 * k, 5 + k, hold=0.5 * k) for k in range(12)]
    # side A the client (it speaks first), side B the plant's GCS link; loss each way
    proxy = ImpairProxy(("127.0.0.1", 0), ("127.0.0.1", sitl_plant.gcs_bind_port),
                        Impairment(drop=loss), Impairment(drop=loss), seed=int(loss * 100))
    thread = threading.Thread(target=proxy.run, daemon=True)
    thread.start()
    try:
        conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{proxy.listen[1]}",
                                          source_system=255, source_component=190)
        deadline = time.monotonic() + 10
        while conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.3) is None:
            conn.mav.heartbeat_send(6, 8, 0, 0, 4)    # let the plant adopt the proxy
            assert time.monotonic() < deadline, "no heartbeat through the proxy"
        upload(conn, 1, 0, items, timeout_s=0.3, retries=30)
        got = download(conn, 1, 0, timeout_s=0.3, retries=30)
        assert keys(got) == keys(items)
        assert proxy.stats["a_to_b"].dropped > 0 and proxy.stats["b_to_a"].dropped > 0
        conn.close()
    finally:
        proxy.stop()
        thread.join(1.0)
        proxy.close()
    direct = mavlink_peer(sitl_plant.api_url)           # what the vehicle stored, no loss
    assert keys(download(direct.conn, 1, 0)) == keys(items)


def _begin(peer, count: int, mission_type: int = 0):
    peer.mav.mission_count_send(1, 1, count, mission_type)
    return peer.wait(None, 2.0, lambda m: m.get_type() in ("MISSION_REQUEST_INT",
                                                           "MISSION_ACK"))


def _ack(peer, timeout_s: float = 2.0):
    return peer.wait("MISSION_ACK", timeout_s)


def _item_int(peer, seq: int, it: WireItem, mission_type: int = 0):
    peer.mav.mission_item_int_send(1, 1, seq, it.frame, it.command, 0, it.autocontinue,
                                   it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z,
                                   mission_type)


@pytest.fixture
def stored(sitl_plant, mavlink_peer):
    peer = mavlink_peer(sitl_plant.api_url)
    upload(peer.conn, 1, 0, GOOD)
    yield peer
    assert keys(download(peer.conn, 1, 0)) == keys(GOOD), "the stored mission changed"


def test_count_over_the_limit_is_no_space(stored):
    first = _begin(stored, 501)
    assert first.get_type() == "MISSION_ACK" and first.type == mavlink.MAV_MISSION_NO_SPACE


def test_item_out_of_sequence_is_ignored_then_past_the_count_invalid_sequence(stored):
    req = _begin(stored, 3)
    assert req.get_type() == "MISSION_REQUEST_INT" and req.seq == 0
    _item_int(stored, 1, GOOD[1])                 # not the one asked for: PX4 ignores it
    again = stored.wait("MISSION_REQUEST_INT", 2.0)
    assert again is not None and again.seq == 0   # and asks for 0 again (250 ms retry)
    _item_int(stored, 7, GOOD[1])
    ack = _ack(stored)
    assert ack.type == mavlink.MAV_MISSION_INVALID_SEQUENCE


def test_nan_coordinates_float_item_is_invalid_param5(stored):
    _begin(stored, 1)
    stored.mav.mission_item_send(1, 1, 0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                 mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, NAN, NAN, 8.5, 5.0)
    assert _ack(stored).type == mavlink.MAV_MISSION_INVALID_PARAM5_X


def test_unknown_frame_is_unsupported_frame(stored):
    _begin(stored, 1)
    bad = WireItem(mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_CMD_NAV_WAYPOINT, 1, 0, 0, 0, 0,
                   1, 1, -5.0)
    _item_int(stored, 0, bad)
    assert _ack(stored).type == mavlink.MAV_MISSION_UNSUPPORTED_FRAME


def test_unknown_command_is_unsupported(stored):
    _begin(stored, 1)
    _item_int(stored, 0, WireItem(6, 12345, 1, 0, 0, 0, 0, GOOD[0].x, GOOD[0].y, 5.0))
    assert _ack(stored).type == mavlink.MAV_MISSION_UNSUPPORTED


def test_negative_acceptance_radius_is_invalid_param2(stored):
    _begin(stored, 1)
    it = GOOD[0]
    _item_int(stored, 0, WireItem(it.frame, it.command, 1, 0, -3.0, 0, NAN, it.x, it.y, it.z))
    assert _ack(stored).type == mavlink.MAV_MISSION_INVALID_PARAM2


def test_fence_polygon_of_two_vertices_is_error(stored):
    fence = [WireItem(mavlink.MAV_FRAME_GLOBAL_INT,
                      mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, 1, 2, 0, 0, 0,
                      GOOD[k].x, GOOD[k].y, 0) for k in (0, 1)]
    _begin(stored, 2, mission_type=1)
    _item_int(stored, 0, fence[0], mission_type=1)
    ack = _ack(stored)
    assert ack.type == mavlink.MAV_MISSION_ERROR and ack.mission_type == 1
    assert download(stored.conn, 1, 1) == []        # no fence stored


def test_interrupted_upload_times_out_and_keeps_the_mission(stored):
    _begin(stored, 3)
    _item_int(stored, 0, wp(30, 30))                 # then silence
    text = stored.wait("STATUSTEXT", 8.0, lambda m: "Operation timeout" in m.text)
    assert text is not None


def test_upload_while_the_mission_flies_is_denied(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=5)
    peer = mavlink_peer(plant.api_url)
    upload(peer.conn, 1, 0, GOOD)
    for cmd, p1 in ((mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1), (mavlink.MAV_CMD_MISSION_START, 0)):
        peer.mav.command_long_send(1, 1, cmd, 0, p1, 0, 0, 0, 0, 0, 0)
        ack = peer.wait("COMMAND_ACK", 2.0, lambda m, c=cmd: m.command == c)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert peer.wait("MISSION_CURRENT", 3.0, lambda m: m.mission_state == 3) is not None
    first = _begin(peer, 2)
    assert first.get_type() == "MISSION_ACK" and first.type == mavlink.MAV_MISSION_DENIED
    assert keys(download(peer.conn, 1, 0)) == keys(GOOD)
    reached = peer.wait("MISSION_ITEM_REACHED", 20.0, lambda m: m.seq == 2)
    assert reached is not None                        # and the mission flew on to its end


def test_autopilot_version_advertises_mission_fence_rally(sitl_plant, mavlink_peer):
    peer = mavlink_peer(sitl_plant.api_url)
    _, msg = request(peer, mavlink.MAV_CMD_REQUEST_MESSAGE, "AUTOPILOT_VERSION",
                     mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    bits = (mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
            | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
    assert msg.capabilities & bits == bits
