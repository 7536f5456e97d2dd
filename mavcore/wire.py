"""The project's own MAVLink numbers, declared once for the three processes.

Every standard number is used by its pymavlink name (``mavlink.MAV_CMD_DO_SET_MODE``,
``mavlink.MAV_RESULT_DENIED``, ...); declared here is only what the project chose, and the two
standard values pymavlink has no name for (MAV_RESULT_CANCELLED, FORCE_MAGIC).

The plant's commands (COMMAND_LONG to sysid/compid 1; docs/architecture.md, "Time" and
"Reset"): MAV_CMD_USER_1 reset, MAV_CMD_USER_2 lockstep, MAV_CMD_USER_4 the reset's
acceleration. The offboard's trial protocol (COMMAND_LONG MAV_CMD_USER_3 to compid 191,
MAV_COMP_ID_ONBOARD_COMPUTER; param1 the action; docs/protocol.md).

The values are plain numbers, not ``mavlink.MAV_CMD_USER_1`` etc.: the GCS imports this module
and runs on mavutil's dialect, and importing pymavlink's common dialect here as well would add
about 12 ms to every `gcs` command. tests/test_wire.py pins each number to its pymavlink name.
"""
CMD_RESET = 31010         # MAV_CMD_USER_1: N, E, D (m), yaw (rad), vN, vE, vD (m/s)
CMD_LOCKSTEP = 31011      # MAV_CMD_USER_2: param1 1/0 on/off, param2 period (µs)
CMD_TRIAL = 31012         # MAV_CMD_USER_3 on OFFBOARD_COMPID: the trial protocol
CMD_RESET_ACC = 31013     # MAV_CMD_USER_4: after a reset, acceleration N, E, D (m/s^2)

PLANT_COMPID = 1          # MAV_COMP_ID_AUTOPILOT1: the plant (its firmware is the autopilot)
OFFBOARD_COMPID = 191     # MAV_COMP_ID_ONBOARD_COMPUTER: the offboard process
ACT_LOAD, ACT_START, ACT_ABORT, ACT_RESET_LEARNER, ACT_STATUS = 1, 2, 3, 4, 5   # CMD_TRIAL param1

# MAVLink's MAV_RESULT_CANCELLED (common.xml: "cancelled as a result of receiving a
# COMMAND_CANCEL"), the trial protocol's answer to an aborted START. pymavlink 2.4.50 does not
# export it; tests/test_wire.py fails if a pymavlink that does gives it another value.
MAV_RESULT_CANCELLED = 6

# MAV_CMD_COMPONENT_ARM_DISARM param2 that forces (dis)arming past the checks (MAVLink
# common.xml, PX4 Commander.cpp); a number without a pymavlink name.
FORCE_MAGIC = 21196
