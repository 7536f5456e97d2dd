"""Acceptance: the plant's PX4 behaviour on the wire, with real plant processes and pymavlink.

Checked against /work/shared/reference/px4-wire-contract.md (§2 commands and requests, §5
capabilities, §7 instance ports) and docs/architecture.md ("The wire contract", "Time",
"Reset"). Each test starts its own plant on free ports (plugin fixture sitl_plant_factory) and
every wait is bounded. Rates are measured in sim time (message time_boot_ms), so a loaded machine
does not change them. The helpers at the top are shared with test_link_offboard.py.
"""
from __future__ import annotations

import math
import time

import pytest
from pymavlink import mavutil

MAV = mavutil.mavlink
NAN = math.nan
HOLD = 0x03040000            # AUTO_LOITER custom_mode (contract §3)
TAKEOFF_ALT_M = 2.5          # MIS_TAKEOFF_ALT default


# ---- helpers shared with test_link_offboard.py --------------------------------------------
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
    import struct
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


# ---- requests --------------------------------------------------------------------------------
CAPS_IMPLEMENTED = (MAV.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                    | MAV.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | MAV.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                    | MAV.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                    | MAV.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                    | MAV.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION
                    | MAV.MAV_PROTOCOL_CAPABILITY_MAVLINK2)


def test_requested_messages_and_legacy_requests(sitl_plant, mavlink_peer):
    gcs = mavlink_peer(sitl_plant.gcs_url)
    ack, version = request(gcs, MAV.MAV_CMD_REQUEST_MESSAGE, "AUTOPILOT_VERSION",
                           MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack == 0 and version is not None
    assert version.capabilities == CAPS_IMPLEMENTED, (
        f"capabilities {version.capabilities:#x}: want exactly what is implemented "
        f"(no MISSION, FTP, FENCE, RALLY, C_CAST): {CAPS_IMPLEMENTED:#x}")
    sw = version.flight_sw_version
    assert sw & 0xFF == MAV.FIRMWARE_VERSION_TYPE_OFFICIAL and sw >> 24 >= 1, f"{sw:#x}"

    ack, home = request(gcs, MAV.MAV_CMD_REQUEST_MESSAGE, "HOME_POSITION",
                        MAV.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack == 0 and home is not None
    assert (home.latitude, home.longitude, home.altitude) == (473977420, 85455940, 489400)

    assert result(command(gcs, MAV.MAV_CMD_REQUEST_MESSAGE, 12345)) == MAV.MAV_RESULT_DENIED
    # MAVSDK alternates to 520 for AUTOPILOT_VERSION on retries (contract §2)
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


def test_speed_factor_scales_sim_time_not_heartbeats(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=4.0)
    gcs = mavlink_peer(plant.gcs_url)
    stamps: list[tuple[float, object]] = []
    deadline = time.monotonic() + 4.0
    while time.monotonic() < deadline:
        msg = gcs.conn.recv_match(type=["ATTITUDE", "HEARTBEAT"], blocking=True, timeout=0.2)
        if msg is not None and msg.get_srcSystem() == 1:
            stamps.append((time.monotonic(), msg))
    att = [(t, m) for t, m in stamps if m.get_type() == "ATTITUDE"]
    beats = [t for t, m in stamps if m.get_type() == "HEARTBEAT"]
    ratio = (att[-1][1].time_boot_ms - att[0][1].time_boot_ms) * 1e-3 / (att[-1][0] - att[0][0])
    assert 3.0 <= ratio <= 5.0, f"sim/wall {ratio:.2f}, want 4 +- 25 %"
    mean_interval_s = (beats[-1] - beats[0]) / (len(beats) - 1)
    assert 0.75 <= mean_interval_s <= 1.25, f"HEARTBEAT every {mean_interval_s:.2f} s wall"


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
