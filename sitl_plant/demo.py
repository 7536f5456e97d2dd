"""The main job until the GCS demo lands: start a plant and fly a short built-in check.

`make demo` runs this. It starts `sitl-plant` on free loopback ports exactly as a user's test
would (the pytest plugin's launcher), connects as a ground station over MAVLink on the GCS link
(pymavlink, as MAVProxy/QGroundControl would), and flies: arm, takeoff to MIS_TAKEOFF_ALT, hold,
land, auto-disarm. Then it asks for unpaced lockstep (SIM_SPEED_FAC 0, as a campaign does), runs
a lockstep peer on the API link and reports the speed-up.
Every number printed is measured in this run. Exit code 0 only if every step passed.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

from pymavlink import mavutil

from mavcore.px4_mode import Mode
from mavcore.spawn import start_plant, stop_plant
from mavcore.wire import PLANT_COMPID

MAV = mavutil.mavlink


class Check:
    def __init__(self):
        self.rows: list[tuple[str, bool, str]] = []

    def add(self, name: str, ok: bool, detail: str) -> bool:
        self.rows.append((name, ok, detail))
        print(f"  [{'ok' if ok else 'FAIL'}] {name}: {detail}", flush=True)
        return ok


def _wait(gcs, predicate, timeout_s: float, types=None):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        msg = gcs.recv_match(type=types, blocking=True, timeout=0.2)
        if msg is not None and predicate(msg):
            return msg
    return None


def _command(gcs, command: int, *params: float, timeout_s: float = 3.0) -> int | None:
    p = list(params) + [0.0] * (7 - len(params))
    gcs.mav.command_long_send(1, PLANT_COMPID, command, 0, *p)
    ack = _wait(gcs, lambda m: m.command == command, timeout_s, "COMMAND_ACK")
    return None if ack is None else ack.result


def fly(plant, speed: float, check: Check) -> None:
    gcs = mavutil.mavlink_connection(plant.gcs_url, source_system=255,
                                     source_component=MAV.MAV_COMP_ID_MISSIONPLANNER)
    hb = gcs.wait_heartbeat(timeout=5)
    if not check.add("heartbeat", hb is not None and hb.autopilot == MAV.MAV_AUTOPILOT_PX4,
                     f"PX4 quadrotor, custom_mode {hb.custom_mode:#x}" if hb else "none in 5 s"):
        return
    # 20 Hz local position on the GCS link (default 1 Hz), as a GCS would ask for it.
    result = _command(gcs, MAV.MAV_CMD_SET_MESSAGE_INTERVAL, MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
                      50000)
    check.add("SET_MESSAGE_INTERVAL", result == MAV.MAV_RESULT_ACCEPTED,
              f"LOCAL_POSITION_NED at 20 Hz, ack {result}")
    result = _command(gcs, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    if not check.add("arm", result == MAV.MAV_RESULT_ACCEPTED, f"COMMAND_ACK result {result}"):
        return
    t0 = time.monotonic()
    result = _command(gcs, MAV.MAV_CMD_NAV_TAKEOFF, *([math.nan] * 7))
    check.add("takeoff command", result == MAV.MAV_RESULT_ACCEPTED, f"COMMAND_ACK result {result}")
    hold = _wait(gcs, lambda m: Mode.from_custom_mode(m.custom_mode) is Mode.AUTO_LOITER,
                 20 / speed + 5, "HEARTBEAT")
    alt = _wait(gcs, lambda m: True, 2, "LOCAL_POSITION_NED")
    check.add("takeoff to 2.5 m", hold is not None and alt is not None and abs(-alt.z - 2.5)
              < 0.2, f"Hold reached after {time.monotonic() - t0:.1f} s wall, altitude "
              f"{-alt.z:.2f} m" if alt else "no Hold")
    samples = []
    end = time.monotonic() + 5 / speed
    while time.monotonic() < end:
        m = gcs.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=0.5)
        if m:
            samples.append(math.sqrt(m.x ** 2 + m.y ** 2 + (m.z + 2.5) ** 2))
    worst = max(samples) if samples else math.inf
    check.add("hold 5 s", worst < 0.25, f"max position error {worst:.3f} m over "
              f"{len(samples)} samples")
    result = _command(gcs, MAV.MAV_CMD_NAV_LAND)
    check.add("land command", result == MAV.MAV_RESULT_ACCEPTED, f"COMMAND_ACK result {result}")
    t0 = time.monotonic()
    disarmed = _wait(gcs, lambda m: m.get_srcComponent() == PLANT_COMPID and
                     not m.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED,
                     30 / speed + 5, "HEARTBEAT")
    check.add("land + auto-disarm", disarmed is not None,
              f"disarmed {time.monotonic() - t0:.1f} s wall after LAND" if disarmed else
              "still armed")
    gcs.close()


def _full_speed(plant, check: Check) -> None:
    """SIM_SPEED_FAC 0 at run time, as a campaign asks a running plant: lockstep unpaced."""
    gcs = mavutil.mavlink_connection(plant.gcs_url, source_system=255,
                                     source_component=MAV.MAV_COMP_ID_MISSIONPLANNER)
    gcs.wait_heartbeat(timeout=5)
    gcs.mav.param_set_send(1, PLANT_COMPID, b"SIM_SPEED_FAC", 0.0, MAV.MAV_PARAM_TYPE_REAL32)
    echo = _wait(gcs, lambda m: m.param_id == "SIM_SPEED_FAC", 3, "PARAM_VALUE")
    check.add("SIM_SPEED_FAC 0", echo is not None and echo.param_value == 0.0,
              "lockstep as fast as the peer answers" if echo else "no PARAM_VALUE")
    gcs.close()


def lockstep(plant, check: Check) -> None:
    from mavcore.model.airframe import load_airframe
    from sitl_plant.testing.lockstep_peer import LockstepPeer

    _full_speed(plant, check)

    with LockstepPeer(bind_port=plant.api_remote_port,
                      plant_addr=("127.0.0.1", plant.api_bind_port)) as peer:
        result = peer.enable(10000)
        if not check.add("lockstep handshake", result == MAV.MAV_RESULT_ACCEPTED,
                         f"COMMAND_ACK result {result}"):
            return
        report = peer.run(1000, 10000, load_airframe("x500").hover_throttle)
        check.add("lockstep 10 s at 100 Hz", report.periods == 1000,
                  f"{report.periods} periods, {report.rtf:.1f}x real time")
        peer.disable()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sitl_plant.demo", description=__doc__.split(
        "\n")[0])
    ap.add_argument("--speed-factor", type=float, default=4.0,
                    help="simulation speed for the flight check (default 4)")
    ap.add_argument("--log-dir", type=Path, help="keep the plant's logs here (default: temp)")
    args = ap.parse_args(argv)
    check = Check()
    log_dir = args.log_dir or Path(tempfile.mkdtemp(prefix="sitl-demo-"))
    print(f"sitl-plant demo: flight check at {args.speed_factor:g}x real time, logs in {log_dir}")
    plant = start_plant(log_dir, speed_factor=args.speed_factor)
    try:
        fly(plant, args.speed_factor, check)
        lockstep(plant, check)
    finally:
        problem = stop_plant(plant)
        check.add("plant stopped cleanly", problem is None, problem or "exit 0 on SIGINT")
    failed = [name for name, ok, _ in check.rows if not ok]
    width = max(len(n) for n, _, _ in check.rows)
    print("\n" + "\n".join(f"{n:<{width}}  {'ok' if ok else 'FAIL':<4}  {d}"
                           for n, ok, d in check.rows))
    print(f"\n{len(check.rows) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
