"""The MAVLink mission protocol for the mission, fence and rally lists, as PX4's mission manager.

Upload: MISSION_COUNT -> MISSION_REQUEST_INT seq 0 -> MISSION_ITEM_INT 0 -> ... -> MISSION_ACK;
download: MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT -> MISSION_ITEM_INT ...
-> the partner's MISSION_ACK; MISSION_CLEAR_ALL; MISSION_WRITE_PARTIAL_LIST (items start..end
replaced in place, while the mission is not being flown); MISSION_SET_CURRENT. MISSION_ITEM and
MISSION_REQUEST (the float protocol) are answered in kind, as PX4 switches its int mode.

Timing as PX4 (mavlink_mission.h): during an upload the expected item is requested again every
MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT (250 ms) without an answer, and a transfer with nothing
from the partner for MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT (5 s) is abandoned ("Operation
timeout"), the stored list untouched. These are link timings, so they run on the wall clock
(``clock``), also when sim time runs faster or stalls in lockstep.

Results (MISSION_ACK.type) as PX4: NO_SPACE for a count over the list's capacity, the item's own
fault (UNSUPPORTED_FRAME, UNSUPPORTED, INVALID_PARAMn, ERROR for a fence polygon under three
vertices or a fence/rally item in a mission), ERROR for a second partner while busy; and, beyond
PX4, INVALID_SEQUENCE for an item numbered past the announced count and DENIED for an upload of
the mission while the vehicle flies it (docs/missions.md). An item of the wrong sequence number
within the count is ignored and the expected one requested again, as PX4 does.

Source: PX4 src/modules/mavlink/mavlink_mission.cpp.
"""
from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING, Callable

from pymavlink.dialects.v20 import common as mavlink

from sitl_plant.firmware.mission_store import (MAX_COUNT, MISSION, TYPE_NAMES, Item,
                                               ItemRejected, MissionStore, check_item,
                                               check_list, item_from_message)

if TYPE_CHECKING:
    from mavcore.link import Link

log = logging.getLogger("sitl_plant.mission")

RETRY_TIMEOUT_S = 0.25      # MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT
PROTOCOL_TIMEOUT_S = 5.0    # MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT
MISSION_PLANNER_COMPID = mavlink.MAV_COMP_ID_MISSIONPLANNER

IDLE, GETLIST, SENDLIST = "idle", "getlist", "sendlist"


