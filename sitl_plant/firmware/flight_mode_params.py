"""The parameters of the manual modes, the RC input, orbit, follow-me and the RC-loss,
data-link-loss and low-battery failsafes, with PX4's names, defaults and ranges
(src/modules/commander/commander_params.c, src/modules/navigator/navigator_params.c,
src/modules/sensors/rc_params.c, src/modules/mc_pos_control/multicopter_*_params.c,
src/modules/mc_rate_control/mc_rate_control_params.c, src/modules/battery_status and
src/lib/battery/battery_params.c, src/modules/flight_mode_manager/tasks/Orbit and
AutoFollowTarget/follow_target_params.c). Appended to the plant's table in
sitl_plant/firmware/paramdefs.py; docs/flight-modes.md says what each one shapes."""
from __future__ import annotations

from mavcore.params.definitions import ParamDef

_F, _I = "REAL32", "INT32"


def _rc_channel_params(n: int) -> tuple[ParamDef, ...]:
    """RCn_MIN/MAX/TRIM/REV/DZ of channels 1..n (PX4 rc_params.c: a calibrated transmitter;
    PX4 maps the throttle channel from MIN to MAX, the others about TRIM)."""
    out: list[ParamDef] = []
    for i in range(1, n + 1):
        out += [
            ParamDef(f"RC{i}_MIN", _F, 1000.0, 800.0, 1500.0, "us", f"RC channel {i} minimum"),
            ParamDef(f"RC{i}_MAX", _F, 2000.0, 1500.0, 2200.0, "us", f"RC channel {i} maximum"),
            ParamDef(f"RC{i}_TRIM", _F, 1500.0, 800.0, 2200.0, "us", f"RC channel {i} trim"),
            ParamDef(f"RC{i}_REV", _F, 1.0, -1.0, 1.0, "", f"RC channel {i} reverse "
                     "(-1 reversed)"),
            ParamDef(f"RC{i}_DZ", _F, 10.0, 0.0, 100.0, "us", f"RC channel {i} deadzone"),
        ]
    return tuple(out)


