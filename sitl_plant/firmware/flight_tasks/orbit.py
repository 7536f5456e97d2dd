"""PX4's orbit (MAV_CMD_DO_ORBIT, src/modules/flight_mode_manager/tasks/Orbit/FlightTaskOrbit.cpp):
fly to the circle, then round it at the tangential speed, one yaw behaviour of
ORBIT_YAW_BEHAVIOUR. Pure.

Command (PX4 FlightTaskOrbit::applyCommandParameters): param1 radius (m; > 0 clockwise seen from
above, < 0 counter-clockwise; NaN keeps the current one), param2 tangential speed (m/s; NaN
keeps), param3 yaw behaviour (NaN keeps), centre and altitude (NaN keeps: the vehicle's position
when starting, else the current centre). Entered as a mode (DO_SET_MODE 3/1) it starts as
FlightTaskOrbit::activate does: centred where the vehicle is, radius 1 m, 1 m/s. The radius is kept in 1 m .. MC_ORBIT_RAD_MAX and the
speed below MPC_XY_VEL_MAX and sqrt(MPC_ACC_HOR * radius) (the centripetal acceleration).

Away from the circle (more than APPROACH_M off it) the vehicle first flies straight to its
nearest point at MPC_XY_CRUISE (FlightTaskOrbit::_generate_circle_approach_setpoints) and
settles there; on it,
the setpoint runs round the circle (position, tangential velocity and centripetal acceleration
feed-forward), the speed ramped up at half MPC_ACC_HOR.
"""
from __future__ import annotations

import math
from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from mavcore.model.rotation import yaw_of
from mavcore.model.state import Vec3, VehicleState
from sitl_plant.firmware.setpoints import NAN, TrajectorySetpoint

RADIUS_MIN_M = 1.0
DEFAULT_RADIUS_M = 1.0       # FlightTaskOrbit::activate: radius _radius_min, 1 m/s, centre here
DEFAULT_SPEED_M_S = 1.0      # FlightTaskOrbit's initial _orbit_velocity
APPROACH_M = 1.0          # on the circle: this close to it ...
SETTLED_M_S = 0.5         # ... and this slow (the approach's overshoot over)
YAW_BEHAVIOURS = (mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TO_CIRCLE_CENTER,
                  mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_INITIAL_HEADING,
                  mavlink.ORBIT_YAW_BEHAVIOUR_UNCONTROLLED,
                  mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TANGENT_TO_CIRCLE,
                  mavlink.ORBIT_YAW_BEHAVIOUR_RC_CONTROLLED)


