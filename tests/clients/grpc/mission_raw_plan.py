"""A MAVSDK-Python script for the gRPC wrapper (PyPI `mavsdk<4`): MissionRaw imports a
QGroundControl .plan (mission + rally points), uploads both, starts the mission and waits for
the vehicle to land. The plan takes off, flies 20 m north and returns (NAV_RETURN_TO_LAUNCH);
with RTL_TYPE 0 the vehicle returns to the closest safe point, the plan's rally point 15 m
north, not home.

    python mission_raw_plan.py udpin://127.0.0.1:14540 PLAN_FILE GRPC_PORT

Prints "LANDED N E" and "PASS".
"""
import asyncio
import math
import sys

from mavsdk import System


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


async def run(url: str, grpc_port: int, plan: str) -> None:
    drone = System(port=grpc_port)
    await drone.connect(system_address=url)
    await within(first(drone.core.connection_state(), lambda s: s.is_connected), 20,
                 "connection")
    await within(first(drone.telemetry.health(),
                       lambda h: h.is_global_position_ok and h.is_home_position_ok), 20,
                 "global position and home")
    home = await within(first(drone.telemetry.home(), lambda h: True), 5, "home")
    data = await drone.mission_raw.import_qgroundcontrol_mission(plan)
    print(f"-- imported {len(data.mission_items)} mission items, {len(data.rally_items)} "
          "rally points", flush=True)
    await drone.param.set_param_float("RTL_RETURN_ALT", 5.0)
    await drone.mission_raw.upload_mission(data.mission_items)
    await drone.mission_raw.upload_rally_points(data.rally_items)
    print("-- uploaded mission and rally points", flush=True)
    rally = await drone.mission_raw.download_rallypoints()
    if len(rally) != len(data.rally_items) or any(
            (a.x, a.y) != (b.x, b.y) for a, b in zip(rally, data.rally_items)):
        raise StepFailed(f"rally points downloaded differ: {rally}")
    await drone.action.arm()
    await drone.mission_raw.start_mission()
    print("-- mission started", flush=True)
    await within(first(drone.telemetry.armed(), lambda a: not a), 90, "landing and disarm")
    pos = await first(drone.telemetry.position(), lambda q: True)
    n = math.radians(pos.latitude_deg - home.latitude_deg) * 6371000.0
    e = math.radians(pos.longitude_deg - home.longitude_deg) * 6371000.0 * math.cos(
        math.radians(home.latitude_deg))
    print(f"LANDED {n:.1f} {e:.1f}", flush=True)
    rn = math.radians(rally[0].x * 1e-7 - home.latitude_deg) * 6371000.0
    if abs(n - rn) > 1.5 or abs(e) > 1.5:
        raise StepFailed(f"landed at N{n:.1f} E{e:.1f}, not at the rally point N{rn:.1f}")


def main() -> int:
    try:
        asyncio.run(run(sys.argv[1], int(sys.argv[3]), sys.argv[2]))
    except StepFailed as exc:
        print(f"FAIL: {exc}", file=sys.stderr)
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
