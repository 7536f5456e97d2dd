"""The plant's parameter table and store, served over the MAVLink PARAM protocol.

Each parameter is declared once (ParamDef): the commander's and simulator's here, the onboard
controllers' in sitl_plant/firmware/control/params.py. Names, defaults and ranges are PX4's
(src/modules/commander/commander_params.c, navigator/*_params.c, mc_*_control/*_params.c).

INT32 values travel bytewise in PARAM_VALUE.param_value, as PX4 sends them
(mavlink_parameters.cpp send_param); MAVSDK and MAVProxy decode them that way for a PX4 heartbeat.
"""
from __future__ import annotations

import math
import struct
from typing import Iterable, Mapping

from mavcore.params.definitions import ParamDef

MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9

# MAV_PARAM_ERROR codes (PARAM_ERROR, message 345).
PARAM_ERROR_DOES_NOT_EXIST = 1
PARAM_ERROR_VALUE_OUT_OF_RANGE = 2
PARAM_ERROR_READ_ONLY = 5
PARAM_ERROR_TYPE_MISMATCH = 7

_F, _I = "REAL32", "INT32"

PLANT_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("MIS_TAKEOFF_ALT", _F, 2.5, 0.0, 100.0, "m", "Takeoff altitude above home"),
    ParamDef("RTL_RETURN_ALT", _F, 60.0, 0.0, 150.0, "m", "Return altitude above home for RTL"),
    ParamDef("MPC_XY_CRUISE", _F, 5.0, 0.5, 20.0, "m/s", "Horizontal cruise speed in auto modes"),
    ParamDef("MPC_TKO_SPEED", _F, 1.5, 0.5, 5.0, "m/s", "Takeoff climb rate"),
    ParamDef("MPC_LAND_SPEED", _F, 0.7, 0.3, 3.0, "m/s", "Landing descent rate"),
    ParamDef.flag("SYS_FAILURE_EN", True, "Enable failure injection (PX4 SITL sets 1)"),
    ParamDef("COM_OF_LOSS_T", _F, 1.0, 0.0, 60.0, "s", "Offboard setpoint loss timeout"),
    ParamDef("COM_OBL_RC_ACT", _I, 0, 0, 7, "", "Offboard loss action with RC (no RC here: "
             "NAV_RCL_ACT applies)"),
    ParamDef("NAV_RCL_ACT", _I, 2, 0, 6, "", "RC/offboard loss failsafe: 0 disabled, 1 Hold, "
             "2 Return, 3 Land, 5 Terminate, 6 Lockdown"),
    ParamDef("COM_FAIL_ACT_T", _F, 5.0, 0.0, 25.0, "s", "Hold before a failsafe action"),
    ParamDef("COM_DISARM_LAND", _F, 2.0, -1.0, 20.0, "s", "Auto-disarm delay after landing "
             "(-1 off)"),
    ParamDef("COM_DISARM_PRFLT", _F, 10.0, -1.0, 20.0, "s", "Auto-disarm if no takeoff after "
             "arming (-1 off)"),
    ParamDef("COM_RC_IN_MODE", _I, 1, 0, 4, "", "RC input mode (SITL: 1, joystick only)"),
    ParamDef("BAT1_N_CELLS", _I, 4, 1, 14, "", "Battery cells in series"),
    ParamDef("BAT1_CAPACITY", _F, 5000.0, 100.0, 100000.0, "mAh", "Battery capacity"),
    ParamDef("BAT_LOW_THR", _F, 0.15, 0.12, 0.5, "", "Low battery threshold (fraction)"),
    ParamDef("MAV_SYS_ID", _I, 1, 1, 250, "", "MAVLink system id (instance + 1)",
             reboot_required=True),
    ParamDef("MAV_TYPE", _I, 2, 0, 30, "", "MAV_TYPE in HEARTBEAT (2 quadrotor)",
             reboot_required=True),
)


def encode_value(pdef: ParamDef, value: float) -> float:
    """Value as it goes into PARAM_VALUE.param_value (INT32 bytewise, as PX4)."""
    if pdef.type == _I:
        return struct.unpack("<f", struct.pack("<i", int(value)))[0]
    return float(value)


def decode_value(pdef: ParamDef, wire_value: float, wire_type: int) -> float:
    """Value of a PARAM_SET. Raises ValueError with a PARAM_ERROR code in args[1]."""
    expected = MAV_PARAM_TYPE_INT32 if pdef.type == _I else MAV_PARAM_TYPE_REAL32
    if wire_type != expected:
        raise ValueError(f"{pdef.name} is {pdef.type}, PARAM_SET sent type {wire_type}",
                         PARAM_ERROR_TYPE_MISMATCH)
    if pdef.type == _I:
        return float(struct.unpack("<i", struct.pack("<f", wire_value))[0])
    if not math.isfinite(wire_value):
        raise ValueError(f"{pdef.name}: value {wire_value} is not finite",
                         PARAM_ERROR_VALUE_OUT_OF_RANGE)
    return float(wire_value)


class ParamStore:
    """Values of one component's parameters, indexed as PARAM_VALUE needs (sorted by name)."""

    def __init__(self, defs: Iterable[ParamDef], overrides: Mapping[str, float] | None = None):
        self.defs: dict[str, ParamDef] = {}
        for d in defs:
            if d.name in self.defs:
                raise ValueError(f"parameter {d.name} declared twice")
            self.defs[d.name] = d
        self.names: list[str] = sorted(self.defs)
        self.index_of = {n: i for i, n in enumerate(self.names)}
        self.values: dict[str, float] = {n: float(d.default) for n, d in self.defs.items()}
        self.version = 0  # bumped on every change so consumers can rebuild gains lazily
        for name, value in (overrides or {}).items():
            self.set(name, float(value))

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def __len__(self) -> int:
        return len(self.names)

    def set(self, name: str, value: float) -> float:
        """Set a value after range checking. Raises KeyError or ValueError(msg, code)."""
        pdef = self.defs.get(name)
        if pdef is None:
            raise KeyError(name)
        if not (pdef.min <= value <= pdef.max):
            raise ValueError(f"{name}={value:g} outside [{pdef.min:g}, {pdef.max:g}] "
                             f"{pdef.unit}".rstrip(), PARAM_ERROR_VALUE_OUT_OF_RANGE)
        if pdef.type == _I:
            value = float(int(value))
        if self.values[name] != value:
            self.values[name] = value
            self.version += 1
        return value

    def wire(self, name: str) -> tuple[bytes, float, int, int, int]:
        """(param_id, param_value, param_type, param_count, param_index) for PARAM_VALUE."""
        pdef = self.defs[name]
        ptype = MAV_PARAM_TYPE_INT32 if pdef.type == _I else MAV_PARAM_TYPE_REAL32
        return (name.encode(), encode_value(pdef, self.values[name]), ptype, len(self.names),
                self.index_of[name])
