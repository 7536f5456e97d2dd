"""Acceptance: MAVProxy, as a ground station on the plant's GCS link, sees a PX4 vehicle.

MAVProxy (with pymavlink) decodes mode and armed state from HEARTBEAT (pymavlink mavutil.py
interpret_px4_mode, bit 128), arms with COMMAND_LONG 400 and changes mode with DO_SET_MODE.
`mode NAME` is not used: with pymavlink 2.4.50 it raises struct.error before sending anything
(MAVProxy modules/mavproxy_mode.py hands pymavlink's px4_map tuple to set_mode_px4), so
`long DO_SET_MODE` is (modules/mavproxy_cmdlong.py).
MAVProxy runs interactively on a stdin pipe in a temporary directory (it writes logs and state).
"""
from __future__ import annotations

import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time

import pytest

MAVPROXY = shutil.which("mavproxy.py", path=os.path.dirname(sys.executable) + os.pathsep
                        + os.environ.get("PATH", ""))


class MavProxySession:
    """MAVProxy on a stdin/stdout pipe; every wait is bounded."""

    def __init__(self, master_url: str, workdir):
        self.proc = subprocess.Popen(
            [sys.executable, MAVPROXY, f"--master={master_url}", f"--state-basedir={workdir}"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            cwd=workdir, env=dict(os.environ, HOME=str(workdir)))
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line.rstrip())

    def send(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float) -> re.Match:
        """First output line (from now on) matching pattern; fails the test on timeout."""
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            try:
                line = self.lines.get(timeout=remaining)
            except queue.Empty:
                break
            self.seen.append(line)
            if match := re.search(pattern, line):
                return match
        pytest.fail(f"MAVProxy printed no line matching {pattern!r} within {timeout_s} s; "
                    f"output so far:\n" + "\n".join(self.seen[-40:]), pytrace=False)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()  # EOF ends MAVProxy's input loop
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture
def mavproxy(sitl_plant, tmp_path):
    # MAVProxy is a declared test dependency: missing, it is a broken install, not a skip.
    assert MAVPROXY is not None, "mavproxy.py not found: pip install -e '.[test]'"
    session = MavProxySession(sitl_plant.gcs_url, tmp_path)
    yield session
    session.close()


def test_mavproxy_connects_shows_mode_and_arms(mavproxy):
    mavproxy.expect(r"Detected vehicle 1:1 on link", 20.0)
    assert mavproxy.expect(r"Mode (\w+)", 10.0).group(1) == "LOITER"   # boot mode AUTO_LOITER

    mavproxy.send("long DO_SET_MODE 1 3 0")                            # POSCTL, disarmed: allowed
    mavproxy.expect(r"COMMAND_ACK: DO_SET_MODE: ACCEPTED", 5.0)
    assert mavproxy.expect(r"Mode (\w+)", 5.0).group(1) == "POSCTL"
    mavproxy.send("long DO_SET_MODE 1 4 3")                            # back to Hold
    assert mavproxy.expect(r"Mode (\w+)", 5.0).group(1) == "LOITER"

    mavproxy.send("arm throttle")
    mavproxy.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED", 5.0)
    mavproxy.expect(r"(?:^|\s)ARMED$", 5.0)  # HEARTBEAT base_mode 128
    mavproxy.send("disarm")                                            # on the ground: allowed
    mavproxy.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED", 5.0)
    mavproxy.expect(r"(?:^|\s)DISARMED$", 5.0)
