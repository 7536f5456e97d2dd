"""Seed 004's cable-suspended payload over the link: the real MAVSDK client flies takeoff-hold-
land on the seed004 airframe with the payload of scenario seed004_helix (the onboard cascade
carries a heavier, swinging vehicle), and the plant's trial reset (31010, 31013) places the
vehicle above the payload's reset position."""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as MAV

from helpers.link import command, position, result, take_off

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
    assert result(command(api, 31013, 0.0, 200.0, 0.0)) == MAV.MAV_RESULT_DENIED
