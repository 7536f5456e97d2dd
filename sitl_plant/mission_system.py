"""Missions on the plant: the stored lists, the mission protocol, Mission mode, the geofence and
rally-point RTL, wired to the Plant's links and commander (a member of the Plant, ``p.missions``).

- sitl_plant/firmware/mission_store.py: the lists and PX4's item checks;
- sitl_plant/firmware/mission_protocol.py: the MISSION_* transfer state machine;
- sitl_plant/firmware/mission.py: Mission mode, stepped by the navigator every control tick;
- sitl_plant/firmware/geofence.py: the fence, checked after every advance (sim time).

Here: the commands that drive a mission (MAV_CMD_MISSION_START, MAV_CMD_DO_SET_MISSION_CURRENT,
MAV_CMD_DO_PAUSE_CONTINUE, MISSION_SET_CURRENT), MISSION_CURRENT (1 Hz stream and at once on a
change) and MISSION_ITEM_REACHED (at once, then again at 1 Hz, ten times, as PX4's mission
manager), and the geofence action. Semantics: docs/missions.md.
"""
from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink

from mavcore.px4_mode import Mode
from sitl_plant.firmware import commander as C
from sitl_plant.firmware.geofence import Geofence
from sitl_plant.firmware.mission import MissionRunner
from sitl_plant.firmware.rtl import rtl_plan
from sitl_plant.firmware.mission_protocol import MissionProtocol
from sitl_plant.firmware.mission_store import FENCE, MISSION, MissionStore

if TYPE_CHECKING:
    from sitl_plant.simulator import Plant

log = logging.getLogger("sitl_plant.mission")

REACHED_REPEATS = 10          # PX4 sends the last MISSION_ITEM_REACHED another 10 times, 1 Hz


