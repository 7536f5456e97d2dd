"""The failsafes around the manual modes and the ground station, as PX4's commander
(src/modules/commander/Commander.cpp, failsafe/failsafe.cpp, HealthAndArmingChecks/checks/
rcAndDataLinkCheck.cpp and batteryCheck.cpp; parameters in commander_params.c,
navigator_params.c, src/lib/battery/battery_params.c). Pure: the commander calls update() every
control tick while armed.

- Manual control loss: in a manual mode (Position, Altitude, Stabilized, Acro, Manual) no
  MANUAL_CONTROL / RC_CHANNELS_OVERRIDE for COM_RC_LOSS_T, then at once NAV_RCL_ACT (1 Hold,
  2 Return, 3 Land, 5 Terminate, 6 Lockdown; 0 disabled: the vehicle keeps its mode with
  centred sticks); the failsafe mode stays until a person picks another.
- Data link loss: no HEARTBEAT from a ground station (MAV_TYPE_GCS) for COM_DL_LOSS_T, after
  one was heard, then NAV_DLL_ACT (default 0: disabled, announced only).
- Battery: below BAT_LOW_THR, BAT_CRIT_THR and BAT_EMERGEN_THR the COM_LOW_BAT_ACT action (0
  warning only, 1 Return at critical, 2 Land at critical, 3 Return at critical and Land at
  emergency), each level announced once.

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

    def reset(self) -> None:
        """On disarm: every condition re-armed (announced again on the next flight)."""
        self.rc_lost = self.dl_lost = False
        self.battery = BATTERY_OK

    def act(self, action: int) -> None:
        """Switch to the action's mode (Return without home: Land), as the failsafe does."""
        c = self.c
        target = ACTIONS.get(action)
        if target is None:
            return
        c.failsafe = True
        if target is Mode.TERMINATION:
            c.terminate()
            return
        if target is Mode.AUTO_RTL and not c.last_view_home_ok:
            target = Mode.AUTO_LAND
        if c.mode is not target:
            c._set_mode(target)
            c.notify(SEVERITY_CRITICAL, "Failsafe activated")     # framework.cpp notifyUser

    def update(self, now_us: int, view: "VehicleView") -> None:
        c, p = self.c, self.c.params
        c.last_view_home_ok = view.home_ok
        # manual control loss, in the manual modes
        if c.mode.is_manual and not view.manual_fresh:
            if not self.rc_lost:
                self.rc_lost = True
                self.rc_lost_us = now_us
                c.notify(SEVERITY_CRITICAL, "Manual control lost")   # rcAndDataLinkCheck.cpp
                self.act(int(p["NAV_RCL_ACT"]))
        elif self.rc_lost and view.manual_fresh:
            self.rc_lost = False
            # PX4: the time since the last valid input before the loss
            elapsed = (now_us - self.rc_lost_us) * 1e-6 + p["COM_RC_LOSS_T"]
            c.notify(SEVERITY_INFO, f"Manual control regained after {elapsed:.1f} s")
        # ground station data link
        if view.gcs_link_lost and not self.dl_lost:
            self.dl_lost = True
            c.notify(SEVERITY_INFO, "Connection to ground station lost")   # Commander.cpp
            self.act(int(p["NAV_DLL_ACT"]))
        elif self.dl_lost and not view.gcs_link_lost:
            self.dl_lost = False
            c.notify(SEVERITY_INFO, "GCS connection regained")
        # battery
        level = battery_level(view.battery_remaining, p)
        if level > self.battery:
            self.battery = level
            self._battery(level, int(p["COM_LOW_BAT_ACT"]))

    def _battery(self, level: int, action: int) -> None:
        c = self.c
        c.notify(SEVERITY_EMERGENCY, "Low battery level")           # batteryCheck.cpp
        if level == BATTERY_CRITICAL and action in (1, 3):
            self.act(2)
        elif level == BATTERY_CRITICAL and action == 2:
            self.act(3)
        elif level == BATTERY_EMERGENCY and action in (2, 3):
            self.act(3)
        elif level == BATTERY_LOW:                                   # framework.cpp events
            c.notify(SEVERITY_WARNING, "Low battery level, return advised")
        elif level == BATTERY_CRITICAL:
            c.notify(SEVERITY_CRITICAL, "Critical battery level, land now")
        else:
            c.notify(SEVERITY_EMERGENCY, "Emergency battery level, land immediately")
