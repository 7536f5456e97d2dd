"""Mission mode (AUTO.MISSION): the stored mission flown item by item, as PX4's navigator.

Pure: the navigator calls ``MissionRunner.setpoint`` every control tick while the mode is
AUTO.MISSION (sitl_plant/firmware/navigator.py), with the control period as dt; every time,
hold and acceptance is in sim time, so a mission flies the same in real time, at a speed factor
and in lockstep (deterministic there). What a ground station must hear (MISSION_CURRENT,
MISSION_ITEM_REACHED, STATUSTEXT) and what the commander must do (RTL, Hold) is queued in
``events`` for the plant to send and apply after the tick.

Items (PX4 src/modules/navigator/mission_block.cpp ``is_mission_item_reached_or_completed``,
mission_base.cpp, mission.cpp; docs/missions.md maps each):
- NAV_TAKEOFF: climb to its altitude above the takeoff point (MPC_TKO_SPEED); reached within
  NAV_MC_ALT_RAD. A mission started on the ground whose first position item is not a takeoff
  climbs to MIS_TAKEOFF_ALT first, as PX4 inserts a takeoff.
- NAV_WAYPOINT: fly there at MPC_XY_CRUISE (or DO_CHANGE_SPEED's), accelerating at MPC_ACC_HOR;
  reached within its acceptance radius (param2, or NAV_ACC_RAD when 0) and NAV_MC_ALT_RAD, with
  the heading param4 (deg) within MIS_YAW_ERR when it is given, then held param1 s.
- NAV_LOITER_UNLIM (never completes), NAV_LOITER_TIME (param1 s), NAV_DELAY (param1 s where it
  is), NAV_LAND (fly over the point, descend at MPC_LAND_SPEED, complete when landed; the
  commander disarms after COM_DISARM_LAND), NAV_RETURN_TO_LAUNCH (the mode becomes RTL).
- DO_JUMP (param1 target, param2 repeats, -1 for ever), DO_CHANGE_SPEED (param2 m/s, -1 the
  default), DO_SET_HOME (issued as the command: param1 1 here, else the item's position),
  DO_LAND_START (a marker; RTL flies the landing sequence after it, ``rtl.rtl_plan``);
  camera, gimbal, ROI and the other accepted payload items complete at once (no such hardware).
- The end: "Mission finished, loitering" (hold where the last item left it) or "Mission
  finished, landed"; the mode stays AUTO.MISSION, as PX4's.
"""
from __future__ import annotations

import math
from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from mavcore.model.rotation import yaw_of
from mavcore.model.state import Vec3, VehicleState
from mavcore.params.store import ParamStore
from sitl_plant.firmware.mission_store import MISSION, Item, MissionStore
from sitl_plant.firmware.setpoints import TrajectorySetpoint

MISSION_STATE_NO_MISSION = 1
MISSION_STATE_NOT_STARTED = 2
MISSION_STATE_ACTIVE = 3
MISSION_STATE_PAUSED = 4
MISSION_STATE_COMPLETE = 5

_SKIPPED = frozenset((   # accepted on upload, complete at once when flown (no such hardware)
    mavlink.MAV_CMD_DO_LAND_START, mavlink.MAV_CMD_NAV_ROI, mavlink.MAV_CMD_DO_SET_ROI,
    mavlink.MAV_CMD_DO_SET_ROI_LOCATION, mavlink.MAV_CMD_DO_WINCH, mavlink.MAV_CMD_DO_GRIPPER,
    mavlink.MAV_CMD_DO_TRIGGER_CONTROL, mavlink.MAV_CMD_DO_DIGICAM_CONTROL,
    mavlink.MAV_CMD_DO_MOUNT_CONFIGURE, mavlink.MAV_CMD_DO_MOUNT_CONTROL,
    mavlink.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, mavlink.MAV_CMD_SET_CAMERA_FOCUS,
    mavlink.MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE, mavlink.MAV_CMD_IMAGE_START_CAPTURE,
    mavlink.MAV_CMD_IMAGE_STOP_CAPTURE, mavlink.MAV_CMD_VIDEO_START_CAPTURE,
    mavlink.MAV_CMD_VIDEO_STOP_CAPTURE, mavlink.MAV_CMD_DO_CONTROL_VIDEO,
    mavlink.MAV_CMD_DO_SET_CAM_TRIGG_DIST, mavlink.MAV_CMD_OBLIQUE_SURVEY,
    mavlink.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL, mavlink.MAV_CMD_SET_CAMERA_MODE,
    mavlink.MAV_CMD_DO_VTOL_TRANSITION, mavlink.MAV_CMD_DO_SET_ROI_WPNEXT_OFFSET,
    mavlink.MAV_CMD_DO_SET_ROI_NONE, mavlink.MAV_CMD_CONDITION_DELAY,
    mavlink.MAV_CMD_CONDITION_DISTANCE, mavlink.MAV_CMD_DO_SET_ACTUATOR,
    mavlink.MAV_CMD_CONDITION_GATE, mavlink.MAV_CMD_NAV_LOITER_TO_ALT,
    mavlink.MAV_CMD_NAV_VTOL_TAKEOFF, mavlink.MAV_CMD_NAV_VTOL_LAND))
