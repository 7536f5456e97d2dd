"""Vehicle status from telemetry: mode, armed, position, attitude, battery (for status/watch)."""
from __future__ import annotations

import math
import time
from typing import NamedTuple

from gcs_cli.connection import PLANT_COMPID, Vehicle, mavlink
from mavcore.px4_mode import Mode

LANDED = {mavlink.MAV_LANDED_STATE_UNDEFINED: "unknown",
          mavlink.MAV_LANDED_STATE_ON_GROUND: "on ground",
          mavlink.MAV_LANDED_STATE_IN_AIR: "in air",
          mavlink.MAV_LANDED_STATE_TAKEOFF: "taking off",
          mavlink.MAV_LANDED_STATE_LANDING: "landing"}
STATE = {mavlink.MAV_STATE_UNINIT: "uninit", mavlink.MAV_STATE_STANDBY: "standby",
         mavlink.MAV_STATE_ACTIVE: "active", mavlink.MAV_STATE_CRITICAL: "critical",
         mavlink.MAV_STATE_FLIGHT_TERMINATION: "terminated"}
TYPES = ["HEARTBEAT", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT", "ATTITUDE",
         "BATTERY_STATUS", "SYS_STATUS", "EXTENDED_SYS_STATE"]


class Status(NamedTuple):
    mode: str
    armed: bool
    system_status: str
    landed: str
    pos_ned_m: tuple[float, float, float] | None
    alt_rel_m: float | None
    attitude_deg: tuple[float, float, float] | None
    battery_v: float | None
    battery_pct: int | None

    def lines(self) -> list[str]:
        def fmt(v, spec):
            return "-" if v is None else format(v, spec)
        pos = "-" if self.pos_ned_m is None else \
            "N {:.2f}  E {:.2f}  D {:.2f} m".format(*self.pos_ned_m)
        att = "-" if self.attitude_deg is None else \
            "roll {:.1f}  pitch {:.1f}  yaw {:.1f} deg".format(*self.attitude_deg)
        return [f"mode      {self.mode}", f"armed     {'yes' if self.armed else 'no'}",
                f"state     {self.system_status}, {self.landed}", f"position  {pos}",
                f"altitude  {fmt(self.alt_rel_m, '.2f')} m above home",
                f"attitude  {att}",
                f"battery   {fmt(self.battery_v, '.2f')} V, {fmt(self.battery_pct, 'd')} %"]


def mode_name(hb) -> str:
    if not hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return "unknown"
    mode = Mode.from_custom_mode(hb.custom_mode)
    return mode.label if mode else f"custom {hb.custom_mode:#x}"


def read_status(vehicle: Vehicle, window_s: float = 1.5) -> Status:
    """Latest values seen within window_s (a HEARTBEAT at least)."""
    last = {}
    deadline = time.monotonic() + window_s
    while time.monotonic() < deadline and not (len(last) == len(TYPES)):
        m = vehicle.recv(TYPES, deadline - time.monotonic(),
                         lambda m: m.get_srcComponent() == PLANT_COMPID)
        if m is not None:
            last[m.get_type()] = m
    hb = last.get("HEARTBEAT")
    lp, gp, att = (last.get(k) for k in ("LOCAL_POSITION_NED", "GLOBAL_POSITION_INT",
                                         "ATTITUDE"))
    bat, ss, ess = (last.get(k) for k in ("BATTERY_STATUS", "SYS_STATUS", "EXTENDED_SYS_STATE"))
    volts = (bat.voltages[0] * 1e-3 if bat else ss.voltage_battery * 1e-3 if ss else None)
    pct = bat.battery_remaining if bat else ss.battery_remaining if ss else None
    armed = bool(hb and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    return Status(mode_name(hb) if hb else "no heartbeat", armed,
                  STATE.get(hb.system_status, str(hb.system_status)) if hb else "-",
                  LANDED.get(ess.landed_state, "?") if ess else "-",
                  (lp.x, lp.y, lp.z) if lp else None,
                  gp.relative_alt * 1e-3 if gp else (-lp.z if lp else None),
                  tuple(math.degrees(a) for a in (att.roll, att.pitch, att.yaw)) if att else None,
                  volts, pct)
