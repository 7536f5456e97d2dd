"""The offboard's trial protocol driven from a pymavlink GCS peer on the plant's GCS link
(docs/protocol.md: COMMAND_LONG 31012 to compid 191, its acks, NAMED_VALUE_FLOAT results).
Every wait is bounded.
"""
from __future__ import annotations

import time
from typing import NamedTuple

from pymavlink import mavutil

MAV = mavutil.mavlink
OFB = (1, 191)
CMD_TRIAL = 31012
LOAD, START, ABORT, RESET_LEARNER, STATUS = 1, 2, 3, 4, 5
SIM_RESET = 2
ACCEPTED, TEMP_REJECTED, DENIED, UNSUPPORTED, FAILED, IN_PROGRESS, CANCELLED = range(7)
STABILIZE = MAV.MAV_MODE_FLAG_STABILIZE_ENABLED
OFFBOARD_MAIN = 6


class Iteration(NamedTuple):
    result: int | None           # final ack of the START (None: none within the timeout)
    metrics: dict                # NAMED_VALUE_FLOAT from 191
    texts: list                  # STATUSTEXT from 191
    msgs: list                   # every message, in arrival order

    @property
    def rmse(self) -> float:
        return self.metrics["RMSE_POS"]


def ofb_active(m) -> bool:
    return m.get_type() == "HEARTBEAT" and m.system_status == MAV.MAV_STATE_ACTIVE


def trial(gcs, action: int, *params: float, timeout_s: float = 3.0, command: int = CMD_TRIAL):
    """COMMAND_LONG to 191; (final ack result or None, STATUSTEXTs of 191 meanwhile)."""
    p = (list(params) + [0.0] * 6)[:6]
    gcs.mav.command_long_send(*OFB, command, 0, action, *p)
    texts, deadline = [], time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = gcs.wait(None, deadline - time.monotonic(), src=OFB)
        if m is None:
            break
        if m.get_type() == "STATUSTEXT":
            texts.append(m.text)
        elif m.get_type() == "COMMAND_ACK" and m.command == command and m.result != IN_PROGRESS:
            return m.result, texts
    return None, texts


def fly(gcs, k: int, mode: int = SIM_RESET, timeout_s: float = 30.0, on_msg=None,
        skip=()) -> Iteration:
    """START iteration k and follow it to its final ack (on_msg(msg) sees every message; acks
    with a result in skip are those of other commands sent meanwhile)."""
    gcs.mav.command_long_send(*OFB, CMD_TRIAL, 0, START, k, mode, 0, 0, 0, 0)
    metrics, texts, msgs = {}, [], []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = gcs.wait(None, deadline - time.monotonic(), src=None)
        if m is None:
            break
        msgs.append(m)
        if on_msg is not None:
            on_msg(m)
        if m.get_srcComponent() != 191:
            continue
        if m.get_type() == "NAMED_VALUE_FLOAT":
            metrics[m.name] = m.value
        elif m.get_type() == "STATUSTEXT":
            texts.append(m.text)
        elif m.get_type() == "COMMAND_ACK" and m.command == CMD_TRIAL and \
                m.result != IN_PROGRESS and m.result not in skip:
            return Iteration(m.result, metrics, texts, msgs)
    return Iteration(None, metrics, texts, msgs)


def run_heartbeats(it: Iteration) -> list:
    """The plant's OFFBOARD HEARTBEATs between T_RUN0 and the results (the RUN phase). The
    plant sends one per second of sim time in lockstep, as PX4 (and refuses a request to
    change that rate): a d-second run carries at least d - 1 of them."""
    out, running = [], False
    for m in it.msgs:
        if m.get_type() == "NAMED_VALUE_FLOAT" and m.get_srcComponent() == 191:
            if m.name == "T_RUN0":
                running = True
            elif not m.name.startswith("DHAT_"):   # a law's estimate streams during RUN
                running = False                    # the results: RUN is over
        elif running and m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1 and \
                (m.custom_mode >> 16) & 0xFF == OFFBOARD_MAIN:
            out.append(m)
    return out
