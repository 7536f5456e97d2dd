"""QGroundControl .plan documents for the mission tests: every list filled, and one in the
shape of QGroundControl's own test plan."""
from __future__ import annotations

import json
from pathlib import Path

from mavcore.geo import DEFAULT_HOME, Geo

DATA = Path(__file__).parent.parent / "clients" / "data"
GEO = Geo(*DEFAULT_HOME)


def ll(n: float, e: float) -> list[float]:
    lat, lon, _ = GEO.to_global((n, e, 0.0))
    return [lat * 1e-7, lon * 1e-7]


def item(cmd, frame, params, auto=True) -> dict:
    return {"autoContinue": auto, "command": cmd, "doJumpId": 0, "frame": frame,
            "params": params, "type": "SimpleItem"}


def full_plan() -> dict:
    """A .plan with every kind of content: takeoff, waypoints with hold and yaw, a DO_JUMP,
    DO_CHANGE_SPEED, a loiter, RTL; an inclusion polygon, an exclusion circle; two rally
    points."""
    doc = json.loads((DATA / "rally_return.plan").read_text())
    items = [
        item(22, 3, [0, 0, 0, None, 0, 0, 4.5]),
        item(16, 3, [1.5, 0.3, 0, 90, *ll(6, 0), 4.25]),
        item(178, 2, [1, 2.5, -1, 0, 0, 0, 0]),
        item(16, 3, [0, 0, 0, None, *ll(6, 6), 5.1]),
        item(177, 2, [2, 1, 0, 0, 0, 0, 0]),          # jump to doJumpId 2 (seq 1), once
        item(19, 3, [2.0, 0, 0, None, *ll(0, 6), 5.1], auto=False),
        item(20, 2, [0, 0, 0, 0, 0, 0, 0]),
    ]
    for n, it in enumerate(items):
        it["doJumpId"] = n + 1          # as QGroundControl saves them (its sequence numbers)
    doc["mission"]["items"] = items
    doc["geoFence"]["polygons"] = [{"inclusion": True, "polygon": [
        ll(-30, -30), ll(-30, 30), ll(30, 30), ll(30, -30)], "version": 1}]
    doc["geoFence"]["circles"] = [{"circle": {"center": ll(10, 10), "radius": 3.5},
                                   "inclusion": False, "version": 1}]
    doc["rallyPoints"]["points"] = [[*ll(12, 0), 5], [*ll(0, -12), 7.5]]
    return doc


def qgc_shaped_plan() -> dict:
    """A .plan in the shape QGroundControl's own test plan has (QGC
    src/MissionManager/UnitTest/SectionTest.plan: plan version 1, mission version 2 with items
    of the older form, params of 4 and a "coordinate", doJumpIds 1.., a geoFence and
    rallyPoints of version 1, which QGC ignores), here about the plant's home and with a DO_JUMP
    back to the second waypoint. The doJumpIds are not the items' positions (QGC matches them
    by value): 5, 10, 15, ..."""
    def simple(jump_id, cmd, frame, params, coord):
        return {"autoContinue": True, "command": cmd, "coordinate": coord,
                "doJumpId": jump_id, "frame": frame, "params": params, "type": "SimpleItem"}
    return {
        "fileType": "Plan",
        "geoFence": {"polygon": [], "version": 1},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": 15, "firmwareType": 12, "hoverSpeed": 5,
            "items": [
                simple(5, 22, 3, [0, 0, 0, None], [*ll(0, 0), 4]),
                simple(10, 16, 3, [0, 0, 0, None], [*ll(6, 0), 4]),
                simple(15, 16, 3, [0, 0, 0, None], [*ll(6, 6), 4]),
                simple(20, 177, 2, [10, 1, 0, 0], [0, 0, 0]),      # to doJumpId 10, once
                simple(25, 21, 3, [0, 0, 0, None], [*ll(0, 6), 0]),
            ],
            "plannedHomePosition": [*ll(0, 0), 488],
            "vehicleType": 2, "version": 2},
        "rallyPoints": {"points": [], "version": 1},
        "version": 1,
    }
