"""Parameter declarations: each parameter is declared once, here or in the module that owns it.

One ParamDef feeds the MAVLink PARAM protocol (index, type, value), validation of PARAM_SET
(type and range) and the generated docs, as PX4's *_params.yaml does.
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

    def __post_init__(self) -> None:
        if len(self.name) > 16:
            raise ValueError(f"parameter name {self.name!r} is longer than 16 characters")
        if not (self.min <= self.default <= self.max):
            raise ValueError(f"parameter {self.name}: default {self.default} outside "
                             f"[{self.min}, {self.max}]")
        if self.type == "INT32" and float(self.default) != int(self.default):
            raise ValueError(f"parameter {self.name}: INT32 default must be integral")
