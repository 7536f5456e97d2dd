"""Seed 004's cable-suspended payload over the link, with real processes: component 169's
ODOMETRY in every lockstep period and on request (docs/architecture.md, "The payload on the
wire"); the real MAVSDK client flies takeoff-hold-land on the seed004 airframe with the payload of
scenario seed004_helix (the onboard cascade carries a heavier, swinging vehicle); the plant's
trial reset (31010, 31013) places the vehicle above the payload's reset position."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from helpers.link import command, position, result, take_off
from mavcore.fastcodec import decode_odometry, source
from mavcore.model.payload import cable_vector
from mavcore.spawn import FULL_SPEED
from mavcore.wire import PAYLOAD_COMPID, PLANT_COMPID
from sitl_plant.testing.lockstep_peer import LockstepPeer

PAYLOAD = dict(airframe="seed004", scenario="seed004_helix")


def _peer(plant) -> LockstepPeer:
    return LockstepPeer(bind_port=plant.api_remote_port,
                        plant_addr=("127.0.0.1", plant.api_bind_port))


def test_every_lockstep_period_carries_the_payload_before_the_vehicle(sitl_plant_factory):
    plant = sitl_plant_factory(**PAYLOAD, speed_factor=FULL_SPEED)
    with _peer(plant) as peer:
        assert peer.enable(10_000) == mavlink2.MAV_RESULT_ACCEPTED
        sock, sp, mav = peer.sock, peer._sp, peer.mav
        sock.settimeout(2.0)
        payload_at: dict[int, tuple] = {}
        periods, answered = [], -1
        while len(periods) < 150:
            data = sock.recv(2048)
            odom = decode_odometry(data)
            if odom is None:
                continue
            if source(data)[1] == PAYLOAD_COMPID:
                payload_at[odom.time_usec] = (odom.x, odom.y, odom.z)
                continue
            assert source(data)[1] == PLANT_COMPID
            if odom.time_usec <= answered:
                continue   # the 30 Hz stream's copy of a period already answered
            periods.append((odom.time_usec, (odom.x, odom.y, odom.z)))
            answered = odom.time_usec
            sp.time_boot_ms, sp.q, sp.thrust = odom.time_usec // 1000, (1, 0, 0, 0), 0.0
            sock.sendto(sp.pack(mav), peer.plant_addr)
    # every period's vehicle state had the payload's of the same stamp before it
    assert [t for t, _ in periods if t not in payload_at] == []
    assert [b - a for (a, _), (b, _) in zip(periods, periods[1:])] == [10_000] * 149
    # disarmed on the ground: the payload rests on the ground below the vehicle, cable slack
    t, vehicle = periods[-1]
    pl = payload_at[t]
    assert pl[2] == pytest.approx(0.0, abs=0.01) and vehicle[2] == pytest.approx(0.0, abs=0.05)
    assert cable_vector(vehicle, pl)[1] < 0.8


def test_a_ground_station_asks_component_169_for_its_odometry(sitl_plant_factory,
                                                              mavlink_peer):
    plant = sitl_plant_factory(**PAYLOAD)
    gcs = mavlink_peer(plant.gcs_url)
    assert gcs.wait("ODOMETRY", 1.5, src=(1, PAYLOAD_COMPID)) is None   # no default stream
    gcs.collect(0.3)   # drain before a command (a full queue drops the ack)
    gcs.mav.command_long_send(1, PAYLOAD_COMPID, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                              mavlink2.MAVLINK_MSG_ID_ODOMETRY, 50_000, 0, 0, 0, 0, 0)
    ack = gcs.wait("COMMAND_ACK", 2.0, src=(1, PAYLOAD_COMPID))
    assert ack is not None and ack.result == mavlink2.MAV_RESULT_ACCEPTED
    got = [m for m in gcs.collect(1.0) if m.get_type() == "ODOMETRY"
           and m.get_srcComponent() == PAYLOAD_COMPID]
    assert 12 <= len(got) <= 28                      # 20 Hz of sim time = wall time here
    assert all(m.frame_id == m.child_frame_id == mavlink2.MAV_FRAME_LOCAL_NED for m in got)
    assert all(abs(m.z) < 0.01 for m in got)         # resting on the ground
    # the vehicle's own ODOMETRY stays the vehicle's (component 1)
    gcs.mav.command_long_send(1, PAYLOAD_COMPID, mavlink2.MAV_CMD_DO_SET_MODE, 0,
                              1, 4, 0, 0, 0, 0, 0)
    ack = gcs.wait("COMMAND_ACK", 2.0, src=(1, PAYLOAD_COMPID),
                   predicate=lambda m: m.command == mavlink2.MAV_CMD_DO_SET_MODE)
    assert ack is not None and ack.result == mavlink2.MAV_RESULT_UNSUPPORTED


def test_without_a_payload_there_is_no_component_169(sitl_plant, mavlink_peer):
    gcs = mavlink_peer(sitl_plant.gcs_url)
    gcs.collect(0.3)
    gcs.mav.command_long_send(1, PAYLOAD_COMPID, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                              mavlink2.MAVLINK_MSG_ID_ODOMETRY, 50_000, 0, 0, 0, 0, 0)
    assert gcs.wait("COMMAND_ACK", 1.0, src=None,
                    predicate=lambda m: m.command == mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL) \
        is None
    assert gcs.wait("ODOMETRY", 0.5, src=(1, PAYLOAD_COMPID)) is None


EXPECTED_STEPS = ("health ok", "armed", "takeoff done", "held", "landed", "disarmed",
                  "back in Hold")


def test_mavsdk_takeoff_hold_land_with_the_payload(sitl_plant_factory, python_client):
    plant = sitl_plant_factory(airframe="seed004", scenario="seed004_helix", speed_factor=3.0)
    run = python_client("mavsdk_flight.py", plant.mavsdk_url, "--takeoff-hold-land",
                        timeout_s=100.0)
    progress = [line for line in run.stdout.splitlines() if line.startswith("-- ")]
    missing = [step for step in EXPECTED_STEPS if not any(step in line for line in progress)]
    assert run.returncode == 0 and not missing, (
        f"exit {run.returncode}, steps missing {missing}\n" + "\n".join(progress)
        + f"\n--- stderr ---\n{run.stderr[-3000:]}")
    held = next(line for line in progress if "held" in line)
    assert abs(float(held.split("altitude")[1].split()[0]) - 2.5) < 0.2   # MIS_TAKEOFF_ALT


def test_a_reset_with_the_payload_puts_the_vehicle_above_the_payload(sitl_plant_factory,
                                                                     mavlink_peer):
    plant = sitl_plant_factory(airframe="seed004", scenario="seed004_helix", speed_factor=3.0)
    api = mavlink_peer(plant.api_url)
    take_off(api)
    # the payload's reset position N 0, E 1, D -2; the scenario shifts it 0.25 m north
    assert result(command(api, 31010, 0.0, 1.0, -2.0, 0.0)) == 0
    pos = position(api)
    hang = 0.8 + 0.6 * 9.80665 / 5000.0           # cable + static stretch
    assert abs(pos.x - 0.25) < 0.05 and abs(pos.y - 1.0) < 0.05, (pos.x, pos.y)
    assert abs(pos.z - (-2.0 - hang)) < 0.05, pos.z
    # 31013: tilted into 2 m/s^2 east; the payload stays and lags behind: the vehicle is east
    assert result(command(api, 31013, 0.0, 2.0, 0.0)) == 0
    att = api.wait("ATTITUDE", 1.0)
    tilt = math.atan2(2.0, 9.80665)
    assert abs(att.roll - tilt) < 0.03, att.roll
    pos = position(api)
    assert abs(pos.y - (1.0 + hang * math.sin(tilt))) < 0.05, pos.y
    assert result(command(api, 31013, 0.0, 200.0, 0.0)) == mavlink2.MAV_RESULT_DENIED
