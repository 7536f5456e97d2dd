"""Setpoints for the auto modes (takeoff, hold, land, RTL), as PX4's navigator + flight tasks.

Pure: given the mode, the vehicle state and parameters, produce a TrajectorySetpoint for the
onboard position controller, or None for "motors at idle" (landed). Sources: PX4
src/modules/navigator/takeoff.cpp, loiter.cpp, land.cpp, rtl.cpp and
src/modules/flight_mode_manager/tasks/Auto*; simplified to straight-line legs at the cruise,
climb and landing speeds, which is what a SITL user observes.
"""
from __future__ import annotations

import math

from mavcore.model.rotation import yaw_of  # noqa: F401 (re-exported)
from mavcore.px4_mode import Mode
from mavcore.params.store import ParamStore
from sitl_plant.firmware.setpoints import NAN, TrajectorySetpoint
from mavcore.model.state import VehicleState, Vec3

TAKEOFF_ACCEPT_M = 0.1     # altitude error at which takeoff is complete
ARRIVE_M = 0.3
CARROT_LEAD_S = 0.4


class Navigator:
    def __init__(self, params: ParamStore):
        self.params = params
        self.hold_ned_m: Vec3 = (0.0, 0.0, 0.0)
        self.hold_yaw_rad = 0.0
        self.takeoff_down_m = -2.5
        self.rtl_phase = "climb"
        self.rtl_plan = None          # a mission.RtlPlan (RTL_TYPE), set on entering RTL
        self._rtl_leg = 0
        self._mode: Mode | None = None
        self.takeoff_done = False
        self._carrot: Vec3 | None = None
        self.reposition_speed_m_s = 5.0
        # Mission mode and rally-point RTL (sitl_plant/firmware/mission.py), set by the plant:
        # mission: a MissionRunner; rtl_destination(pos, mission_seq) -> mission.RtlPlan
        self.mission = None
        self.rtl_destination = None

    def enter(self, mode: Mode, state: VehicleState, takeoff_down_m: float | None = None) -> None:
        """Capture what the new mode needs from the state at entry."""
        self.hold_ned_m = state.pos_ned_m
        self.hold_yaw_rad = yaw_of(state.q_wxyz)
        self._carrot = state.pos_ned_m
        self.takeoff_done = False
        if mode is Mode.AUTO_TAKEOFF:
            alt = self.params["MIS_TAKEOFF_ALT"]
            self.takeoff_down_m = (takeoff_down_m if takeoff_down_m is not None
                                   else state.pos_ned_m[2] - alt)
        prev, self._mode = self._mode, mode
        if mode is Mode.AUTO_RTL:
            from_mission = prev is Mode.AUTO_MISSION and self.mission is not None
            self.rtl_plan = self._rtl_plan(state.pos_ned_m,
                                           self.mission.current if from_mission else None)
            self.rtl_phase = "climb" if self.rtl_plan.climb_down is not None else "return"
            self._rtl_leg = 0
        if mode is Mode.AUTO_MISSION and self.mission is not None:
            self.mission.activate(state, state.pos_ned_m[2] > -0.05)

    def hold_at(self, pos_ned_m: Vec3, yaw_rad: float) -> None:
        self.hold_ned_m, self.hold_yaw_rad, self._carrot = pos_ned_m, yaw_rad, pos_ned_m

    def reposition(self, here_ned_m: Vec3, target_ned_m: Vec3, yaw_rad: float,
                   speed_m_s: float) -> None:
        """Fly from here to target at speed_m_s (MAV_CMD_DO_REPOSITION), then hold there."""
        self.hold_ned_m, self.hold_yaw_rad, self._carrot = target_ned_m, yaw_rad, here_ned_m
        self.reposition_speed_m_s = speed_m_s

    def _toward(self, target: Vec3, speed_m_s: float, dt_s: float,
                pos: Vec3 | None = None) -> TrajectorySetpoint:
        """Move a carrot toward target at speed; position + velocity feed-forward. The carrot
        waits while it is more than CARROT_LEAD_S * speed ahead of the vehicle at pos, so the
        vehicle never has to catch up faster than the commanded speed."""
        c = self._carrot or target
        if pos is not None and math.dist(c, pos) > CARROT_LEAD_S * speed_m_s + ARRIVE_M:
            speed_m_s = 0.0
        d = (target[0] - c[0], target[1] - c[1], target[2] - c[2])
        dist = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        step = speed_m_s * dt_s
        if dist <= step or dist < 1e-9:
            self._carrot = target
            return TrajectorySetpoint(target, (0.0, 0.0, 0.0), yaw_rad=self.hold_yaw_rad)
        k = step / dist
        self._carrot = (c[0] + d[0] * k, c[1] + d[1] * k, c[2] + d[2] * k)
        ff = speed_m_s
        if pos is not None:  # the position loop adds P * lag: keep the sum at the speed
            gain = self.params.values.get("MPC_XY_P", 0.95)   # PX4 default if not declared
            ff = max(0.0, speed_m_s - gain * math.dist(c, pos))
        v = (d[0] / dist * ff, d[1] / dist * ff, d[2] / dist * ff)
        return TrajectorySetpoint(self._carrot, v, yaw_rad=self.hold_yaw_rad)

    def setpoint(self, mode: Mode, state: VehicleState, landed: bool,
                 dt_s: float) -> TrajectorySetpoint | None:
        p = self.params
        pos = state.pos_ned_m
        if mode is Mode.AUTO_TAKEOFF:
            target = (self.hold_ned_m[0], self.hold_ned_m[1], self.takeoff_down_m)
            sp = self._toward(target, p["MPC_TKO_SPEED"], dt_s)
            if abs(pos[2] - target[2]) < TAKEOFF_ACCEPT_M and abs(state.vel_ned_m_s[2]) < 0.3:
                self.takeoff_done = True
            return sp
        if mode is Mode.AUTO_LAND:
            return None if landed else self._land()
        if mode is Mode.AUTO_RTL:
            return self._rtl(state, landed, dt_s)
        if mode is Mode.AUTO_MISSION and self.mission is not None:
            return self.mission.setpoint(self, state, landed, dt_s)
        if landed:
            return None  # Hold (and the rest) on the ground: stay landed at idle
        # Hold: at the hold point, or flying to it after a reposition at its speed.
        return self._toward(self.hold_ned_m, self.reposition_speed_m_s, dt_s, pos)

    def _land(self) -> TrajectorySetpoint:
        return TrajectorySetpoint((self.hold_ned_m[0], self.hold_ned_m[1], NAN),
                                  (NAN, NAN, self.params["MPC_LAND_SPEED"]),
                                  yaw_rad=self.hold_yaw_rad)

    def _rtl_plan(self, pos: Vec3, mission_seq: int | None):
        if self.rtl_destination is not None:
            return self.rtl_destination(pos, mission_seq)
        from sitl_plant.firmware.rtl import RtlPlan, return_altitude_down
        down = return_altitude_down(self.params, (0.0, 0.0, 0.0), pos)   # home, no mission
        return RtlPlan("direct", down, ((0.0, 0.0, down),), 0)

    def _rtl(self, state: VehicleState, landed: bool, dt_s: float) -> TrajectorySetpoint | None:
        """Climb (if the plan says), fly the plan's path point by point, land at its last."""
        p = self.params
        pos = state.pos_ned_m
        plan = self.rtl_plan
        if self.rtl_phase == "climb":
            self.hold_ned_m = (self.hold_ned_m[0], self.hold_ned_m[1], plan.climb_down)
            if abs(pos[2] - plan.climb_down) < ARRIVE_M:
                self.rtl_phase = "return"
            return self._toward(self.hold_ned_m, p["MPC_TKO_SPEED"] * 2, dt_s, pos)
        if self.rtl_phase == "return":
            target = plan.path[self._rtl_leg]
            last = self._rtl_leg == len(plan.path) - 1
            sp = self._toward(target, p["MPC_XY_CRUISE"], dt_s, pos)
            horiz = math.hypot(pos[0] - target[0], pos[1] - target[1])
            if last and horiz < ARRIVE_M:
                self.rtl_phase = "land"
                self.hold_ned_m = (target[0], target[1], pos[2])
            elif not last and horiz <= p["NAV_ACC_RAD"] and \
                    abs(pos[2] - target[2]) <= p["NAV_MC_ALT_RAD"]:
                self._rtl_leg += 1     # a mission path's waypoint: no hold, on to the next
            return sp
        return None if landed else self._land()
