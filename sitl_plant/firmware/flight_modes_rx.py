"""The receiver's part of the manual modes, orbit, follow-me and the data-link failsafe:
MANUAL_CONTROL, RC_CHANNELS_OVERRIDE, FOLLOW_TARGET, a ground station's HEARTBEAT and
MAV_CMD_DO_ORBIT, as PX4's src/modules/mavlink/mavlink_receiver.cpp takes them
(handle_message_manual_control, handle_message_rc_channels_override,
handle_message_follow_target, handle_message_heartbeat) and commander's DO_ORBIT. Registered
into the receiver's dispatch tables by ``register``; the vehicle side is
sitl_plant/flight_mode_actions.py."""
from __future__ import annotations

import math
from types import MethodType

from pymavlink.dialects.v20 import common as mavlink

from sitl_plant.firmware import manual_control as MC
from sitl_plant.firmware.mavlink_receiver import Rejected


def register(rx) -> None:
    """Bind the handlers below to the receiver rx (each a method of it, as its own)."""
    rx.by_type.update({"MANUAL_CONTROL": MethodType(manual_control, rx),
                       "RC_CHANNELS_OVERRIDE": MethodType(rc_override, rx),
                       "FOLLOW_TARGET": MethodType(follow_target, rx),
                       "HEARTBEAT": MethodType(heartbeat, rx)})
    rx.commands[mavlink.MAV_CMD_DO_ORBIT] = MethodType(cmd_do_orbit, rx)


def manual_control(rx, msg, link) -> None:
    p = rx.p
    if msg.target not in (0, p.sysid):
        return
    try:
        inp = MC.from_manual_control(msg.x, msg.y, msg.z, msg.r, msg.buttons)
    except ValueError as exc:
        raise Rejected(str(exc)) from None
    if MC.accepts(MC.SOURCE_MAVLINK, int(p.params["COM_RC_IN_MODE"])):
        p.manual_control(inp)


def rc_override(rx, msg, link) -> None:
    p = rx.p
    if msg.target_system not in (0, p.sysid):
        return
    values = [getattr(msg, f"chan{i}_raw", 0) for i in range(1, 19)]
    try:
        taken = p.rc.override(values)
    except ValueError as exc:
        raise Rejected(str(exc)) from None
    if taken and MC.accepts(MC.SOURCE_RC, int(p.params["COM_RC_IN_MODE"])):
        p.manual_control(p.rc.sticks(p.params))


def follow_target(rx, msg, link) -> None:
    p = rx.p
    lat, lon, alt = msg.lat * 1e-7, msg.lon * 1e-7, msg.alt
    vel = tuple(msg.vel)
    if not (abs(lat) <= 90 and abs(lon) <= 180 and math.isfinite(alt)):
        raise Rejected(f"target position {lat}, {lon}, {alt} invalid")
    has_vel = bool(msg.est_capabilities & 2) and all(math.isfinite(v) for v in vel)
    p.follow_target_report(lat, lon, alt, vel if has_vel else None)


def heartbeat(rx, msg, link) -> None:
    if msg.type == mavlink.MAV_TYPE_GCS:
        rx.p.gcs_heartbeat_us = rx.p.sim_us


def cmd_do_orbit(rx, prm, msg, link):
    # radius, velocity, yaw behaviour, orbits (unused), lat / x, lon / y, alt / z
    return rx.p.do_orbit(prm[0], prm[1], prm[2], prm[4], prm[5], prm[6])
