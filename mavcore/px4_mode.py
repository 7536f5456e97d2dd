"""PX4 flight modes and their HEARTBEAT encoding.

custom_mode: main mode in bits 16-23, sub mode in bits 24-31 (PX4 src/modules/commander/
px4_custom_mode.h). base_mode flags follow PX4 streams/HEARTBEAT.hpp with ModeUtil/control_mode.cpp;
the HIL flag (32) is never set, or MAVSDK would treat the vehicle as HITL.
See ../shared/reference/px4-wire-contract.md section 3.
"""
from __future__ import annotations

from enum import Enum

MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_AUTO_ENABLED = 4
MAV_MODE_FLAG_GUIDED_ENABLED = 8
MAV_MODE_FLAG_STABILIZE_ENABLED = 16
MAV_MODE_FLAG_MANUAL_INPUT_ENABLED = 64
MAV_MODE_FLAG_SAFETY_ARMED = 128


class Mode(Enum):
    """PX4 mode: value = (main_mode, sub_mode, base_mode flags when disarmed)."""

    MANUAL = (1, 0, 81)
    ALTCTL = (2, 0, 81)
    POSCTL = (3, 0, 81)
    AUTO_READY = (4, 1, 29)
    AUTO_TAKEOFF = (4, 2, 29)
    AUTO_LOITER = (4, 3, 29)
    AUTO_MISSION = (4, 4, 29)
    AUTO_RTL = (4, 5, 29)
    AUTO_LAND = (4, 6, 29)
    AUTO_FOLLOW_TARGET = (4, 8, 29)
    AUTO_PRECLAND = (4, 9, 29)
    ACRO = (5, 0, 65)
    OFFBOARD = (6, 0, 17)
    STABILIZED = (7, 0, 81)
    TERMINATION = (10, 0, 1)

    @property
    def main(self) -> int:
        return self.value[0]

    @property
    def sub(self) -> int:
        return self.value[1]

    @property
    def custom_mode(self) -> int:
        return (self.main << 16) | (self.sub << 24)

    def base_mode(self, armed: bool) -> int:
        return self.value[2] | (MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)

    @property
    def is_manual(self) -> bool:
        """Modes that need MANUAL_CONTROL input (SITL sets COM_RC_IN_MODE = 1)."""
        return self in (Mode.MANUAL, Mode.ALTCTL, Mode.POSCTL, Mode.ACRO, Mode.STABILIZED)

    @property
    def label(self) -> str:
        return self.name.replace("AUTO_", "AUTO.")

    @classmethod
    def from_main_sub(cls, main: int, sub: int) -> "Mode | None":
        """The mode for a DO_SET_MODE/SET_MODE request; AUTO with sub 0 means Hold, as PX4."""
        if main == 4 and sub == 0:
            return cls.AUTO_LOITER
        for mode in cls:
            if mode.main == main and (mode.main == 4 and mode.sub == sub or
                                      mode.main != 4):
                return mode
        return None

    @classmethod
    def from_custom_mode(cls, custom_mode: int) -> "Mode | None":
        return cls.from_main_sub((custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF)


# Modes from which arming is refused (PX4 ModeUtil/mode_requirements.cpp and Commander.cpp).
ARMING_BLOCKED = frozenset({Mode.AUTO_RTL, Mode.AUTO_LAND, Mode.TERMINATION})

# MAV_STATE values used in HEARTBEAT.system_status.
MAV_STATE_UNINIT = 0
MAV_STATE_STANDBY = 3
MAV_STATE_ACTIVE = 4
MAV_STATE_CRITICAL = 5
MAV_STATE_FLIGHT_TERMINATION = 8

# MAV_LANDED_STATE for EXTENDED_SYS_STATE.
LANDED_ON_GROUND = 1
LANDED_IN_AIR = 2
LANDED_TAKEOFF = 3
LANDED_LANDING = 4