FLIGHT_MODE_PARAMS: tuple[ParamDef, ...] = (
    # --- stick shaping (ManualPosition, ManualAltitude, Stabilized, Acro) ---
    ParamDef("MPC_VEL_MANUAL", _F, 10.0, 3.0, 20.0, "m/s", "Position mode: horizontal "
             "velocity at full stick"),
    ParamDef("MPC_HOLD_DZ", _F, 0.1, 0.0, 1.0, "", "Stick deadzone of Position and Altitude "
             "modes (fraction of full stick)"),
    ParamDef("MPC_XY_MAN_EXPO", _F, 0.6, 0.0, 1.0, "", "Horizontal stick expo (0 linear, "
             "1 cubic)"),
    ParamDef("MPC_Z_MAN_EXPO", _F, 0.6, 0.0, 1.0, "", "Throttle stick expo of Position and "
             "Altitude modes"),
    ParamDef("MPC_YAW_EXPO", _F, 0.6, 0.0, 1.0, "", "Yaw stick expo of the manual modes"),
    ParamDef("MPC_MAN_Y_MAX", _F, 150.0, 0.0, 400.0, "deg/s", "Yaw rate at full yaw stick"),
    ParamDef("MPC_MAN_TILT_MAX", _F, 35.0, 1.0, 90.0, "deg", "Tilt at full stick in "
             "Stabilized and Altitude modes"),
    ParamDef("MPC_MANTHR_MIN", _F, 0.08, 0.0, 1.0, "norm", "Thrust at zero throttle in "
             "Stabilized mode"),
    ParamDef("MC_ACRO_R_MAX", _F, 720.0, 0.0, 1800.0, "deg/s", "Acro: roll rate at full stick"),
    ParamDef("MC_ACRO_P_MAX", _F, 720.0, 0.0, 1800.0, "deg/s", "Acro: pitch rate at full "
             "stick"),
    ParamDef("MC_ACRO_Y_MAX", _F, 540.0, 0.0, 1800.0, "deg/s", "Acro: yaw rate at full stick"),
    ParamDef("MC_ACRO_EXPO", _F, 0.69, 0.0, 1.0, "", "Acro: roll/pitch expo"),
    ParamDef("MC_ACRO_EXPO_Y", _F, 0.69, 0.0, 1.0, "", "Acro: yaw expo"),
    ParamDef("MC_ACRO_SUPEXPO", _F, 0.7, 0.0, 0.95, "", "Acro: roll/pitch super expo"),
    ParamDef("MC_ACRO_SUPEXPOY", _F, 0.7, 0.0, 0.95, "", "Acro: yaw super expo"),
    # --- RC input (RC_CHANNELS_OVERRIDE; MANUAL_CONTROL needs no mapping) ---
    ParamDef("RC_MAP_ROLL", _I, 1, 0, 18, "", "RC channel of roll (0 unmapped)"),
    ParamDef("RC_MAP_PITCH", _I, 2, 0, 18, "", "RC channel of pitch (0 unmapped)"),
    ParamDef("RC_MAP_THROTTLE", _I, 3, 0, 18, "", "RC channel of throttle (0 unmapped)"),
    ParamDef("RC_MAP_YAW", _I, 4, 0, 18, "", "RC channel of yaw (0 unmapped)"),
) + _rc_channel_params(8) + (
    # --- failsafes (commander) ---
    ParamDef("COM_RC_LOSS_T", _F, 0.5, 0.0, 35.0, "s", "Manual control loss timeout"),
    ParamDef("COM_RCL_EXCEPT", _I, 0, 0, 31, "", "Modes where manual control loss is "
             "ignored (bitmask): 1 Mission, 2 auto modes (Hold, Takeoff, Land, Return, Follow "
             "target, Orbit), 4 Offboard"),
    ParamDef("COM_DL_LOSS_T", _F, 10.0, 5.0, 300.0, "s", "GCS data link loss timeout"),
    ParamDef("NAV_DLL_ACT", _I, 0, 0, 6, "", "Data link loss failsafe: 0 disabled, 1 Hold, "
             "2 Return, 3 Land, 5 Terminate, 6 Lockdown"),
    ParamDef("BAT_CRIT_THR", _F, 0.07, 0.05, 0.5, "", "Critical battery threshold (fraction)"),
    ParamDef("BAT_EMERGEN_THR", _F, 0.05, 0.03, 0.5, "", "Emergency battery threshold "
             "(fraction)"),
    ParamDef("COM_LOW_BAT_ACT", _I, 0, 0, 3, "", "Battery failsafe: 0 warning, 1 Return at "
             "critical, 2 Land at critical, 3 Return at critical and Land at emergency"),
    # --- orbit (FlightTaskOrbit) ---
    ParamDef("MC_ORBIT_RAD_MAX", _F, 1000.0, 1.0, 10000.0, "m", "Maximum orbit radius"),
    # --- follow-me (FlightTaskAutoFollowTarget) ---
    ParamDef("FLW_TGT_HT", _F, 8.0, 8.0, 1000.0, "m", "Follow height above home (or the "
             "target, FLW_TGT_ALT_M 2)"),
    ParamDef("FLW_TGT_DST", _F, 8.0, 1.0, 1000.0, "m", "Horizontal follow distance"),
    ParamDef("FLW_TGT_FA", _F, 180.0, -180.0, 180.0, "deg", "Follow angle from the target's "
             "course, clockwise (0 front, 90 right, 180 behind)"),
    ParamDef("FLW_TGT_RS", _F, 0.1, 0.0, 1.0, "", "Responsiveness to the target's moves "
             "(0 immediate, 1 very smooth)"),
    ParamDef("FLW_TGT_ALT_M", _I, 0, 0, 2, "", "Follow altitude: 0 constant above home, "
             "1 terrain (as 0 here), 2 3D tracking of the target"),
    ParamDef("FLW_TGT_MAX_VEL", _F, 5.0, 0.0, 20.0, "m/s", "Speed at which the follow angle "
             "turns about the target"),
)
