"""The offboard's side of the payload on the wire (seed 004; docs/architecture.md, "The payload
on the wire"): the payload component's ODOMETRY joined to the vehicle's, and the point a trial
tracks when the law carries a payload.

The plant's payload is component mavcore.wire.PAYLOAD_COMPID (169) of the vehicle's system. In
lockstep its ODOMETRY of each period comes just before the vehicle's, with the same stamp; in
real time the node asks component 169 for it at the control rate, as it asks the autopilot for
the vehicle's. A law that declares PayloadController (offboard/controllers/base.py) gets every
estimate with ``payload`` set; the trial (offboard/trial.py) then tracks the payload: its hold,
approach, settling and metrics are the payload's, and the feedback-only hold law, which flies
the vehicle, is given the reference moved up to where the vehicle is when the payload hangs at
the reference (mavcore.model.payload.vehicle_above).
"""
from __future__ import annotations

from mavcore.fastcodec import OdometryFrame
from mavcore.model.payload import PayloadParams, PayloadState, vehicle_above
from mavcore.model.trajectories import ReferenceSample
from offboard.controllers import VehicleEstimate

# A payload sample older than this many control periods is not joined to the vehicle's (a lost
# datagram in real time; in lockstep the two carry the same stamp).
MAX_AGE_PERIODS = 2


class PayloadFeed:
    """The newest payload ODOMETRY (component 169)."""

    def __init__(self) -> None:
        self.state: PayloadState | None = None
        self.stamp_us = -1

    def on_odometry(self, msg: OdometryFrame) -> None:
        """Position and velocity, both NED (the component's frame_id and child_frame_id)."""
        if msg.time_usec >= self.stamp_us:
            self.state = PayloadState((msg.x, msg.y, msg.z), (msg.vx, msg.vy, msg.vz))
            self.stamp_us = msg.time_usec

    def join(self, est: VehicleEstimate, stamp_us: int, period_us: float) -> VehicleEstimate:
        """est with the payload of stamp_us (or at most MAX_AGE_PERIODS periods older)."""
        if self.state is None or not 0 <= stamp_us - self.stamp_us <= MAX_AGE_PERIODS * period_us:
            return est
        return est._replace(payload=self.state)


def tracked(est: VehicleEstimate) -> VehicleEstimate:
    """The estimate of the point the trial tracks: the payload's position and velocity in
    place of the vehicle's (attitude and rates stay the vehicle's)."""
    pl = est.payload
    return est._replace(pos_ned_m=pl.pos_ned_m, vel_ned_m_s=pl.vel_ned_m_s)


def vehicle_reference(ref: ReferenceSample, model: PayloadParams) -> ReferenceSample:
    """A payload reference moved to where the vehicle flies it (for the vehicle hold law)."""
    return ref._replace(pos_ned_m=vehicle_above(ref.pos_ned_m, model, ref.yaw_rad))