class MissionProtocol:
    """One mission manager for the plant (PX4 shares one state over its MAVLink instances).

    store: the lists; sysid, compid: ours; flying_mission(): True while the vehicle flies the
    stored mission (an upload or partial update of it is then DENIED); notify(severity, text):
    a STATUSTEXT; changed(mission_type): called after a list changed."""

    def __init__(self, store: MissionStore, sysid: int, compid: int,
                 flying_mission: Callable[[], bool], notify: Callable[[int, str], None],
                 changed: Callable[[int], None] = lambda t: None,
                 clock: Callable[[], float] = time.monotonic):
        self.store = store
        self.sysid, self.compid = sysid, compid
        self.flying_mission = flying_mission
        self.notify = notify
        self.changed = changed
        self.clock = clock
        self.state = IDLE
        self.link: "Link | None" = None
        self.partner = (0, 0)
        self.mission_type = MISSION
        self.int_mode = True
        self.seq = 0                  # upload: the item expected; download: the next to send
        self.count = 0
        self.start = None             # a partial update's first index
        self.received: list[Item] = []
        self.current_seq: int | None = None
        self.last_sent = 0.0
        self.last_recv = 0.0
        self.last_ack_id = 0          # for a repeated last item after the final ACK

    # ---- helpers ----------------------------------------------------------------------------
    def _for_us(self, msg) -> bool:
        return msg.target_system == self.sysid and msg.target_component in (
            self.compid, MISSION_PLANNER_COMPID, mavlink.MAV_COMP_ID_ALL)

    def _ack(self, link, to, result: int, mission_type: int | None = None) -> None:
        t = self.mission_type if mission_type is None else mission_type
        link.send(link.mav.mission_ack_encode(to[0], to[1], result, t))
        if result != mavlink.MAV_MISSION_ACCEPTED:
            log.info("MISSION_ACK %d (%s) to %d/%d", result, TYPE_NAMES.get(t, t), *to)

    def _request(self) -> None:
        link, (sysid, compid) = self.link, self.partner
        self.last_sent = self.clock()
        if self.int_mode:
            link.send(link.mav.mission_request_int_encode(sysid, compid, self.seq,
                                                          self.mission_type))
        else:
            link.send(link.mav.mission_request_encode(sysid, compid, self.seq,
                                                      self.mission_type))

    def _send_item(self, seq: int) -> None:
        it = self.store.items[self.mission_type][seq]
        link, (sysid, compid) = self.link, self.partner
        current = int(self.mission_type == MISSION and seq == self.store.current_seq)
        self.last_sent = self.clock()
        if self.int_mode:
            link.send(link.mav.mission_item_int_encode(
                sysid, compid, seq, it.frame, it.command, current, it.autocontinue, it.param1,
                it.param2, it.param3, it.param4, it.x, it.y, it.z, self.mission_type))
        else:
            x, y = (it.x * 1e-7, it.y * 1e-7) if it.is_global else (float(it.x), float(it.y))
            link.send(link.mav.mission_item_encode(
                sysid, compid, seq, it.frame, it.command, current, it.autocontinue, it.param1,
                it.param2, it.param3, it.param4, x, y, it.z, self.mission_type))

    def _idle(self) -> None:
        self.state = IDLE
        self.received = []
        self.start = None

    def _from(self, msg) -> tuple[int, int]:
        return msg.get_srcSystem(), msg.get_srcComponent()

    # ---- the periodic part (PX4 MavlinkMissionManager::send) --------------------------------
    def pump(self) -> None:
        if self.state == IDLE:
            return
        now = self.clock()
        if now - self.last_recv > PROTOCOL_TIMEOUT_S:
            self.notify(3, "Operation timeout")   # MAV_SEVERITY_ERROR, as send_statustext_critical
            log.info("mission %s transfer timed out", TYPE_NAMES.get(self.mission_type))
            self._idle()
        elif self.state == GETLIST and now - self.last_sent > RETRY_TIMEOUT_S:
            self._request()

    # ---- messages ---------------------------------------------------------------------------
    def handle_count(self, msg, link) -> None:
        if not self._for_us(msg):
            return
        src = self._from(msg)
        t = msg.mission_type
        if self.state == SENDLIST and self.seq >= self.count and src == self.partner:
            self._idle()     # the partner got every item; its final ACK was lost
        if self.state == GETLIST:
            self.last_recv = self.clock()
            if src != self.partner:
                self._ack(link, src, mavlink.MAV_MISSION_ERROR, t)
            elif self.seq == 0 and self.start is None:   # our first request was lost
                self._request()
            else:
                self.notify(2, "WPM: REJ. CMD: Busy")
                self._ack(link, src, mavlink.MAV_MISSION_ERROR, t)
            return
        if self.state != IDLE:
            self.notify(2, "WPM: IGN MISSION_COUNT: Busy")
            self._ack(link, src, mavlink.MAV_MISSION_ERROR, t)
            return
        if t not in MAX_COUNT:
            self._ack(link, src, mavlink.MAV_MISSION_UNSUPPORTED, t)
            return
        if msg.count > MAX_COUNT[t]:
            self._ack(link, src, mavlink.MAV_MISSION_NO_SPACE, t)
            return
        if t == MISSION and self.flying_mission():
            self.notify(4, "Mission upload denied: the mission is being flown; switch to Hold "
                        "first")
            self._ack(link, src, mavlink.MAV_MISSION_DENIED, t)
            return
        self.mission_type, self.partner, self.link = t, src, link
        self.last_recv = self.clock()
        if msg.count == 0:
            self.store.commit(t, [])
            self.changed(t)
            self._ack(link, src, mavlink.MAV_MISSION_ACCEPTED, t)
            return
        self.state, self.seq, self.count, self.start = GETLIST, 0, msg.count, None
        self.received, self.current_seq = [], None
        self._request()

    def handle_write_partial_list(self, msg, link) -> None:
        if not self._for_us(msg):
            return
        src, t = self._from(msg), msg.mission_type
        n = self.store.count(t) if t in MAX_COUNT else 0
        end = msg.end_index if msg.end_index >= 0 else n - 1   # -1: to the end
        if self.state != IDLE:
            self._ack(link, src, mavlink.MAV_MISSION_ERROR, t)
            return
        if t not in MAX_COUNT:
            self._ack(link, src, mavlink.MAV_MISSION_UNSUPPORTED, t)
            return
        if not 0 <= msg.start_index <= end < n:
            self._ack(link, src, mavlink.MAV_MISSION_INVALID_SEQUENCE, t)
            return
        if t == MISSION and self.flying_mission():
            self.notify(4, "Mission update denied: the mission is being flown; switch to Hold "
                        "first")
            self._ack(link, src, mavlink.MAV_MISSION_DENIED, t)
            return
        self.mission_type, self.partner, self.link = t, src, link
        self.last_recv = self.clock()
        self.state, self.seq, self.count = GETLIST, msg.start_index, end + 1
        self.start, self.received, self.current_seq = msg.start_index, [], None
        self._request()

    def handle_item(self, msg, link, int_mode: bool) -> None:
        if not self._for_us(msg):
            return
        src = self._from(msg)
        if src != self.partner and self.state != IDLE:
            self.notify(2, "REJ. MIS ITEM: partner id mismatch")
            return
        if self.state == IDLE:
            if src == self.partner and msg.seq + 1 == self.seq and \
                    msg.mission_type == self.mission_type:
                # a repeat of the last item: our final ACK was lost
                self._ack(link, src, mavlink.MAV_MISSION_ACCEPTED, msg.mission_type)
            else:
                self._ack(link, src, mavlink.MAV_MISSION_ERROR, msg.mission_type)
            return
        if self.state != GETLIST:
            self._ack(link, src, mavlink.MAV_MISSION_ERROR, msg.mission_type)
            return
        if msg.mission_type != self.mission_type:
            self._ack(link, src, mavlink.MAV_MISSION_ERROR, msg.mission_type)
            return
        self.last_recv = self.clock()
        if msg.seq >= self.count:
            self.notify(2, f"Mission item {msg.seq} is beyond the announced count {self.count}")
            self._ack(link, src, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            self._idle()
            return
        if msg.seq != self.seq:
            return   # PX4 ignores it; the retry asks for the expected one again
        self.int_mode = int_mode
        total = self.count if self.start is None else self.store.count(self.mission_type)
        try:
            item = item_from_message(msg, int_mode)
            check_item(item, self.mission_type, total)
        except ItemRejected as exc:
            result, reason = exc.args
            self.notify(2, f"IGN MISSION_ITEM: Invalid item {msg.seq}: {reason}")
            self._ack(link, src, result)
            self._idle()
            return
        self.received.append(item)
        if msg.current and self.mission_type == MISSION:
            self.current_seq = msg.seq
        self.seq = msg.seq + 1
        if self.seq < self.count:
            self._request()
            return
        try:
            if self.start is None:
                check_list(self.received, self.mission_type)
        except ItemRejected as exc:
            self.notify(2, exc.args[1])
            self._ack(link, src, exc.args[0])
            self._idle()
            return
        self.store.commit(self.mission_type, self.received, self.current_seq, self.start)
        t = self.mission_type
        self._idle()
        self.changed(t)
        self._ack(link, src, mavlink.MAV_MISSION_ACCEPTED, t)

    def handle_request_list(self, msg, link) -> None:
        if not self._for_us(msg):
            return
        src, t = self._from(msg), msg.mission_type
        if self.state == SENDLIST and self.seq >= self.count:
            self._idle()     # all sent and a new request: the ACK was lost
        if not (self.state == IDLE or (self.state == SENDLIST and src == self.partner
                                       and t == self.mission_type)):
            self.notify(6, "Mission download request ignored, already active")
            return
        if t not in MAX_COUNT:
            self._ack(link, src, mavlink.MAV_MISSION_UNSUPPORTED, t)
            return
        self.mission_type, self.partner, self.link = t, src, link
        self.state, self.seq, self.count = SENDLIST, 0, self.store.count(t)
        self.last_recv = self.clock()
        self.last_sent = self.last_recv
        link.send(link.mav.mission_count_encode(src[0], src[1], self.count, t))
        if self.count == 0:
            self._idle()

    def handle_request(self, msg, link, int_mode: bool) -> None:
        if not self._for_us(msg):
            return
        src = self._from(msg)
        if self.state == IDLE:
            return    # PX4 silently ignores it (buggy OSDs)
        if src != self.partner or self.state != SENDLIST:
            self.notify(2, "WPM: REJ. CMD: Busy" if src == self.partner else
                        "WPM: REJ. CMD: partner id mismatch")
            return
        if msg.mission_type != self.mission_type:
            return
        self.last_recv = self.clock()
        self.int_mode = int_mode
        if msg.seq == self.seq and self.seq < self.count:
            self.seq += 1
        elif msg.seq != self.seq - 1:
            self._idle()
            self._ack(link, src, mavlink.MAV_MISSION_ERROR)
            self.notify(2, "WPM: REJ. CMD: Req. WP was unexpected")
            return
        self._send_item(msg.seq)

    def handle_ack(self, msg, link) -> None:
        if not self._for_us(msg) or self._from(msg) != self.partner:
            return
        if self.state == SENDLIST and msg.mission_type == self.mission_type:
            self._idle()
        elif self.state == GETLIST and msg.type == mavlink.MAV_MISSION_OPERATION_CANCELLED:
            self._idle()

    def handle_clear_all(self, msg, link) -> None:
        if not self._for_us(msg):
            return
        src, t = self._from(msg), msg.mission_type
        if self.state != IDLE:
            self.notify(2, "WPM: IGN CLEAR CMD: Busy")
            return
        if t not in MAX_COUNT and t != mavlink.MAV_MISSION_TYPE_ALL:
            self._ack(link, src, mavlink.MAV_MISSION_UNSUPPORTED, t)
            return
        if t in (MISSION, mavlink.MAV_MISSION_TYPE_ALL) and self.flying_mission():
            self._ack(link, src, mavlink.MAV_MISSION_DENIED, t)
            return
        self.store.clear(t)
        self.changed(t)
        self._ack(link, src, mavlink.MAV_MISSION_ACCEPTED, t)
