"""The parameters of Mission mode, the geofence and rally-point RTL, with PX4's names, defaults
and ranges (src/modules/navigator/navigator_params.c, mission_params.c, geofence_params.c,
rtl_params.yaml; src/modules/mc_pos_control/multicopter_autonomous_params.c for MPC_ACC_HOR;
NAV_ACC_RAD 2 m as ROMFS/px4fmu_common/init.d/rc.mc_defaults sets it for multicopters).
Appended to the plant's table in sitl_plant/firmware/paramdefs.py."""
from __future__ import annotations

from mavcore.params.definitions import ParamDef

_F, _I = "REAL32", "INT32"

MISSION_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("NAV_ACC_RAD", _F, 2.0, 0.05, 200.0, "m", "Acceptance radius of a waypoint "
             "whose item gives none (param2 0)"),
    ParamDef("NAV_MC_ALT_RAD", _F, 0.8, 0.05, 200.0, "m", "Altitude acceptance radius of "
             "multicopter mission items"),
    ParamDef("MIS_YAW_ERR", _F, 12.0, 0.0, 90.0, "deg", "Heading error within which a "
             "waypoint's yaw counts as reached"),
    ParamDef("MPC_ACC_HOR", _F, 3.0, 2.0, 15.0, "m/s^2", "Horizontal acceleration of auto "
             "modes (missions)"),
    ParamDef("GF_ACTION", _I, 2, 0, 5, "", "Geofence breach action: 0 none, 1 warning, "
             "2 Hold, 3 Return, 4 Terminate, 5 Land"),
    ParamDef("GF_MAX_HOR_DIST", _F, 0.0, 0.0, 10000.0, "m", "Maximum horizontal distance from "
             "home (0: no limit)"),
    ParamDef("GF_MAX_VER_DIST", _F, 0.0, 0.0, 10000.0, "m", "Maximum altitude above home "
             "(0: no limit)"),
    ParamDef("RTL_TYPE", _I, 0, 0, 6, "", "Return type: 0 direct to home or rally point, "
             "1 direct to mission landing or rally point, 2 mission path to landing else "
             "reverse home, 3 direct to the closest of home, mission landing and rally points, "
             "4 mission path, closest of landing or home, 5 direct to rally point only, 6 home "
             "if battery allows else rally point"),
    ParamDef("RTL_CONE_ANG", _I, 45, 0, 90, "deg", "Half-angle of the return altitude cone "
             "about the destination (0: always RTL_RETURN_ALT above it)"),
    ParamDef("RTL_MIN_DIST", _F, 10.0, 0.5, 1000.0, "m", "Within this horizontal distance of "
             "the destination the return altitude comes from RTL_CONE_ANG"),
)
