"""RTL as PX4 plans it for each RTL_TYPE (sitl_plant/firmware/mission.py ``rtl_plan``; PX4
src/modules/navigator/rtl.cpp, rtl_direct_mission_land.cpp, rtl_mission_fast.cpp,
rtl_mission_fast_reverse.cpp, rtl_params.yaml), on the pure code, and the navigator flying a
plan (climb, the path point by point, land at its last point)."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavcore.geo import DEFAULT_HOME, Geo
from mavcore.model.state import VehicleState
from mavcore.params.store import ParamStore
from mavcore.px4_mode import Mode
from sitl_plant.firmware.rtl import land_indices, return_altitude_down, rtl_plan
from sitl_plant.firmware.mission_store import MISSION, RALLY, Item, MissionStore
from sitl_plant.firmware.navigator import Navigator
from sitl_plant.firmware.paramdefs import PLANT_PARAMS

GEO = Geo(*DEFAULT_HOME)
REL = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
HOME = (0.0, 0.0, 0.0)


def params(**values) -> ParamStore:
    ps = ParamStore(PLANT_PARAMS)
    for k, v in values.items():
        ps.set(k, v)
    return ps


def item(cmd: int, north: float | None = None, east: float = 0.0, alt: float = 10.0,
         param1: float = 0.0) -> Item:
    if north is None:
        return Item(0, mavlink.MAV_FRAME_MISSION, cmd, 0, 1, param1, 0.0, 0.0, 0.0, 0, 0, 0.0)
    lat, lon, _ = GEO.to_global((north, east, 0.0))
    return Item(0, REL, cmd, 0, 1, param1, 0.0, 0.0, math.nan, lat, lon, alt)


def store(mission=(), rally=()) -> MissionStore:
    s = MissionStore()
    s.commit(MISSION, list(mission))
    s.commit(RALLY, list(rally))
    return s


def plan(st: MissionStore, pos, mission_seq=None, **values):
    return rtl_plan(params(**values), st, GEO.to_local, HOME, pos, GEO.alt_m, mission_seq)


WP, LAND = mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LAND
TAKEOFF, LAND_START = mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_DO_LAND_START
JUMP, RALLY_PT = mavlink.MAV_CMD_DO_JUMP, mavlink.MAV_CMD_NAV_RALLY_POINT
# takeoff, out to 100 m north, a DO_JUMP, DO_LAND_START, approach at 60 m east, land 80 m east
MISSION_WITH_LANDING = [item(TAKEOFF, 0.0, 0.0, 10.0), item(WP, 50.0), item(WP, 100.0),
                        item(JUMP, param1=1), item(LAND_START), item(WP, 60.0, 60.0, 8.0),
                        item(LAND, 0.0, 80.0, 0.0)]


def ne(p):
    return (round(p[0], 1), round(p[1], 1))


def test_land_indices_as_the_upload_marks_them():
    assert land_indices(MISSION_WITH_LANDING) == (4, 6)
    assert land_indices([item(WP, 10.0), item(LAND, 20.0)]) == (1, 1), "no DO_LAND_START"
    assert land_indices([]) == (-1, -1)


@pytest.mark.parametrize("rtl_type, dest", [(0, (0.0, 0.0)), (3, (0.0, 0.0)), (1, (90.0, 0.0)),
                                            (5, (90.0, 0.0)), (6, (0.0, 0.0))])
def test_direct_types_choose_home_or_rally_point(rtl_type, dest):
    st = store(rally=[item(RALLY_PT, 90.0, 0.0, 0.0)])
    p = plan(st, (30.0, 0.0, -10.0), RTL_TYPE=rtl_type)     # home 30 m, rally point 60 m
    assert p.kind == "direct" and ne(p.path[-1]) == dest


def test_rally_point_wins_when_closer_by_the_threshold():
    st = store(rally=[item(RALLY_PT, 90.0, 0.0, 0.0)])
    assert ne(plan(st, (60.0, 0.0, -10.0), RTL_TYPE=0).path[-1]) == (90.0, 0.0)
    # 45.5 m from home, 44.5 m from the rally point: not closer by 2 m, home
    assert ne(plan(st, (45.5, 0.0, -10.0), RTL_TYPE=0).path[-1]) == (0.0, 0.0)


def test_rally_point_near_home_ignored_unless_type_5():
    st = store(rally=[item(RALLY_PT, 8.0, 0.0, 0.0)])
    assert ne(plan(st, (9.0, 0.0, -5.0), RTL_TYPE=0).path[-1]) == (0.0, 0.0)
    assert ne(plan(st, (9.0, 0.0, -5.0), RTL_TYPE=5).path[-1]) == (8.0, 0.0)


def test_type_5_without_rally_points_lands_here():
    p = plan(store(), (30.0, 20.0, -10.0), RTL_TYPE=5)
    assert p.kind == "direct" and ne(p.path[-1]) == (30.0, 20.0)


def test_type_1_flies_to_the_mission_landing_and_along_it():
    p = plan(store(MISSION_WITH_LANDING), (100.0, 0.0, -10.0), RTL_TYPE=1)
    assert p.kind == "mission_land"
    assert [ne(q) for q in p.path] == [(60.0, 60.0), (0.0, 80.0)], "DO_JUMP skipped"
    assert p.path[0][2] == pytest.approx(-8.0), "the approach at its own altitude"


def test_type_3_takes_the_closest_of_home_landing_and_rally():
    st = store(MISSION_WITH_LANDING)
    assert plan(st, (10.0, 5.0, -10.0), RTL_TYPE=3).kind == "direct"     # home closest
    assert plan(st, (5.0, 75.0, -10.0), RTL_TYPE=3).kind == "mission_land"
    assert plan(st, (10.0, 5.0, -10.0), RTL_TYPE=0).kind == "direct"
    assert plan(st, (5.0, 75.0, -10.0), RTL_TYPE=0).kind == "direct", "type 0: no mission land"


def test_type_1_without_landing_or_rally_returns_home():
    st = store([item(WP, 50.0)])
    p = plan(st, (50.0, 0.0, -10.0), RTL_TYPE=1)
    assert p.kind == "direct" and ne(p.path[-1]) == (0.0, 0.0)


def test_type_2_flies_the_mission_forward_from_the_current_item():
    p = plan(store(MISSION_WITH_LANDING), (50.0, 0.0, -10.0), mission_seq=2, RTL_TYPE=2)
    assert p.kind == "mission_fast" and p.climb_down is None
    assert [ne(q) for q in p.path] == [(100.0, 0.0), (60.0, 60.0), (0.0, 80.0)]


def test_type_2_outside_a_mission_starts_at_the_closest_item():
    p = plan(store(MISSION_WITH_LANDING), (55.0, 55.0, -8.0), RTL_TYPE=2)
    assert [ne(q) for q in p.path] == [(60.0, 60.0), (0.0, 80.0)]


def test_type_2_without_landing_reverses_the_mission_home():
    st = store([item(TAKEOFF, 0.0, 0.0, 10.0), item(WP, 50.0), item(WP, 100.0, 0.0, 20.0)])
    p = plan(st, (100.0, 5.0, -20.0), RTL_TYPE=2)
    assert p.kind == "mission_reverse"
    assert [ne(q) for q in p.path] == [(100.0, 0.0), (50.0, 0.0), (0.0, 0.0), (0.0, 0.0)]
    assert p.path[-1][2] == pytest.approx(-10.0), "home at the first item's altitude"


def test_types_2_and_4_without_a_mission_go_home_directly():
    for t in (2, 4):
        p = plan(store(), (20.0, 0.0, -10.0), RTL_TYPE=t)
        assert p.kind == "direct" and ne(p.path[-1]) == (0.0, 0.0)


def test_type_4_forward_only_when_the_landing_is_nearer_in_items():
    st = store(MISSION_WITH_LANDING)
    st.current_seq = 1                     # land start 4: 3 items ahead, 1 behind: reverse
    assert plan(st, (50.0, 0.0, -10.0), RTL_TYPE=4).kind == "mission_reverse"
    st.current_seq = 3                     # 1 ahead, 3 behind: forward
    assert plan(st, (100.0, 0.0, -10.0), RTL_TYPE=4).kind == "mission_fast"


def test_return_altitude_cone():
    p = params(RTL_RETURN_ALT=30.0, NAV_ACC_RAD=2.0, RTL_MIN_DIST=10.0, RTL_CONE_ANG=45)
    assert return_altitude_down(p, HOME, (50.0, 0.0, -5.0)) == pytest.approx(-30.0)
    assert return_altitude_down(p, HOME, (6.0, 0.0, -1.0)) == pytest.approx(-6.0), "on the cone"
    assert return_altitude_down(p, HOME, (3.0, 0.0, -1.0)) == pytest.approx(-4.0), "2 NAV_ACC_RAD"
    assert return_altitude_down(p, HOME, (1.0, 0.0, -1.0)) == pytest.approx(-2.0)
    assert return_altitude_down(p, HOME, (6.0, 0.0, -40.0)) == pytest.approx(-40.0), "no descent"
    p.set("RTL_CONE_ANG", 0)
    assert return_altitude_down(p, HOME, (6.0, 0.0, -1.0)) == pytest.approx(-30.0)


def test_navigator_flies_the_mission_landing_and_lands_at_its_land_item():
    st = store(MISSION_WITH_LANDING)
    n = Navigator(params(MPC_XY_CRUISE=10.0))
    n.rtl_destination = lambda pos, seq: rtl_plan(n.params, st, GEO.to_local, HOME, pos,
                                                  GEO.alt_m, seq)
    s = VehicleState.at_rest((100.0, 0.0, -10.0))
    n.params.set("RTL_TYPE", 1)
    n.enter(Mode.AUTO_RTL, s)
    seen = []
    for _ in range(20000):
        sp = n.setpoint(Mode.AUTO_RTL, s, landed=s.pos_ned_m[2] >= 0.0, dt_s=0.02)
        if sp is None:
            break
        seen.append(s.pos_ned_m)
        x = sp.pos_ned_m
        z = x[2] if math.isfinite(x[2]) else min(0.0, s.pos_ned_m[2] + 0.02 * 2.0)
        s = s._replace(pos_ned_m=(x[0], x[1], z))
    assert sp is None and n.rtl_phase == "land"
    assert ne(s.pos_ned_m) == (0.0, 80.0), "landed at the mission's land item"
    assert min(math.dist(q[:2], (60.0, 60.0)) for q in seen) < 2.0, "through the approach"
