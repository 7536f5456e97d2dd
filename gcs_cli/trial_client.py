"""The ground station's side of the offboard's trial protocol (docs/protocol.md, command 31012):
START iteration k, follow it to its final ack while every message goes to the iteration's tlog,
and take its results; and the progress line that shows it. gcs_cli/campaign.py flies a
campaign of such iterations; docs/reliability.md says what a lossy link costs here."""
from __future__ import annotations

import sys
import time

from gcs_cli.connection import OFFBOARD_COMPID, Vehicle, mavlink
from mavcore.wire import ACT_ABORT, ACT_START, CMD_TRIAL

# START again when the offboard has said nothing for this long (wall s; it sends IN_PROGRESS
# every 0.5 s while it flies), at most MAX_RESTARTS times per iteration (a START answered is
# idempotent: IN_PROGRESS while it flies, its result again once flown)
RESTART_S = 1.5
MAX_RESTARTS = 10

# a law's estimate streamed during RUN (DHAT_X, ...: docs/protocol.md): a trace, not a metric
STREAMED = ("DHAT_",)


class Progress:
    """Iterations numbered k = 0 .. N-1, as every table, with the count beside: "k = 0 (1/8)".

    On a terminal, one line per iteration rewritten in place (carriage return) while it flies,
    then its result; otherwise (a pipe, a file, a log) only the result line of each iteration."""

    BAR = 20

    def __init__(self, total: int, out=None):
        out = out if out is not None else sys.stderr   # at call time: a redirect is followed
        self.total, self.out, self.tty = total, out, out.isatty()
        self._shown = 0    # length of the progress line on the terminal now

    def label(self, k: int) -> str:
        return f"k = {k} ({k + 1}/{self.total})"

    def update(self, k: int, percent: int) -> None:
        if not self.tty:
            return
        filled = max(0, min(self.BAR, percent * self.BAR // 100))
        line = f"  {self.label(k)} [{'#' * filled}{'.' * (self.BAR - filled)}] {percent:3d} %"
        self.out.write("\r" + line)
        self.out.flush()
        self._shown = len(line)

    def done(self, k: int, text: str) -> None:
        line = f"  {self.label(k)}: {text}"
        if self.tty:   # over the progress line, blanking what is left of it
            line = "\r" + line.ljust(self._shown)
            self._shown = 0
        self.out.write(line + "\n")
        self.out.flush()


def _results_of(results: dict[int, dict[str, float]], k: int) -> dict[str, float] | None:
    """The results of iteration k among those heard (grouped by their sim stamp: the offboard
    sends one iteration's values with one stamp, ITER among them), the newest if several."""
    mine = [(ms, r) for ms, r in results.items() if r.get("ITER") == k]
    return max(mine)[1] if mine else None


def fly_iteration(vehicle: Vehicle, k: int, reset_mode: int, tlog, progress: Progress,
                  timeout_s: float, stop=None, watch=None) -> tuple[int, dict[str, float], str]:
    """START iteration k and follow it to its final ack; every message goes to tlog.
    stop() true (another thread's Ctrl-C): KeyboardInterrupt here, as a Ctrl-C would.
    watch(message or None), every 0.2 s at most: raises gcs_cli.crash.ProcessDied when the
    plant or the offboard has died (gcs_cli/crash.py).

    Over a lossy link (docs/reliability.md) START is sent again, with MAVLink's confirmation
    count, when the offboard has said nothing for RESTART_S, and when its final ack counts more
    results (result_param2) than arrived: the offboard answers a retransmission of the START it
    is flying with IN_PROGRESS and one of the START it has flown with its result again, so an
    iteration is flown once whatever was lost."""
    if watch is not None:
        watch.restart()   # silence counts from this START
        watch()
    vehicle.send_command(CMD_TRIAL, ACT_START, k, reset_mode, compid=OFFBOARD_COMPID)
    metrics: dict[str, float] = {}
    results: dict[int, dict[str, float]] = {}   # sim stamp (ms) -> the results sent with it
    reason = ""
    now = time.monotonic()
    deadline = now + timeout_s
    confirmation, heard = 0, now

    def again() -> None:
        nonlocal confirmation, heard
        confirmation += 1
        heard = time.monotonic()
        vehicle.send_command(CMD_TRIAL, ACT_START, k, reset_mode, compid=OFFBOARD_COMPID,
                             confirmation=confirmation)

    while time.monotonic() < deadline:
        if stop is not None and stop():
            raise KeyboardInterrupt
        m = vehicle.conn.recv_match(blocking=True, timeout=0.2)
        if m is not None and m.get_type() == "BAD_DATA":
            m = None
        if watch is not None:
            watch(m)
        if time.monotonic() - heard > RESTART_S and confirmation < MAX_RESTARTS:
            again()
        if m is None:
            continue
        tlog.write(m)
        mtype, comp = m.get_type(), m.get_srcComponent()
        if comp == OFFBOARD_COMPID and mtype in ("COMMAND_ACK", "NAMED_VALUE_FLOAT"):
            heard = time.monotonic()   # the trial's own answers (not its 1 Hz heartbeat)
        if mtype == "NAMED_VALUE_FLOAT" and comp == OFFBOARD_COMPID:
            if m.name == "T_RUN0" or m.name.startswith(STREAMED):
                metrics[m.name] = m.value
            else:    # a result: one iteration's values share its sim stamp
                results.setdefault(m.time_boot_ms, {})[m.name] = m.value
        elif mtype == "STATUSTEXT" and comp == OFFBOARD_COMPID:
            reason = vehicle.text_of(m)     # a long reason comes in chunks
        elif mtype == "COMMAND_ACK" and m.command == CMD_TRIAL and comp == OFFBOARD_COMPID:
            if m.result == mavlink.MAV_RESULT_IN_PROGRESS:
                progress.update(k, m.progress)
                deadline = time.monotonic() + timeout_s
                continue
            expected = getattr(m, "result_param2", 0) or 0
            if m.result == mavlink.MAV_RESULT_ACCEPTED:
                mine = _results_of(results, k)
                if mine is None or len(mine) < expected:
                    # some of the results were lost on the way, or this ack answered a late
                    # retransmission of the previous iteration's START: ask for k's again
                    if confirmation < MAX_RESTARTS:
                        again()
                        continue
                    if mine is None:
                        return mavlink.MAV_RESULT_FAILED, metrics, \
                            f"the results of iteration {k} did not arrive"
                return m.result, {**metrics, **mine}, reason
            return m.result, metrics, reason
    vehicle.send_command(CMD_TRIAL, ACT_ABORT, compid=OFFBOARD_COMPID)
    return mavlink.MAV_RESULT_FAILED, metrics, f"no progress from the offboard for {timeout_s:g} s"
