"""MAVSDK-Python's gRPC wrapper (PyPI `mavsdk<4`, its bundled C++ mavsdk_server) in PX4's other
flight modes, written as PX4 users write it, in the style of MAVSDK-Python's examples
(manual_control.py, orbit.py, follow_me_example.py); the same flights as
tests/clients/mavsdk_flight_modes.py (the native binding):

    python flight_modes.py URL manual|orbit|follow SPEED GRPC_PORT

manual: take off, start position control with centred sticks, push the pitch stick forward,
centre it, push the roll stick right, centre it. orbit: take off, orbit a point 6 m north at
radius 5 m and 2.5 m/s. follow: take off, start follow-me (5 m behind, 8 m up) and move the
target north at 1.5 m/s. Each records the flight from MAVSDK's telemetry and prints it as one
JSON line before "PASS"; the test judges the numbers. Exits non-zero on a failed step.

SPEED is the plant's speed factor (its SIM_SPEED_FAC, sim seconds per wall second): the flights'
durations, the sticks' and the target's timing are in sim time, so a faster plant flies the same
flight in less wall time; MAVSDK's own timeouts (and the waits for its events) stay wall time.
"""
from __future__ import annotations

import asyncio
import contextlib
import json
import math
import sys
import time
from pathlib import Path

from mavsdk import System
from mavsdk.action import OrbitYawBehavior
from mavsdk.follow_me import Config, TargetLocation
from mavsdk.telemetry import FlightMode

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # the native scripts' steps
from client_steps import StepFailed, first, log, report  # noqa: E402

EARTH_R = 6371000.0
SPEED = 1.0   # the plant's speed factor (argv): sim seconds per wall second


def now() -> float:
    """Sim time (s) on the wall clock: wall time times the plant's speed factor."""
    return time.monotonic() * SPEED


async def sleep(sim_s: float) -> None:
    await asyncio.sleep(sim_s / SPEED)


class Recorder:
    """Position and velocity NED samples from the telemetry, with sim time (now())."""

    def __init__(self, telemetry):
        self.samples: list[tuple[float, float, float, float, float, float]] = []
        self._task = asyncio.ensure_future(self._run(telemetry))

    async def _run(self, telemetry):
        async with contextlib.aclosing(telemetry.position_velocity_ned()) as updates:
            async for pv in updates:
                p, v = pv.position, pv.velocity
                self.samples.append((now(), p.north_m, p.east_m, p.down_m,
                                     v.north_m_s, v.east_m_s))

    def last(self):
        return self.samples[-1]

    def since(self, t0: float):
        return [s for s in self.samples if s[0] >= t0]

    def stop(self):
        self._task.cancel()


async def take_off(telemetry, action) -> None:
    await first(telemetry.health(), lambda h: h.is_global_position_ok
                and h.is_home_position_ok and h.is_armable, 15.0, "armable state")
    await action.arm()
    await action.takeoff()
    await first(telemetry.in_air(), bool, 10.0, "in-air state")
    await first(telemetry.flight_mode(), lambda m: m == FlightMode.HOLD, 30.0,
                "Hold after takeoff")
    log("took off")


async def manual(drone, telemetry, action, rec: Recorder) -> dict:
    mc = drone.manual_control
    stick = [0.0, 0.0, 0.5, 0.0]          # x pitch, y roll, z throttle 0..1, r yaw

    async def stream():                   # MANUAL_CONTROL at 20 Hz (sim), as the example does
        while True:
            await mc.set_manual_control_input(*stick)
            await sleep(0.05)
    # PX4's stick-loss timeout (0.5 s) in sim time; the stream is paced by this process's
    # wall clock, so it gets the same wall-time allowance at the plant's speed factor
    await drone.param.set_param_float("COM_RC_LOSS_T", 0.5 * SPEED)
    sender = asyncio.ensure_future(stream())
    await take_off(telemetry, action)
    await sleep(0.5)
    await mc.start_position_control()
    await first(telemetry.flight_mode(), lambda m: m == FlightMode.POSCTL, 5.0,
                "Position mode")
    log("position control")
    euler = await first(telemetry.attitude_euler(), lambda e: True, 2.0, "attitude")
    out = {"yaw_deg": euler.yaw_deg}
    for name, index, value in (("forward", 0, 0.6), ("right", 1, 0.6)):
        await sleep(1.0)
        start = rec.last()
        stick[index] = value
        await sleep(3.0)
        moved = rec.last()
        stick[index] = 0.0
        await sleep(3.0)
        t_settled = now()
        await sleep(1.5)
        still = rec.since(t_settled)
        out[name] = {"start": start[1:4], "moved": moved[1:4], "stopped": still[-1][1:4],
                     "drift_m": math.hypot(still[-1][1] - still[0][1],
                                           still[-1][2] - still[0][2]),
                     "speed_m_s": max(math.hypot(s[4], s[5]) for s in still)}
        log(f"{name}: {json.dumps(out[name])}")
    sender.cancel()
    await action.hold()
    return out


