"""PX4's follow-me (AUTO.FOLLOW_TARGET: src/modules/flight_mode_manager/tasks/AutoFollowTarget,
the FLW_TGT_* parameters of follow_target_params.c). Pure.

The target is what FOLLOW_TARGET (144) reports: position (lat, lon, alt AMSL) and, when
est_capabilities has bit 1, velocity (NED); without it the velocity comes from the last two
positions. The estimate is smoothed by FLW_TGT_RS (0: each report taken as is, 1: very smooth)
and predicted forward with the velocity between reports.

The vehicle flies FLW_TGT_DST from the target at the follow angle FLW_TGT_FA from the target's
course (clockwise; 180 behind, the course being the direction of its velocity when it moves
faster than COURSE_MIN_SPEED_M_S), FLW_TGT_HT above home (FLW_TGT_ALT_M 0 and 1) or above the
target (2), with the target's velocity as feed-forward, facing the target. A change of course
turns the follow point round the target at most at FLW_TGT_MAX_VEL.

Target lost: no FOLLOW_TARGET for TARGET_TIMEOUT_S. The vehicle then holds where it is (the
mode stays AUTO.FOLLOW_TARGET, as PX4: no failsafe) and follows again when reports come back.
"""
from __future__ import annotations

import math

from mavcore.model.rotation import yaw_of
from mavcore.model.state import Vec3, VehicleState
from sitl_plant.firmware.setpoints import NAN, TrajectorySetpoint

TARGET_TIMEOUT_S = 1.5
COURSE_MIN_SPEED_M_S = 0.5


class FollowTarget:
    def __init__(self, params):
        self.params = params
        self.target_pos: Vec3 | None = None      # NED, m (smoothed)
        self.target_vel: Vec3 = (0.0, 0.0, 0.0)
        self.target_us: int | None = None
        self._raw_prev: tuple[Vec3, int] | None = None
        self.course = 0.0
        self._angle: float | None = None     # the follow point's bearing from the target
        self.hold: Vec3 | None = None
        self.lost_announced = False
        self._yaw = 0.0

    def report(self, pos_ned_m: Vec3, vel_ned_m_s: Vec3 | None, now_us: int) -> None:
        """One FOLLOW_TARGET, converted to the local frame (velocity None: not estimated)."""
        if vel_ned_m_s is None:
            if self._raw_prev is not None and now_us > self._raw_prev[1]:
                (p0, t0), dt = self._raw_prev, (now_us - self._raw_prev[1]) * 1e-6
                vel_ned_m_s = tuple((a - b) / dt for a, b in zip(pos_ned_m, p0))
            else:
                vel_ned_m_s = (0.0, 0.0, 0.0)
        self._raw_prev = (pos_ned_m, now_us)
        k = 1.0 - self.params["FLW_TGT_RS"]
        if self.target_pos is None or self.target_us is None:
            self.target_pos, self.target_vel = pos_ned_m, tuple(vel_ned_m_s)
        else:
            pred = self.predicted(now_us)
            self.target_pos = tuple(p + k * (m - p) for p, m in zip(pred, pos_ned_m))
            self.target_vel = tuple(v + k * (m - v) for v, m in zip(self.target_vel,
                                                                   vel_ned_m_s))
        self.target_us = now_us
        if math.hypot(self.target_vel[0], self.target_vel[1]) > COURSE_MIN_SPEED_M_S:
            self.course = math.atan2(self.target_vel[1], self.target_vel[0])

    def predicted(self, now_us: int) -> Vec3:
        dt = (now_us - self.target_us) * 1e-6
        return tuple(p + v * dt for p, v in zip(self.target_pos, self.target_vel))

    def lost(self, now_us: int) -> bool:
        return self.target_us is None or (now_us - self.target_us) * 1e-6 > TARGET_TIMEOUT_S

    def enter(self, state: VehicleState) -> None:
        self.hold = state.pos_ned_m
        self._yaw = yaw_of(state.q_wxyz)
        self._angle = None
        self.lost_announced = False

    def setpoint(self, state: VehicleState, now_us: int, dt_s: float) -> TrajectorySetpoint:
        p = self.params
        if self.lost(now_us):
            if self.hold is None:
                self.hold = state.pos_ned_m
            return TrajectorySetpoint(self.hold, (0.0, 0.0, 0.0), yaw_rad=self._yaw)
        self.hold = None
        self.lost_announced = False
        tgt = self.predicted(now_us)
        want = self.course + math.radians(p["FLW_TGT_FA"])
        dist = p["FLW_TGT_DST"]
        if self._angle is None:
            self._angle = want
        else:   # turn round the target at most at FLW_TGT_MAX_VEL
            step = p["FLW_TGT_MAX_VEL"] / dist * dt_s
            err = math.remainder(want - self._angle, math.tau)
            self._angle += max(-step, min(step, err))
        down = -p["FLW_TGT_HT"] if p["FLW_TGT_ALT_M"] != 2 else tgt[2] - p["FLW_TGT_HT"]
        pos = (tgt[0] + dist * math.cos(self._angle), tgt[1] + dist * math.sin(self._angle),
               down)
        here = state.pos_ned_m
        if math.hypot(tgt[0] - here[0], tgt[1] - here[1]) > 1.0:
            self._yaw = math.atan2(tgt[1] - here[1], tgt[0] - here[0])
        vz = self.target_vel[2] if p["FLW_TGT_ALT_M"] == 2 else 0.0
        return TrajectorySetpoint(pos, (self.target_vel[0], self.target_vel[1], vz),
                                  yaw_rad=self._yaw, yawspeed_rad_s=NAN)
