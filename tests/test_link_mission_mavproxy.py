"""Acceptance: MAVProxy's `wp load` of a QGC WPL 110 file (what its `wp save` writes), then the
mission started from MAVProxy (`arm throttle`, `long MISSION_START`); a pymavlink peer on the
API link checks what the vehicle did: every item reached in order, and where it ended."""
from __future__ import annotations

import math

from mavcore.geo import DEFAULT_HOME, Geo
from helpers.mavproxy import MAVPROXY, MavProxySession

GEO = Geo(*DEFAULT_HOME)


def _line(seq, frame, cmd, p1, lat, lon, alt, current=0):
    return f"{seq}\t{current}\t{frame}\t{cmd}\t{p1}\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t{alt}\t1"


def test_mavproxy_wp_load_then_start_flies_the_items_in_order(sitl_plant_factory, mavlink_peer,
                                                             tmp_path):
    assert MAVPROXY is not None, "mavproxy.py not found: pip install -e '.[test]'"
    plant = sitl_plant_factory(speed_factor=5)
    points = [(6.0, 0.0), (6.0, 6.0)]
    lines = ["QGC WPL 110", _line(0, 3, 22, 0, 0.0, 0.0, 4.0, current=1)]
    for k, (n, e) in enumerate(points, 1):
        lat, lon, _ = GEO.to_global((n, e, 0.0))
        lines.append(_line(k, 3, 16, 0, lat * 1e-7, lon * 1e-7, 4.0))
    lines.append(_line(3, 3, 21, 0, 0.0, 0.0, 0.0))          # land where it is
    wpfile = tmp_path / "square.waypoints"
    wpfile.write_text("\n".join(lines) + "\n")
    api = mavlink_peer(plant.api_url)
    session = MavProxySession(plant.gcs_url, tmp_path)
    try:
        session.expect(r"Detected vehicle 1:1 on link", 20.0)
        session.send(f"wp load {wpfile}")
        session.expect(r"Sent all 4 waypoints", 15.0)
        session.send("arm throttle")
        session.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED", 5.0)
        session.send("long MISSION_START")
        session.expect(r"COMMAND_ACK: MISSION_START: ACCEPTED", 5.0)
        reached = []
        while not reached or reached[-1] != 3:
            msg = api.wait("MISSION_ITEM_REACHED", 30.0,
                           lambda m: not reached or m.seq != reached[-1])
            assert msg is not None, f"items reached so far {reached}"
            reached.append(msg.seq)
            if msg.seq == 2:
                pos = api.wait("LOCAL_POSITION_NED", 2.0)
                assert math.hypot(pos.x - 6.0, pos.y - 6.0) < 3.0, (pos.x, pos.y)
        assert reached == [0, 1, 2, 3]
        landed = api.wait("EXTENDED_SYS_STATE", 10.0, lambda m: m.landed_state == 1)
        assert landed is not None
        pos = api.wait("LOCAL_POSITION_NED", 2.0)
        assert math.hypot(pos.x - 6.0, pos.y - 6.0) < 2.0 and pos.z > -0.3
    finally:
        session.close()
