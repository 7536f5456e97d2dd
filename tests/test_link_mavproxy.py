"""Acceptance: MAVProxy, as a ground station on the plant's GCS link, sees a PX4 vehicle.

MAVProxy (with pymavlink) decodes mode and armed state from HEARTBEAT (pymavlink mavutil.py
interpret_px4_mode, bit 128), arms with COMMAND_LONG 400 and changes mode with DO_SET_MODE.
`mode NAME` is not used: with pymavlink 2.4.50 it raises struct.error before sending anything
(MAVProxy modules/mavproxy_mode.py hands pymavlink's px4_map tuple to set_mode_px4), so
`long DO_SET_MODE` is (modules/mavproxy_cmdlong.py).
MAVProxy runs interactively on a stdin pipe in a temporary directory (it writes logs and state).
"""
from __future__ import annotations

import pytest

from helpers.mavproxy import MAVPROXY, MavProxySession

@pytest.fixture
def mavproxy(sitl_plant, tmp_path):
    # MAVProxy is a declared test dependency: missing, it is a broken install, not a skip.
    assert MAVPROXY is not None, "mavproxy.py not found: pip install -e '.[test]'"
    session = MavProxySession(sitl_plant.gcs_url, tmp_path)
    yield session
    session.close()


def test_mavproxy_connects_shows_mode_and_arms(mavproxy):
    mavproxy.expect(r"Detected vehicle 1:1 on link", 20.0)
    assert mavproxy.expect(r"Mode (\w+)", 10.0).group(1) == "LOITER"   # boot mode AUTO_LOITER

    mavproxy.send("long DO_SET_MODE 1 3 0")                            # POSCTL, disarmed: allowed
    mavproxy.expect(r"COMMAND_ACK: DO_SET_MODE: ACCEPTED", 5.0)
    assert mavproxy.expect(r"Mode (\w+)", 5.0).group(1) == "POSCTL"
    mavproxy.send("long DO_SET_MODE 1 4 3")                            # back to Hold
    assert mavproxy.expect(r"Mode (\w+)", 5.0).group(1) == "LOITER"

    mavproxy.send("arm throttle")
    mavproxy.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED", 5.0)
    mavproxy.expect(r"(?:^|\s)ARMED$", 5.0)  # HEARTBEAT base_mode 128
    mavproxy.send("disarm")                                            # on the ground: allowed
    mavproxy.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED", 5.0)
    mavproxy.expect(r"(?:^|\s)DISARMED$", 5.0)
