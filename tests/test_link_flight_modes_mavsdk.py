"""Acceptance: MAVSDK (4.x native binding, tests/clients/mavsdk_flight_modes.py, and the gRPC
wrapper with its C++ mavsdk_server, tests/clients/grpc/flight_modes.py) flies PX4's manual
position control, orbit and follow-me against the plant as against PX4 SITL, each client its own
process on the API link. The clients record the flight from their telemetry; the tests judge it:
the vehicle moves in the stick's direction and stops when the stick is centred; the orbit keeps
its radius within 0.5 m over a full lap at the commanded speed; follow-me keeps the distance
and height behind a moving target (docs/flight-modes.md). The plant runs at a speed factor
(SPEED: 1 to 3) and the clients time the flights in sim time, so each takes 1/SPEED of its wall
time."""
from __future__ import annotations

import json
import math

import pytest


def _result(proc) -> dict:
    assert proc.returncode == 0 and proc.stdout.rstrip().endswith("PASS"), (
        f"exit {proc.returncode}\n{proc.stdout[-3000:]}\n--- stderr ---\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-2])


def _check_manual(got: dict) -> None:
    yaw = math.radians(got["yaw_deg"])
    fwd, right = (math.cos(yaw), math.sin(yaw)), (-math.sin(yaw), math.cos(yaw))
    for name, axis, other in (("forward", fwd, right), ("right", right, fwd)):
        leg = got[name]
        d = [leg["moved"][i] - leg["start"][i] for i in range(2)]
        along = d[0] * axis[0] + d[1] * axis[1]
        across = d[0] * other[0] + d[1] * other[1]
        assert along > 3.0, f"{name}: moved {along:.2f} m along the stick in 3 s"
        assert abs(across) < 0.3 * along, f"{name}: {across:.2f} m sideways"
        assert leg["drift_m"] < 0.3 and leg["speed_m_s"] < 0.3, f"{name}: not stopped {leg}"
        assert abs(leg["stopped"][2] - leg["start"][2]) < 0.5, f"{name}: altitude not held"


def _check_orbit(got: dict) -> None:
    assert got["samples"] > 50
    assert got["radius_m"] - 0.5 < got["r_min"] and got["r_max"] < got["radius_m"] + 0.5, got
    assert got["speed_m_s"] - 0.25 < got["v_min"] and got["v_max"] < got["speed_m_s"] + 0.25, \
        got
    assert got["clockwise"], "a positive radius orbits clockwise"


def _check_follow(got: dict) -> None:
    assert got["samples"] > 20 and got["target_moved_m"] > 25.0
    assert 4.0 < got["behind_m"][0] and got["behind_m"][1] < 6.0, got    # FLW_TGT_DST 5
    assert -1.0 < got["side_m"][0] and got["side_m"][1] < 1.0, got       # angle 180: behind
    assert 7.5 < got["height_m"][0] and got["height_m"][1] < 8.5, got    # FLW_TGT_HT 8


CHECKS = {"manual": _check_manual, "orbit": _check_orbit, "follow": _check_follow}
# The plant's speed factor per flight: the clients time their flights in sim time (wall time
# times this), so the same flights and checks take 1/SPEED of the wall time. What a client paces
# by its own wall clock while PX4 watches it in sim time limits it: the stick stream (its loss
# timeout is scaled, tests/clients) and the stick's release fly at 2; follow-me's target, sent
# every 0.1 s against PX4's 1.5 s target timeout (not a parameter), failed at 2 and 3 on a busy
# machine and stays at 1; the orbit flies at 3.
SPEED = {"manual": 2.0, "orbit": 3.0, "follow": 1.0}


@pytest.mark.parametrize("what", ["manual", "orbit", "follow"])
def test_mavsdk_flight_modes(sitl_plant_factory, python_client, what):
    plant = sitl_plant_factory(speed_factor=SPEED[what])
    CHECKS[what](_result(python_client("mavsdk_flight_modes.py", plant.mavsdk_url, what,
                                       str(SPEED[what]), timeout_s=120.0)))


@pytest.mark.parametrize("what", ["manual", "orbit", "follow"])
def test_grpc_mavsdk_flight_modes(sitl_plant_factory, grpc_client, what):
    plant = sitl_plant_factory(speed_factor=SPEED[what])
    CHECKS[what](_result(grpc_client("flight_modes.py", plant.mavsdk_url, what,
                                     str(SPEED[what]), timeout_s=150.0)))
