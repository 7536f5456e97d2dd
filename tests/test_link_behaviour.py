"""Acceptance: the plant's PX4 behaviour on the wire, with real plant processes and pymavlink.

Checked against PX4's behaviour (commands and requests: src/modules/mavlink/mavlink_receiver.cpp;
capabilities: mavlink_main.cpp send_autopilot_capabilities; instance ports:
ROMFS/px4fmu_common/init.d-posix/px4-rc.mavlink) and docs/architecture.md ("The wire contract",
"Time", "Reset"). Each test starts its own plant on free ports (plugin fixture sitl_plant_factory) and
every wait is bounded. Rates are measured in sim time (message time_boot_ms), so a loaded machine
does not change them; nothing here measures wall time (that a speed factor leaves HEARTBEAT at
1 Hz of wall time is StreamSet's wall cap, tests/test_telemetry_streams.py). The helpers are
tests/helpers/link.py.
"""
from __future__ import annotations

import math
import time

from helpers.link import HOLD, MAV, NAN, armed, command, heartbeat, position, rate_hz_sim, \
    reposition_north, request, result, take_off


# ---- requests --------------------------------------------------------------------------------
CAPS_IMPLEMENTED = (MAV.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                    | MAV.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | MAV.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                    | MAV.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                    | MAV.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                    | MAV.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION
                    | MAV.MAV_PROTOCOL_CAPABILITY_FTP      # the vehicle's files (docs/logs.md)
                    | MAV.MAV_PROTOCOL_CAPABILITY_MAVLINK2)


