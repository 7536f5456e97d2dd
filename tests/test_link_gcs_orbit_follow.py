"""`gcs orbit` and `gcs follow` flying a real plant: each command a real process on the GCS
link, the flight judged from the plant's telemetry on the API link (a pymavlink peer): the
orbit's ORBIT_EXECUTION_STATUS and a full lap within 0.5 m of the commanded radius about the
commanded centre; follow-me keeping FLW_TGT_DST behind the target the command moves (its own
FOLLOW_TARGET reports, which the plant routes to the API link as any broadcast) at FLW_TGT_HT;
the live line printed, Hold at the end (docs/flight-modes.md). The plant runs faster than real
time (the commands' clocks are wall time; the plant's sim time): short flights."""
from __future__ import annotations

import math
import re
import subprocess
import time

from helpers.link import HOLD, heartbeat, take_off
from helpers.process import GCS

EARTH_R = 6371000.0
LIVE = r"mode {}\s+alt +\d+\.\d m\s+speed +\d+\.\d m/s\s+battery \d+ %"


def _run(plant, api, args: list[str], seconds: float):
    """Start `gcs ARGS --duration seconds`, record the API link meanwhile: (the messages, the
    finished process's output)."""
    proc = subprocess.Popen([*GCS, *args, "--duration", str(seconds), "--connect",
                             plant.gcs_url], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    msgs = []
    try:
        deadline = time.monotonic() + seconds + 30.0
        while proc.poll() is None and time.monotonic() < deadline:
            msgs += api.collect(0.5)
        out, err = proc.communicate(timeout=max(1.0, deadline - time.monotonic()))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, f"exit {proc.returncode}\n{out[-2000:]}\n{err[-2000:]}"
    return msgs, out


def _local(home, lat_e7: int, lon_e7: int) -> tuple[float, float]:
    """(north, east) m of a lat/lon from home (flat earth, as the plant and the GCS)."""
    lat0 = home.latitude * 1e-7
    return (math.radians(lat_e7 * 1e-7 - lat0) * EARTH_R,
            math.radians(lon_e7 * 1e-7 - home.longitude * 1e-7) * EARTH_R
            * math.cos(math.radians(lat0)))


def _of(msgs, kind: str, src=(1, 1)):
    return [m for m in msgs if m.get_type() == kind and
            (src is None or (m.get_srcSystem(), m.get_srcComponent()) == src)]


def test_gcs_orbit_flies_the_commanded_circle(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=4)
    api = mavlink_peer(plant.api_url)
    take_off(api)
    home = api.wait("HOME_POSITION", 5.0)
    msgs, out = _run(plant, api, ["orbit", "--radius", "4", "--speed", "2", "--north", "6",
                                  "--east", "0"], 9.0)
    status = _of(msgs, "ORBIT_EXECUTION_STATUS")
    assert status, "no ORBIT_EXECUTION_STATUS"
    cn, ce = _local(home, status[-1].x, status[-1].y)
    assert status[-1].radius == 4.0 and abs(cn - 6.0) < 0.1 and abs(ce) < 0.1, status[-1]
    # the last full lap while orbiting (clockwise: the angle about the centre grows), not the
    # Hold's braking after the command stopped
    end_ms = status[-1].time_usec // 1000
    pos = [m for m in _of(msgs, "LOCAL_POSITION_NED") if m.time_boot_ms <= end_ms]
    lap, swept = [], 0.0
    for a, b in zip(reversed(pos[:-1]), reversed(pos[1:])):
        angle = lambda m: math.atan2(m.y - ce, m.x - cn)   # noqa: E731
        swept += math.remainder(angle(b) - angle(a), math.tau)
        lap.append(b)
        if swept > math.tau:
            break
    assert swept > math.tau, f"no full clockwise lap in the recording ({swept:.2f} rad)"
    radii = [math.hypot(m.x - cn, m.y - ce) for m in lap]
    speeds = [math.hypot(m.vx, m.vy) for m in lap]
    assert 3.5 < min(radii) and max(radii) < 4.5, (min(radii), max(radii))
    assert 1.7 < min(speeds) and max(speeds) < 2.3, (min(speeds), max(speeds))
    assert "orbit: accepted, radius 4 m (clockwise)" in out
    assert re.search(LIVE.format("ORBIT"), out), out[-2000:]
    assert out.rstrip().endswith("orbit: stopped, holding")
    assert heartbeat(api, 3.0, lambda m: m.custom_mode == HOLD)


def test_gcs_follow_keeps_distance_and_height_behind_its_target(sitl_plant_factory,
                                                                 mavlink_peer):
    plant = sitl_plant_factory(speed_factor=2)
    api = mavlink_peer(plant.api_url)
    take_off(api)
    home = api.wait("HOME_POSITION", 5.0)
    # the target starts 10 m north of home and drives east (heading 90) at 1 m/s of wall time
    msgs, out = _run(plant, api, ["follow", "--north", "10", "--speed", "1", "--heading",
                                  "90"], 14.0)
    targets = _of(msgs, "FOLLOW_TARGET", src=None)
    assert len(targets) > 20, "the follow command's FOLLOW_TARGET reports were not routed"
    last = targets[-1]
    tn, te = _local(home, last.lat, last.lon)
    assert abs(tn - 10.0) < 0.1 and te > 8.0, (tn, te)      # the target moved east
    i = msgs.index(last)          # the vehicle where it was when the last report came
    pos = _of(msgs[:i], "LOCAL_POSITION_NED")[-1]
    behind = te - pos.y           # FLW_TGT_FA 180: behind the target along its course
    side = pos.x - tn
    # FLW_TGT_DST 8, less the lag of the smoothed target (FLW_TGT_RS) behind its newest report
    assert 6.5 < behind < 9.0 and abs(side) < 1.0, (behind, side)
    assert 7.3 < -pos.z < 8.7, -pos.z                                 # FLW_TGT_HT 8
    assert out.splitlines()[0].startswith("follow: following a target from N10 E0 at 1 m/s")
    assert re.search(LIVE.format(r"AUTO\.FOLLOW_TARGET"), out), out[-2000:]
    assert out.rstrip().endswith("follow: stopped, holding")
    assert heartbeat(api, 3.0, lambda m: m.custom_mode == HOLD)
