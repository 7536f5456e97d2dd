"""Acceptance: MAVSDK 4.x (native binding) flies and configures the plant as it does PX4 SITL.

Each client runs as its own process (tests/clients/) on the plant's API / offboard link, exactly
as a user's script would against PX4 SITL. What MAVSDK expects on the wire is in its sources
(src/mavsdk/: core/system_impl.cpp for health and armed state, core/mavlink_command_sender.cpp
for commands, plugins/offboard/offboard_impl.cpp, core/mavlink_parameter_client.cpp).
"""
from __future__ import annotations

import json
import math

import pytest

EXPECTED_STEPS = ("health ok", "armed", "takeoff done", "offboard started", "rolled to",
                  "arrived at", "offboard stopped", "landed", "disarmed",
                  "back in Hold")


def test_mavsdk_flight_takeoff_offboard_land(sitl_plant_factory, python_client):
    # at speed factor 2, the client's pauses in sim time (tests/clients/mavsdk_flight.py)
    plant = sitl_plant_factory(speed_factor=2.0)
    result = python_client("mavsdk_flight.py", plant.mavsdk_url, "--speed", "2",
                           timeout_s=100.0)
    progress = [line for line in result.stdout.splitlines() if line.startswith("-- ")]
    missing = [step for step in EXPECTED_STEPS if not any(step in line for line in progress)]
    assert result.returncode == 0 and not missing, (
        f"exit {result.returncode}, steps missing {missing}\n" + "\n".join(progress)
        + f"\n--- stderr ---\n{result.stderr[-3000:]}")
    assert result.stdout.rstrip().endswith("PASS")


def test_mavsdk_parameters(sitl_plant, python_client):
    result = python_client("mavsdk_params.py", sitl_plant.mavsdk_url, timeout_s=60.0)
    assert result.returncode == 0, result.stderr[-3000:]
    got = json.loads(result.stdout.strip().splitlines()[-1])

    assert got["MIS_TAKEOFF_ALT"] == pytest.approx(2.5)          # PX4 default, float
    assert got["SYS_FAILURE_EN"] in (0, 1)                      # int, decoded bytewise
    assert got["COM_OBL_RC_ACT"] == 0                            # int default
    assert got["int_as_float"] == {"error": "WRONG_TYPE"}        # INT32 reply to a float get
    assert got["unknown"] == {"error": "DOES_NOT_EXIST"}         # PARAM_ERROR 1, not a timeout
    assert got["set_float"] == "SUCCESS" and got["set_int"] == "SUCCESS"
    assert got["float_after"] == pytest.approx(3.25)
    assert got["int_after"] == 1

    # The full list agrees with single reads, with each name once and in its own type.
    assert got["all_float"]["MPC_XY_CRUISE"] == pytest.approx(3.25)
    assert got["all_float"]["MIS_TAKEOFF_ALT"] == pytest.approx(2.5)
    assert got["all_int"]["COM_OBL_RC_ACT"] == 1
    assert not set(got["all_int"]) & set(got["all_float"])
    assert all(math.isfinite(v) for v in got["all_float"].values())
