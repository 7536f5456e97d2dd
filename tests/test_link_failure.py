"""Acceptance: failure injection on a flying plant, over the link.

(1) MAVSDK 4.1.0's Failure plugin (tests/clients/mavsdk_failure.py, its own process, as a user's
script against PX4 SITL) sends MAV_CMD_INJECT_FAILURE; checked against the plant's documented
mapping (sitl_plant/firmware/sensors.py, after PX4's): acks as MAVSDK results
(Success, Unsupported for a unit the plant does not simulate, Disabled when SYS_FAILURE_EN = 0),
and the vehicle's response: altitude lost with motor 1 WRONG and regained when OK, GPS OFF in
Hold -> failsafe Land and auto-disarm, GYRO OFF -> gyro health bad in SYS_STATUS and arming
refused with "Arming denied: gyro sensor failure", healthy again after OK.

(2) seed 002's scheduled sensor fault (scenario seed002_gust `[[fault]]`: 0.2 rad roll bias at
t = 10 s, 002 sec. 5) seen by a pymavlink GCS as a 0.2 rad jump of ATTITUDE.roll at 10 s of sim
time (ATTITUDE at 100 Hz in sim time); what the cascade does next (level the estimate, then the
position loop levels the true vehicle) is a transient not asserted here.
Speed factors keep the wall time short; every wait is bounded.
"""
from __future__ import annotations

import json

import pytest

from helpers.link import MAV, NAN, command, result

BIAS_RAD = 0.2        # seed002_gust.toml [[fault]] value
FAULT_T_MS = 10_000   # and its time_s
SINK_M = 0.5          # tests/clients/mavsdk_failure.py waits for this loss before motor OK


def test_mavsdk_failure_plugin_on_a_flying_plant(sitl_plant_factory, python_client):
    plant = sitl_plant_factory(speed_factor=3.0)
    run = python_client("mavsdk_failure.py", plant.mavsdk_url, timeout_s=100.0)
    progress = "\n".join(line for line in run.stdout.splitlines() if line.startswith("-- "))
    assert run.returncode == 0, f"{progress}\n--- stderr ---\n{run.stderr[-3000:]}"
    got = json.loads(run.stdout.strip().splitlines()[-2])

    assert got["failure_en_read"] == 0 and got["disabled"] == "DISABLED", got
    # motor 1 at half effectiveness: the vehicle sank SINK_M (the script waited for it) ...
    assert got["motor_wrong"] == "SUCCESS"
    assert got["motor_wrong_alt_m"] < got["hover_alt_m"] - SINK_M
    # ... and with the motor OK again climbs back to its hover altitude, without hitting ground
    low, high = got["motor_ok_alt_m"]
    assert got["motor_ok"] == "SUCCESS" and low > 1.0 and high > got["hover_alt_m"] - 0.3, got
    assert got["baro_off"] == "UNSUPPORTED"
    assert got["gps_off"] == "SUCCESS" and got["gps_off_mode"] == "LAND"
    assert got["gps_off_disarmed"] is True and got["gps_ok"] == "SUCCESS"
    assert got["gyro_off"] == "SUCCESS" and got["gyro_off_armable"] is False
    assert got["gyro_off_arm"] != "SUCCESS"
    assert got["gyro_ok"] == "SUCCESS" and got["gyro_ok_armable"] is True
    texts = got["statustext"]
    for expected in ("Failure injected: motor 1 scale", "Failure injected: gps off",
                     "Failsafe activated: no local position, landing",
                     "Arming denied: gyro sensor failure", "Failure injected: gyro ok"):
        assert expected in texts, texts


def test_scenario_roll_bias_jumps_attitude_at_10_s(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(airframe="seed002", scenario="seed002_gust", seed=0,
                               speed_factor=2.0)
    gcs = mavlink_peer(plant.gcs_url)
    assert result(command(gcs, MAV.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 10_000)) == 0
    assert result(command(gcs, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)) == 0
    assert result(command(gcs, MAV.MAV_CMD_NAV_TAKEOFF, *[NAN] * 7)) == 0
    att, z_at_fault = [], None
    while not att or att[-1].time_boot_ms < FAULT_T_MS + 1000:
        m = gcs.wait(None, 10.0, lambda m: m.get_type() in ("ATTITUDE", "LOCAL_POSITION_NED"))
        assert m is not None, "telemetry stopped"
        if m.get_type() == "ATTITUDE":
            att.append(m)
        elif z_at_fault is None and m.time_boot_ms >= FAULT_T_MS:
            z_at_fault = m.z
    assert att[0].time_boot_ms < FAULT_T_MS - 1000, "joined too late to see the fault start"
    before = [m for m in att if m.time_boot_ms < FAULT_T_MS][-1]
    after = next(m for m in att if m.time_boot_ms >= FAULT_T_MS)
    assert z_at_fault < -0.5, "not airborne at the fault"
    assert after.time_boot_ms - before.time_boot_ms <= 20   # 100 Hz in sim time
    assert abs(before.roll) < 0.05                              # level in Hold before it
    assert after.roll - before.roll == pytest.approx(BIAS_RAD, abs=0.02)
