"""The project's own MAVLink command numbers, declared once for the three processes.

The plant's (COMMAND_LONG to sysid/compid 1; docs/architecture.md, "Time" and "Reset"):
MAV_CMD_USER_1 reset, MAV_CMD_USER_2 lockstep, MAV_CMD_USER_4 the reset's acceleration.
The offboard's trial protocol (COMMAND_LONG 31012, MAV_CMD_USER_3, to compid 191; param1 the
action; docs/protocol.md).
"""
CMD_RESET = 31010         # MAV_CMD_USER_1: N, E, D (m), yaw (rad), vN, vE, vD (m/s)
CMD_LOCKSTEP = 31011      # MAV_CMD_USER_2: param1 1/0 on/off, param2 period (µs)
CMD_TRIAL = 31012         # MAV_CMD_USER_3 on compid 191: the trial protocol
CMD_RESET_ACC = 31013     # MAV_CMD_USER_4: after a reset, acceleration N, E, D (m/s^2)

OFFBOARD_COMPID = 191     # MAV_COMP_ID_ONBOARD_COMPUTER: the offboard process
ACT_LOAD, ACT_START, ACT_ABORT, ACT_RESET_LEARNER, ACT_STATUS = 1, 2, 3, 4, 5   # CMD_TRIAL param1
