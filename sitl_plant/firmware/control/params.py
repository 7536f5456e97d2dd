"""Parameters of the onboard control cascade, declared once (PX4 names, defaults and ranges).

Defaults and ranges are PX4's (`mc_rate_control_params.yaml`, `mc_att_control_params.yaml`,
`multicopter_position_control_*_params.yaml`, `sensors` IMU_DGYRO_CUTOFF) for the default x500
airframe, except where a line says otherwise. Angles and rates are in degrees as in PX4; the
conversion to radians happens once, in cascade.gains_from_params. Per-airframe values go into
the `[params]` table of mavcore/model/airframes/<name>.toml (like PX4 airframe scripts'
`param set-default`); control/tuning.py derives suggestions from an airframe's physics.
"""
from __future__ import annotations

from typing import Mapping

from mavcore.params.definitions import ParamDef


def _r(name: str, default: float, lo: float, hi: float, unit: str, text: str) -> ParamDef:
    return ParamDef(name, "REAL32", default, lo, hi, unit, text)


_RATE_AXES = (("ROLL", "RR", "Roll"), ("PITCH", "PR", "Pitch"), ("YAW", "YR", "Yaw"))
_RATE_P = {"ROLL": 0.15, "PITCH": 0.15, "YAW": 0.2}
_RATE_I = {"ROLL": 0.2, "PITCH": 0.2, "YAW": 0.1}
_RATE_D = {"ROLL": 0.003, "PITCH": 0.003, "YAW": 0.0}


def _rate_params() -> tuple[ParamDef, ...]:
    """Rate-loop gains. Defaults are PX4's; the upper bounds are wider than PX4's (P <= 0.5/0.6,
    D <= 0.01) because a normalised torque unit here is the airframe's own max torque, so the
    same loop gain needs P ~ inertia / max torque (tuning.py): seed000 needs P ~ 1.8."""
    out: list[ParamDef] = []
    for axis, short, label in _RATE_AXES:
        out += [
            _r(f"MC_{axis}RATE_P", _RATE_P[axis], 0.0 if axis == "YAW" else 0.01, 5.0, "",
               f"{label} rate P gain: normalised torque per rad/s of rate error"),
            _r(f"MC_{axis}RATE_I", _RATE_I[axis], 0.0, 20.0, "",
               f"{label} rate I gain: normalised torque per rad of integrated rate error"),
            _r(f"MC_{short}_INT_LIM", 0.3, 0.0, 1.0, "norm",
               f"{label} rate integrator limit (normalised torque)"),
            _r(f"MC_{axis}RATE_D", _RATE_D[axis], 0.0, 0.5, "",
               f"{label} rate D gain: normalised torque per rad/s^2 (on the measurement)"),
            _r(f"MC_{axis}RATE_FF", 0.0, 0.0, 1.0, "",
               f"{label} rate feed-forward: normalised torque per rad/s of rate setpoint"),
            _r(f"MC_{axis}RATE_K", 1.0, 0.01, 5.0, "",
               f"{label} rate controller gain: scales P, I and D (K=1: parallel form)"),
        ]
    return tuple(out)


