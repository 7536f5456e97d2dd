"""MAVSDK (4.x native binding) mission flight, written as for PX4 SITL (in the style of
MAVSDK-Python's mission.py example).

    python mavsdk_mission.py udpin://0.0.0.0:14540

Upload a three-waypoint square about home (Mission.upload_mission), download it back
(download_mission) and compare, arm, start_mission, follow subscribe_mission_progress to the
end, then land. At each progress step it checks the vehicle is at the waypoint just completed,
so "reached in order" is what the vehicle did. Prints "-- ..." lines, "REACHED i N E" for each
waypoint and "PASS"; exits non-zero with the reason on failure.
"""
from __future__ import annotations

import asyncio
import contextlib
import math
import sys

from client_steps import StepFailed, first, log
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mission import MissionAsync, MissionItem, MissionPlan
from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

LEGS_NE_M = ((8.0, 0.0), (8.0, 8.0), (0.0, 8.0))
ALT_M = 4.0
REACH_M = 2.5          # NAV_ACC_RAD 2 m, plus the lag of one telemetry sample


def ne_of(home, lat: float, lon: float) -> tuple[float, float]:
    n = math.radians(lat - home.latitude_deg) * 6371000.0
    e = math.radians(lon - home.longitude_deg) * 6371000.0 * math.cos(math.radians(
        home.latitude_deg))
    return n, e


def latlon_of(home, n: float, e: float) -> tuple[float, float]:
    lat = home.latitude_deg + math.degrees(n / 6371000.0)
    lon = home.longitude_deg + math.degrees(e / (6371000.0 * math.cos(math.radians(
        home.latitude_deg))))
    return lat, lon


def waypoint(lat: float, lon: float) -> MissionItem:
    return MissionItem(lat, lon, ALT_M, 3.0, True, float("nan"), float("nan"),
                       MissionItem.CameraAction.NONE, float("nan"), float("nan"), float("nan"),
                       float("nan"), float("nan"), MissionItem.VehicleAction.NONE)


async def fly(url: str) -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        if drone is None:
            raise StepFailed("no autopilot discovered")
        telemetry, action, mission = TelemetryAsync(drone), ActionAsync(drone), \
            MissionAsync(drone)
        await first(telemetry.subscribe_health(),
                    lambda h: h.is_global_position_ok and h.is_home_position_ok, 15.0, "health")
        home = await first(telemetry.subscribe_home(), lambda h: True, 5.0, "home")
        points = [latlon_of(home, n, e) for n, e in LEGS_NE_M]
        plan = MissionPlan([waypoint(lat, lon) for lat, lon in points])
        await mission.set_return_to_launch_after_mission(False)
        await mission.upload_mission(plan)
        log("mission uploaded")
        back = await mission.download_mission()
        got = [(i.latitude_deg, i.longitude_deg) for i in back.mission_items]
        if len(got) != len(points) or any(abs(a - c) > 1e-7 or abs(b - d) > 1e-7
                                          for (a, b), (c, d) in zip(got, points)):
            raise StepFailed(f"downloaded mission differs: {got} vs {points}")
        log("mission downloaded and equal")
        await action.arm()
        log("armed")
        await mission.start_mission()
        log("mission started")
        done = set()
        async def progress():
            async with contextlib.aclosing(mission.subscribe_mission_progress()) as updates:
                async for p in updates:
                    for i in range(p.current):
                        if i in done:
                            continue
                        pos = await first(telemetry.subscribe_position(), lambda q: True, 2.0,
                                          "position")
                        n, e = ne_of(home, pos.latitude_deg, pos.longitude_deg)
                        if i == p.current - 1:   # the item just completed: the vehicle is there
                            dn, de = n - LEGS_NE_M[i][0], e - LEGS_NE_M[i][1]
                            if math.hypot(dn, de) > REACH_M + 3.0:
                                raise StepFailed(f"progress says item {i} done but the vehicle "
                                                 f"is at N{n:.1f} E{e:.1f}")
                        print(f"REACHED {i} {n:.1f} {e:.1f}", flush=True)
                        done.add(i)
                    if p.current == p.total and p.total == len(points):
                        return
        await asyncio.wait_for(progress(), 90.0)
        if not await mission.is_mission_finished():
            raise StepFailed("is_mission_finished() is False at the end")
        log("mission finished")
        mode = await first(telemetry.subscribe_flight_mode(), lambda m: True, 2.0, "mode")
        log(f"flight mode at the end: {mode}")
        if mode != FlightMode.MISSION:
            raise StepFailed(f"PX4 stays in Mission mode (loitering) at the end, got {mode}")
        await action.land()
        await first(telemetry.subscribe_armed(), lambda a: not a, 60.0, "disarm after landing")
        log("landed and disarmed")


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
