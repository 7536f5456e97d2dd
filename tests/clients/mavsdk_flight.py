"""MAVSDK (4.x native binding) flight against a PX4-like vehicle, written as for PX4 SITL.

    python mavsdk_flight.py udpin://0.0.0.0:14540 [--takeoff-hold-land] [--speed F]

Arm, take off to MIS_TAKEOFF_ALT, fly offboard with attitude then position setpoints, land and
wait for the auto-disarm. With --takeoff-hold-land: take off, hold HOLD_S seconds checking the
altitude, land and wait for the auto-disarm (no offboard part; a vehicle carrying a payload). Prints "-- ..." progress lines and "PASS" at the end; exits 0 on
success and non-zero (with the reason on stderr) on the first failed step or time-out.
--speed F: the plant's speed factor (SIM_SPEED_FAC); the script's own pauses (the roll's 2 s,
the hold) are then sim time, so the same flight takes 1/F of the wall time; MAVSDK's timeouts
stay wall time.
"""
from __future__ import annotations

import asyncio
import math
import sys

from client_steps import StepFailed, first, log
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import Attitude, OffboardAsync, PositionNedYaw
from mavsdk.asyncio.plugins.param import ParamAsync, ParamError
from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

ALT_TOLERANCE_M = 0.2
ARRIVAL_RADIUS_M = 0.3
ROLL_DEG = 5.0
ROLL_TOLERANCE_DEG = 1.0
HOLD_S = 6.0
SPEED = 1.0   # --speed: sim seconds per wall second


async def sleep(sim_s: float) -> None:
    await asyncio.sleep(sim_s / SPEED)


async def fly(url: str, offboard_part: bool = True) -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        log(f"waiting for an autopilot on {url}")
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        if drone is None:
            raise StepFailed("no autopilot discovered")
        telemetry, action = TelemetryAsync(drone), ActionAsync(drone)
        offboard, param = OffboardAsync(drone), ParamAsync(drone)

        await first(telemetry.subscribe_health(),
                    lambda h: h.is_global_position_ok and h.is_local_position_ok
                    and h.is_home_position_ok and h.is_armable, 15.0, "healthy, armable state")
        log("health ok (global/local position, home, armable)")
        takeoff_alt_m = await action.get_takeoff_altitude()
        log(f"takeoff altitude {takeoff_alt_m:.2f} m")
        try:
            hover_thrust = await param.get_param_float("MPC_THR_HOVER")
        except ParamError:
            hover_thrust = 0.5  # PX4's default; only used for the short attitude segment
        log(f"hover thrust {hover_thrust:.2f}")

        await action.arm()
        await first(telemetry.subscribe_armed(), bool, 5.0, "armed state")
        log("armed")
        await action.takeoff()
        await first(telemetry.subscribe_in_air(), bool, 10.0, "in-air state")
        await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD,
                    20.0, "Hold after takeoff")
        await sleep(1.0)
        position = await first(telemetry.subscribe_position(), lambda p: True, 2.0, "position")
        alt_m = position.relative_altitude_m
        log(f"takeoff done, relative altitude {alt_m:.2f} m")
        # A vehicle carrying a payload first sags (the firmware's MPC_THR_HOVER is the bare
        # vehicle's, as on a PX4 without its hover-thrust estimator): checked after the hold.
        if offboard_part and abs(alt_m - takeoff_alt_m) > ALT_TOLERANCE_M:
            raise StepFailed(f"altitude {alt_m:.2f} m not {takeoff_alt_m} +- {ALT_TOLERANCE_M}")

        if not offboard_part:
            await sleep(HOLD_S)
            position = await first(telemetry.subscribe_position(), lambda p: True, 2.0,
                                   "position")
            alt_m = position.relative_altitude_m
            log(f"held {HOLD_S:.0f} s, relative altitude {alt_m:.2f} m")
            if abs(alt_m - takeoff_alt_m) > ALT_TOLERANCE_M:
                raise StepFailed(f"altitude {alt_m:.2f} m not {takeoff_alt_m} +- "
                                 f"{ALT_TOLERANCE_M} in Hold")
            await land_and_disarm(telemetry, action)
            return

        pv = await first(telemetry.subscribe_position_velocity_ned(), lambda p: True, 2.0, "NED")
        start_ned = pv.position
        euler = await first(telemetry.subscribe_attitude_euler(), lambda e: True, 2.0, "attitude")
        yaw_deg = euler.yaw_deg

        await offboard.set_attitude(Attitude(0.0, 0.0, yaw_deg, hover_thrust))
        await offboard.start()
        await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.OFFBOARD,
                    5.0, "Offboard mode")
        log("offboard started (attitude)")
        await offboard.set_attitude(Attitude(ROLL_DEG, 0.0, yaw_deg, hover_thrust))
        await sleep(2.0)
        euler = await first(telemetry.subscribe_attitude_euler(), lambda e: True, 2.0, "attitude")
        log(f"rolled to {euler.roll_deg:.1f} deg")
        if abs(euler.roll_deg - ROLL_DEG) > ROLL_TOLERANCE_DEG:
            raise StepFailed(f"roll {euler.roll_deg:.1f} deg not {ROLL_DEG} +- "
                             f"{ROLL_TOLERANCE_DEG} after 2 s")

        target = PositionNedYaw(start_ned.north_m + 2.0, start_ned.east_m + 1.0,
                                start_ned.down_m, yaw_deg)
        await offboard.set_position_ned(target)
        log(f"position setpoint N {target.north_m:.2f} E {target.east_m:.2f} "
            f"D {target.down_m:.2f}")
        arrived = await first(
            telemetry.subscribe_position_velocity_ned(),
            lambda p: math.dist((p.position.north_m, p.position.east_m, p.position.down_m),
                                (target.north_m, target.east_m, target.down_m))
            < ARRIVAL_RADIUS_M, 20.0, f"arrival within {ARRIVAL_RADIUS_M} m")
        log(f"arrived at N {arrived.position.north_m:.2f} E {arrived.position.east_m:.2f} "
            f"D {arrived.position.down_m:.2f}")
        await offboard.stop()
        await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD,
                    5.0, "Hold after offboard stop")
        log("offboard stopped")
        await land_and_disarm(telemetry, action)


async def land_and_disarm(telemetry, action) -> None:
    await action.land()
    await first(telemetry.subscribe_in_air(), lambda in_air: not in_air, 30.0, "landing")
    log("landed")
    await first(telemetry.subscribe_armed(), lambda armed: not armed, 10.0, "auto-disarm")
    log("disarmed")
    # PX4 reverts to the last armable mode (Hold) after disarming from Land.
    await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD,
                3.0, "Hold after disarm")
    log("back in Hold")


def main() -> int:
    global SPEED
    argv = sys.argv[1:]
    if "--speed" in argv:
        i = argv.index("--speed")
        SPEED = float(argv[i + 1])
        del argv[i:i + 2]
    args = [a for a in argv if not a.startswith("--")]
    url = args[0] if args else "udpin://0.0.0.0:14540"
    offboard_part = "--takeoff-hold-land" not in argv
    try:
        asyncio.run(asyncio.wait_for(fly(url, offboard_part), 120.0))
    except (StepFailed, asyncio.TimeoutError) as exc:
        print(f"FAIL: {exc or 'flight did not finish within 120 s'}", file=sys.stderr, flush=True)
        return 1
    print("PASS", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
