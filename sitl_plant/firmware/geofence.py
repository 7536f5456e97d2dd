"""The geofence, as PX4's navigator checks it (src/modules/navigator/geofence.cpp,
geofence_params.c): the uploaded fence (polygons and circles, inclusion and exclusion) plus
GF_MAX_HOR_DIST from home and GF_MAX_VER_DIST above home (0 disables each).

The vehicle is inside when it is in at least one inclusion fence (if there are any) and in no
exclusion fence, as ``Geofence::checkPolygons``; fence altitudes are not used, as PX4's. On the
transition into a breach, while armed and in the air, GF_ACTION acts: 0 none, 1 warning
(STATUSTEXT only), 2 Hold, 3 Return, 4 Terminate, 5 Land; each breach says what it was in a
STATUSTEXT. Pure: ``check`` returns what to do, the plant applies it.
"""
from __future__ import annotations

import math
from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from mavcore.model.state import Vec3
from mavcore.params.store import ParamStore
from sitl_plant.firmware.mission_store import FENCE, POLYGON_COMMANDS, MissionStore

ACTIONS = {0: "none", 1: "warning", 2: "hold", 3: "return", 4: "terminate", 5: "land"}


def inside_polygon(ne: tuple[float, float], vertices: list[tuple[float, float]]) -> bool:
    """Ray casting (PX4 geofence.cpp insidePolygon)."""
    x, y = ne
    inside = False
    j = len(vertices) - 1
    for i in range(len(vertices)):
        (xi, yi), (xj, yj) = vertices[i], vertices[j]
        if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi) + xi:
            inside = not inside
        j = i
    return inside


class Geofence:
    def __init__(self, params: ParamStore, store: MissionStore,
                 to_local: Callable[[float, float, float], Vec3]):
        self.params = params
        self.store = store
        self.to_local = to_local
        self._version = -1
        self.polygons: list[tuple[bool, list[tuple[float, float]]]] = []   # (inclusion, NE)
        self.circles: list[tuple[bool, tuple[float, float], float]] = []
        self.breached = False

    def _reload(self) -> None:
        self._version = self.store.version
        self.polygons, self.circles = [], []
        items = self.store.items[FENCE]
        i = 0
        while i < len(items):
            it = items[i]
            ne = self.to_local(it.lat_deg, it.lon_deg, 0.0)[:2]
            if it.command in POLYGON_COMMANDS:
                n = int(it.param1 + 0.5)
                verts = [self.to_local(v.lat_deg, v.lon_deg, 0.0)[:2] for v in items[i:i + n]]
                self.polygons.append(
                    (it.command == mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, verts))
                i += n
                continue
            if it.command in (mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                              mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION):
                self.circles.append(
                    (it.command == mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, ne, it.param1))
            i += 1

    def violation(self, pos_ned_m: Vec3, home_ned: Vec3) -> str:
        """Why pos_ned_m is outside the fence ("" when inside)."""
        if self._version != self.store.version:
            self._reload()
        p = self.params
        hor = math.hypot(pos_ned_m[0] - home_ned[0], pos_ned_m[1] - home_ned[1])
        if p["GF_MAX_HOR_DIST"] > 0 and hor > p["GF_MAX_HOR_DIST"]:
            return f"max distance {p['GF_MAX_HOR_DIST']:g} m"
        if p["GF_MAX_VER_DIST"] > 0 and home_ned[2] - pos_ned_m[2] > p["GF_MAX_VER_DIST"]:
            return f"max altitude {p['GF_MAX_VER_DIST']:g} m"
        ne = (pos_ned_m[0], pos_ned_m[1])
        has_inclusion = in_inclusion = False
        for inclusion, verts in self.polygons:
            inside = inside_polygon(ne, verts)
            if inclusion:
                has_inclusion, in_inclusion = True, in_inclusion or inside
            elif inside:
                return "exclusion polygon"
        for inclusion, centre, radius in self.circles:
            inside = math.hypot(ne[0] - centre[0], ne[1] - centre[1]) <= radius
            if inclusion:
                has_inclusion, in_inclusion = True, in_inclusion or inside
            elif inside:
                return "exclusion circle"
        if has_inclusion and not in_inclusion:
            return "outside the inclusion fence"
        return ""

    def check(self, pos_ned_m: Vec3, home_ned: Vec3, flying: bool) -> tuple[str, str] | None:
        """(action, reason) on the transition into a breach while flying, else None."""
        if not flying:
            self.breached = False
            return None
        reason = self.violation(pos_ned_m, home_ned)
        if not reason:
            self.breached = False
            return None
        if self.breached:
            return None
        self.breached = True
        return ACTIONS.get(int(self.params["GF_ACTION"]), "hold"), reason
