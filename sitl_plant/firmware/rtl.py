"""Where and how RTL returns, as PX4's navigator plans it (rtl.cpp, rtl_direct.cpp,
rtl_direct_mission_land.cpp, rtl_mission_fast.cpp, rtl_mission_fast_reverse.cpp,
rtl_params.yaml): the plan for every RTL_TYPE (home, rally points, the mission landing after
DO_LAND_START, the mission forward or in reverse) and the return altitude (RTL_CONE_ANG).
Pure: the navigator flies the plan (sitl_plant/firmware/navigator.py); docs/missions.md maps
each type to PX4."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from mavcore.model.state import Vec3
from mavcore.params.store import ParamStore
from sitl_plant.firmware.mission_store import MISSION, RALLY, Item, MissionStore


# PX4 item_contains_position (mission_block.cpp): the items RTL's mission paths fly through
_POSITION_ITEMS = frozenset((
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM,
    mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_LOITER_TO_ALT,
    mavlink.MAV_CMD_NAV_VTOL_TAKEOFF, mavlink.MAV_CMD_NAV_VTOL_LAND,
    mavlink.MAV_CMD_CONDITION_GATE))
_LANDS = (mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_VTOL_LAND)
MIN_DIST_THRESHOLD_M = 2.0       # rtl.cpp: a destination must be this much closer to win
NEAR_HOME_M = 10.0               # mission_route kLandApproachAssociationDistanceM


@dataclass(frozen=True)
class RtlPlan:
    """What RTL flies (PX4 rtl.cpp ``setRtlTypeAndDestination``): kind is "direct" (to a
    destination: home, a rally point, here), "mission_land" (direct to the mission's landing
    sequence, then along it), "mission_fast" (the mission forward to its landing) or
    "mission_reverse" (the mission backwards, then home). climb_down: the altitude (NED down)
    to climb to first where the vehicle is, or None; path: the points flown in turn, where the
    last one is the landing point (descend there)."""

    kind: str
    climb_down: float | None
    path: tuple[Vec3, ...]
    rtl_type: int
    safe_point: int = -1


def land_indices(items: list[Item]) -> tuple[int, int]:
    """(land_start_index, land_index) as PX4's mission upload marks them (mavlink_mission.cpp):
    the first DO_LAND_START (else the first land item), and the first land item; -1 if none."""
    start = land = -1
    for seq, it in enumerate(items):
        if it.command == mavlink.MAV_CMD_DO_LAND_START and start < 0:
            start = seq
        if it.command in _LANDS and land < 0:
            land = seq
            start = land if start < 0 else start
    return start, land


def return_altitude_down(params: ParamStore, dest: Vec3, pos: Vec3) -> float:
    """The RTL altitude (NED down), rtl.cpp ``computeReturnAltitude`` for a multicopter: with
    RTL_CONE_ANG > 0 the altitude within RTL_MIN_DIST of the destination comes from the cone,
    at least 2 NAV_ACC_RAD above it outside the acceptance radius; never below where the
    vehicle is nor above RTL_RETURN_ALT over the destination."""
    cone, acc = params["RTL_CONE_ANG"], params["NAV_ACC_RAD"]
    dest_alt, cur_alt = -dest[2], -pos[2]
    max_alt = dest_alt + params["RTL_RETURN_ALT"]
    if cone <= 0:
        return -max(cur_alt, max_alt)
    dist = math.hypot(dest[0] - pos[0], dest[1] - pos[1])
    alt = max_alt
    if dist <= acc:
        alt = dest_alt + 2.0 * dist
    else:
        if dist <= params["RTL_MIN_DIST"]:
            half = math.radians(min(max(float(cone), 1.0), 89.0))
            alt = min(dist / math.tan(half) + dest_alt, alt)
        alt = max(alt, dest_alt + 2.0 * acc)
    return -(cur_alt if alt < cur_alt else min(alt, max_alt))   # math::constrain's order


class _RtlContext:
    """The mission, rally points and home as RTL reads them, in local NED."""

    def __init__(self, store: MissionStore, to_local, home_ned: Vec3, home_alt_m: float,
                 pos: Vec3):
        self.items = store.items[MISSION]
        self.rally = store.items[RALLY]
        self.to_local, self.home, self.home_alt_m, self.pos = to_local, home_ned, home_alt_m, pos

    def point(self, it: Item) -> Vec3 | None:
        if it.x == 0 and it.y == 0:
            return None          # "here" (QGC's takeoff and land items): no point of its own
        return self.to_local(it.lat_deg, it.lon_deg,
                             it.z + (self.home_alt_m if it.relative_alt else 0.0))

    def positions(self, indices) -> list[Vec3]:
        out = [self.point(self.items[i]) for i in indices
               if self.items[i].command in _POSITION_ITEMS]
        return [q for q in out if q is not None]

    def land_point(self, before, land: int) -> Vec3:
        """The land item's point; a land item without one lands where the path before ends."""
        q = self.point(self.items[land])
        if q is None:
            prev = self.positions(before)
            q = prev[-1] if prev else self.pos
        return q

    def closest_position_item(self) -> int:
        """mission_base.cpp ``setMissionToClosestItem``: the position item nearest in 3D."""
        best, best_d = -1, math.inf
        for it in self.items:
            q = self.point(it) if it.command in _POSITION_ITEMS else None
            if q is not None and math.dist(q, self.pos) < best_d:
                best, best_d = it.seq, math.dist(q, self.pos)
        return best

    def closest_rally(self, min_dist: float, rtl_type: int) -> tuple[int, Vec3 | None]:
        """rtl.cpp ``findClosestSafePoint``: the rally point closer than min_dist by
        MIN_DIST_THRESHOLD_M; those within NEAR_HOME_M of home only for RTL_TYPE 5 and 6."""
        best, best_q = -1, None
        for k, it in enumerate(self.rally):
            q = self.point(it)
            if q is None or it.command != mavlink.MAV_CMD_NAV_RALLY_POINT:
                continue
            far = math.hypot(q[0] - self.home[0], q[1] - self.home[1]) > NEAR_HOME_M
            if far or rtl_type in (5, 6):
                d = math.hypot(q[0] - self.pos[0], q[1] - self.pos[1])
                if d + MIN_DIST_THRESHOLD_M < min_dist:
                    best, best_q, min_dist = k, q, d
        return best, best_q


