"""MAVLink's standard modes protocol (mavlink.io "Standard Modes Protocol"), as PX4 speaks it:
AVAILABLE_MODES (435) on MAV_CMD_REQUEST_MESSAGE (param2 0: every mode, N: the Nth, from 1),
CURRENT_MODE (436) streamed at 0.5 Hz on every link and on each mode change, and
AVAILABLE_MODES_MONITOR (437), which PX4 streams (0.3 Hz) only once its set of modes has changed
after boot (an external mode registering) and so a vehicle with a fixed set never sends.

pymavlink 2.4.50's common dialect lacks the three messages, so their classes are declared here in
pymavlink's own shape (its generated classes, as mavcore/component_metadata.py does for
COMPONENT_METADATA), from MAVLink common.xml's definitions, with the ids and CRC extras of
mavcore/wire.py; ``register()`` adds them to the decoding table of every loaded dialect.

Sources: PX4 ``src/modules/mavlink/streams/AVAILABLE_MODES.hpp``, ``CURRENT_MODE.hpp``,
``mavlink_main.cpp`` (the stream rates), ``src/lib/modes/standard_modes.hpp`` (the standard mode
of each PX4 mode, for a multicopter) and ``src/lib/modes/ui.hpp`` (the mode names; every mode but
Altitude and Position is "advanced").
"""
from __future__ import annotations

import struct

from pymavlink.dialects.v20 import common as mavlink

from mavcore import wire
from mavcore.px4_mode import Mode

_FORMATS = {"uint8_t": "B", "uint32_t": "I"}
_SIZES = {"uint8_t": 1, "uint32_t": 4, "char": 1}
MODE_NAME_LEN = 35


def _message_class(msg_id: int, name: str, crc_extra: int,
                   fields: tuple[tuple[str, str, int], ...]) -> type:
    """A pymavlink message class for fields (name, type, array length; in the definition's
    order), packed in MAVLink 2's wire order (by type size, largest first, stable) with no
    extensions; char arrays are NUL-padded strings."""
    wire_order = sorted(range(len(fields)), key=lambda i: -_SIZES[fields[i][1]])
    fmt = "<" + "".join(f"{fields[i][2]}s" if fields[i][1] == "char" else _FORMATS[fields[i][1]]
                        for i in wire_order)
    names = [f[0] for f in fields]

    def __init__(self, *values):
        mavlink.MAVLink_message.__init__(self, msg_id, name)
        self._fieldnames = names
        self._instance_field = None
        self._instance_offset = -1
        for (field, ftype, _n), value in zip(fields, values):
            if ftype == "char":
                raw = value.encode() if isinstance(value, str) else bytes(value)
                value = raw.split(b"\0", 1)[0].decode("ascii", errors="replace")
            setattr(self, field, value)

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        values = [getattr(self, fields[i][0]) for i in wire_order]
        values = [v.encode() if isinstance(v, str) else v for v in values]
        return self._pack(mav, crc_extra, self.unpacker.pack(*values),
                          force_mavlink1=force_mavlink1)

    return type(f"MAVLink_{name.lower()}_message", (mavlink.MAVLink_message,), {
        "id": msg_id, "msgname": name, "fieldnames": names,
        "ordered_fieldnames": [names[i] for i in wire_order],
        "fieldtypes": [f[1] for f in fields], "fielddisplays_by_name": {},
        "fieldenums_by_name": {}, "fieldunits_by_name": {},
        "native_format": bytearray(fmt.encode()),
        "orders": [wire_order.index(i) for i in range(len(fields))],
        "lengths": [1] * len(fields), "array_lengths": [f[2] for f in fields],
        "crc_extra": crc_extra, "unpacker": struct.Struct(fmt), "instance_field": None,
        "instance_offset": -1, "__init__": __init__, "pack": pack})


MAVLink_available_modes_message = _message_class(
    wire.MSG_ID_AVAILABLE_MODES, "AVAILABLE_MODES", wire.AVAILABLE_MODES_CRC_EXTRA,
    (("number_modes", "uint8_t", 0), ("mode_index", "uint8_t", 0),
     ("standard_mode", "uint8_t", 0), ("custom_mode", "uint32_t", 0),
     ("properties", "uint32_t", 0), ("mode_name", "char", MODE_NAME_LEN)))
MAVLink_current_mode_message = _message_class(
    wire.MSG_ID_CURRENT_MODE, "CURRENT_MODE", wire.CURRENT_MODE_CRC_EXTRA,
    (("standard_mode", "uint8_t", 0), ("custom_mode", "uint32_t", 0),
     ("intended_custom_mode", "uint32_t", 0)))
