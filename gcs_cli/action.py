"""Vehicle actions: arm, disarm, takeoff, land, hold, mode (COMMAND_LONG with truthful acks)."""
from __future__ import annotations

import math

from gcs_cli.connection import GcsError, Vehicle, mavlink, result_name
from mavcore.px4_mode import Mode
from mavcore.wire import FORCE_MAGIC

MODE_NAMES = {m.name.lower().replace("auto_", ""): m for m in Mode}
MODE_NAMES.update({"hold": Mode.AUTO_LOITER, "position": Mode.POSCTL, "altitude": Mode.ALTCTL,
                   "return": Mode.AUTO_RTL, "rtl": Mode.AUTO_RTL, "land": Mode.AUTO_LAND,
                   "takeoff": Mode.AUTO_TAKEOFF, "mission": Mode.AUTO_MISSION,
                   "stabilized": Mode.STABILIZED, "follow": Mode.AUTO_FOLLOW_TARGET})


class ActionError(GcsError):
    """An action the vehicle refused; the message carries its STATUSTEXT reason if any."""


def _check(vehicle: Vehicle, what: str, result: int) -> None:
    if result != mavlink.MAV_RESULT_ACCEPTED:
        reason = vehicle.last_statustext or vehicle.recv_text(0.3)
        extra = f": {reason}" if reason else ""
        raise ActionError(f"{what} refused by the vehicle ({result_name(result)})"
                          f"{extra}")


def arm(vehicle: Vehicle, force: bool = False) -> None:
    _check(vehicle, "arm", vehicle.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1,
                                           FORCE_MAGIC if force else 0))


def disarm(vehicle: Vehicle, force: bool = False) -> None:
    _check(vehicle, "disarm", vehicle.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                              FORCE_MAGIC if force else 0))


def takeoff(vehicle: Vehicle, altitude_m: float | None = None) -> None:
    """Takeoff to altitude_m above home (default: the vehicle's MIS_TAKEOFF_ALT)."""
    amsl = math.nan
    if altitude_m is not None:
        home = vehicle.recv("HOME_POSITION", 1.0) or _request_home(vehicle)
        amsl = home.altitude * 1e-3 + altitude_m
    _check(vehicle, "takeoff", vehicle.command(mavlink.MAV_CMD_NAV_TAKEOFF, *([math.nan] * 6),
                                               amsl))


def _request_home(vehicle: Vehicle):
    vehicle.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
    home = vehicle.recv("HOME_POSITION", 2.0)
    if home is None:
        raise ActionError("the vehicle sent no HOME_POSITION: takeoff altitude unknown")
    return home


def land(vehicle: Vehicle) -> None:
    _check(vehicle, "land", vehicle.command(mavlink.MAV_CMD_NAV_LAND))


def set_mode(vehicle: Vehicle, name: str) -> Mode:
    mode = MODE_NAMES.get(name.lower())
    if mode is None:
        raise ActionError(f"unknown mode {name!r}; known: {', '.join(sorted(MODE_NAMES))}")
    _check(vehicle, f"mode {mode.label}", vehicle.command(
        mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode.main,
        mode.sub))
    return mode


def hold(vehicle: Vehicle) -> None:
    set_mode(vehicle, "hold")
