"""The failsafes around the manual modes and the ground station, as PX4's commander
(src/modules/commander/Commander.cpp, failsafe/failsafe.cpp, HealthAndArmingChecks/checks/
rcAndDataLinkCheck.cpp and batteryCheck.cpp; parameters in commander_params.c,
navigator_params.c, src/lib/battery/battery_params.c). Pure: the commander calls update() every
control tick while armed.

- Manual control loss: in a manual mode (Position, Altitude, Stabilized, Acro, Manual) no
  MANUAL_CONTROL / RC_CHANNELS_OVERRIDE for COM_RC_LOSS_T: "Manual control lost", then at once
  NAV_RCL_ACT (1 Hold, 2 Return, 3 Land, 5 Terminate, 6 Lockdown; 0 disabled: the vehicle
  keeps its mode with centred sticks). "Manual control regained" when input comes back; the
  failsafe mode stays until a person picks another.
- Data link loss: no HEARTBEAT from a ground station (MAV_TYPE_GCS) for COM_DL_LOSS_T, after
  one was heard: "Data link lost", then NAV_DLL_ACT (default 0: disabled, announced only);
  "Data link regained".
- Battery: below BAT_LOW_THR "Low battery level! Return advised"; below BAT_CRIT_THR and
  BAT_EMERGEN_THR the COM_LOW_BAT_ACT action (0 warning only, 1 Return at critical, 2 Land at
  critical, 3 Return at critical and Land at emergency), each level announced once.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from mavcore.px4_mode import Mode

if TYPE_CHECKING:
    from sitl_plant.firmware.commander import Commander, VehicleView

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

    def reset(self) -> None:
        """On disarm: every condition re-armed (announced again on the next flight)."""
        self.rc_lost = self.dl_lost = False
        self.battery = BATTERY_OK

    def act(self, action: int, why: str) -> None:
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
            c.notify(SEVERITY_WARNING, f"Failsafe activated: {why}, switching to {c.mode.label}")

    def update(self, now_us: int, view: "VehicleView") -> None:
        c, p = self.c, self.c.params
        c.last_view_home_ok = view.home_ok
        # manual control loss, in the manual modes
        if c.mode.is_manual and not view.manual_fresh:
            if not self.rc_lost:
                self.rc_lost = True
                c.notify(SEVERITY_CRITICAL, "Manual control lost")
                self.act(int(p["NAV_RCL_ACT"]), "manual control lost")
        elif self.rc_lost and view.manual_fresh:
            self.rc_lost = False
            c.notify(SEVERITY_INFO, "Manual control regained")
        # ground station data link
        if view.gcs_link_lost and not self.dl_lost:
            self.dl_lost = True
            c.notify(SEVERITY_CRITICAL, "Data link lost")
            self.act(int(p["NAV_DLL_ACT"]), "data link lost")
        elif self.dl_lost and not view.gcs_link_lost:
            self.dl_lost = False
            c.notify(SEVERITY_INFO, "Data link regained")
        # battery
        level = battery_level(view.battery_remaining, p)
        if level > self.battery:
            self.battery = level
            self._battery(level, int(p["COM_LOW_BAT_ACT"]))

    def _battery(self, level: int, action: int) -> None:
        c = self.c
        if level == BATTERY_LOW:
            c.notify(SEVERITY_WARNING, "Low battery level! Return advised")
        elif level == BATTERY_CRITICAL:
            if action in (1, 3):
                c.notify(SEVERITY_CRITICAL, "Critical battery level! Executing RTL")
                self.act(2, "critical battery")
            elif action == 2:
                c.notify(SEVERITY_CRITICAL, "Critical battery level! Landing")
                self.act(3, "critical battery")
            else:
                c.notify(SEVERITY_CRITICAL, "Critical battery level! Landing advised")
        elif level == BATTERY_EMERGENCY:
            if action in (2, 3):
                c.notify(SEVERITY_CRITICAL, "Dangerous battery level! Landing immediately")
                self.act(3, "emergency battery")
            else:
                c.notify(SEVERITY_CRITICAL, "Dangerous battery level! Landing advised")
