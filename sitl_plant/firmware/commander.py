"""Arming, mode switching, auto-disarm and failsafes, as PX4's commander does them.

Pure state machine: no I/O. The simulator calls it with the sim time and a VehicleView of what
the firmware knows, and it reports user-visible events through `notify(severity, text)`.
Sources: PX4 src/modules/commander/Commander.cpp, UserModeIntention.cpp,
ModeUtil/mode_requirements.cpp, failsafe/failsafe.cpp.
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from mavcore import px4_mode as M
from mavcore.px4_mode import Mode
from mavcore.params.store import ParamStore
from sitl_plant.firmware.failsafes import Failsafes
from sitl_plant.firmware.manual_control import THROTTLE_ABOVE_CENTER, THROTTLE_LOW

SEVERITY_CRITICAL = 2
SEVERITY_WARNING = 4
SEVERITY_NOTICE = 5
SEVERITY_INFO = 6


# Lockdown/termination keep the motors off until disarmed.
_FAILSAFE_ACTIONS = {1: Mode.AUTO_LOITER, 2: Mode.AUTO_RTL, 3: Mode.AUTO_LAND,
                     5: Mode.TERMINATION, 6: Mode.TERMINATION}


class VehicleView(NamedTuple):
    """What the commander needs from the rest of the firmware at one instant."""

    landed: bool                 # land detector: on the ground and at rest
    offboard_fresh: bool         # a setpoint younger than COM_OF_LOSS_T
    offboard_is_position: bool   # the newest setpoint needs a local position
    manual_fresh: bool           # MANUAL_CONTROL received recently
    local_position_ok: bool
    global_position_ok: bool
    home_ok: bool
    battery_ok: bool
    sensors_ok: bool             # no injected gyro/accel failure
    sensor_reason: str = ""
    # manual modes and failsafes (sitl_plant/firmware/manual_control.py, failsafes.py)
    manual_throttle: float = -1.0    # throttle stick, -1 (down) .. 1, of the fresh input
    gcs_link_lost: bool = False      # a GCS heartbeat was heard, none for COM_DL_LOSS_T
    battery_remaining: float = 1.0   # fraction


class Commander:
    def __init__(self, params: ParamStore, notify: Callable[[int, str], None]):
        self.params = params
        self.notify = notify
        self.armed = False
        self.mode = Mode.AUTO_LOITER          # PX4 boots in Hold
        self.last_armable_mode = Mode.AUTO_LOITER
        self.terminated = False
        self.failsafe = False
        self.killed = False
        self.armed_at_us = 0
        self.landed_since_us: int | None = None
        self.has_flown = False
        self._failsafe_hold_until_us: int | None = None
        self.mode_changed = False  # set on every change; the simulator clears it
        # why Mission mode cannot run ("" if it can): the plant's MissionRunner.problem
        self.mission_problem: Callable[[], str] = lambda: "no mission available"
        # manual control loss, data link loss, battery (sitl_plant/firmware/failsafes.py)
        self.failsafes = Failsafes(self)
        self.last_view_home_ok = True
        self.last_view_global_ok = True

    # --- what the heartbeat shows -------------------------------------------------------
    def system_status(self, view: VehicleView) -> int:
        if self.terminated or self.killed:
            return mavlink.MAV_STATE_FLIGHT_TERMINATION
        if self.failsafe:
            return mavlink.MAV_STATE_CRITICAL
        if self.armed:
            return mavlink.MAV_STATE_ACTIVE
        if self.arming_problem(view):
            return mavlink.MAV_STATE_UNINIT
        return mavlink.MAV_STATE_STANDBY

    @property
    def intended_mode(self) -> Mode:
        """The mode a person picked: the mode itself unless a failsafe took the vehicle out."""
        return self.failsafes.intended or self.mode

    def _set_mode(self, mode: Mode) -> None:
        if mode is not self.mode:
            self.mode = mode
            self.mode_changed = True
            if mode not in M.ARMING_BLOCKED and mode is not Mode.AUTO_TAKEOFF:
                self.last_armable_mode = mode

    # --- mode requirements (PX4 mode_requirements.cpp, simplified to what we simulate) ---
    def mode_problem(self, mode: Mode, view: VehicleView) -> str:
        if mode is Mode.AUTO_LAND or mode is Mode.TERMINATION:
            return ""
        if mode.is_manual and not view.manual_fresh:
            return "manual control lost"
        if mode is Mode.OFFBOARD:
            if not view.offboard_fresh:
                return "no offboard signal"
            if view.offboard_is_position and not view.local_position_ok:
                return "no local position"
        if mode in (Mode.AUTO_LOITER, Mode.AUTO_MISSION) and not view.global_position_ok:
            return "no global position"
        if mode in (Mode.AUTO_TAKEOFF, Mode.ORBIT) and not view.local_position_ok:
            return "no local position"
        if mode is Mode.AUTO_FOLLOW_TARGET and not view.global_position_ok:
            return "no global position"
        if mode is Mode.AUTO_RTL and not view.home_ok:
            return "no home position"
        if mode is Mode.AUTO_MISSION:
            return self.mission_problem()
        if mode in (Mode.AUTO_PRECLAND, Mode.AUTO_READY):
            return "mode not available in this simulator"
        return ""

    def arming_problem(self, view: VehicleView) -> str:
        if self.terminated:
            return "flight termination active"
        if self.mode in M.ARMING_BLOCKED:
            return f"{self.mode.label} mode does not allow arming"
        if not view.sensors_ok:
            return view.sensor_reason or "sensor failure"
        if not view.battery_ok:
            return "low battery"
        if not view.landed:
            return "vehicle is not landed"
        problem = self.mode_problem(self.mode, view)
        if problem or not self.mode.is_manual:
            return problem
        # PX4 Commander::arm: the throttle stick low in the modes where it is the thrust,
        # not above centre where it is the climb rate
        if self.mode in (Mode.POSCTL, Mode.ALTCTL):
            if view.manual_throttle > THROTTLE_ABOVE_CENTER:
                return "throttle above center"
        elif view.manual_throttle > THROTTLE_LOW:
            return "high throttle"
        return ""

    # --- commands -------------------------------------------------------------------------
    def arm_disarm(self, arm: bool, force: bool, now_us: int, view: VehicleView) -> int:
        if arm:
            if self.armed:
                return mavlink.MAV_RESULT_ACCEPTED
            problem = "" if force else self.arming_problem(view)
            if problem:
                self.notify(SEVERITY_CRITICAL, f"Arming denied: {problem}")
                return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
            self.armed, self.armed_at_us, self.has_flown = True, now_us, not view.landed
            self.killed = False
            self.landed_since_us = now_us if view.landed else None
            self.failsafes.armed(view)
            self.notify(SEVERITY_INFO, "Armed by external command")
            return mavlink.MAV_RESULT_ACCEPTED
        if not self.armed:
            return mavlink.MAV_RESULT_ACCEPTED
        if not view.landed and not force and not self.terminated:
            self.notify(SEVERITY_CRITICAL, "Disarming denied: not landed")
            return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        self.disarm("external command", killed=force and not view.landed)
        return mavlink.MAV_RESULT_ACCEPTED

    def disarm(self, why: str, killed: bool = False) -> None:
        self.armed = False
        self.killed = killed
        self.failsafe = False
        self._failsafe_hold_until_us = None
        self.failsafes.reset()
        self.notify(SEVERITY_INFO, f"Disarmed by {why}")
        if self.mode in (Mode.AUTO_LAND, Mode.AUTO_RTL, Mode.AUTO_TAKEOFF):
            self._set_mode(self.last_armable_mode)

    def request_mode(self, mode: Mode | None, view: VehicleView) -> int:
        """DO_SET_MODE / SET_MODE: always accepted while disarmed (PX4 UserModeIntention)."""
        if mode is None:
            return mavlink.MAV_RESULT_DENIED
        if self.terminated and mode is not Mode.TERMINATION:
            self.notify(SEVERITY_CRITICAL, "Mode change denied: flight terminated")
            return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        if self.armed:
            problem = self.mode_problem(mode, view)
            if problem:
                self.notify(SEVERITY_CRITICAL, f"Switching to {mode.label} is currently not "
                            f"possible: {problem}")
                return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        if mode is Mode.TERMINATION:
            return self.terminate()
        self.failsafe = False
        self._failsafe_hold_until_us = None
        self.failsafes.user_mode_change()
        self._set_mode(mode)
        return mavlink.MAV_RESULT_ACCEPTED

    def terminate(self) -> int:
        if not self.armed:
            return mavlink.MAV_RESULT_DENIED
        self.terminated = True
        self._set_mode(Mode.TERMINATION)
        self.notify(SEVERITY_CRITICAL, "Flight termination active")
        return mavlink.MAV_RESULT_ACCEPTED

    # --- periodic -------------------------------------------------------------------------
    def update(self, now_us: int, view: VehicleView) -> None:
        p = self.params
        if not self.armed:
            return
        if view.landed:
            if self.landed_since_us is None:
                self.landed_since_us = now_us
        else:
            self.landed_since_us = None
            self.has_flown = True
        landed_for_s = (now_us - self.landed_since_us) * 1e-6 if self.landed_since_us else 0.0
        # PX4 Commander::handleAutoDisarm: in every mode, a delay <= 0 disables each rule.
        if self.has_flown and view.landed and p["COM_DISARM_LAND"] > 0:
            if landed_for_s >= p["COM_DISARM_LAND"]:
                self.disarm("auto disarm on land")
                return
        if not self.has_flown and p["COM_DISARM_PRFLT"] > 0:
            if (now_us - self.armed_at_us) * 1e-6 >= p["COM_DISARM_PRFLT"]:
                self.disarm("auto preflight disarming")
                return
        self._position_failsafe(view)
        self._offboard_failsafe(now_us, view)
        if self.armed and not self.terminated:
            self.failsafes.update(now_us, view)

    def _position_failsafe(self, view: VehicleView) -> None:
        """No local position in a mode that needs it: PX4 descends (here: Land)."""
        needs = self.mode in (Mode.AUTO_LOITER, Mode.AUTO_TAKEOFF, Mode.AUTO_RTL,
                              Mode.AUTO_MISSION, Mode.POSCTL) or (
            self.mode is Mode.OFFBOARD and view.offboard_is_position)
        if needs and not view.local_position_ok and not view.landed:
            self.failsafe = True
            self._set_mode(Mode.AUTO_LAND)
            self.notify(SEVERITY_CRITICAL, "Failsafe activated: no local position, landing")

    def _offboard_failsafe(self, now_us: int, view: VehicleView) -> None:
        if self.mode is Mode.OFFBOARD and not view.offboard_fresh:
            self.failsafes.leaving(self.mode)
            self.failsafe = True
            self._set_mode(Mode.AUTO_LOITER)
            delay = self.params["COM_FAIL_ACT_T"]
            self._failsafe_hold_until_us = now_us + int(delay * 1e6)
            self.notify(SEVERITY_CRITICAL, "Failsafe activated: offboard control lost, "
                        f"holding {delay:g} s")
        hold_until = self._failsafe_hold_until_us
        if hold_until is not None and now_us >= hold_until:
            self._failsafe_hold_until_us = None
            action = int(self.params["NAV_RCL_ACT"])  # no RC in SITL: COM_OBL_RC_ACT unused
            target = _FAILSAFE_ACTIONS.get(action)
            if target is Mode.TERMINATION:
                self.terminate()
            elif target is Mode.AUTO_RTL and not view.home_ok:
                self._set_mode(Mode.AUTO_LAND)
            elif target is not None:
                self._set_mode(target)
            if target is not None:
                self.notify(SEVERITY_WARNING, f"Failsafe: switching to {self.mode.label}")


def finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)