async def orbit(drone, telemetry, action, rec: Recorder) -> dict:
    await take_off(telemetry, action)
    home = await first(telemetry.home(), lambda h: True, 5.0, "home")
    here = rec.last()
    radius, speed = 5.0, 2.5
    cn, ce = here[1] + 6.0, here[2]
    lat = home.latitude_deg + math.degrees(cn / EARTH_R)
    lon = home.longitude_deg + math.degrees(ce / (EARTH_R * math.cos(math.radians(
        home.latitude_deg))))
    await action.do_orbit(radius, speed, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER, lat, lon,
                          float("nan"))
    log("orbit commanded")
    # on the circle at the speed: then one full lap
    def on_circle(s):
        return abs(math.hypot(s[1] - cn, s[2] - ce) - radius) < 0.5 and \
            abs(math.hypot(s[4], s[5]) - speed) < 0.2
    deadline = now() + 40.0
    while not (rec.samples and on_circle(rec.last())):
        if now() > deadline:
            raise StepFailed("not on the circle at the speed within 40 s")
        await sleep(0.1)
    await sleep(2.0)
    t0 = now()
    a0 = None
    swept = 0.0
    while swept < 2 * math.pi:
        await sleep(0.1)
        if now() - t0 > 40:
            raise StepFailed(f"no full lap within 40 s (swept {swept:.2f} rad)")
        lap = rec.since(t0)
        angles = [math.atan2(s[2] - ce, s[1] - cn) for s in lap]
        if angles:
            a0 = angles[0]
            swept = sum(abs(math.remainder(b - a, math.tau)) for a, b in zip(angles, angles[1:]))
    lap = rec.since(t0)
    radii = [math.hypot(s[1] - cn, s[2] - ce) for s in lap]
    speeds = [math.hypot(s[4], s[5]) for s in lap]
    direction = sum(math.remainder(math.atan2(b[2] - ce, b[1] - cn)
                                   - math.atan2(a[2] - ce, a[1] - cn), math.tau)
                    for a, b in zip(lap, lap[1:]))
    await action.hold()
    await first(telemetry.flight_mode(), lambda m: m == FlightMode.HOLD, 5.0,
                "Hold after the orbit")
    log("back in Hold")
    return {"radius_m": radius, "speed_m_s": speed, "r_min": min(radii), "r_max": max(radii),
            "v_min": min(speeds), "v_max": max(speeds), "samples": len(lap),
            "clockwise": direction > 0, "a0": a0}


async def follow(drone, telemetry, action, rec: Recorder) -> dict:
    fm = drone.follow_me
    await take_off(telemetry, action)
    home = await first(telemetry.home(), lambda h: True, 5.0, "home")
    await fm.set_config(Config(follow_height_m=8.0, follow_distance_m=5.0, responsiveness=0.1,
                               altitude_mode=Config.FollowAltitudeMode.CONSTANT,
                               max_tangential_vel_m_s=5.0, follow_angle_deg=180.0))
    speed = 1.5
    here = rec.last()
    tn0, te0 = here[1] + 3.0, here[2]
    coslat = math.cos(math.radians(home.latitude_deg))

    def target(n, e, vn):
        return TargetLocation(home.latitude_deg + math.degrees(n / EARTH_R),
                              home.longitude_deg + math.degrees(e / (EARTH_R * coslat)),
                              home.absolute_altitude_m, vn, 0.0, 0.0)
    await fm.start()
    await first(telemetry.flight_mode(), lambda m: m == FlightMode.FOLLOW_ME, 5.0,
                "Follow-me mode")
    await fm.set_target_location(target(tn0, te0, 0.0))
    log("follow-me started")
    t0 = now()
    track = []
    while now() - t0 < 22.0:
        t = now() - t0
        tn = tn0 + speed * t
        await fm.set_target_location(target(tn, te0, speed))
        s = rec.last()
        track.append((t, tn, te0, s[1], s[2], s[3]))
        await sleep(0.1)
    await fm.stop()
    await first(telemetry.flight_mode(), lambda m: m == FlightMode.HOLD, 5.0,
                "Hold after follow-me")
    log("back in Hold")
    tail = [r for r in track if r[0] > 14.0]    # climbed to 8 m and caught up by then
    behind, side, height = ([f(r) for r in tail] for f in (
        lambda r: r[1] - r[3], lambda r: r[4] - r[2], lambda r: -r[5]))
    return {"behind_m": [min(behind), max(behind)], "side_m": [min(side), max(side)],
            "height_m": [min(height), max(height)], "target_moved_m": track[-1][1] - tn0,
            "samples": len(tail)}


async def run(url: str, what: str, grpc_port: int) -> dict:
    drone = System(port=grpc_port)
    await drone.connect(system_address=url)
    await first(drone.core.connection_state(), lambda c: c.is_connected, 20.0, "connection")
    rec = Recorder(drone.telemetry)
    try:
        return await {"manual": manual, "orbit": orbit, "follow": follow}[what](
            drone, drone.telemetry, drone.action, rec)
    finally:
        rec.stop()


def main() -> int:
    global SPEED
    url, what, SPEED, grpc_port = sys.argv[1], sys.argv[2], float(sys.argv[3]), \
        int(sys.argv[4])
    return report(run(url, what, grpc_port))


if __name__ == "__main__":
    sys.exit(main())