def test_requested_messages_and_legacy_requests(sitl_plant, mavlink_peer):
    gcs = mavlink_peer(sitl_plant.gcs_url)
    ack, version = request(gcs, MAV.MAV_CMD_REQUEST_MESSAGE, "AUTOPILOT_VERSION",
                           MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack == 0 and version is not None
    assert version.capabilities == CAPS_IMPLEMENTED, (
        f"capabilities {version.capabilities:#x}: want exactly what is implemented "
        f"(no MISSION, FENCE, RALLY, C_CAST): {CAPS_IMPLEMENTED:#x}")
    sw = version.flight_sw_version
    assert sw & 0xFF == MAV.FIRMWARE_VERSION_TYPE_OFFICIAL and sw >> 24 >= 1, f"{sw:#x}"

    ack, home = request(gcs, MAV.MAV_CMD_REQUEST_MESSAGE, "HOME_POSITION",
                        MAV.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack == 0 and home is not None
    assert (home.latitude, home.longitude, home.altitude) == (473977420, 85455940, 489400)

    assert result(command(gcs, MAV.MAV_CMD_REQUEST_MESSAGE, 12345)) == MAV.MAV_RESULT_DENIED
    # MAVSDK alternates to 520 for AUTOPILOT_VERSION on retries
    # (src/mavsdk/core/mavlink_request_message.cpp)
    ack, version = request(gcs, MAV.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
                           "AUTOPILOT_VERSION", 1)
    assert ack == 0 and version is not None
    ack, home = request(gcs, MAV.MAV_CMD_GET_HOME_POSITION, "HOME_POSITION")
    assert ack == 0 and home is not None


def test_set_message_interval_changes_the_stream_on_that_link(sitl_plant, mavlink_peer):
    gcs = mavlink_peer(sitl_plant.gcs_url)
    attitude = MAV.MAVLINK_MSG_ID_ATTITUDE

    def attitudes(seconds):
        return [m for m in gcs.collect(seconds) if m.get_type() == "ATTITUDE"]

    assert result(command(gcs, MAV.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 20000)) == 0
    gcs.collect(0.3)
    fast = attitudes(1.5)
    assert len(fast) > 10 and 40 <= rate_hz_sim(fast) <= 60, "ATTITUDE at 50 Hz"

    assert result(command(gcs, MAV.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, -1)) == 0
    gcs.collect(0.3)
    assert attitudes(1.0) == [], "ATTITUDE still streamed after interval -1"

    assert result(command(gcs, MAV.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 0)) == 0
    gcs.collect(0.3)
    default = attitudes(1.5)
    assert len(default) > 5 and 12 <= rate_hz_sim(default) <= 18, "PX4 normal-link 15 Hz"

    assert result(command(gcs, MAV.MAV_CMD_SET_MESSAGE_INTERVAL, 12345, 10000)) == \
        MAV.MAV_RESULT_FAILED


def test_ping_timesync_and_empty_mission_lists(sitl_plant, mavlink_peer):
    gcs = mavlink_peer(sitl_plant.gcs_url)
    gcs.mav.ping_send(123456789, 77, 0, 0)
    pong = gcs.wait("PING", 2.0, lambda m: m.seq == 77)
    assert pong is not None
    assert (pong.time_usec, pong.target_system, pong.target_component) == (123456789, 255, 190)

    gcs.mav.timesync_send(0, 987654321)
    sync = gcs.wait("TIMESYNC", 2.0, lambda m: m.ts1 == 987654321)
    assert sync is not None and sync.tc1 != 0

    for mission_type in (MAV.MAV_MISSION_TYPE_MISSION, MAV.MAV_MISSION_TYPE_FENCE,
                         MAV.MAV_MISSION_TYPE_RALLY):
        gcs.mav.mission_request_list_send(1, 1, mission_type)
        count = gcs.wait("MISSION_COUNT", 2.0, lambda m: m.mission_type == mission_type)
        assert count is not None, f"no MISSION_COUNT for type {mission_type}"
        assert (count.count, count.target_system, count.target_component) == (0, 255, 190)


def test_instance_offset_gives_sysid_and_ignores_other_systems(sitl_plant_factory,
                                                               mavlink_peer):
    plant = sitl_plant_factory(instance=2)
    api = mavlink_peer(plant.api_url, plant_id=(3, 1))
    hb = heartbeat(api, sysid=3)
    assert hb is not None, "no HEARTBEAT from sysid 3 (instance 2)"
    api.mav.command_long_send(1, 1, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert api.wait("COMMAND_ACK", 1.5, src=None) is None, "acked a command for sysid 1"
    hb = heartbeat(api, sysid=3)
    assert hb is not None and not armed(hb)
    ack = command(api, MAV.MAV_CMD_REQUEST_MESSAGE, MAV.MAVLINK_MSG_ID_HOME_POSITION,
                  target=(3, 1))
    assert result(ack) == 0 and (ack.target_system, ack.target_component) == (255, 190)


def test_reset_places_the_vehicle_and_keeps_it_armed(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=4.0)
    api = mavlink_peer(plant.api_url)
    take_off(api)
    assert result(command(api, 31010, 1.0, 2.0, -3.0, 0.5)) == 0
    pos = position(api)
    assert pos is not None
    assert math.dist((pos.x, pos.y, pos.z), (1.0, 2.0, -3.0)) < 0.1, pos
    assert math.hypot(pos.vx, pos.vy, pos.vz) < 0.2, pos
    att = api.wait("ATTITUDE", 1.0)
    assert abs(att.yaw - 0.5) < 0.05 and abs(att.roll) < 0.05 and abs(att.pitch) < 0.05
    hb = heartbeat(api)
    assert armed(hb) and hb.custom_mode == HOLD, "reset keeps armed state and mode"
    api.collect(1.0)
    held = position(api)
    assert math.dist((held.x, held.y, held.z), (1.0, 2.0, -3.0)) < 0.3, "holds the new point"

    assert result(command(api, 31010, NAN, NAN, NAN, NAN)) == 0
    pos = position(api)
    assert math.dist((pos.x, pos.y, pos.z), (0.0, 0.0, 0.0)) < 0.1, pos
    assert result(command(api, 31010, math.inf, 0, 0, 0)) == MAV.MAV_RESULT_DENIED


def test_reposition_flies_at_cruise_speed(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=4.0)
    api = mavlink_peer(plant.api_url)
    take_off(api)
    assert reposition_north(api, 20.0) == 0
    speeds, deadline = [], time.monotonic() + 6.0
    while time.monotonic() < deadline:
        pos = position(api, timeout_s=1.0)
        if pos is not None:
            speeds.append(math.hypot(pos.vx, pos.vy))
            if pos.x > 19.5:
                break
    assert speeds and max(speeds) > 1.0, "did not move"
    assert max(speeds) <= 5.0 * 1.2, f"max ground speed {max(speeds):.1f} m/s"
