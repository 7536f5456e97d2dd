"""The project's own MAVLink numbers, declared once for the three processes (and the one text
the plant answers with, CMD_SIM_INFO's).

Every standard number is used by its pymavlink name (``mavlink.MAV_CMD_DO_SET_MODE``,
``mavlink.MAV_RESULT_DENIED``, ...); declared here is only what the project chose, and the two
standard values pymavlink has no name for (MAV_RESULT_CANCELLED, FORCE_MAGIC).

The plant's commands (COMMAND_LONG to sysid/compid 1; docs/architecture.md, "Time" and
"Reset"): MAV_CMD_USER_1 reset, MAV_CMD_USER_2 lockstep, MAV_CMD_USER_4 the reset's
acceleration, MAV_CMD_USER_5 "what do you simulate" (answered with a STATUSTEXT in the
format of ``sim_info_text``, then ACCEPTED). The offboard's trial protocol (COMMAND_LONG MAV_CMD_USER_3 to compid 191,
MAV_COMP_ID_ONBOARD_COMPUTER; param1 the action; docs/protocol.md).

The values are plain numbers, not ``mavlink.MAV_CMD_USER_1`` etc.: the GCS imports this module
and runs on mavutil's dialect, and importing pymavlink's common dialect here as well would add
about 12 ms to every `gcs` command. tests/test_wire.py pins each number to its pymavlink name.
"""
CMD_RESET = 31010         # MAV_CMD_USER_1: N, E, D (m), yaw (rad), vN, vE, vD (m/s)
CMD_LOCKSTEP = 31011      # MAV_CMD_USER_2: param1 1/0 on/off, param2 period (µs)
CMD_TRIAL = 31012         # MAV_CMD_USER_3 on OFFBOARD_COMPID: the trial protocol
CMD_RESET_ACC = 31013     # MAV_CMD_USER_4: after a reset, acceleration N, E, D (m/s^2)
CMD_SIM_INFO = 31014      # MAV_CMD_USER_5: the plant says what it simulates (sim_info_text)

PLANT_COMPID = 1          # MAV_COMP_ID_AUTOPILOT1: the plant (its firmware is the autopilot)
OFFBOARD_COMPID = 191     # MAV_COMP_ID_ONBOARD_COMPUTER: the offboard process
# MAV_COMP_ID_WINCH: the plant's cable-suspended payload (seed 004), a second component of the
# vehicle's system that sends its own ODOMETRY (docs/architecture.md, "The payload on the
# wire"): it hangs from the vehicle by a cable, as from a winch. Only present with a payload.
PAYLOAD_COMPID = 169
ACT_LOAD, ACT_START, ACT_ABORT, ACT_RESET_LEARNER, ACT_STATUS = 1, 2, 3, 4, 5   # CMD_TRIAL param1

# MAVLink's MAV_RESULT_CANCELLED (common.xml: "cancelled as a result of receiving a
# COMMAND_CANCEL"), the trial protocol's answer to an aborted START. pymavlink 2.4.50 does not
# export it; tests/test_wire.py fails if a pymavlink that does gives it another value.
MAV_RESULT_CANCELLED = 6

# MAV_CMD_COMPONENT_ARM_DISARM param2 that forces (dis)arming past the checks (MAVLink
# common.xml, PX4 Commander.cpp); a number without a pymavlink name.
FORCE_MAGIC = 21196

# MAVLink common.xml's COMPONENT_METADATA message (id 397; CRC extra 182, of its fields
# uint32_t time_boot_ms, uint32_t file_crc, char[100] uri) and COMP_METADATA_TYPE values, which
# pymavlink 2.4.50's dialect does not have: how QGroundControl finds the parameter metadata
# (mavcore/component_metadata.py; tests/test_wire.py pins them to a pymavlink that has them).
MSG_ID_COMPONENT_METADATA = 397
COMPONENT_METADATA_CRC_EXTRA = 182
COMP_METADATA_TYPE_GENERAL, COMP_METADATA_TYPE_PARAMETER = 0, 1

# MAVLink common.xml's standard-modes messages (mavlink.io "Standard Modes Protocol"), also
# absent from pymavlink 2.4.50: ids, CRC extras (of their fields, as mavparse computes them) and
# the MAV_STANDARD_MODE and MAV_MODE_PROPERTY values the plant sends (mavcore/standard_modes.py).
MSG_ID_AVAILABLE_MODES, AVAILABLE_MODES_CRC_EXTRA = 435, 134
MSG_ID_CURRENT_MODE, CURRENT_MODE_CRC_EXTRA = 436, 193
MSG_ID_AVAILABLE_MODES_MONITOR, AVAILABLE_MODES_MONITOR_CRC_EXTRA = 437, 30
(MAV_STANDARD_MODE_NON_STANDARD, MAV_STANDARD_MODE_POSITION_HOLD, MAV_STANDARD_MODE_ORBIT,
 MAV_STANDARD_MODE_ALTITUDE_HOLD, MAV_STANDARD_MODE_SAFE_RECOVERY, MAV_STANDARD_MODE_MISSION,
 MAV_STANDARD_MODE_LAND, MAV_STANDARD_MODE_TAKEOFF) = (0, 1, 2, 4, 5, 6, 7, 8)
MAV_MODE_PROPERTY_ADVANCED, MAV_MODE_PROPERTY_NOT_USER_SELECTABLE = 1, 2


# ---- the answer to CMD_SIM_INFO --------------------------------------------------------------
# Why a STATUSTEXT: the answer is strings of any length (an airframe or scenario may be a file
# path), which no parameter holds (PARAM_VALUE carries one float) and which do not fit
# COMPONENT_INFORMATION_BASIC's 32-character fields or AUTOPILOT_VERSION's 8-byte custom
# version; a STATUSTEXT is chunked when long (mavcore/statustext.py), every ground station
# shows it to a person (MAVProxy: `long 31014`), and it needs no message outside MAVLink's
# common dialect. The text is one line of KEY=VALUE words (values quoted as a POSIX shell
# quotes them), after the prefix:
SIM_INFO_PREFIX = "Simulation:"
SIM_INFO_KEYS = ("airframe", "scenario", "seed", "lockstep")


def sim_info_text(airframe: str, scenario: str, seed: int | None, lockstep: bool) -> str:
    """``Simulation: airframe=x500 scenario=calm seed=0 lockstep=0`` (seed "-" if none)."""
    import shlex
    values = (airframe, scenario, "-" if seed is None else str(int(seed)), str(int(lockstep)))
    return " ".join([SIM_INFO_PREFIX] + [f"{k}={shlex.quote(v)}"
                                         for k, v in zip(SIM_INFO_KEYS, values)])


def parse_sim_info(text: str) -> dict[str, str] | None:
    """The KEY -> VALUE strings of a sim_info_text, or None if text is not one."""
    import shlex
    if not text.startswith(SIM_INFO_PREFIX):
        return None
    try:
        words = shlex.split(text[len(SIM_INFO_PREFIX):])
    except ValueError:
        return None
    out = dict(w.split("=", 1) for w in words if "=" in w)
    return out if all(k in out for k in SIM_INFO_KEYS) else None
