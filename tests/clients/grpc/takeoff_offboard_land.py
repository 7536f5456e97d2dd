"""A MAVSDK-Python script as PX4 users write it for the gRPC wrapper (PyPI `mavsdk<4`, whose
bundled `mavsdk_server` is MAVSDK's C++), in the style of MAVSDK-Python's own examples
(takeoff_and_land.py, offboard_position_ned.py): connect, wait for the global position, arm,
take off, fly an offboard position setpoint, land, wait for the disarm.

    python takeoff_offboard_land.py udpin://127.0.0.1:14540 GRPC_PORT

GRPC_PORT: the port of its mavsdk_server (50051 by default in MAVSDK; a test gives each run its
own). Prints "-- ..." progress lines and "PASS"; exits non-zero with the reason on failure.
"""
import asyncio
import sys

from mavsdk import System
from mavsdk.offboard import OffboardError, PositionNedYaw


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


async def run(url: str, grpc_port: int) -> None:
    drone = System(port=grpc_port)
    await drone.connect(system_address=url)
    print("-- waiting for the vehicle", flush=True)
    await within(first(drone.core.connection_state(), lambda s: s.is_connected), 20,
                 "connection")
    await within(first(drone.telemetry.health(),
                       lambda h: h.is_global_position_ok and h.is_home_position_ok), 20,
                 "global position and home")
    info = await drone.info.get_version()
    print(f"-- flight software {info.flight_sw_major}.{info.flight_sw_minor}", flush=True)
    await drone.action.set_takeoff_altitude(2.5)
    print("-- arming", flush=True)
    await drone.action.arm()
    print("-- taking off", flush=True)
    await drone.action.takeoff()
    await within(first(drone.telemetry.position(), lambda p: p.relative_altitude_m > 2.2), 30,
                 "altitude above 2.2 m")
    print("-- offboard: 1 m north of here, 3 m up", flush=True)
    here = await first(drone.telemetry.position_velocity_ned(), lambda _: True)
    north = here.position.north_m + 1.0
    await drone.offboard.set_position_ned(PositionNedYaw(north, here.position.east_m, -3.0, 0))
    try:
        await drone.offboard.start()
    except OffboardError as exc:
        raise StepFailed(f"offboard start refused: {exc._result.result}") from None
    await within(first(drone.telemetry.position_velocity_ned(),
                       lambda pv: abs(pv.position.north_m - north) < 0.3
                       and abs(pv.position.down_m + 3.0) < 0.3), 30, "arrival at the setpoint")
    await drone.offboard.stop()
    print("-- landing", flush=True)
    await drone.action.land()
    await within(first(drone.telemetry.armed(), lambda armed: not armed), 60, "disarm")
    print("PASS", flush=True)


def main() -> int:
    url, grpc_port = sys.argv[1], int(sys.argv[2])
    try:
        asyncio.run(run(url, grpc_port))
    except StepFailed as exc:
        print(f"FAIL: {exc}", file=sys.stderr, flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
