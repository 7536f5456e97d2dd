"""A process of a campaign died: which one, how, and what it said last (docs/reliability.md,
"Crash recovery").

A campaign watches the processes it flies with while an iteration runs (and while it takes
off): ``SpawnWatch`` polls the pair it spawned (a dead process is seen at the next poll, every
0.1 to 0.2 s, with its returncode or signal and the last lines of its log and output:
mavcore.spawn), ``LinkWatch`` the messages of a pair it connected to, which it did not start and
cannot poll: a component that has sent nothing for HEARTBEAT_LOST_S is taken for dead (MAVSDK
disconnects after 3 s without a heartbeat, `core/mavsdk_impl.hpp`; the offboard sends one every
second and more while it flies, the plant streams at 50 Hz for the tlogs). Either raises
ProcessDied, which the campaign records as an ``aborted`` iteration before it stops.
"""
from __future__ import annotations

import sys
import time

from gcs_cli.connection import OFFBOARD_COMPID, PLANT_COMPID, GcsError

HEARTBEAT_LOST_S = 3.0
NAMES = {PLANT_COMPID: "sitl-plant (the vehicle, compid 1)",
         OFFBOARD_COMPID: "offboard (compid 191)"}


class ProcessDied(GcsError):
    """who died, status (its exit status, or how its death was seen), lines (its last ones)."""

    def __init__(self, who: str, status: str, lines: list[str] | None = None):
        self.who, self.status, self.lines = who, status, list(lines or [])
        super().__init__(f"{who} died: {status}")

    def tell(self) -> None:
        """For a person, at once, on stderr: the first line says which process and how, then
        its last lines (indented)."""
        text = f"{self}"
        if self.lines:
            text += "; its last lines:\n" + "\n".join(f"    | {ln}" for ln in self.lines)
        print(text, file=sys.stderr, flush=True)


class SpawnWatch:
    """The pair of gcs_cli.spawn.spawned: ProcessDied when one of them has exited."""

    POLL_S = 0.1    # at most this often (it is called for every message a campaign reads)

    def __init__(self, spawned):
        self.procs = (("sitl-plant", spawned.plant), ("offboard", spawned.offboard))
        self._next = 0.0

    def restart(self) -> None:
        """(LinkWatch's interface: a process's exit is polled, not timed, so nothing to do.)"""

    def __call__(self, msg=None) -> None:
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + self.POLL_S
        for name, proc in self.procs:
            status = proc.exit_report()
            if status is not None:
                raise ProcessDied(f"{name} (pid {proc.process.pid})", status, proc.last_lines())


class LinkWatch:
    """A connected pair (--connect): ProcessDied when the plant or the offboard has sent
    nothing for timeout_s (every message the campaign reads goes through ``__call__``)."""

    def __init__(self, timeout_s: float = HEARTBEAT_LOST_S):
        self.timeout_s = timeout_s
        self.restart()

    def restart(self) -> None:
        """Count from now (after a phase in which messages were not read)."""
        now = time.monotonic()
        self.heard = {PLANT_COMPID: now, OFFBOARD_COMPID: now}

    def __call__(self, msg=None) -> None:
        now = time.monotonic()
        if msg is not None and msg.get_srcComponent() in self.heard:
            self.heard[msg.get_srcComponent()] = now
        # the plant first: without it nothing of the offboard comes through either
        for comp in (PLANT_COMPID, OFFBOARD_COMPID):
            silent = now - self.heard[comp]
            if silent > self.timeout_s:
                raise ProcessDied(NAMES[comp], f"nothing heard from it for {silent:.1f} s (no "
                                  "heartbeat; exit status unknown: it was not started by this "
                                  "gcs, see its own log)")
