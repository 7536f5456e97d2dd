"""Acceptance: MAVSDK's Mission, MissionRaw and Geofence plugins fly missions on the plant as on
PX4 SITL, each client a process (tests/clients/), each checking what the vehicle did.
The plants run at SIM_SPEED_FAC 5 so the flights take seconds of wall time."""
from __future__ import annotations

import re
from pathlib import Path

FAST = 5


def _passed(result) -> str:
    assert result.returncode == 0, f"exit {result.returncode}\n{result.stdout}\n{result.stderr[-3000:]}"
    assert result.stdout.rstrip().endswith("PASS")
    return result.stdout


def test_mavsdk_v4_mission_flies_waypoints_in_order(sitl_plant_factory, python_client):
    plant = sitl_plant_factory(speed_factor=FAST)
    out = _passed(python_client("mavsdk_mission.py", plant.mavsdk_url, timeout_s=120.0))
    reached = [int(m.group(1)) for m in re.finditer(r"^REACHED (\d+)", out, re.M)]
    assert reached == [0, 1, 2], out


def test_mavsdk_v4_geofence_breach_returns(sitl_plant_factory, python_client):
    plant = sitl_plant_factory(speed_factor=FAST)
    out = _passed(python_client("mavsdk_geofence.py", plant.mavsdk_url, timeout_s=120.0))
    assert "geofence action: Return" in out and "landed home" in out, out


def test_grpc_mavsdk_mission_finishes_and_returns(sitl_plant_factory, grpc_client):
    plant = sitl_plant_factory(speed_factor=FAST)
    out = _passed(grpc_client("mission.py", plant.mavsdk_url, timeout_s=120.0))
    reached = [int(m.group(1)) for m in re.finditer(r"^REACHED (\d+)", out, re.M)]
    assert reached == [0, 1, 2] and "landed home" in out, out


def test_grpc_mission_raw_imports_plan_and_returns_to_rally_point(sitl_plant_factory,
                                                                   grpc_client):
    plant = sitl_plant_factory(speed_factor=FAST)
    plan = Path(__file__).parent / "clients" / "data" / "rally_return.plan"
    out = _passed(grpc_client("mission_raw_plan.py", plant.mavsdk_url, str(plan),
                              timeout_s=120.0))
    assert "imported 3 mission items, 1 rally points" in out, out
