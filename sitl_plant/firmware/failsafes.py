"""The failsafes around the manual modes and the ground station, as PX4's commander
(src/modules/commander/Commander.cpp, failsafe/failsafe.cpp, HealthAndArmingChecks/checks/
rcAndDataLinkCheck.cpp and batteryCheck.cpp; parameters in commander_params.c,
navigator_params.c, src/lib/battery/battery_params.c). Pure: the commander calls update() every
control tick while armed.

- Manual control loss: no MANUAL_CONTROL / RC_CHANNELS_OVERRIDE for COM_RC_LOSS_T, once the
  input was there at arming or since, in any mode COM_RCL_EXCEPT does not except (bit 0
  Mission, 1 the auto modes, 2 Offboard; never the manual modes), then NAV_RCL_ACT (1 Hold,
  2 Return, 3 Land, 5 Terminate, 6 Lockdown; 0 disabled: the vehicle keeps its mode, a manual
  one with centred sticks); the failsafe mode stays until a person picks another.
- Data link loss: no HEARTBEAT from a ground station (MAV_TYPE_GCS) for COM_DL_LOSS_T, after
  one was heard, then NAV_DLL_ACT (default 0: disabled, announced only).
- Battery: below BAT_LOW_THR, BAT_CRIT_THR and BAT_EMERGEN_THR the COM_LOW_BAT_ACT action (0
  warning only, 1 Return at critical, 2 Land at critical, 3 Return at critical and Land at
  emergency), each level announced once.
- Return and Land come after a Hold of COM_FAIL_ACT_T seconds (framework.cpp: the delayed
  action; Hold, Terminate and Lockdown act at once), "Failsafe activated: entering Hold for N
  seconds", during which a mode a person picks takes over; no Return while landing or
  returning already, no data-link action while landing (failsafe.cpp).

The announcements are PX4's. Its STATUSTEXTs (mavlink_log_*): "Connection to ground station
lost" and "GCS connection regained" (info; Commander.cpp dataLinkCheck), "Low battery level"
(emergency; HealthAndArmingChecks/checks/batteryCheck.cpp), "Failsafe activated" (critical)
when an action other than a warning starts (failsafe/framework.cpp notifyUser). What PX4 says
only through its events interface, which the plant does not speak, goes out as a STATUSTEXT
of the event's text and severity: "Manual control lost" (critical) and "Manual control
regained after N.N s" (info; checks/rcAndDataLinkCheck.cpp), and the battery warnings
"Low battery level, return advised" (warning), "Critical battery level, land now" (critical),
"Emergency battery level, land immediately" (emergency) when the level's action is only a
warning (framework.cpp notifyUser).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from mavcore.px4_mode import Mode

if TYPE_CHECKING:
    from sitl_plant.firmware.commander import Commander, VehicleView

SEVERITY_EMERGENCY = 0
SEVERITY_CRITICAL = 2
SEVERITY_WARNING = 4
SEVERITY_INFO = 6

# NAV_RCL_ACT / NAV_DLL_ACT -> mode (0: disabled); 5 and 6 end in termination / lockdown
ACTIONS = {1: Mode.AUTO_LOITER, 2: Mode.AUTO_RTL, 3: Mode.AUTO_LAND, 5: Mode.TERMINATION,
           6: Mode.TERMINATION}
BATTERY_OK, BATTERY_LOW, BATTERY_CRITICAL, BATTERY_EMERGENCY = 0, 1, 2, 3
# PX4's failsafe action order (framework.h Action): a worse one wins
SEVERITY = {Mode.AUTO_LOITER: 5, Mode.AUTO_RTL: 6, Mode.AUTO_LAND: 7, Mode.TERMINATION: 10}
DELAYED = (Mode.AUTO_RTL, Mode.AUTO_LAND)     # after a COM_FAIL_ACT_T Hold
# COM_RCL_EXCEPT bits (failsafe.h LinkLossExceptionBits; bits 3 external modes and 4 altitude
# cruise have no mode here): the modes where manual control loss is ignored
RCL_EXCEPT_MISSION, RCL_EXCEPT_AUTO, RCL_EXCEPT_OFFBOARD = 1, 2, 4
AUTO_MODES = frozenset({Mode.AUTO_LOITER, Mode.AUTO_TAKEOFF, Mode.AUTO_LAND, Mode.AUTO_RTL,
                        Mode.AUTO_FOLLOW_TARGET, Mode.AUTO_PRECLAND, Mode.ORBIT})


def rc_loss_excepted(mode: Mode, mask: int) -> bool:
    """Whether COM_RCL_EXCEPT ignores manual control loss in mode (failsafe.cpp
    isFailsafeIgnored); never in the manual modes."""
    if mode is Mode.AUTO_MISSION:
        return bool(mask & RCL_EXCEPT_MISSION)
    if mode in AUTO_MODES:
        return bool(mask & RCL_EXCEPT_AUTO)
    if mode is Mode.OFFBOARD:
        return bool(mask & RCL_EXCEPT_OFFBOARD)
    return False


def battery_level(remaining: float, params) -> int:
    if remaining < params["BAT_EMERGEN_THR"]:
        return BATTERY_EMERGENCY
    if remaining < params["BAT_CRIT_THR"]:
        return BATTERY_CRITICAL
    if remaining < params["BAT_LOW_THR"]:
        return BATTERY_LOW
    return BATTERY_OK


class Failsafes:
    def __init__(self, commander: "Commander"):
        self.c = commander
        self.rc_lost = False
        self.dl_lost = False
        self.battery = BATTERY_OK
        self.rc_lost_us = 0
        self.rc_seen = False             # manual input at arming or since (PX4: not
        #                                  _manual_control_lost_at_arming)
        self.pending: Mode | None = None  # the action after the COM_FAIL_ACT_T Hold
        self.pending_at_us = 0
        self.intended: Mode | None = None  # the mode a person picked, while a failsafe flies

    def reset(self) -> None:
        """On disarm: every condition re-armed (announced again on the next flight)."""
        self.rc_lost = self.dl_lost = False
        self.battery = BATTERY_OK
        self.pending = self.intended = None

    def armed(self, view: "VehicleView") -> None:
        """On arming: manual control loss counts only if the input was there at arming or
        comes later (failsafe.cpp updateArmingState)."""
        self.rc_seen = view.manual_fresh

    def user_mode_change(self) -> None:
        """A mode a person picked: the failsafe (and its delayed action) is taken over
        (framework.cpp: user takeover by a mode switch; ClearCondition OnModeChangeOrDisarm)."""
        self.pending = self.intended = None

    def leaving(self, mode: Mode) -> None:
        """A failsafe takes the vehicle out of mode: the one a person picked, if it is the
        first (CURRENT_MODE intended_custom_mode)."""
        if self.intended is None:
            self.intended = mode

    def act(self, action: int, now_us: int = 0) -> None:
        """The failsafe action of a NAV_*_ACT value: Hold, Return (without home: Land), Land
        at once, or first a Hold of COM_FAIL_ACT_T seconds (framework.cpp getSelectedAction:
        Return and Land are delayed, Hold, Terminate and Lockdown are not)."""
        c = self.c
        target = ACTIONS.get(action)
        if target is None:
            return
        if target is Mode.AUTO_RTL and c.mode in (Mode.AUTO_LAND, Mode.AUTO_RTL):
            return          # already landing or returning: no Return (and no Hold) on top
        if target is c.mode and target is Mode.AUTO_LAND:
            return          # already landing: no Hold first (the plant's simplification)
        if self.pending is not None:     # a worse action replaces the delayed one
            if SEVERITY[target] > SEVERITY[self.pending] and target is not Mode.TERMINATION:
                self.pending = target
                return
            if target is not Mode.TERMINATION:
                return
        delay_s = float(c.params["COM_FAIL_ACT_T"])
        in_failsafe_action = c.failsafe and c.mode in (Mode.AUTO_RTL, Mode.AUTO_LAND)
        if target in DELAYED and delay_s > 0.1 and not in_failsafe_action \
                and c.last_view_global_ok:
            self.pending, self.pending_at_us = target, now_us + int(delay_s * 1e6)
            self.leaving(c.mode)
            c.failsafe = True
            c._set_mode(Mode.AUTO_LOITER)
            c.notify(SEVERITY_CRITICAL, "Failsafe activated: entering Hold for "
                     f"{int(delay_s + 0.5)} seconds")             # framework.cpp notifyUser
            return
        self._now(target)

    def _now(self, target: Mode) -> None:
        c = self.c
        self.pending = None
        self.leaving(c.mode)
        c.failsafe = True
        if target is Mode.TERMINATION:
            c.terminate()
            return
        if target is Mode.AUTO_RTL and not c.last_view_home_ok:
            target = Mode.AUTO_LAND
        if c.mode is not target or target is Mode.AUTO_LOITER:
            c._set_mode(target)
            c.notify(SEVERITY_CRITICAL, "Failsafe activated")     # framework.cpp notifyUser

    def update(self, now_us: int, view: "VehicleView") -> None:
        c, p = self.c, self.c.params
        c.last_view_home_ok = view.home_ok
        c.last_view_global_ok = view.global_position_ok
        if self.pending is not None and now_us >= self.pending_at_us:
            self._now(self.pending)                  # the Hold is over: the action itself
        # manual control loss: in every mode COM_RCL_EXCEPT does not except, once the input
        # was there at arming or since (failsafe.cpp checkStateAndMode)
        if view.manual_fresh:
            self.rc_seen = True
        if self.rc_seen and not view.manual_fresh:
            if not self.rc_lost:
                self.rc_lost = True
                self.rc_lost_us = now_us
                c.notify(SEVERITY_CRITICAL, "Manual control lost")   # rcAndDataLinkCheck.cpp
                if not rc_loss_excepted(c.mode, int(p["COM_RCL_EXCEPT"])):
                    self.act(int(p["NAV_RCL_ACT"]), now_us)
        elif self.rc_lost and view.manual_fresh:
            self.rc_lost = False
            # PX4: the time since the last valid input before the loss
            elapsed = (now_us - self.rc_lost_us) * 1e-6 + p["COM_RC_LOSS_T"]
            c.notify(SEVERITY_INFO, f"Manual control regained after {elapsed:.1f} s")
        # ground station data link (not while landing: failsafe.cpp dll_loss_ignored_land)
        if view.gcs_link_lost and not self.dl_lost:
            self.dl_lost = True
            c.notify(SEVERITY_INFO, "Connection to ground station lost")   # Commander.cpp
            if c.mode is not Mode.AUTO_LAND:
                self.act(int(p["NAV_DLL_ACT"]), now_us)
        elif self.dl_lost and not view.gcs_link_lost:
            self.dl_lost = False
            c.notify(SEVERITY_INFO, "GCS connection regained")
        # battery
        level = battery_level(view.battery_remaining, p)
        if level > self.battery:
            self.battery = level
            self._battery(level, int(p["COM_LOW_BAT_ACT"]), now_us)

    def _battery(self, level: int, action: int, now_us: int) -> None:
        c = self.c
        c.notify(SEVERITY_EMERGENCY, "Low battery level")           # batteryCheck.cpp
        if level == BATTERY_CRITICAL and action in (1, 3):
            self.act(2, now_us)
        elif level == BATTERY_CRITICAL and action == 2:
            self.act(3, now_us)
        elif level == BATTERY_EMERGENCY and action in (2, 3):
            self.act(3, now_us)
        elif level == BATTERY_LOW:                                   # framework.cpp events
            c.notify(SEVERITY_WARNING, "Low battery level, return advised")
        elif level == BATTERY_CRITICAL:
            c.notify(SEVERITY_CRITICAL, "Critical battery level, land now")
        else:
            c.notify(SEVERITY_EMERGENCY, "Emergency battery level, land immediately")