class Orbit:
    def __init__(self, params):
        self.params = params
        self.center_ne: tuple[float, float] = (0.0, 0.0)
        self.down_m = 0.0
        self.radius_m = DEFAULT_RADIUS_M      # signed: > 0 clockwise
        self.speed_m_s = DEFAULT_SPEED_M_S
        self.yaw_behaviour = mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TO_CIRCLE_CENTER
        self.initial_yaw = 0.0
        self.active = False
        self.on_circle = False
        self._angle = 0.0
        self._speed_now = 0.0
        self._yaw_sp = 0.0

    def command(self, radius: float, speed: float, yaw_behaviour: float,
                center_ne: tuple[float, float] | None, down_m: float | None,
                state: VehicleState) -> str:
        """Take a DO_ORBIT's values (None / NaN: keep); '' if accepted, else the reason."""
        p = self.params
        if math.isfinite(yaw_behaviour) and int(yaw_behaviour) not in YAW_BEHAVIOURS:
            return f"yaw behaviour {yaw_behaviour:g} is not an ORBIT_YAW_BEHAVIOUR"
        if math.isfinite(radius):
            if not RADIUS_MIN_M <= abs(radius) <= p["MC_ORBIT_RAD_MAX"]:
                return (f"radius {radius:g} m outside {RADIUS_MIN_M:g}.."
                        f"{p['MC_ORBIT_RAD_MAX']:g} m (MC_ORBIT_RAD_MAX)")
            self.radius_m = radius
        if math.isfinite(speed):
            self.speed_m_s = abs(speed)
        if math.isfinite(yaw_behaviour):
            self.yaw_behaviour = int(yaw_behaviour)
        pos = state.pos_ned_m
        if not self.active:
            self.center_ne, self.down_m = (pos[0], pos[1]), pos[2]
            self.initial_yaw = self._yaw_sp = yaw_of(state.q_wxyz)
            self.on_circle = False
            self._speed_now = 0.0
        if center_ne is not None:
            self.center_ne = center_ne
            self.on_circle = False
        if down_m is not None:
            self.down_m = down_m
        self.active = True
        return ""

    def stop(self) -> None:
        self.active = False
        self.on_circle = False

    @property
    def max_speed_m_s(self) -> float:
        p = self.params
        return min(p["MPC_XY_VEL_MAX"], math.sqrt(p["MPC_ACC_HOR"] * abs(self.radius_m)))

    def setpoint(self, state: VehicleState, dt_s: float,
                 toward: Callable[[Vec3, float, float, Vec3], TrajectorySetpoint],
                 yaw_stick_rate: float = 0.0) -> TrajectorySetpoint:
        p = self.params
        pos = state.pos_ned_m
        cn, ce = self.center_ne
        r = abs(self.radius_m)
        dn, de = pos[0] - cn, pos[1] - ce
        dist = math.hypot(dn, de)
        if not self.on_circle:
            if dist < 1e-6:
                dn, de, dist = 1.0, 0.0, 1.0
            target = (cn + dn / dist * r, ce + de / dist * r, self.down_m)
            v = state.vel_ned_m_s
            if math.dist(target, pos) < APPROACH_M and math.hypot(v[0], v[1]) < SETTLED_M_S:
                self.on_circle = True
                self._angle = math.atan2(de, dn)
                self._speed_now = 0.0
            else:
                sp = toward(target, p["MPC_XY_CRUISE"], dt_s, pos)
                return sp._replace(yaw_rad=self._yaw(pos, (0.0, 0.0), dt_s, yaw_stick_rate),
                                   yawspeed_rad_s=NAN)
        v = min(self.speed_m_s, self.max_speed_m_s)
        self._speed_now = min(v, self._speed_now + 0.5 * p["MPC_ACC_HOR"] * dt_s)
        w = math.copysign(self._speed_now / r, self.radius_m)
        self._angle = math.remainder(self._angle + w * dt_s, math.tau)
        ca, sa = math.cos(self._angle), math.sin(self._angle)
        vel = (-sa * r * w, ca * r * w)
        # the centripetal acceleration, scaled by 1 + MPC_XY_VEL_D_ACC: the velocity loop's D
        # term acts on the measured acceleration and would take that share of it back
        a = r * w * w * (1.0 + p.values.get("MPC_XY_VEL_D_ACC", 0.0))
        acc = (-ca * a, -sa * a)
        yaw = self._yaw(pos, vel, dt_s, yaw_stick_rate)
        return TrajectorySetpoint((cn + ca * r, ce + sa * r, self.down_m), (vel[0], vel[1], 0.0),
                                  (acc[0], acc[1], NAN), yaw, NAN)

    def _yaw(self, pos: Vec3, vel, dt_s: float, stick_rate: float) -> float:
        b = self.yaw_behaviour
        cn, ce = self.center_ne
        if b == mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TO_CIRCLE_CENTER:
            if math.hypot(cn - pos[0], ce - pos[1]) > 0.5:
                self._yaw_sp = math.atan2(ce - pos[1], cn - pos[0])
        elif b == mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_INITIAL_HEADING:
            self._yaw_sp = self.initial_yaw
        elif b == mavlink.ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TANGENT_TO_CIRCLE:
            if math.hypot(*vel) > 0.1:
                self._yaw_sp = math.atan2(vel[1], vel[0])
        elif b == mavlink.ORBIT_YAW_BEHAVIOUR_RC_CONTROLLED:
            self._yaw_sp = math.remainder(self._yaw_sp + stick_rate * dt_s, math.tau)
        # UNCONTROLLED: the heading the vehicle had when the behaviour was chosen
        return self._yaw_sp
