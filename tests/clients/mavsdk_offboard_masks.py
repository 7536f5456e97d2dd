"""MAVSDK (4.x native binding) offboard setpoint types, goto, RTL and kill, as for PX4 SITL.

    python mavsdk_offboard_masks.py udpin://0.0.0.0:14540

Each MAVSDK offboard call uses its own SET_POSITION_TARGET_LOCAL_NED / SET_ATTITUDE_TARGET
type_mask (MAVSDK src/mavsdk/plugins/offboard/offboard_impl.cpp); every step checks that the vehicle
moves the commanded way (signs in NED / FRD). Prints one JSON line per passed step
({"step": ..., measurements}) and exits 0 after the last, non-zero with the reason on stderr.
"""
from __future__ import annotations

import asyncio
import json
import math
import sys

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import AccelerationNed, AttitudeRate, OffboardAsync, \
    PositionNedYaw, VelocityBodyYawspeed, VelocityNedYaw
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync
from mavsdk_flight import StepFailed, first

SPEED_M_S = 1.0
YAW_RATE_DEG_S = 30.0
ROLL_RATE_DEG_S = 20.0


def report(step: str, **values: float) -> None:
    print(json.dumps({"step": step, **{k: round(v, 3) for k, v in values.items()}}),
          flush=True)


