"""A client process on a pseudo-terminal (python's pty), for commands that need a terminal
(`gcs fly` reads single keys): its stdin, stdout and stderr are the pty's slave side, the test
types on the master side and reads what the process printed. Every wait is bounded."""
from __future__ import annotations

import os
import pty
import re
import select
import signal
import subprocess
import time


class PtyProcess:
    def __init__(self, args: list[str]):
        master, slave = pty.openpty()
        self.proc = subprocess.Popen(args, stdin=slave, stdout=slave, stderr=slave,
                                     close_fds=True, start_new_session=True)
        os.close(slave)
        self.master = master
        self.output = ""

    def _read(self, timeout_s: float) -> None:
        ready, _, _ = select.select([self.master], [], [], max(0.0, timeout_s))
        if ready:
            try:
                data = os.read(self.master, 65536)
            except OSError:          # the slave side closed: the process ended
                data = b""
            self.output += data.decode(errors="replace")

    def pump(self, duration_s: float) -> None:
        """Read what the process prints for duration_s seconds."""
        end = time.monotonic() + duration_s
        while (left := end - time.monotonic()) > 0:
            self._read(min(left, 0.05))

    def expect(self, pattern: str, timeout_s: float) -> re.Match:
        """The first match of pattern in the output so far, or fail after timeout_s seconds."""
        end = time.monotonic() + timeout_s
        while True:
            m = re.search(pattern, self.output)
            if m is not None:
                return m
            left = end - time.monotonic()
            if left <= 0:
                raise AssertionError(f"{pattern!r} not printed within {timeout_s} s; output:\n"
                                     f"{self.output[-3000:]}")
            self._read(min(left, 0.05))

    def send(self, text: str) -> None:
        os.write(self.master, text.encode())

    def wait(self, timeout_s: float) -> int:
        """The exit code, reading the output meanwhile; fail (and kill) after timeout_s."""
        end = time.monotonic() + timeout_s
        while self.proc.poll() is None:
            if time.monotonic() > end:
                self.close()
                raise AssertionError(f"did not exit within {timeout_s} s; output:\n"
                                     f"{self.output[-3000:]}")
            self._read(0.05)
        self.pump(0.1)
        return self.proc.returncode

    def close(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(5.0)
        try:
            os.close(self.master)
        except OSError:
            pass
