"""MAVSDK (4.x native binding): a Geofence upload, then a mission that flies out of it; written
as for PX4 SITL (in the style of MAVSDK-Python's geofence.py example).

    python mavsdk_geofence.py udpin://0.0.0.0:14540

Upload an inclusion polygon 20 m x 20 m about home (Geofence.upload_geofence) with GF_ACTION 3
(Return) and RTL_RETURN_ALT 6 m, then a mission whose second waypoint is 40 m north. The vehicle must switch to
Return on its own near the fence's north edge (y = +10 m) and come home. Prints the breach
position as "BREACH N E" and "PASS"; exits non-zero with the reason on failure.
"""
from __future__ import annotations

import asyncio
import math
import sys

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.geofence import FenceType, GeofenceAsync, GeofenceData, Point, \
    Polygon
from mavsdk.asyncio.plugins.mission import MissionAsync, MissionPlan
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

from mavsdk_mission import StepFailed, first, latlon_of, log, ne_of, waypoint

HALF_M = 10.0


async def fly(url: str) -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        if drone is None:
            raise StepFailed("no autopilot discovered")
        telemetry, action = TelemetryAsync(drone), ActionAsync(drone)
        mission, geofence, param = MissionAsync(drone), GeofenceAsync(drone), ParamAsync(drone)
        await first(telemetry.subscribe_health(),
                    lambda h: h.is_global_position_ok and h.is_home_position_ok, 15.0, "health")
        home = await first(telemetry.subscribe_home(), lambda h: True, 5.0, "home")
        corners = [latlon_of(home, n, e) for n, e in ((HALF_M, -HALF_M), (HALF_M, HALF_M),
                                                      (-HALF_M, HALF_M), (-HALF_M, -HALF_M))]
        fence = Polygon([Point(lat, lon) for lat, lon in corners], FenceType.INCLUSION)
        await geofence.upload_geofence(GeofenceData([fence], []))
        log("geofence uploaded")
        await param.set_param_int("GF_ACTION", 3)
        await param.set_param_float("RTL_RETURN_ALT", 6.0)   # PX4's 60 m would take a while
        await mission.set_return_to_launch_after_mission(False)
        await mission.upload_mission(MissionPlan([waypoint(*latlon_of(home, 5.0, 0.0)),
                                                  waypoint(*latlon_of(home, 40.0, 0.0))]))
        await action.arm()
        await mission.start_mission()
        log("mission started towards 40 m north, through the fence")
        await first(telemetry.subscribe_flight_mode(),
                    lambda m: m == FlightMode.RETURN_TO_LAUNCH, 60.0, "Return after the breach")
        pos = await first(telemetry.subscribe_position(), lambda p: True, 2.0, "position")
        n, e = ne_of(home, pos.latitude_deg, pos.longitude_deg)
        print(f"BREACH {n:.1f} {e:.1f}", flush=True)
        if not HALF_M - 1.0 < n < HALF_M + 4.0:
            raise StepFailed(f"Return began at N{n:.1f}, not at the fence edge N{HALF_M:g}")
        log("geofence action: Return")
        await first(telemetry.subscribe_armed(), lambda a: not a, 90.0, "disarm after RTL")
        pos = await first(telemetry.subscribe_position(), lambda p: True, 2.0, "position")
        n, e = ne_of(home, pos.latitude_deg, pos.longitude_deg)
        if math.hypot(n, e) > 1.5:
            raise StepFailed(f"RTL landed at N{n:.1f} E{e:.1f}, not home")
        log(f"landed home at N{n:.1f} E{e:.1f}")


def main() -> int:
    try:
        asyncio.run(fly(sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"))
    except StepFailed as exc:
        print(f"FAIL: {exc}", file=sys.stderr)
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