class Flight:
    def __init__(self, drone):
        self.telemetry, self.action = TelemetryAsync(drone), ActionAsync(drone)
        self.offboard, self.param = OffboardAsync(drone), ParamAsync(drone)

    async def ned(self):
        return await first(self.telemetry.subscribe_position_velocity_ned(), lambda p: True,
                           2.0, "NED position")

    async def yaw_deg(self) -> float:
        e = await first(self.telemetry.subscribe_attitude_euler(), lambda e: True, 2.0, "euler")
        return e.yaw_deg

    async def mode(self, mode, timeout_s: float) -> None:
        await first(self.telemetry.subscribe_flight_mode(), lambda m: m == mode, timeout_s,
                    f"flight mode {mode}")

    async def take_off(self) -> None:
        await first(self.telemetry.subscribe_health(), lambda h: h.is_armable and
                    h.is_local_position_ok and h.is_home_position_ok, 15.0, "armable")
        await self.action.arm()
        await self.action.takeoff()
        # the flight-mode and in-air subscriptions may first repeat the last value (Hold,
        # landed), so wait for the altitude before waiting for Hold
        alt_m = await self.action.get_takeoff_altitude()
        await first(self.telemetry.subscribe_position_velocity_ned(),
                    lambda p: p.position.down_m < -(alt_m - 0.3), 15.0, "takeoff altitude")
        await self.mode(FlightMode.HOLD, 20.0)

    async def hold_position(self, timeout_s: float = 10.0):
        """Offboard position setpoint at the current point; wait until nearly at rest."""
        here = (await self.ned()).position
        await self.offboard.set_position_ned(PositionNedYaw(here.north_m, here.east_m,
                                                            here.down_m, await self.yaw_deg()))
        await first(self.telemetry.subscribe_position_velocity_ned(),
                    lambda p: math.hypot(p.velocity.north_m_s, p.velocity.east_m_s,
                                         p.velocity.down_m_s) < 0.2, timeout_s, "at rest")

    async def velocity_ned(self, yaw: float) -> None:
        await self.offboard.set_velocity_ned(VelocityNedYaw(SPEED_M_S, 0.0, 0.0, yaw))
        await self.offboard.start()
        await self.mode(FlightMode.OFFBOARD, 5.0)
        p = await first(self.telemetry.subscribe_position_velocity_ned(),
                        lambda p: p.velocity.north_m_s > 0.8 * SPEED_M_S, 8.0, "north velocity")
        report("velocity ned north", north_m_s=p.velocity.north_m_s)
        await self.offboard.set_velocity_ned(VelocityNedYaw(0.0, -SPEED_M_S, 0.0, yaw))
        p = await first(self.telemetry.subscribe_position_velocity_ned(),
                        lambda p: p.velocity.east_m_s < -0.8 * SPEED_M_S
                        and abs(p.velocity.north_m_s) < 0.3, 8.0, "west velocity")
        report("velocity ned east", east_m_s=p.velocity.east_m_s)

    async def position_velocity_ned(self, yaw: float) -> None:
        start = (await self.ned()).position
        target = (start.north_m + 1.5, start.east_m + 1.0, start.down_m - 0.5)
        await self.offboard.set_position_velocity_ned(PositionNedYaw(*target, yaw),
                                                      VelocityNedYaw(0.0, 0.0, 0.0, yaw))
        p = await first(self.telemetry.subscribe_position_velocity_ned(),
                        lambda p: math.dist((p.position.north_m, p.position.east_m,
                                             p.position.down_m), target) < 0.3, 10.0,
                        "position+velocity target")
        report("position velocity ned", north_m=p.position.north_m, east_m=p.position.east_m,
               down_m=p.position.down_m)

    async def acceleration_ned(self) -> None:
        await self.hold_position()
        await self.offboard.set_acceleration_ned(AccelerationNed(1.0, 0.0, 0.0))
        p = await first(self.telemetry.subscribe_position_velocity_ned(),
                        lambda p: p.velocity.north_m_s > 0.5, 5.0, "north acceleration")
        report("acceleration ned", north_m_s=p.velocity.north_m_s,
               east_m_s=p.velocity.east_m_s)
        await self.hold_position()

    async def velocity_body(self) -> None:
        yaw0 = await self.yaw_deg()
        await self.offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0,
                                                                   YAW_RATE_DEG_S))
        turned = await first(self.telemetry.subscribe_attitude_euler(),
                             lambda e: 20.0 < (e.yaw_deg - yaw0) % 360.0 < 180.0, 6.0,
                             "yaw turning right (positive yaw rate)")
        await self.offboard.set_velocity_body(VelocityBodyYawspeed(SPEED_M_S, 0.0, 0.0, 0.0))
        await asyncio.sleep(1.5)
        heading = math.radians(await self.yaw_deg())
        v = (await self.ned()).velocity
        along = v.north_m_s * math.cos(heading) + v.east_m_s * math.sin(heading)
        if along < 0.7 * SPEED_M_S:
            raise StepFailed(f"body forward 1 m/s gave {along:.2f} m/s along the heading")
        report("velocity body yawspeed", yaw_change_deg=(turned.yaw_deg - yaw0) % 360.0,
               forward_m_s=along)
        await self.hold_position()

    async def attitude_rate(self) -> None:
        hover = await self.param.get_param_float("MPC_THR_HOVER")
        await self.offboard.set_attitude_rate(AttitudeRate(ROLL_RATE_DEG_S, 0.0, 0.0, hover))
        e = await first(self.telemetry.subscribe_attitude_euler(), lambda e: e.roll_deg > 5.0,
                        3.0, "positive roll from a positive roll rate")
        report("attitude rate roll", roll_deg=e.roll_deg)
        await self.hold_position()

    async def goto_rtl(self) -> None:
        await self.offboard.stop()
        await self.mode(FlightMode.HOLD, 5.0)
        report("offboard stopped")
        start = (await self.ned()).position
        pos = await first(self.telemetry.subscribe_position(), lambda p: True, 2.0, "position")
        lat = pos.latitude_deg + math.degrees(5.0 / 6371000.0)
        await self.action.goto_location(lat, pos.longitude_deg, pos.absolute_altitude_m,
                                        await self.yaw_deg())
        p = await first(self.telemetry.subscribe_position_velocity_ned(),
                        lambda p: abs(p.position.north_m - start.north_m - 5.0) < 0.5
                        and abs(p.position.east_m - start.east_m) < 0.5, 10.0, "goto target")
        report("goto location", north_m=p.position.north_m - start.north_m)
        await self.action.set_return_to_launch_altitude(5.0)
        await self.action.return_to_launch()
        await self.mode(FlightMode.RETURN_TO_LAUNCH, 5.0)
        await first(self.telemetry.subscribe_armed(), lambda a: not a, 40.0, "disarm after RTL")
        home = (await self.ned()).position
        if math.hypot(home.north_m, home.east_m) > 1.0:
            raise StepFailed(f"RTL landed at N {home.north_m:.2f} E {home.east_m:.2f}")
        report("return to launch", north_m=home.north_m, east_m=home.east_m)

    async def kill(self) -> None:
        await self.take_off()
        alt = (await self.ned()).position.down_m    # a plain disarm is refused up here
        await self.action.kill()
        await first(self.telemetry.subscribe_armed(), lambda a: not a, 3.0, "disarm by kill")
        p = await first(self.telemetry.subscribe_position_velocity_ned(),
                        lambda p: p.position.down_m > -0.1, 10.0, "fall after kill")
        report("kill in air", down_at_kill_m=alt, down_after_m=p.position.down_m)


async def fly(url: str) -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        if drone is None:
            raise StepFailed("no autopilot discovered")
        f = Flight(drone)
        await f.take_off()
        yaw = await f.yaw_deg()
        await f.velocity_ned(yaw)
        await f.position_velocity_ned(yaw)
        await f.acceleration_ned()
        await f.velocity_body()
        await f.attitude_rate()
        await f.goto_rtl()
        await f.kill()


def main() -> int:
    url = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
    try:
        asyncio.run(asyncio.wait_for(fly(url), 140.0))
    except (StepFailed, asyncio.TimeoutError) as exc:
        print(f"FAIL: {exc or 'did not finish within 140 s'}", file=sys.stderr, flush=True)
        return 1
    except Exception as exc:  # a MAVSDK action error names the failed call
        print(f"FAIL: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
        return 1
    print("PASS", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