class MissionSystem:
    def __init__(self, plant: "Plant", dataman: str | None = None):
        self.p = plant
        geo = plant.geo
        self.store = MissionStore(dataman)
        self.runner = MissionRunner(plant.params, self.store, geo.to_local, geo.alt_m)
        self.fence = Geofence(plant.params, self.store, geo.to_local)
        self.protocol = MissionProtocol(self.store, plant.sysid, 1, self.flying_mission,
                                        plant.notify, self._changed)
        plant.navigator.mission = self.runner
        plant.navigator.rtl_destination = lambda pos, seq: rtl_plan(
            plant.params, self.store, geo.to_local, self.runner.home_ned, pos,
            self.runner.home_alt_m, seq)
        plant.commander.mission_problem = self.runner.problem
        self.home_global = (geo.lat_e7, geo.lon_e7, geo.alt_mm)   # HOME_POSITION's lat, lon, alt
        self._reached_left = 0
        self._next_reached_us = 0
        self._handlers = self._make_handlers()

    # ---- what the protocol asks ---------------------------------------------------------------
    def flying_mission(self) -> bool:
        c = self.p.commander
        return c.armed and c.mode is Mode.AUTO_MISSION and not self.runner.finished

    def _changed(self, mission_type: int) -> None:
        if mission_type == MISSION:
            self.runner.mission_changed()

    # ---- receiver dispatch (sitl_plant/firmware/mavlink_receiver.py) -------------------------
    def handlers(self) -> dict:
        return self._handlers

    def _make_handlers(self) -> dict:
        pr = self.protocol
        return {
            "MISSION_COUNT": pr.handle_count,
            "MISSION_ITEM_INT": lambda m, link: pr.handle_item(m, link, True),
            "MISSION_ITEM": lambda m, link: pr.handle_item(m, link, False),
            "MISSION_REQUEST_LIST": pr.handle_request_list,
            "MISSION_REQUEST_INT": lambda m, link: pr.handle_request(m, link, True),
            "MISSION_REQUEST": lambda m, link: pr.handle_request(m, link, False),
            "MISSION_ACK": pr.handle_ack,
            "MISSION_CLEAR_ALL": pr.handle_clear_all,
            "MISSION_WRITE_PARTIAL_LIST": pr.handle_write_partial_list,
            "MISSION_SET_CURRENT": self.mission_set_current,
        }

    def mission_set_current(self, msg, link) -> None:
        if msg.target_system != self.p.sysid:
            return
        if not self.runner.set_current(msg.seq):
            self.p.notify(C.SEVERITY_CRITICAL, "WPM: WP CURR CMD: Not in list")
        self.send_current()

    def cmd_set_mission_current(self, prm, msg, link):
        """param1: the item to continue at (PX4: DENIED when it is not in the list)."""
        if not math.isfinite(prm[0]) or not self.runner.set_current(int(prm[0])):
            return mavlink.MAV_RESULT_DENIED
        self.send_current()
        return mavlink.MAV_RESULT_ACCEPTED

    def cmd_mission_start(self, prm, msg, link):
        """param1: first item (NaN or 0: the current one), param2 last (unused)."""
        if self.runner.problem():
            self.p.notify(C.SEVERITY_CRITICAL, "Mission start denied: no mission available")
            return mavlink.MAV_RESULT_DENIED
        if math.isfinite(prm[0]) and prm[0] > 0 and not self.runner.set_current(int(prm[0])):
            return mavlink.MAV_RESULT_DENIED
        return self.p.request_mode(Mode.AUTO_MISSION)

    def cmd_set_home(self, prm, msg, link):
        return self.set_home(prm)

    def set_home(self, prm) -> int:
        """MAV_CMD_DO_SET_HOME, as a command and as a mission item (PX4 commander
        Commander::handle_command, HomePosition::setManually): param1 > 0.5 the current
        position; else param5..7 latitude, longitude (deg) and altitude (m AMSL), DENIED unless
        all three are finite. Here also DENIED: a latitude outside [-90, 90] or a longitude
        outside [-180, 180] (PX4 checks only finiteness). Home moves: HOME_POSITION, RTL, the
        geofence distances and relative altitudes follow; the local frame's origin stays."""
        if prm[0] > 0.5:
            pos = self.p.est.pos_ned_m
            self.runner.home_ned, self.home_global = pos, self.p.geo.to_global(pos)
            return mavlink.MAV_RESULT_ACCEPTED
        lat, lon, alt = prm[4], prm[5], prm[6]
        if not all(math.isfinite(v) for v in (lat, lon, alt)) or abs(lat) > 90 or \
                abs(lon) > 180:
            return mavlink.MAV_RESULT_DENIED
        self.runner.home_ned = self.p.geo.to_local(lat, lon, alt)
        self.home_global = (round(lat * 1e7), round(lon * 1e7), round(alt * 1000))
        return mavlink.MAV_RESULT_ACCEPTED

    def home_message(self, mav):
        """HOME_POSITION: home's latitude, longitude, altitude AMSL and its local x, y, z."""
        h = self.runner.home_ned
        lat, lon, alt_mm = self.home_global
        return mav.home_position_encode(lat, lon, alt_mm, h[0], h[1], h[2],
                                        (1.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0, self.p.time_usec)

    def cmd_pause_continue(self, prm, msg, link):
        """param1 0: pause (Hold), 1: continue the mission."""
        if not math.isfinite(prm[0]):
            return mavlink.MAV_RESULT_DENIED
        return self.p.request_mode(Mode.AUTO_MISSION if prm[0] >= 0.5 else Mode.AUTO_LOITER)

    # ---- after every advance (sim time) -------------------------------------------------------
    def tick(self) -> None:
        p = self.p
        r = self.runner
        events, r.events = r.events, []
        for ev in events:
            kind = ev[0]
            if kind == "current":
                self.send_current()
            elif kind == "reached":
                self._send_reached(ev[1])
                self._reached_left = REACHED_REPEATS
                self._next_reached_us = p.sim_us + 1_000_000
            elif kind == "text":
                p.notify(ev[1], ev[2])
            elif kind == "rtl":
                p.request_mode(Mode.AUTO_RTL)
            elif kind == "set_home":
                param1, lat, lon, alt = ev[1]
                if self.set_home((param1, 0.0, 0.0, 0.0, lat, lon, alt)) != \
                        mavlink.MAV_RESULT_ACCEPTED:
                    p.notify(C.SEVERITY_WARNING, "Mission: DO_SET_HOME position invalid")
        if self._reached_left and p.sim_us >= self._next_reached_us and r.reached >= 0:
            self._reached_left -= 1
            self._next_reached_us = p.sim_us + 1_000_000
            self._send_reached(r.reached)
        c = p.commander
        if self.store.count(FENCE) or p.params.values["GF_MAX_HOR_DIST"] > 0 or \
                p.params.values["GF_MAX_VER_DIST"] > 0:
            hit = self.fence.check(p.est.pos_ned_m, r.home_ned,
                                   c.armed and not c.terminated and not p.landed)
            if hit is not None:
                self._breach(*hit)
        self.protocol.pump()

    def _breach(self, action: str, reason: str) -> None:
        p = self.p
        p.notify(C.SEVERITY_CRITICAL, f"Geofence breached: {reason}, action: {action}")
        log.info("geofence breach (%s): %s", reason, action)
        if action == "hold":
            p.request_mode(Mode.AUTO_LOITER)
        elif action == "return":
            p.request_mode(Mode.AUTO_RTL)
        elif action == "land":
            p.request_mode(Mode.AUTO_LAND)
        elif action == "terminate":
            p.commander.terminate()

    # ---- messages -----------------------------------------------------------------------------
    def current_message(self, mav):
        r, c = self.runner, self.p.commander
        total = self.store.count(MISSION)
        seq = r.current if total else 0
        in_mode = c.mode is Mode.AUTO_MISSION
        return mav.mission_current_encode(seq, total if total else 0xFFFF,
                                          r.mission_state(in_mode), int(in_mode))

    def send_current(self) -> None:
        for link in self.p.links:
            link.send(self.current_message(link.mav))

    def _send_reached(self, seq: int) -> None:
        for link in self.p.links:
            link.send(link.mav.mission_item_reached_encode(seq))
