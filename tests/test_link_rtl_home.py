"""RTL along the mission's landing sequence and MAV_CMD_DO_SET_HOME on the wire
(sitl_plant/firmware/mission.py ``rtl_plan``, sitl_plant/mission_system.py ``set_home``; PX4
src/modules/navigator/rtl.cpp, rtl_direct_mission_land.cpp, and commander's handle_command for
VEHICLE_CMD_DO_SET_HOME; docs/missions.md)."""
from __future__ import annotations

import math
import struct

from pymavlink.dialects.v20 import common as mavlink

from gcs_cli.mission_transfer import WireItem, upload
from mavcore.geo import DEFAULT_HOME, Geo
from helpers.link import set_param
from helpers.mission_flight import _command, _reached, _start, land, takeoff, wp

GEO = Geo(*DEFAULT_HOME)
NAN = math.nan
MISSION_FRAME = mavlink.MAV_FRAME_MISSION


def do_item(cmd: int, param1: float = 0.0) -> WireItem:
    return WireItem(MISSION_FRAME, cmd, 1, param1, 0.0, 0.0, 0.0, 0, 0, 0.0)


def _track_until_disarmed(peer, timeout_s: float = 40.0) -> list:
    track = []
    while True:
        msg = peer.wait(None, timeout_s, lambda m: m.get_type() in ("LOCAL_POSITION_NED",
                                                                    "HEARTBEAT"))
        assert msg is not None, f"still armed; last {track[-1:] if track else None}"
        if msg.get_type() == "LOCAL_POSITION_NED":
            track.append((msg.x, msg.y, msg.z))
        elif msg.get_srcComponent() == 1 and track and \
                not msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
            return track


def test_rtl_flies_the_mission_landing_after_do_land_start(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=8)
    peer = mavlink_peer(plant.api_url)
    set_param(peer, "RTL_TYPE", 1, int32=True)   # direct to mission landing or rally point
    # out to 12 m north and wait there; the landing sequence: via (6, 8), land at (0, 8)
    upload(peer.conn, 1, 0, [takeoff(3.0), wp(12, 0, 3.0, hold=60.0),
                             do_item(mavlink.MAV_CMD_DO_LAND_START), wp(6, 8, 3.0),
                             land(0, 8)])
    _start(peer)
    assert _reached(peer, 0) == [0]
    at_wp = peer.wait("LOCAL_POSITION_NED", 20.0, lambda m: math.hypot(m.x - 12, m.y) < 1.0)
    assert at_wp is not None, "item 1 not reached"
    assert _command(peer, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH) == mavlink.MAV_RESULT_ACCEPTED
    track = _track_until_disarmed(peer)
    via = min(math.hypot(x - 6, y - 8) for x, y, _ in track)
    assert via < 2.5, f"did not fly the landing sequence's waypoint (closest {via:.1f} m)"
    x, y, z = track[-1]
    assert math.hypot(x, y - 8) < 1.0 and z > -0.2, f"landed at {track[-1]}, not the land item"


def f32(v: float) -> float:
    """As COMMAND_LONG carries a parameter."""
    return struct.unpack("<f", struct.pack("<f", v))[0]


def _home(peer, how: int = mavlink.MAV_CMD_REQUEST_MESSAGE, predicate=lambda m: True):
    """HOME_POSITION as the request answers it (the plant sends it before the COMMAND_ACK)."""
    args = [float(mavlink.MAVLINK_MSG_ID_HOME_POSITION)] if \
        how == mavlink.MAV_CMD_REQUEST_MESSAGE else []
    for _ in range(3):
        peer.mav.command_long_send(1, 1, how, 0, *(args + [0.0] * (7 - len(args))))
        msg = peer.wait("HOME_POSITION", 2.0, predicate)
        if msg is not None:
            return msg
    raise AssertionError(f"no HOME_POSITION answering command {how}")


def test_do_set_home_moves_home_position_and_refuses_bad_coordinates(sitl_plant_factory,
                                                                     mavlink_peer):
    plant = sitl_plant_factory(speed_factor=4)
    peer = mavlink_peer(plant.api_url)
    boot = _home(peer)
    assert (boot.latitude, boot.longitude) == (GEO.lat_e7, GEO.lon_e7)
    cmd = mavlink.MAV_CMD_DO_SET_HOME
    lat, lon = 47.3979, 8.5458
    for bad in ((NAN, lon, 500.0), (lat, NAN, 500.0), (lat, lon, NAN), (95.0, lon, 500.0),
                (lat, 200.0, 500.0)):
        assert _command(peer, cmd, 0, 0, 0, NAN, *bad) == mavlink.MAV_RESULT_DENIED, bad
    same = _home(peer)
    assert (same.latitude, same.longitude, same.altitude) == (boot.latitude, boot.longitude,
                                                              boot.altitude), "home moved"
    assert _command(peer, cmd, 0, 0, 0, NAN, lat, lon, 500.0) == mavlink.MAV_RESULT_ACCEPTED
    north, east, down = GEO.to_local(f32(lat), f32(lon), 500.0)
    want = (round(f32(lat) * 1e7), round(f32(lon) * 1e7), 500000)   # COMMAND_LONG's float32
    for got in (_home(peer), _home(peer, mavlink.MAV_CMD_GET_HOME_POSITION),
                peer.wait("HOME_POSITION", 4.0)):          # the 0.5 Hz stream too
        assert got is not None
        assert (got.latitude, got.longitude, got.altitude) == want
        assert math.isclose(got.x, north, abs_tol=0.01) and \
            math.isclose(got.y, east, abs_tol=0.01) and math.isclose(got.z, down, abs_tol=0.01)
    gpi = peer.wait("GLOBAL_POSITION_INT", 2.0)
    assert gpi is not None and abs(gpi.relative_alt - (gpi.alt - 500000)) <= 1, \
        "relative_alt is above the new home"
    assert _command(peer, cmd, 1) == mavlink.MAV_RESULT_ACCEPTED     # here (on the ground)
    here = _home(peer, predicate=lambda m: m.altitude != 500000)
    assert math.hypot(here.x, here.y) < 0.1 and abs(here.latitude - GEO.lat_e7) <= 2


def test_do_set_home_mission_item_moves_rtl_destination(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=8)
    peer = mavlink_peer(plant.api_url)
    upload(peer.conn, 1, 0, [takeoff(2.0), wp(8, 0, 2.0), do_item(mavlink.MAV_CMD_DO_SET_HOME, 1),
                             do_item(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)])
    _start(peer)
    assert _reached(peer, 2) == [0, 1, 2]
    # item 1 is accepted within NAV_ACC_RAD (2 m): home is where the vehicle was then
    home = peer.wait("HOME_POSITION", 4.0, lambda m: m.x > 5.0)
    assert home is not None, "HOME_POSITION did not follow the mission's DO_SET_HOME"
    track = _track_until_disarmed(peer)
    x, y, z = track[-1]
    assert math.hypot(x - home.x, y - home.y) < 1.0 and z > -0.2, \
        f"RTL landed at {track[-1]}, not the new home {home.x:.1f}, {home.y:.1f}"
