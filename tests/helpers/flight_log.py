"""A short armed flight on a running plant, so that it has a .ulg to list, download and read."""
from __future__ import annotations

import time
from pathlib import Path

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

WAIT_S = 15.0


def _ack(gcs, command: int) -> int:
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        m = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
        if m is not None and m.command == command:
            return m.result
    raise AssertionError(f"no COMMAND_ACK for {command} within {WAIT_S} s")


def armed_flight(plant, gcs=None, seconds: float = 1.0) -> Path:
    """Arm on the ground, wait `seconds` of wall time, disarm; the path of the .ulg written
    (closed at disarming). gcs: a pymavlink connection on the GCS link (default: a new one)."""
    own = gcs is None
    if own:
        gcs = mavutil.mavlink_connection(plant.gcs_url, source_system=255)
        gcs.wait_heartbeat(timeout=WAIT_S)
    before = set(Path(plant.root).glob("log/*/*.ulg"))
    for arm in (1, 0):
        gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, arm,
                                  0, 0, 0, 0, 0, 0)
        assert _ack(gcs, mavlink.MAV_CMD_COMPONENT_ARM_DISARM) == mavlink.MAV_RESULT_ACCEPTED
        if arm:
            time.sleep(seconds)
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:   # the plant closes the file after its next advance
        new = set(Path(plant.root).glob("log/*/*.ulg")) - before
        if new:
            path = new.pop()
            size = path.stat().st_size
            time.sleep(0.2)
            if size > 0 and path.stat().st_size == size:
                if own:
                    gcs.close()
                return path
        time.sleep(0.05)
    raise AssertionError(f"no new .ulg under {plant.root} within {WAIT_S} s")
