"""A MAVSDK-Python mission script for the gRPC wrapper (PyPI `mavsdk<4`, C++ mavsdk_server),
in the style of MAVSDK-Python's examples/mission.py: upload a mission, arm, start it, print the
progress, wait until it is finished, then return to launch.

    python mission.py udpin://127.0.0.1:14540 GRPC_PORT

Prints "REACHED i N E" (where the vehicle is when item i completes) for each item and "PASS".
"""
import asyncio
import math
import sys

from mavsdk import System
from mavsdk.mission import MissionItem, MissionPlan

LEGS_NE_M = ((6.0, 0.0), (6.0, 6.0), (0.0, 6.0))


class StepFailed(Exception):
    pass


async def within(coro, timeout_s, what):
    try:
        return await asyncio.wait_for(coro, timeout_s)
    except asyncio.TimeoutError:
        raise StepFailed(f"no {what} within {timeout_s} s") from None


async def first(aiter, predicate):
    async for item in aiter:
        if predicate(item):
            return item


def latlon(home, n, e):
    return (home.latitude_deg + math.degrees(n / 6371000.0),
            home.longitude_deg + math.degrees(e / (6371000.0 * math.cos(math.radians(
                home.latitude_deg)))))


def ne(home, pos):
    return (math.radians(pos.latitude_deg - home.latitude_deg) * 6371000.0,
            math.radians(pos.longitude_deg - home.longitude_deg) * 6371000.0
            * math.cos(math.radians(home.latitude_deg)))


async def run(url: str, grpc_port: int) -> None:
    drone = System(port=grpc_port)
    await drone.connect(system_address=url)
    await within(first(drone.core.connection_state(), lambda s: s.is_connected), 20,
                 "connection")
    await within(first(drone.telemetry.health(),
                       lambda h: h.is_global_position_ok and h.is_home_position_ok), 20,
                 "global position and home")
    home = await within(first(drone.telemetry.home(), lambda h: True), 5, "home")
    items = []
    for n, e in LEGS_NE_M:
        lat, lon = latlon(home, n, e)
        items.append(MissionItem(lat, lon, 4, 3, True, float("nan"), float("nan"),
                                 MissionItem.CameraAction.NONE, float("nan"), float("nan"),
                                 float("nan"), float("nan"), float("nan"),
                                 MissionItem.VehicleAction.NONE))
    await drone.param.set_param_float("RTL_RETURN_ALT", 5.0)
    await drone.mission.set_return_to_launch_after_mission(True)
    print("-- uploading mission", flush=True)
    await drone.mission.upload_mission(MissionPlan(items))
    print("-- arming", flush=True)
    await drone.action.arm()
    print("-- starting mission", flush=True)
    await drone.mission.start_mission()

    async def progress():
        last = 0
        async for p in drone.mission.mission_progress():
            print(f"Mission progress: {p.current}/{p.total}", flush=True)
            while last < min(p.current, len(LEGS_NE_M)):
                pos = await first(drone.telemetry.position(), lambda q: True)
                n, e = ne(home, pos)
                if last == p.current - 1 and math.hypot(n - LEGS_NE_M[last][0],
                                                        e - LEGS_NE_M[last][1]) > 5.0:
                    raise StepFailed(f"item {last} done at N{n:.1f} E{e:.1f}")
                print(f"REACHED {last} {n:.1f} {e:.1f}", flush=True)
                last += 1
            if await drone.mission.is_mission_finished():
                return
    await within(progress(), 90, "the end of the mission")
    print("-- mission finished; return to launch after mission", flush=True)
    await within(first(drone.telemetry.armed(), lambda a: not a), 90, "disarm after RTL")
    pos = await first(drone.telemetry.position(), lambda q: True)
    n, e = ne(home, pos)
    if math.hypot(n, e) > 1.5:
        raise StepFailed(f"landed at N{n:.1f} E{e:.1f}, not home")
    print(f"-- landed home at N{n:.1f} E{e:.1f}", flush=True)


def main() -> int:
    try:
        asyncio.run(run(sys.argv[1], int(sys.argv[2])))
    except StepFailed as exc:
        print(f"FAIL: {exc}", file=sys.stderr)
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
