"""The parameter store of one MAVLink component, served over the PARAM protocol.

Each component declares its parameters once (ParamDef tables: the plant's in
sitl_plant/firmware/paramdefs.py and sitl_plant/firmware/control/params.py, the offboard's in
offboard/params.py); a ParamStore holds their values and validates every set.

INT32 values travel bytewise in PARAM_VALUE.param_value, as PX4 sends them
(mavlink_parameters.cpp send_param); MAVSDK and MAVProxy decode them that way for a PX4 heartbeat.
"""
from __future__ import annotations

import math
import struct
from typing import Iterable, Mapping

from pymavlink.dialects.v20 import common as mavlink

from mavcore.params.definitions import ParamDef

MAV_PARAM_TYPE_INT32 = mavlink.MAV_PARAM_TYPE_INT32
MAV_PARAM_TYPE_REAL32 = mavlink.MAV_PARAM_TYPE_REAL32

# MAV_PARAM_ERROR codes (PARAM_ERROR, message 345).
PARAM_ERROR_DOES_NOT_EXIST = mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST
PARAM_ERROR_VALUE_OUT_OF_RANGE = mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
PARAM_ERROR_READ_ONLY = mavlink.MAV_PARAM_ERROR_READ_ONLY
# MAV_PARAM_ERROR_TYPE_MISMATCH (7) is in MAVLink's common.xml but not in every pymavlink
# release this project supports: declared here by its value.
PARAM_ERROR_TYPE_MISMATCH = getattr(mavlink, "MAV_PARAM_ERROR_TYPE_MISMATCH", 7)

_F, _I = "REAL32", "INT32"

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
        self._start = dict(self.values)   # as the component started: defaults and overrides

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

    def reset_to_start(self) -> int:
        """Every value back to what it was when the store was made (the defaults and the
        component's own overrides); the number of values that changed."""
        changed = [n for n, v in self._start.items() if self.values[n] != v]
        if changed:
            self.values.update({n: self._start[n] for n in changed})
            self.version += 1
        return len(changed)

    def wire(self, name: str) -> tuple[bytes, float, int, int, int]:
        """(param_id, param_value, param_type, param_count, param_index) for PARAM_VALUE."""
        pdef = self.defs[name]
        ptype = MAV_PARAM_TYPE_INT32 if pdef.type == _I else MAV_PARAM_TYPE_REAL32
        return (name.encode(), encode_value(pdef, self.values[name]), ptype, len(self.names),
                self.index_of[name])
