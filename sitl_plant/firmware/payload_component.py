"""The cable-suspended payload as a MAVLink component of the vehicle (seed 004).

A vehicle flown with a payload (a scenario's ``[payload]`` table) has a second component in its
system, mavcore.wire.PAYLOAD_COMPID (MAV_COMP_ID_WINCH, 169), that sends the payload's state as
a standard ODOMETRY (docs/architecture.md, "The payload on the wire"):

- time_usec: the same sim stamp as the vehicle's ODOMETRY of that instant;
- frame_id = child_frame_id = MAV_FRAME_LOCAL_NED: position and velocity of the point mass in
  NED (a point mass has no body frame);
- q: the cable frame (mavcore/model/payload.py: roll phi_L, pitch theta_L, yaw 0), whose down
  axis is the cable from the attach point to the payload; rollspeed, pitchspeed: the swing
  rates d phi_L / dt, d theta_L / dt (rad/s), yawspeed 0;
- covariances unknown (NaN first), quality 100: it is the simulation's truth (no payload sensor
  is simulated).

When it is sent: in lockstep, every period, just before the vehicle's ODOMETRY of the same stamp
(so a peer has both when the vehicle's arrives); otherwise only when asked, as any component
streams: MAV_CMD_SET_MESSAGE_INTERVAL (ODOMETRY) or MAV_CMD_REQUEST_MESSAGE addressed to
component 169, acked by it. No stream by default: a MAVSDK or QGroundControl session that
subscribes to the vehicle's ODOMETRY never sees the payload's. The component sends no HEARTBEAT
(it is part of the vehicle, not a separate device; the autopilot's heartbeat speaks for the
system). Any other command addressed to it is acked UNSUPPORTED by it. Without a payload there
is no component 169: commands to it are routed like those to any absent component.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink

from mavcore import fastcodec
from mavcore.model import payload as P
from mavcore.model.rotation import cross, rotate_frd_to_ned
from mavcore.wire import PAYLOAD_COMPID

if TYPE_CHECKING:
    from mavcore.link import Link
    from sitl_plant.simulator import Plant

ODOMETRY_ID = mavlink.MAVLINK_MSG_ID_ODOMETRY
_TEMPLATE = fastcodec.odometry_template(mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_LOCAL_NED,
                                        100)


def payload_odometry(p: "Plant") -> fastcodec.OdometryMessage:
    """The payload's ODOMETRY at p.sim_us (module docstring); p must carry a payload."""
    s, pl, params = p.state, p.payload, p.payload_params
    attach_off = rotate_frd_to_ned(s.q_wxyz, params.attach_frd_m)
    attach = tuple(a + b for a, b in zip(s.pos_ned_m, attach_off))
    omega_ned = rotate_frd_to_ned(s.q_wxyz, s.omega_frd_rad_s)
    attach_vel = tuple(a + b for a, b in zip(s.vel_ned_m_s, cross(omega_ned, attach_off)))
    r, d = P.cable_vector(attach, pl.pos_ned_m)
    rel_v = tuple(a - b for a, b in zip(pl.vel_ned_m_s, attach_vel))
    radial = rel_v[0] * r[0] + rel_v[1] * r[1] + rel_v[2] * r[2]
    r_dot = tuple((v - radial * c) / d for v, c in zip(rel_v, r)) if d > 1e-9 else (0.0,) * 3
    phi, theta = P.swing_angles(r)
    phi_dot, theta_dot = P.swing_rates(r, r_dot)
    return fastcodec.OdometryMessage(_TEMPLATE, (p.sim_us, *pl.pos_ned_m,
                                                 *P.cable_quaternion(phi, theta),
                                                 *pl.vel_ned_m_s, phi_dot, theta_dot, 0.0))


class PayloadComponent:
    """Component 169 of the plant's system: its streams per link and its commands."""

    def __init__(self, plant: "Plant"):
        self.p = plant
        self.interval_us: dict[str, int] = {}     # link name -> ODOMETRY interval (sim µs)
        self.next_us: dict[str, int] = {}

    @property
    def present(self) -> bool:
        return self.p.payload is not None

    def send(self, link: "Link") -> None:
        """One payload ODOMETRY on link, from component 169."""
        link.send_as(PAYLOAD_COMPID, payload_odometry(self.p))

    def send_due(self, sim_us: int) -> None:
        """The asked-for streams whose time has come (in sim time, as requested rates are)."""
        for link in self.p.links:
            interval = self.interval_us.get(link.name)
            if interval is not None and sim_us >= self.next_us[link.name]:
                nxt = self.next_us[link.name] + interval
                self.next_us[link.name] = nxt if nxt > sim_us else sim_us + interval
                self.send(link)

    def command(self, msg, link: "Link", command: int, prm: tuple) -> None:
        """A COMMAND_LONG / COMMAND_INT addressed to component 169: acked by it."""
        result = mavlink.MAV_RESULT_UNSUPPORTED
        if command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = self._set_interval(prm, link)
        elif command == mavlink.MAV_CMD_REQUEST_MESSAGE:
            result = mavlink.MAV_RESULT_DENIED
            if _as_int(prm[0]) == ODOMETRY_ID:
                self.send(link)
                result = mavlink.MAV_RESULT_ACCEPTED
        if result != mavlink.MAV_RESULT_ACCEPTED:
            self.p.reject(f"command {command} to the payload component: result {result}")
        link.send_as(PAYLOAD_COMPID, link.mav.command_ack_encode(
            command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))

    def _set_interval(self, prm: tuple, link: "Link") -> int:
        """PX4's set_message_interval semantics (telemetry.StreamSet.set_interval) for its one
        message: < 0 stops, 0 restores the default (off), > 0 sets the interval (>= 1 ms)."""
        if _as_int(prm[0]) != ODOMETRY_ID or prm[1] != prm[1]:   # another message, or NaN
            return mavlink.MAV_RESULT_DENIED
        interval = prm[1]
        if interval <= 1e-5:
            self.interval_us.pop(link.name, None)
        else:
            self.interval_us[link.name] = max(int(interval), 1000)
            self.next_us[link.name] = self.p.sim_us
        return mavlink.MAV_RESULT_ACCEPTED


def _as_int(x: float) -> int:
    return int(x) if x == x and abs(x) < 2**31 else -1
