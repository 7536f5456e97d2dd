"""PX4 flight modes and their HEARTBEAT encoding.

custom_mode: main mode in bits 16-23, sub mode in bits 24-31 (PX4 src/modules/commander/
px4_custom_mode.h). base_mode flags follow PX4 streams/HEARTBEAT.hpp with ModeUtil/control_mode.cpp;
the HIL flag (32) is never set, or MAVSDK would treat the vehicle as HITL. MAVSDK decodes the
mode only if base_mode bit 0 is set (src/mavsdk/core/flight_mode.cpp); QGroundControl looks up
the whole 32-bit custom_mode (src/FirmwarePlugin/PX4/PX4FirmwarePlugin.cc).
"""
from __future__ import annotations

from enum import Enum

# MAVLink's MAV_MODE_FLAG bits, the one standard enum this module declares: the GCS imports it
# and runs on mavutil's dialect, and importing pymavlink's common dialect here too would add
# about 12 ms to every `gcs` command. tests/test_wire.py pins each to its pymavlink name.
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_AUTO_ENABLED = 4
MAV_MODE_FLAG_GUIDED_ENABLED = 8
MAV_MODE_FLAG_STABILIZE_ENABLED = 16
MAV_MODE_FLAG_MANUAL_INPUT_ENABLED = 64
MAV_MODE_FLAG_SAFETY_ARMED = 128

# base_mode (disarmed) per kind of mode, as PX4's HEARTBEAT stream sets it
_MANUAL = (MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED
           | MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)                                      # 81
_AUTO = (MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_AUTO_ENABLED
         | MAV_MODE_FLAG_GUIDED_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED)            # 29
_ACRO = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_MANUAL_INPUT_ENABLED        # 65
_OFFBOARD = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED       # 17
_TERMINATION = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED                                      # 1


class Mode(Enum):
    """PX4 mode: value = (main_mode, sub_mode, base_mode flags when disarmed)."""

    MANUAL = (1, 0, _MANUAL)
    ALTCTL = (2, 0, _MANUAL)
    POSCTL = (3, 0, _MANUAL)
    # PX4's orbit: POSCTL main mode, sub mode PX4_CUSTOM_SUB_MODE_POSCTL_ORBIT (1); position,
    # velocity and attitude controlled without manual input (ModeUtil/control_mode.cpp)
    ORBIT = (3, 1, _OFFBOARD)
    AUTO_READY = (4, 1, _AUTO)
    AUTO_TAKEOFF = (4, 2, _AUTO)
    AUTO_LOITER = (4, 3, _AUTO)
    AUTO_MISSION = (4, 4, _AUTO)
    AUTO_RTL = (4, 5, _AUTO)
    AUTO_LAND = (4, 6, _AUTO)
    AUTO_FOLLOW_TARGET = (4, 8, _AUTO)
    AUTO_PRECLAND = (4, 9, _AUTO)
    ACRO = (5, 0, _ACRO)
    OFFBOARD = (6, 0, _OFFBOARD)
    STABILIZED = (7, 0, _MANUAL)
    TERMINATION = (10, 0, _TERMINATION)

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
    def is_auto(self) -> bool:
        """PX4's AUTO main mode (Hold, Takeoff, Mission, RTL, Land, ...)."""
        return self.main == 4   # PX4_CUSTOM_MAIN_MODE_AUTO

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
        if main == 3:   # POSCTL: sub 1 is ORBIT; 0 (and PX4's 2, POSCTL_SLOW) Position
            return cls.ORBIT if sub == 1 else cls.POSCTL
        for mode in cls:
            if mode.main == main and (mode.main == 4 and mode.sub == sub or
                                      mode.main != 4):
                return mode
        return None

    @classmethod
    def from_custom_mode(cls, custom_mode: int) -> "Mode | None":
        """The mode a HEARTBEAT's custom_mode encodes (the inverse of Mode.custom_mode); the
        one decoder of custom_mode in the project. None for a mode not simulated here."""
        return cls.from_main_sub((custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF)


# Modes from which arming is refused (PX4 ModeUtil/mode_requirements.cpp and Commander.cpp).
ARMING_BLOCKED = frozenset({Mode.AUTO_RTL, Mode.AUTO_LAND, Mode.TERMINATION, Mode.ORBIT})
