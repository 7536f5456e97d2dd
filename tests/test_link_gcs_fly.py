"""`gcs fly` as a person runs it: a real process on a pseudo-terminal against a real plant. The
test takes off (pymavlink on the API link), starts `gcs fly` on the GCS link, presses keys and
judges the flight from the plant's own telemetry on the API link: Position mode taken once the
input streams, the vehicle moves along its heading while `w` is held, stops when released, and
`q` leaves it in Hold (`L` landing), with the live line printed. Without a terminal the command
says so, exits 2 (gcs_cli/args.py EXIT_USAGE) and sends nothing (docs/flight-modes.md)."""
from __future__ import annotations

import math
import re
import subprocess
import time

from helpers.link import HOLD, heartbeat, position, take_off
from helpers.pty_process import PtyProcess
from helpers.process import GCS
from gcs_cli.args import EXIT_USAGE
from mavcore.px4_mode import Mode


def _fly(plant, *extra: str) -> PtyProcess:
    return PtyProcess([*GCS, "fly", "--connect", plant.gcs_url, *extra])


def _now(api):
    """The newest LOCAL_POSITION_NED (the peer's socket queues what came while the test typed)."""
    msgs = [m for m in api.collect(0.3) if m.get_type() == "LOCAL_POSITION_NED"
            and m.get_srcSystem() == 1]
    assert msgs, "no LOCAL_POSITION_NED"
    return msgs[-1]


def _hold_key(fly: PtyProcess, key: str, seconds: float) -> None:
    """A held key, as a terminal's auto-repeat sends it (every 0.1 s)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        fly.send(key)
        fly.pump(0.1)


def test_gcs_fly_on_a_terminal_moves_with_the_keys_and_holds_on_quit(sitl_plant_factory,
                                                                      mavlink_peer):
    plant = sitl_plant_factory(speed_factor=2)
    api = mavlink_peer(plant.api_url)
    take_off(api)
    yaw = api.wait("ATTITUDE", 2.0).yaw
    fly = _fly(plant)
    try:
        fly.expect(r"keys: w/s forward/back", 20.0)
        assert heartbeat(api, 15.0, lambda m: m.custom_mode == Mode.POSCTL.custom_mode), \
            "gcs fly did not take Position mode:\n" + fly.output[-2000:]
        start = _now(api)
        _hold_key(fly, "w", 2.0)                    # forward
        moved = _now(api)
        fly.pump(2.0)                               # released: brake and hold
        stopped = _now(api)
        fly.pump(1.0)
        still = _now(api)
        fly.send("q")
        fly.expect(r"fly: stopped, holding", 15.0)
        assert fly.wait(10.0) == 0
    finally:
        fly.close()
    assert heartbeat(api, 3.0, lambda m: m.custom_mode == HOLD), "not in Hold after q"
    assert re.search(r"mode POSCTL\s+alt +\d+\.\d m\s+speed +\d+\.\d m/s\s+battery \d+ %",
                     fly.output), fly.output[-2000:]
    # COM_RCL_EXCEPT 0 (PX4's default): the command says the manual input ends in Hold
    assert "takes NAV_RCL_ACT" in fly.output
    dn, de = moved.x - start.x, moved.y - start.y
    along = dn * math.cos(yaw) + de * math.sin(yaw)
    across = -dn * math.sin(yaw) + de * math.cos(yaw)
    assert along > 2.0, f"moved {along:.2f} m forward with w held"
    assert abs(across) < 0.3 * along, f"{across:.2f} m sideways"
    assert math.hypot(still.x - stopped.x, still.y - stopped.y) < 0.5, "did not stop"
    assert abs(moved.z - start.z) < 0.7, "altitude not held with the throttle centred"


def test_gcs_fly_land_key_lands(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=2)
    api = mavlink_peer(plant.api_url)
    take_off(api)
    fly = _fly(plant)
    try:
        fly.expect(r"keys:", 20.0)
        assert heartbeat(api, 15.0, lambda m: m.custom_mode == Mode.POSCTL.custom_mode)
        fly.send("L")
        fly.expect(r"fly: stopped, landing", 15.0)
        assert fly.wait(10.0) == 0
    finally:
        fly.close()
    assert heartbeat(api, 3.0, lambda m: m.custom_mode == Mode.AUTO_LAND.custom_mode)
    assert position(api, lambda m: m.vz > 0.3, timeout_s=5.0) is not None, "not descending"


def test_gcs_fly_without_a_terminal_says_so_and_sends_nothing(sitl_plant, mavlink_peer):
    api = mavlink_peer(sitl_plant.api_url)
    out = subprocess.run([*GCS, "fly", "--connect", sitl_plant.gcs_url],
                         stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=30)
    assert out.returncode == EXIT_USAGE
    assert "stdin is not a terminal" in out.stderr and "fix: run it in a terminal" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert heartbeat(api, 3.0, lambda m: m.custom_mode == HOLD and not m.base_mode & 128)
