"""MAVProxy as a real process on a stdin/stdout pipe, for the link tests (every wait bounded).
MAVProxy runs interactively in a temporary directory (it writes logs and state)."""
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