CONTROL_PARAMS: tuple[ParamDef, ...] = _rate_params() + (
    _r("IMU_DGYRO_CUTOFF", 30.0, 0.0, 1000.0, "Hz",
       "Low-pass cutoff of the rate derivative used by the rate D term (0 = unfiltered)"),
    # Attitude (mc_att_control). PX4 main carries MC_ROLL_P = MC_PITCH_P = 6.5.
    _r("MC_ROLL_P", 6.5, 0.0, 12.0, "", "Roll P gain: rad/s of rate setpoint per rad of error"),
    _r("MC_PITCH_P", 6.5, 0.0, 12.0, "", "Pitch P gain: rad/s of rate setpoint per rad of error"),
    _r("MC_YAW_P", 2.8, 0.0, 5.0, "", "Yaw P gain: rad/s of rate setpoint per rad of error"),
    _r("MC_YAW_WEIGHT", 0.4, 0.0, 1.0, "",
       "Yaw weight: fraction [0,1] de-prioritising yaw against roll and pitch"),
    _r("MC_ROLLRATE_MAX", 220.0, 0.0, 1800.0, "deg/s", "Max roll rate setpoint"),
    _r("MC_PITCHRATE_MAX", 220.0, 0.0, 1800.0, "deg/s", "Max pitch rate setpoint"),
    _r("MC_YAWRATE_MAX", 200.0, 0.0, 1800.0, "deg/s", "Max yaw rate setpoint"),
    # Position and velocity (mc_pos_control).
    _r("MPC_XY_P", 0.95, 0.0, 2.0, "1/s", "Horizontal position P: m/s per m of error"),
    _r("MPC_Z_P", 1.0, 0.1, 1.5, "1/s", "Vertical position P: m/s per m of error"),
    _r("MPC_XY_VEL_P_ACC", 1.8, 1.2, 5.0, "1/s",
       "Horizontal velocity P: m/s^2 per m/s of error"),
    _r("MPC_XY_VEL_I_ACC", 0.4, 0.0, 60.0, "1/s^2",
       "Horizontal velocity I: m/s^2 per m of integrated velocity error"),
    _r("MPC_XY_VEL_D_ACC", 0.2, 0.1, 2.0, "",
       "Horizontal velocity D: m/s^2 per m/s^2 of velocity derivative"),
    _r("MPC_Z_VEL_P_ACC", 4.0, 2.0, 15.0, "1/s", "Vertical velocity P: m/s^2 per m/s of error"),
    _r("MPC_Z_VEL_I_ACC", 2.0, 0.2, 3.0, "1/s^2",
       "Vertical velocity I: m/s^2 per m of integrated velocity error"),
    _r("MPC_Z_VEL_D_ACC", 0.0, 0.0, 2.0, "",
       "Vertical velocity D: m/s^2 per m/s^2 of velocity derivative"),
    _r("MPC_XY_VEL_MAX", 12.0, 0.0, 20.0, "m/s", "Maximum horizontal velocity setpoint"),
    _r("MPC_Z_VEL_MAX_UP", 3.0, 0.5, 8.0, "m/s", "Maximum ascent velocity setpoint"),
    _r("MPC_Z_VEL_MAX_DN", 1.5, 0.5, 4.0, "m/s", "Maximum descent velocity setpoint"),
    _r("MPC_TILTMAX_AIR", 45.0, 20.0, 89.0, "deg", "Maximum tilt angle in air"),
    # PX4's generic default is 0.5; its gz x500 airframe sets 0.60. Airframes here set their
    # own value from physics (hover_throttle) in [params].
    _r("MPC_THR_HOVER", 0.5, 0.1, 0.8, "norm", "Hover thrust (normalised collective)"),
    _r("MPC_THR_MIN", 0.12, 0.05, 0.5, "norm", "Minimum collective thrust in the air"),
    _r("MPC_THR_MAX", 1.0, 0.0, 1.0, "norm", "Maximum collective thrust"),
    _r("MPC_THR_XY_MARG", 0.3, 0.0, 0.5, "norm",
       "Horizontal thrust margin kept when vertical thrust is prioritised"),
    # PX4 dropped MPC_VELD_LP (the estimator now provides the acceleration); here the firmware
    # differentiates the velocity itself, with PX4's former default cutoff.
    _r("MPC_VELD_LP", 5.0, 0.0, 10.0, "Hz",
       "Low-pass cutoff of the velocity derivative used by the velocity D term"),
    # Not a PX4 name: PX4 sets the armed idle through DSHOT_MIN / PWM_MAIN_MINn.
    _r("MOT_IDLE", 0.05, 0.0, 0.3, "norm",
       "Armed idle: minimum motor command while armed (fraction of full command)"),
)

CONTROL_PARAM_NAMES: frozenset[str] = frozenset(p.name for p in CONTROL_PARAMS)


def default_values() -> dict[str, float]:
    """Name -> PX4 default of every control parameter."""
    return {p.name: float(p.default) for p in CONTROL_PARAMS}


def resolve(values: Mapping[str, float]) -> dict[str, float]:
    """Defaults overlaid with the control parameters found in values (others are ignored:
    the firmware passes its whole parameter table)."""
    out = default_values()
    for name in CONTROL_PARAM_NAMES.intersection(values):
        out[name] = float(values[name])
    return out
