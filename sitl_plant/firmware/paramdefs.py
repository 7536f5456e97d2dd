"""The plant's own parameter table: the commander's, navigator's and simulator's parameters.

Each parameter is declared once (mavcore.params.definitions.ParamDef); the onboard controllers'
are in sitl_plant/firmware/control/params.py. Names, defaults and ranges are PX4's
(src/modules/commander/commander_params.c, navigator/*_params.c, mc_*_control/*_params.c).
"""
from __future__ import annotations

from mavcore.params.definitions import ParamDef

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
    ParamDef("COM_RC_IN_MODE", _I, 1, 0, 4, "", "Manual input: 0 RC only (RC_CHANNELS_OVERRIDE)"
             ", 1 MAVLink joystick only (MANUAL_CONTROL; SITL's 1), 2 and 3 both, 4 none"),
    ParamDef("BAT1_N_CELLS", _I, 4, 1, 14, "", "Battery cells in series"),
    ParamDef("BAT1_CAPACITY", _F, 5000.0, 100.0, 100000.0, "mAh", "Battery capacity"),
    ParamDef("BAT_LOW_THR", _F, 0.15, 0.12, 0.5, "", "Low battery threshold (fraction)"),
    ParamDef("MAV_SYS_ID", _I, 1, 1, 250, "", "MAVLink system id (instance + 1)",
             reboot_required=True),
    ParamDef("MAV_TYPE", _I, 2, 0, 30, "", "MAV_TYPE in HEARTBEAT (2 quadrotor)",
             reboot_required=True),
    ParamDef("MAV_SIGN_CFG", _I, 0, 0, 2, "", "MAVLink signing (PX4's): 0 unsigned messages "
             "accepted, 1 refused except on USB links, 2 always refused; the plant's links are "
             "UDP, so 1 and 2 refuse alike; --signing-key sets 1 (sitl_plant/firmware/"
             "sign_control.py)"),
    ParamDef("SDLOG_MODE", _I, 0, -1, 0, "", "Flight log (ULog, docs/logs.md): -1 off, 0 from "
             "arming to disarming (PX4's logger_params.c; its boot-time modes 1-4 are not "
             "simulated); read at each arming"),
    # The simulator's own (PX4 has the environment variable PX4_SIM_SPEED_FACTOR instead): a
    # parameter, so that any ground station (gcs param set, MAVProxy, QGC) can read and change
    # it at run time and every change is broadcast as PARAM_VALUE; a campaign sets it to 0 on a
    # plant a person started and restores it afterwards (docs/architecture.md, "Time").
    ParamDef("SIM_SPEED_FAC", _F, 1.0, 0.0, 1000.0, "", "Sim time per wall time (as "
             "PX4_SIM_SPEED_FACTOR), in real time and in lockstep; 0: lockstep as fast as the "
             "peer answers (real time at 1 without a lockstep peer); --speed-factor sets it"),
)

# Mission mode, geofence and rally RTL (sitl_plant/firmware/mission_params.py)
from sitl_plant.firmware.mission_params import MISSION_PARAMS  # noqa: E402

# Manual modes, RC input, failsafes, orbit, follow-me (sitl_plant/firmware/flight_mode_params.py)
from sitl_plant.firmware.flight_mode_params import FLIGHT_MODE_PARAMS  # noqa: E402

PLANT_PARAMS = PLANT_PARAMS + MISSION_PARAMS + FLIGHT_MODE_PARAMS
