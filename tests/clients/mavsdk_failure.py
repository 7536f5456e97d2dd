"""MAVSDK (4.x native binding) failure injection against a PX4-like vehicle, as for PX4 SITL.

    python mavsdk_failure.py udpin://0.0.0.0:14540

The Failure plugin sends MAV_CMD_INJECT_FAILURE; it refuses by itself (Disabled) while the
vehicle's SYS_FAILURE_EN is 0, read when the plugin starts. Steps: SYS_FAILURE_EN 0 -> Disabled;
1 -> arm, take off; motor 1 WRONG (loss of effectiveness) -> altitude lost; motor 1 OK ->
altitude back; BARO OFF -> Unsupported (the plant does not simulate it); GPS OFF -> failsafe to
Land, landed and disarmed; GPS OK; GYRO OFF -> gyro health bad and arming refused; GYRO OK ->
armable. Prints "-- ..." progress lines, then one JSON line of the observations and "PASS";
exits non-zero (reason on stderr) when a step times out. The checks are the test's
(tests/test_link_failure.py): this script only observes.
"""
from __future__ import annotations

import asyncio
import contextlib
import json
import sys

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync, ActionError
from mavsdk.asyncio.plugins.failure import FailureAsync, FailureError, FailureType, FailureUnit
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync
from mavsdk_flight import StepFailed, first, log  # the shared client helpers

TAKEOFF_ALT_M = 5.0      # room to sink with a weak motor and recover
SINK_M = 0.5             # altitude lost with motor 1 wrong before it is switched back to OK
RECOVER_WATCH_S = 4.0    # watch the altitude this long after motor 1 is OK again


async def inject(failure: FailureAsync, unit, kind, instance: int = 0) -> str:
    """The plugin's result name: SUCCESS, or the FailureError's result (DISABLED, ...)."""
    try:
        return (await failure.inject(unit, kind, instance)).name
    except FailureError as exc:
        return exc.result.name


async def altitude_range(telemetry: TelemetryAsync, duration_s: float) -> tuple[float, float]:
    """(min, max) relative altitude (m) over duration_s."""
    seen: list[float] = []

    async def scan():
        async with contextlib.aclosing(telemetry.subscribe_position()) as updates:
            async for p in updates:
                seen.append(p.relative_altitude_m)
    with contextlib.suppress(asyncio.TimeoutError):
        await asyncio.wait_for(scan(), duration_s)
    if not seen:
        raise StepFailed("no position within the watch")
    return min(seen), max(seen)


async def run(url: str) -> dict:
    out: dict = {}
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        if drone is None:
            raise StepFailed("no autopilot discovered")
        telemetry, action, param = TelemetryAsync(drone), ActionAsync(drone), ParamAsync(drone)
        texts: list[str] = []

        async def collect_texts():
            async with contextlib.aclosing(telemetry.subscribe_status_text()) as updates:
                async for t in updates:
                    texts.append(t.text)
        text_task = asyncio.ensure_future(collect_texts())
        await first(telemetry.subscribe_health(), lambda h: h.is_armable and
                    h.is_local_position_ok, 15.0, "armable state")

        await param.set_param_int("SYS_FAILURE_EN", 0)
        out["failure_en_read"] = await param.get_param_int("SYS_FAILURE_EN")
        off = FailureAsync(drone)      # reads SYS_FAILURE_EN when it starts
        await asyncio.sleep(0.5)       # ... asynchronously: let that read complete
        out["disabled"] = await inject(off, FailureUnit.SYSTEM_MOTOR, FailureType.WRONG, 1)
        log(f"SYS_FAILURE_EN 0: {out['disabled']}")
        off.destroy()
        await param.set_param_int("SYS_FAILURE_EN", 1)
        failure = FailureAsync(drone)

        await action.set_takeoff_altitude(TAKEOFF_ALT_M)
        await action.arm()
        await action.takeoff()
        await first(telemetry.subscribe_position(),
                    lambda p: p.relative_altitude_m > TAKEOFF_ALT_M - 0.3, 20.0, "climb")
        await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 20.0,
                    "Hold after takeoff")
        await asyncio.sleep(1.0)
        out["hover_alt_m"] = (await altitude_range(telemetry, 0.5))[0]
        log(f"hovering at {out['hover_alt_m']:.2f} m")

        # a 50 % loss of effectiveness on motor 1: the vehicle sinks; switched back to OK once
        # it has lost SINK_M, it must climb back to the hover altitude
        out["motor_wrong"] = await inject(failure, FailureUnit.SYSTEM_MOTOR, FailureType.WRONG, 1)
        low = await first(telemetry.subscribe_position(),
                          lambda p: p.relative_altitude_m < out["hover_alt_m"] - SINK_M, 10.0,
                          f"an altitude loss of {SINK_M} m with motor 1 wrong")
        out["motor_wrong_alt_m"] = low.relative_altitude_m
        log(f"motor 1 wrong: {out['motor_wrong']}, altitude {low.relative_altitude_m:.2f} m")
        out["motor_ok"] = await inject(failure, FailureUnit.SYSTEM_MOTOR, FailureType.OK, 1)
        out["motor_ok_alt_m"] = await altitude_range(telemetry, RECOVER_WATCH_S)
        log(f"motor 1 ok: {out['motor_ok']}, altitude {out['motor_ok_alt_m']}")

        out["baro_off"] = await inject(failure, FailureUnit.SENSOR_BARO, FailureType.OFF, 0)
        log(f"baro off: {out['baro_off']}")

        out["gps_off"] = await inject(failure, FailureUnit.SENSOR_GPS, FailureType.OFF, 0)
        mode = await first(telemetry.subscribe_flight_mode(), lambda m: m != FlightMode.HOLD,
                           10.0, "a mode change after GPS off")
        out["gps_off_mode"] = mode.name
        log(f"gps off: {out['gps_off']}, mode {mode.name}")
        await first(telemetry.subscribe_armed(), lambda armed: not armed, 30.0,
                    "disarm after the failsafe landing")
        out["gps_off_disarmed"] = True
        log("landed and disarmed")
        out["gps_ok"] = await inject(failure, FailureUnit.SENSOR_GPS, FailureType.OK, 0)

        out["gyro_off"] = await inject(failure, FailureUnit.SENSOR_GYRO, FailureType.OFF, 0)
        health = await first(telemetry.subscribe_health(),
                             lambda h: not h.is_gyrometer_calibration_ok, 5.0, "gyro unhealthy")
        out["gyro_off_armable"] = health.is_armable
        try:
            await action.arm()
            out["gyro_off_arm"] = "SUCCESS"
        except ActionError as exc:
            out["gyro_off_arm"] = exc.result.name
        log(f"gyro off: {out['gyro_off']}, arm {out['gyro_off_arm']}")
        out["gyro_ok"] = await inject(failure, FailureUnit.SENSOR_GYRO, FailureType.OK, 0)
        health = await first(telemetry.subscribe_health(),
                             lambda h: h.is_gyrometer_calibration_ok and h.is_armable, 5.0,
                             "gyro healthy and armable again")
        out["gyro_ok_armable"] = health.is_armable
        await asyncio.sleep(0.3)
        text_task.cancel()
        out["statustext"] = texts
    return out


def main() -> int:
    url = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
    try:
        out = asyncio.run(asyncio.wait_for(run(url), 90.0))
    except (StepFailed, asyncio.TimeoutError) as exc:
        print(f"FAIL: {exc or 'did not finish within 90 s'}", file=sys.stderr, flush=True)
        return 1
    print(json.dumps(out), flush=True)
    print("PASS", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