def rtl_plan(params: ParamStore, store: MissionStore,
             to_local: Callable[[float, float, float], Vec3], home_ned: Vec3,
             pos_ned_m: Vec3, home_alt_m: float, mission_seq: int | None) -> RtlPlan:
    """What RTL flies for RTL_TYPE (PX4 navigator/rtl.cpp ``setRtlTypeAndDestination`` and
    ``findRtlDestination``, rtl_params.yaml), from pos_ned_m; mission_seq: the mission's
    current item when RTL was entered from Mission mode (None otherwise):
    0 direct to the closest of home and the rally points;
    1 direct to the closest of the mission landing and the rally points, home only without both;
    2 the mission forward to its landing when it has one (DO_LAND_START or a land item), else
      the mission backwards to home; without a mission home;
    3 direct to the closest of home, the mission landing and the rally points;
    4 as 2, but the mission forward only when the landing is nearer in item indices than the
      start (``reverseIsFurther``), else backwards;
    5 direct to the closest rally point (not home, not the mission landing), else land here;
    6 home when the battery's time estimate allows (the plant estimates none: as in PX4 without
      one, the closest of home and the rally points, those near home included).
    The mission landing flown: from its land start, each position item in turn (as a plain
    waypoint, no hold), DO_JUMP and the other items without a position skipped, landing at the
    land item (rtl_direct_mission_land.cpp, rtl_mission_fast.cpp, rtl_mission_fast_reverse.cpp)."""
    kind = int(params["RTL_TYPE"])
    ctx = _RtlContext(store, to_local, home_ned, home_alt_m, pos_ned_m)
    items = ctx.items
    start, land = land_indices(items)
    has_land = start >= 0 and land >= 0
    if kind in (2, 4) and items:
        cur = store.current_seq
        if has_land and (kind == 2 or (start - cur) < cur):
            return _mission_fast(ctx, kind, mission_seq, land)
        return _mission_reverse(ctx, kind)
    if kind in (2, 4):
        return _direct(params, ctx, kind, home_ned, -1)
    min_dist = math.inf       # rtl.cpp: home out of the race for 1 (and 5)
    if kind != 5:
        if kind != 1:
            min_dist = math.hypot(home_ned[0] - pos_ned_m[0], home_ned[1] - pos_ned_m[1])
        if kind in (1, 3) and has_land:
            q = ctx.land_point(range(start, land), land)
            d = math.hypot(q[0] - pos_ned_m[0], q[1] - pos_ned_m[1])
            if d + MIN_DIST_THRESHOLD_M < min_dist:
                k, rally = ctx.closest_rally(d, kind)
                if k < 0:
                    return _mission_land(params, ctx, kind, start, land, q)
                return _direct(params, ctx, kind, rally, k)
        k, rally = ctx.closest_rally(min_dist, kind)
        return _direct(params, ctx, kind, rally if k >= 0 else home_ned, k)
    k, rally = ctx.closest_rally(min_dist, kind)
    return _direct(params, ctx, kind, rally if k >= 0 else pos_ned_m, k)


def _direct(params, ctx: _RtlContext, kind: int, dest: Vec3, safe_point: int) -> RtlPlan:
    down = return_altitude_down(params, dest, ctx.pos)
    return RtlPlan("direct", down, ((dest[0], dest[1], down),), kind, safe_point)


def _mission_land(params, ctx: _RtlContext, kind: int, start: int, land: int,
                  land_point: Vec3) -> RtlPlan:
    """Climb to the return altitude over the landing if lower, then from the land start along
    the position items to the land item (rtl_direct_mission_land.cpp)."""
    down = return_altitude_down(params, land_point, ctx.pos)
    path = ctx.positions(range(start, land)) + [land_point]
    return RtlPlan("mission_land", down if down < ctx.pos[2] else None, tuple(path), kind)


def _mission_fast(ctx: _RtlContext, kind: int, mission_seq: int | None, land: int) -> RtlPlan:
    """From the mission's current item (entered from Mission mode) or the closest position
    item, forward along the position items to the land item (rtl_mission_fast.cpp)."""
    first = mission_seq if mission_seq is not None else ctx.closest_position_item()
    first = land if first < 0 or first > land else first
    path = ctx.positions(range(first, land)) + [ctx.land_point(range(first, land), land)]
    return RtlPlan("mission_fast", None, tuple(path), kind)


def _mission_reverse(ctx: _RtlContext, kind: int) -> RtlPlan:
    """From the closest position item backwards along the position items to the first (or a
    takeoff item), then to home at that altitude, landing there
    (rtl_mission_fast_reverse.cpp)."""
    first = ctx.closest_position_item()
    path: list[Vec3] = []
    for i in range(first, -1, -1) if first >= 0 else ():
        it = ctx.items[i]
        if it.command not in _POSITION_ITEMS:
            continue
        q = ctx.point(it)
        if q is not None:
            path.append(q)
        if it.command in (mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF):
            break
    last = path[-1] if path else ctx.pos
    path.append((ctx.home[0], ctx.home[1], last[2]))
    return RtlPlan("mission_reverse", None, tuple(path), kind)
