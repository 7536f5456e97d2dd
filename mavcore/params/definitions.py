"""Parameter declarations: each parameter is declared once, here or in the module that owns it.

One ParamDef feeds the MAVLink PARAM protocol (index, type, value), validation of PARAM_SET
(type and range) and the generated docs, as PX4's *_params.yaml does.

A boolean (PX4's ``type: boolean``) is declared as such (``boolean=True``, or ``ParamDef.flag``)
and travels as PX4 sends it: an INT32 0 or 1. Code that needs to know whether a parameter is
a boolean asks ``pdef.boolean``, never its description.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

ParamType = Literal["INT32", "REAL32"]


@dataclass(frozen=True, slots=True)
class ParamDef:
    name: str                 # PX4 name, at most 16 characters
    type: ParamType
    default: float
    min: float
    max: float
    unit: str
    description: str
    reboot_required: bool = False
    boolean: bool = False     # an INT32 that means off (0) / on (1)

    @classmethod
    def flag(cls, name: str, default: bool, description: str,
             reboot_required: bool = False) -> "ParamDef":
        """A boolean parameter: INT32, range [0, 1], no unit."""
        return cls(name, "INT32", int(default), 0, 1, "", description, reboot_required, True)

    def __post_init__(self) -> None:
        if len(self.name) > 16:
            raise ValueError(f"parameter name {self.name!r} is longer than 16 characters")
        if not (self.min <= self.default <= self.max):
            raise ValueError(f"parameter {self.name}: default {self.default} outside "
                             f"[{self.min}, {self.max}]")
        if self.type == "INT32" and float(self.default) != int(self.default):
            raise ValueError(f"parameter {self.name}: INT32 default must be integral")
        if self.boolean and (self.type != "INT32" or (self.min, self.max) != (0, 1)):
            raise ValueError(f"parameter {self.name}: a boolean is an INT32 in [0, 1]")