MAVLink_available_modes_monitor_message = _message_class(
    wire.MSG_ID_AVAILABLE_MODES_MONITOR, "AVAILABLE_MODES_MONITOR",
    wire.AVAILABLE_MODES_MONITOR_CRC_EXTRA, (("seq", "uint8_t", 0),))
CLASSES = (MAVLink_available_modes_message, MAVLink_current_mode_message,
           MAVLink_available_modes_monitor_message)

# The plant's modes in PX4's nav_state order (AVAILABLE_MODES.hpp enumerates valid nav states
# by number): name (ui.hpp nav_state_names), standard mode (standard_modes.hpp, rotary wing).
MODES: tuple[tuple[Mode, str, int], ...] = (
    (Mode.MANUAL, "Manual", wire.MAV_STANDARD_MODE_NON_STANDARD),
    (Mode.ALTCTL, "Altitude", wire.MAV_STANDARD_MODE_ALTITUDE_HOLD),
    (Mode.POSCTL, "Position", wire.MAV_STANDARD_MODE_POSITION_HOLD),
    (Mode.AUTO_MISSION, "Mission", wire.MAV_STANDARD_MODE_MISSION),
    (Mode.AUTO_LOITER, "Hold", wire.MAV_STANDARD_MODE_NON_STANDARD),
    (Mode.AUTO_RTL, "Return", wire.MAV_STANDARD_MODE_SAFE_RECOVERY),
    (Mode.ACRO, "Acro", wire.MAV_STANDARD_MODE_NON_STANDARD),
    (Mode.TERMINATION, "Termination", wire.MAV_STANDARD_MODE_NON_STANDARD),
    (Mode.OFFBOARD, "Offboard", wire.MAV_STANDARD_MODE_NON_STANDARD),
    (Mode.STABILIZED, "Stabilized", wire.MAV_STANDARD_MODE_NON_STANDARD),
    (Mode.AUTO_TAKEOFF, "Takeoff", wire.MAV_STANDARD_MODE_TAKEOFF),
    (Mode.AUTO_LAND, "Land", wire.MAV_STANDARD_MODE_LAND),
    (Mode.AUTO_FOLLOW_TARGET, "Follow Target", wire.MAV_STANDARD_MODE_NON_STANDARD),
    (Mode.AUTO_PRECLAND, "Precision Landing", wire.MAV_STANDARD_MODE_NON_STANDARD),
    (Mode.ORBIT, "Orbit", wire.MAV_STANDARD_MODE_ORBIT),
)
STANDARD = {mode: std for mode, _name, std in MODES}
# Modes a person cannot pick on this vehicle (can_set_nav_states_mask): the plant refuses
# Precision Landing (no landing target); Termination is entered by its own command.
NOT_SELECTABLE = frozenset({Mode.AUTO_PRECLAND, Mode.TERMINATION})


def available_modes(index: int) -> list:
    """AVAILABLE_MODES for index (0: all, N: the Nth from 1); [] for an index past the list
    (PX4 then answers the request with a failure)."""
    if not 0 <= index <= len(MODES):
        return []
    out = []
    for i, (mode, name, std) in enumerate(MODES, start=1):
        if index not in (0, i):
            continue
        props = 0 if mode in (Mode.ALTCTL, Mode.POSCTL) else wire.MAV_MODE_PROPERTY_ADVANCED
        if mode in NOT_SELECTABLE:
            props |= wire.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
        # PX4 names only the non-standard modes
        label = name if std == wire.MAV_STANDARD_MODE_NON_STANDARD else ""
        out.append(MAVLink_available_modes_message(len(MODES), i, std, mode.custom_mode,
                                                   props, label))
    return out


def current_mode(mode: Mode, intended: Mode | None) -> object:
    """CURRENT_MODE: the mode, its standard mode, and the one a person last picked (different
    while a failsafe holds the vehicle elsewhere; 0 unknown)."""
    return MAVLink_current_mode_message(STANDARD.get(mode, wire.MAV_STANDARD_MODE_NON_STANDARD),
                                        mode.custom_mode,
                                        intended.custom_mode if intended else 0)


def register() -> None:
    """Let pymavlink decode the three messages (idempotent), in every MAVLink 2 dialect
    loaded."""
    import sys
    for name, module in list(sys.modules.items()):
        if name.startswith("pymavlink.dialects.v20.") and hasattr(module, "mavlink_map"):
            for cls in CLASSES:
                module.mavlink_map.setdefault(cls.id, cls)
