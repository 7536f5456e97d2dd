"""The ground station's side of the MAVLink mission protocol (mission, fence and rally lists):
upload, download and clear over any pymavlink connection, with retries on a lossy link.

As MAVSDK's mission transfer client (src/mavsdk/core/mavlink_mission_transfer_client.cpp):
every step waits ``timeout_s`` for the vehicle's answer and sends its last message again, at
most ``retries`` times in a row; the vehicle's own retransmissions (PX4 asks for an item again
after 250 ms) make the two ends meet. A refused upload raises TransferError with the MISSION_ACK
result's name (NO_SPACE, UNSUPPORTED_FRAME, INVALID_PARAM1, DENIED, ...).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, fields

from gcs_cli.connection import PLANT_COMPID, mavlink

MISSION, FENCE, RALLY = 0, 1, 2
TYPE_BY_NAME = {"mission": MISSION, "fence": FENCE, "rally": RALLY}

_ACK_NAMES = {v: e.name.removeprefix("MAV_MISSION_")
              for v, e in mavlink.enums["MAV_MISSION_RESULT"].items()
              if not e.name.endswith("ENUM_END")}


def ack_name(result: int) -> str:
    return _ACK_NAMES.get(result, str(result))


class TransferError(Exception):
    """A transfer failed: args[0] a message for a person; result the MISSION_ACK type or
    None (no answer)."""

    def __init__(self, text: str, result: int | None = None):
        super().__init__(text)
        self.result = result


@dataclass(frozen=True)
class WireItem:
    """One item as MISSION_ITEM_INT carries it (x, y degE7 in global frames)."""

    frame: int
    command: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    current: int = 0

    @classmethod
    def from_message(cls, msg) -> "WireItem":
        return cls(msg.frame, msg.command, msg.autocontinue, msg.param1, msg.param2,
                   msg.param3, msg.param4, msg.x, msg.y, msg.z, msg.current)

    def key(self) -> tuple:
        """Everything but `current`, with NaN made comparable (for exact round-trip checks)."""
        return tuple("nan" if isinstance(v, float) and v != v else v
                     for f in fields(self) if f.name != "current" for v in (getattr(self, f.name),))


class _Link:
    def __init__(self, conn, sysid: int, compid: int, timeout_s: float, retries: int):
        self.conn, self.mav = conn, conn.mav
        self.target = (sysid, compid)
        self.timeout_s, self.retries = timeout_s, retries

    def recv(self, types, predicate, resend, what: str):
        """Wait for a message of types matching predicate; call resend() after each timeout."""
        for _ in range(self.retries + 1):
            deadline = time.monotonic() + self.timeout_s
            while (remaining := deadline - time.monotonic()) > 0:
                msg = self.conn.recv_match(type=types, blocking=True,
                                           timeout=min(remaining, 0.05))
                if msg is None or msg.get_srcSystem() != self.target[0] or \
                        msg.get_srcComponent() != self.target[1]:
                    continue
                if predicate(msg):
                    return msg
            resend()
        raise TransferError(f"no answer from the vehicle to {what} after {self.retries} retries "
                            f"of {self.timeout_s:g} s: is it connected?")


def upload(conn, sysid: int, mission_type: int, items: list[WireItem], *,
        compid: int = PLANT_COMPID,
           timeout_s: float = 0.5, retries: int = 10) -> None:
    """Send items as the vehicle's list of mission_type; returns when it ACKs ACCEPTED."""
    ln = _Link(conn, sysid, compid, timeout_s, retries)
    n = len(items)
    last: list = [lambda: ln.mav.mission_count_send(sysid, compid, n, mission_type)]
    sent_last_item = n == 0
    last[0]()
    while True:
        msg = ln.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                      lambda m: m.mission_type == mission_type, lambda: last[0](),
                      f"the upload of {n} items")
        if msg.get_type() == "MISSION_ACK":
            if msg.type == mavlink.MAV_MISSION_ACCEPTED and sent_last_item:
                return
            if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                raise TransferError(f"the vehicle refused the upload: {ack_name(msg.type)}",
                                    msg.type)
            continue
        seq = msg.seq
        if not 0 <= seq < n:
            raise TransferError(f"the vehicle asked for item {seq} of {n}")
        it = items[seq]
        if msg.get_type() == "MISSION_REQUEST_INT":
            def send(it=it, seq=seq):
                ln.mav.mission_item_int_send(sysid, compid, seq, it.frame, it.command,
                                             it.current, it.autocontinue, it.param1, it.param2,
                                             it.param3, it.param4, it.x, it.y, it.z,
                                             mission_type)
        else:
            def send(it=it, seq=seq):
                glob = it.frame != mavlink.MAV_FRAME_MISSION
                ln.mav.mission_item_send(sysid, compid, seq, it.frame, it.command, it.current,
                                         it.autocontinue, it.param1, it.param2, it.param3,
                                         it.param4, it.x * 1e-7 if glob else float(it.x),
                                         it.y * 1e-7 if glob else float(it.y), it.z,
                                         mission_type)
        last[0] = send
        sent_last_item = sent_last_item or seq == n - 1
        send()


def download(conn, sysid: int, mission_type: int, *,
        compid: int = PLANT_COMPID, timeout_s: float = 0.5,
             retries: int = 10) -> list[WireItem]:
    """The vehicle's list of mission_type, item by item (MISSION_REQUEST_INT)."""
    ln = _Link(conn, sysid, compid, timeout_s, retries)
    ask = lambda: ln.mav.mission_request_list_send(sysid, compid, mission_type)  # noqa: E731
    ask()
    count = ln.recv(["MISSION_COUNT"], lambda m: m.mission_type == mission_type, ask,
                    "MISSION_REQUEST_LIST").count
    items: list[WireItem] = []
    for seq in range(count):
        req = lambda seq=seq: ln.mav.mission_request_int_send(  # noqa: E731
            sysid, compid, seq, mission_type)
        req()
        msg = ln.recv(["MISSION_ITEM_INT"],
                      lambda m, seq=seq: m.seq == seq and m.mission_type == mission_type, req,
                      f"the request of item {seq}")
        items.append(WireItem.from_message(msg))
    ln.mav.mission_ack_send(sysid, compid, mavlink.MAV_MISSION_ACCEPTED, mission_type)
    return items


def clear(conn, sysid: int, mission_type: int, *,
        compid: int = PLANT_COMPID, timeout_s: float = 0.5,
          retries: int = 10) -> None:
    ln = _Link(conn, sysid, compid, timeout_s, retries)
    send = lambda: ln.mav.mission_clear_all_send(sysid, compid, mission_type)  # noqa: E731
    send()
    ack = ln.recv(["MISSION_ACK"], lambda m: m.mission_type == mission_type, send,
                  "MISSION_CLEAR_ALL")
    if ack.type != mavlink.MAV_MISSION_ACCEPTED:
        raise TransferError(f"the vehicle refused to clear: {ack_name(ack.type)}", ack.type)
