"""The firmware's control node: routes the active setpoint into the onboard cascade.

As PX4's mc_* modules do for their libraries: it owns parameter -> gain conversion (rebuilt when
a PARAM_SET changes the table) and picks the cascade entry point by setpoint type. None means
"armed but landed": rotors at idle, integrators reset.
"""
from __future__ import annotations

from sitl_plant.firmware.control.cascade import Cascade, gains_from_params
from sitl_plant.firmware.control.params import CONTROL_PARAMS
from mavcore.params.store import ParamStore
from sitl_plant.firmware.setpoints import AttitudeSetpoint, RatesSetpoint, Setpoint, \
    TorqueSetpoint, TrajectorySetpoint
from mavcore.model.state import MotorCommand, VehicleState


class Onboard:
    def __init__(self, airframe, params: ParamStore):
        self.params = params
        self.cascade = Cascade.for_airframe(airframe, params.values)
        self._version = params.version

    @staticmethod
    def param_defs():
        return tuple(CONTROL_PARAMS)

    def reset(self) -> None:
        self.cascade.reset()

    @property
    def attitude_target(self):
        """(q_sp_wxyz, thrust_norm) of the last tick, without building the full status."""
        return self.cascade.attitude_target

    def update(self, sp: Setpoint | None, state: VehicleState, dt_s: float,
               landed: bool = False) -> MotorCommand:
        """Motor commands for the active setpoint; landed freezes the rate integrators."""
        if self._version != self.params.version:
            self.cascade.set_gains(gains_from_params(self.params.values))
            self._version = self.params.version
        c = self.cascade
        if sp is None:
            c.reset()
            idle = c.mixer.idle
            return (idle, idle, idle, idle)
        if isinstance(sp, TrajectorySetpoint):
            return c.update_position(sp.pos_ned_m, sp.vel_ned_m_s, sp.acc_ned_m_s2, sp.yaw_rad,
                                     sp.yawspeed_rad_s, state, dt_s, landed)
        if isinstance(sp, AttitudeSetpoint):
            return c.update_attitude(sp.q_wxyz, sp.thrust_norm, sp.yaw_rate_ff_rad_s, state, dt_s,
                                     landed)
        if isinstance(sp, RatesSetpoint):
            return c.update_rates(sp.rates_frd_rad_s, sp.thrust_norm, state, dt_s, landed)
        if isinstance(sp, TorqueSetpoint):
            return c.update_torque(sp.torque_norm_frd, sp.thrust_norm)
        raise TypeError(f"unknown setpoint {sp!r}")
