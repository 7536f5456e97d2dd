"""MAVSDK-Python's gRPC wrapper (PyPI ``mavsdk<4``), the binding most existing PX4 scripts use:
its bundled mavsdk_server is MAVSDK's own C++, so this is C++ MAVSDK against the plant, as
against PX4 SITL. The script is written as for PX4 SITL, in the style of MAVSDK-Python's
examples (tests/clients/grpc/)."""
from __future__ import annotations


def test_grpc_mavsdk_takes_off_flies_offboard_and_lands(sitl_plant_factory, grpc_client):
    # every step waits for an event (no pause of its own), so the flight holds at a speed factor
    plant = sitl_plant_factory(speed_factor=2.0)
    result = grpc_client("takeoff_offboard_land.py", plant.mavsdk_url, timeout_s=120.0)
    assert result.returncode == 0, f"{result.stdout}\n{result.stderr}"
    lines = result.stdout.splitlines()
    assert lines[-1] == "PASS"
    assert "-- flight software 1.16" in lines   # AUTOPILOT_VERSION as PX4 v1.16.0
