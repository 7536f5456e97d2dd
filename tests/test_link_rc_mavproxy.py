"""Acceptance: MAVProxy's RC override (`rc 3 1500` and friends: RC_CHANNELS_OVERRIDE at
MAVProxy's override_hz, modules/mavproxy_rc.py) flies the vehicle in Position mode.

As on PX4 SITL, the override counts only once COM_RC_IN_MODE takes RC (0, 2 or 3; SITL's 1 is
the MAVLink joystick only): MAVProxy sets it with `param set`, as an INT32 (it learnt the type
from PARAM_REQUEST_LIST: the vehicle has no @PARAM/param.pck, as PX4 v1.16; docs/logs.md). MAVProxy then
arms in Position mode with the sticks centred, climbs on the throttle, pushes the pitch stick
forward and centres the sticks; a pymavlink peer on the API link records the flight, and the test
checks it climbed, moved forward (along the heading) and stopped when the sticks were centred.
"""
from __future__ import annotations

import math
import struct

from pymavlink.dialects.v20 import common as mavlink

from mavcore.px4_mode import Mode
from helpers.mavproxy import MAVPROXY, MavProxySession


def _int32(param_value: float) -> int:
    return struct.unpack("<i", struct.pack("<f", param_value))[0]     # PX4's bytewise INT32


def test_mavproxy_rc_override_flies_position_mode(sitl_plant_factory, mavlink_peer, tmp_path):
    assert MAVPROXY is not None, "mavproxy.py not found: pip install -e '.[test]'"
    plant = sitl_plant_factory(speed_factor=2)
    api = mavlink_peer(plant.api_url)
    session = MavProxySession(plant.gcs_url, tmp_path)
    try:
        session.expect(r"Detected vehicle 1:1 on link", 20.0)
        session.expect(r"Received \d+ parameters", 30.0)
        # Typed once more if nothing came of it: in about one full-suite run in three the first
        # `param set` right after the parameter download brought no PARAM_VALUE within 10 s and
        # no set reached the plant (cause not found: docs/testing-with-the-plant.md); a user
        # would type it again, and the second must take.
        for _attempt in range(2):
            session.send("param set COM_RC_IN_MODE 2")
            echo = api.wait("PARAM_VALUE", 10.0, lambda m: m.param_id == "COM_RC_IN_MODE")
            if echo is not None:
                break
        assert echo is not None, "COM_RC_IN_MODE not set: " + "\n".join(session.seen[-20:])
        assert (echo.param_type, _int32(echo.param_value)) == (mavlink.MAV_PARAM_TYPE_INT32, 2)
        # RC loss after COM_RC_LOSS_T without an override: MAVProxy's 10 Hz, at twice real time
        # on a loaded machine, may miss 0.5 s; a REAL32 set, as PX4 takes it.
        session.send("param set COM_RC_LOSS_T 3")
        echo = api.wait("PARAM_VALUE", 10.0, lambda m: m.param_id == "COM_RC_LOSS_T")
        assert echo is not None and echo.param_value == 3.0
        assert not [line for line in session.seen if "Failed to set" in line]

        for ch in (1, 2, 3, 4):                       # centred sticks (throttle centre: hold)
            session.send(f"rc {ch} 1500")
        session.send("long DO_SET_MODE 1 3 0")        # POSCTL
        session.expect(r"COMMAND_ACK: DO_SET_MODE: ACCEPTED", 5.0)
        session.send("arm throttle")
        session.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED", 5.0)

        session.send("rc 3 1800")                     # throttle up: climb
        up = api.wait("LOCAL_POSITION_NED", 20.0, lambda m: m.z < -4.0)
        assert up is not None, "no climb to 4 m on the throttle"
        session.send("rc 3 1500")
        hover = api.wait("LOCAL_POSITION_NED", 10.0,
                         lambda m: abs(m.vz) < 0.2 and math.hypot(m.vx, m.vy) < 0.2)
        assert hover is not None, "no hover with the sticks centred"
        yaw = api.wait("ATTITUDE", 2.0).yaw
        start = api.wait("LOCAL_POSITION_NED", 2.0)

        session.send("rc 2 1800")                     # pitch forward
        api.collect(3.0)
        moved = api.wait("LOCAL_POSITION_NED", 2.0)
        session.send("rc 2 1500")                     # centred: brake and hold
        stopped = api.wait("LOCAL_POSITION_NED", 15.0,
                           lambda m: math.hypot(m.vx, m.vy) < 0.2)
        assert stopped is not None, "did not stop with the sticks centred"
        later = api.collect(1.0)
        mode = api.wait("HEARTBEAT", 2.0)
    finally:
        session.close()

    dn, de = moved.x - start.x, moved.y - start.y
    along = dn * math.cos(yaw) + de * math.sin(yaw)
    across = -dn * math.sin(yaw) + de * math.cos(yaw)
    assert along > 3.0, f"moved {along:.2f} m forward in 3 s of pitch stick"
    assert abs(across) < 0.3 * along, f"{across:.2f} m sideways"
    assert abs(moved.z - start.z) < 0.7, "altitude not held with the throttle centred"
    held = [m for m in later if m.get_type() == "LOCAL_POSITION_NED"]
    assert held and max(math.hypot(m.x - stopped.x, m.y - stopped.y) for m in held) < 0.5
    assert Mode.from_custom_mode(mode.custom_mode) is Mode.POSCTL, "left Position mode"