_AT_POINT = (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM,
             mavlink.MAV_CMD_NAV_LOITER_TIME)


def _wrap_pi(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class MissionRunner:
    """The mission executor. store: the stored lists; to_local(lat, lon, alt_amsl) -> NED m
    about the local origin (the boot home); origin_alt_m: its altitude AMSL. home_ned: the
    home position (DO_SET_HOME moves it); relative-altitude frames are above its altitude."""

    def __init__(self, params: ParamStore, store: MissionStore,
                 to_local: Callable[[float, float, float], Vec3], origin_alt_m: float):
        self.params = params
        self.store = store
        self.to_local = to_local
        self.origin_alt_m = origin_alt_m
        self.home_ned: Vec3 = (0.0, 0.0, 0.0)
        self.events: list[tuple] = []
        self._version = -1
        self.reset()

    @property
    def home_alt_m(self) -> float:
        """Home's altitude AMSL (the origin's until DO_SET_HOME moves home)."""
        return self.origin_alt_m - self.home_ned[2]

    # ---- state ------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the start of the stored mission (a new mission, or a restart)."""
        self.current = self.store.current_seq if self.store.count(MISSION) else 0
        self.reached = -1
        self.started = False
        self.finished = False
        self.active = False
        self.jumps: dict[int, int] = {}
        self.speed_m_s: float | None = None
        self._phase: str | None = None
        self._target: Vec3 = (0.0, 0.0, 0.0)
        self._yaw: float = math.nan
        self._wait_s = 0.0
        self._v_m_s = 0.0
        self._version = self.store.version

    @property
    def items(self) -> list[Item]:
        return self.store.items[MISSION]

    def problem(self) -> str:
        """Why Mission mode cannot run now ("" if it can)."""
        return "" if self.items else "no mission available"

    def mission_state(self, in_mission_mode: bool) -> int:
        if not self.items:
            return MISSION_STATE_NO_MISSION
        if self.finished:
            return MISSION_STATE_COMPLETE
        if not self.started:
            return MISSION_STATE_NOT_STARTED
        return MISSION_STATE_ACTIVE if in_mission_mode else MISSION_STATE_PAUSED

    def mission_changed(self) -> None:
        """A new mission was stored: fly it from its current item (PX4 restarts the mission)."""
        self.reset()
        self.events.append(("current", self.current))

    def set_current(self, seq: int) -> bool:
        """MAV_CMD_DO_SET_MISSION_CURRENT / MISSION_SET_CURRENT: continue at seq."""
        if not self.store.set_current(seq):
            return False
        self.current, self.finished, self._phase = seq, False, None
        self.jumps.clear()
        self.events.append(("current", seq))
        return True

    def activate(self, state: VehicleState, landed: bool) -> None:
        """The mode became AUTO.MISSION: start (or restart after it finished), or resume the
        current item from where the vehicle is (after a pause in Hold)."""
        if self._version != self.store.version or self.finished:
            self.reset()
            self.current = 0 if self.finished else self.current
        self.active = True
        self._phase = None
        self._v_m_s = 0.0
        if not self.started:
            self.events.append(("text", 6, "Executing Mission"))
        self.events.append(("current", self.current))

    # ---- the tick ---------------------------------------------------------------------------
    def setpoint(self, nav, state: VehicleState, landed: bool,
                 dt_s: float) -> TrajectorySetpoint | None:
        if self._version != self.store.version:
            self.mission_changed()
        items = self.items
        pos = state.pos_ned_m
        if not items or self.finished:
            if landed:
                return None
            return nav._toward(nav.hold_ned_m, self._cruise(), dt_s, pos)
        self.started = True
        for _ in range(len(items) + 1):   # instant items, each at most once per tick
            if self._phase is None:
                self._begin(nav, items[self.current], state, landed)
            if self._phase != "instant":
                break
            self._complete(nav, state, landed)
            if self.finished:
                return None if landed else nav._toward(nav.hold_ned_m, self._cruise(), dt_s, pos)
        return self._fly(nav, items[self.current], state, landed, dt_s)

    def _cruise(self) -> float:
        return self.speed_m_s or self.params["MPC_XY_CRUISE"]

    def _point(self, it: Item, state: VehicleState) -> Vec3:
        """The item's position in local NED; latitude and longitude 0 mean "here" (QGC's
        takeoff and land items), as the altitude does for a land item."""
        here = state.pos_ned_m
        alt = it.z + (self.home_alt_m if it.relative_alt else 0.0)
        if it.x == 0 and it.y == 0:
            return (here[0], here[1], self.to_local(0.0, 0.0, alt)[2])
        return self.to_local(it.lat_deg, it.lon_deg, alt)

    def _begin(self, nav, it: Item, state: VehicleState, landed: bool) -> None:
        cmd, pos = it.command, state.pos_ned_m
        self._wait_s = 0.0
        self._yaw = math.nan
        if cmd == mavlink.MAV_CMD_NAV_TAKEOFF:
            p = self._point(it, state)
            down = min(p[2], pos[2] - 0.5) if landed else p[2]
            self._target, self._phase = (pos[0], pos[1], down), "takeoff"
            if math.isfinite(it.param4):
                self._yaw = math.radians(it.param4)
        elif cmd in _AT_POINT or cmd == mavlink.MAV_CMD_NAV_LAND:
            p = self._point(it, state)
            if cmd == mavlink.MAV_CMD_NAV_LAND:
                p = (p[0], p[1], pos[2])   # over the point at the altitude flown, then descend
            if landed and cmd != mavlink.MAV_CMD_NAV_LAND:
                # PX4 inserts a takeoff before a mission started on the ground
                self._target = (pos[0], pos[1], pos[2] - self.params["MIS_TAKEOFF_ALT"])
                self._phase = "pre_takeoff"
                return
            self._target, self._phase = p, "goto"
            if math.isfinite(it.param4) and cmd != mavlink.MAV_CMD_NAV_LOITER_TIME:
                self._yaw = math.radians(it.param4)
            elif math.hypot(p[0] - pos[0], p[1] - pos[1]) > 2.0:
                self._yaw = math.atan2(p[1] - pos[1], p[0] - pos[0])   # MPC_YAW_MODE 0
            if math.isfinite(self._yaw):
                nav.hold_yaw_rad = self._yaw
        elif cmd == mavlink.MAV_CMD_NAV_DELAY:
            self._target, self._phase = nav.hold_ned_m, "wait"
            self._wait_s = max(0.0, it.param1) if math.isfinite(it.param1) else 0.0
        elif cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self._phase = "instant"
        else:
            self._phase = "instant"

    def _fly(self, nav, it: Item, state: VehicleState, landed: bool,
             dt_s: float) -> TrajectorySetpoint | None:
        p = self.params
        pos = state.pos_ned_m
        tgt = self._target
        if self._phase in ("takeoff", "pre_takeoff"):
            nav.hold_ned_m = tgt
            sp = nav._toward(tgt, p["MPC_TKO_SPEED"], dt_s)
            if abs(pos[2] - tgt[2]) < p["NAV_MC_ALT_RAD"] and not landed:
                if self._phase == "pre_takeoff":
                    self._phase = None          # now fly the item itself
                else:
                    self._phase = "yaw"
            return sp
        if self._phase == "land":
            if landed:
                self._complete(nav, state, landed)
                return None
            return nav._land()
        if self._phase == "goto":
            dist = math.dist(tgt, pos)
            horiz = math.hypot(tgt[0] - pos[0], tgt[1] - pos[1])
            # accelerate at MPC_ACC_HOR, and brake so that the speed is 0 at the target
            a = p["MPC_ACC_HOR"]
            self._v_m_s = min(self._cruise(), self._v_m_s + a * dt_s,
                              math.sqrt(2.0 * a * max(0.0, math.dist(nav._carrot or pos, tgt)))
                              + 0.2)
            nav.hold_ned_m = tgt
            sp = nav._toward(tgt, self._v_m_s, dt_s, pos)
            if it.command == mavlink.MAV_CMD_NAV_LAND:
                if horiz < p["NAV_ACC_RAD"] * 0.5 or dist < 0.3:
                    self._phase = "land"
                return sp
            radius = it.param2 if it.command == mavlink.MAV_CMD_NAV_WAYPOINT and \
                it.param2 > 0 else p["NAV_ACC_RAD"]
            if horiz <= radius and abs(tgt[2] - pos[2]) <= p["NAV_MC_ALT_RAD"]:
                self._phase = "yaw"
            return sp
        if self._phase == "yaw":
            sp = nav._toward(nav.hold_ned_m, self._cruise(), dt_s, pos)
            if math.isfinite(self._yaw) and abs(_wrap_pi(yaw_of(state.q_wxyz) - self._yaw)) > \
                    math.radians(p["MIS_YAW_ERR"]):
                return sp
            self._phase = "wait"
            cmd = it.command
            self._wait_s = (max(0.0, it.param1) if cmd in (mavlink.MAV_CMD_NAV_WAYPOINT,
                                                           mavlink.MAV_CMD_NAV_LOITER_TIME)
                            else 0.0)
            if cmd == mavlink.MAV_CMD_NAV_LOITER_UNLIM:
                self._phase = "loiter"
            return sp
        if self._phase == "loiter":      # NAV_LOITER_UNLIM: until the current item changes
            return nav._toward(nav.hold_ned_m, self._cruise(), dt_s, pos)
        # "wait": a hold time, a loiter time or a delay, counted in sim time
        self._wait_s -= dt_s
        sp = None if landed else nav._toward(nav.hold_ned_m, self._cruise(), dt_s, pos)
        if self._wait_s <= 1e-9:
            if it.autocontinue or it.command == mavlink.MAV_CMD_NAV_DELAY:
                self._complete(nav, state, landed)
            else:
                self._phase = "loiter"    # autocontinue 0: hold here until told otherwise
        return sp

    def _complete(self, nav, state: VehicleState, landed: bool) -> None:
        """The current item is done: its effect (do items), reached, then the next item."""
        it = self.items[self.current]
        cmd = it.command
        nxt = self.current + 1
        if cmd == mavlink.MAV_CMD_DO_JUMP:
            target, repeat = int(it.param1), int(it.param2)
            done = self.jumps.get(self.current, 0)
            if repeat < 0 or done < repeat:
                self.jumps[self.current] = done + 1
                nxt = target
            else:
                self._mark_reached()
        else:
            if cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
                self.speed_m_s = it.param2 if it.param2 > 0 else None
            elif cmd == mavlink.MAV_CMD_DO_SET_HOME:
                # PX4 issues the item as a DO_SET_HOME command (mission_block.cpp issue_command)
                self.events.append(("set_home", (it.param1, it.lat_deg, it.lon_deg, it.z)))
            elif cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                self.events.append(("rtl",))
            self._mark_reached()
        self._phase = None
        self._v_m_s = 0.0
        if cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH or nxt >= len(self.items):
            self.finished = True
            self.jumps.clear()
            self.events.append(("text", 6, "Mission finished, landed" if landed else
                                "Mission finished, loitering"))
            if not landed:
                nav.hold_at(state.pos_ned_m if cmd not in _AT_POINT else self._target,
                            nav.hold_yaw_rad)
            return
        self.current = nxt
        self.store.current_seq = nxt
        self.events.append(("current", nxt))

    def _mark_reached(self) -> None:
        self.reached = self.current
        self.events.append(("reached", self.current))
