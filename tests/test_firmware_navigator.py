"""Unit: auto-mode setpoints of the navigator (takeoff, hold, land, RTL phases).

Expected behaviour: PX4 navigator takeoff.cpp (target = current altitude + MIS_TAKEOFF_ALT, or
the commanded altitude), land.cpp (descend at MPC_LAND_SPEED, horizontal position held),
rtl.cpp (climb to RTL_RETURN_ALT unless higher, fly home at cruise speed, land). The vehicle
is replaced by an ideal
follower that sits on each position setpoint, so only the navigator's logic is under test.
"""
from __future__ import annotations

import math

import pytest

from mavcore.px4_mode import Mode
from sitl_plant.firmware.navigator import Navigator
from mavcore.params.store import ParamStore
from sitl_plant.firmware.paramdefs import PLANT_PARAMS
from mavcore.model.state import VehicleState

DT_S = 0.02


def nav(**params: float) -> Navigator:
    return Navigator(ParamStore(PLANT_PARAMS, params))


def follow(sp, state: VehicleState) -> VehicleState:
    """Ideal follower: take every controlled position component, and the velocity setpoint."""
    pos = tuple(s if not math.isnan(s) else p for s, p in zip(sp.pos_ned_m, state.pos_ned_m))
    vel = tuple(0.0 if math.isnan(v) else v for v in sp.vel_ned_m_s)
    if any(math.isnan(s) for s in sp.pos_ned_m):   # velocity-only axes integrate
        pos = tuple(p + v * DT_S if math.isnan(s) else p
                    for p, v, s in zip(pos, vel, sp.pos_ned_m))
    return state._replace(pos_ned_m=pos, vel_ned_m_s=vel)


def test_takeoff_climbs_to_mis_takeoff_alt_above_the_start():
    n = nav(MIS_TAKEOFF_ALT=4.0, MPC_TKO_SPEED=2.0)
    s = VehicleState.at_rest((1.0, -2.0, 0.0), yaw_rad=0.7)
    n.enter(Mode.AUTO_TAKEOFF, s)
    sp = n.setpoint(Mode.AUTO_TAKEOFF, s, landed=True, dt_s=DT_S)
    assert sp.vel_ned_m_s == pytest.approx((0.0, 0.0, -2.0)), "climbs at MPC_TKO_SPEED"
    assert sp.yaw_rad == pytest.approx(0.7)
    assert not n.takeoff_done
    for _ in range(500):
        s = follow(sp, s)
        sp = n.setpoint(Mode.AUTO_TAKEOFF, s, landed=False, dt_s=DT_S)
        if n.takeoff_done:
            break
    assert n.takeoff_done
    assert s.pos_ned_m == pytest.approx((1.0, -2.0, -4.0), abs=0.1)


def test_takeoff_to_a_commanded_altitude():
    n = nav()
    s = VehicleState.at_rest()
    n.enter(Mode.AUTO_TAKEOFF, s, takeoff_down_m=-10.0)
    assert n.takeoff_down_m == -10.0


def test_takeoff_is_not_done_while_still_moving_vertically():
    n = nav(MIS_TAKEOFF_ALT=2.5)
    s = VehicleState.at_rest()
    n.enter(Mode.AUTO_TAKEOFF, s)
    fast = s._replace(pos_ned_m=(0.0, 0.0, -2.5), vel_ned_m_s=(0.0, 0.0, -1.0))
    n.setpoint(Mode.AUTO_TAKEOFF, fast, landed=False, dt_s=DT_S)
    assert not n.takeoff_done


def test_hold_in_air_holds_the_entry_point_and_idles_on_the_ground():
    n = nav()
    s = VehicleState.at_rest((3.0, 4.0, -5.0), yaw_rad=-1.0)
    n.enter(Mode.AUTO_LOITER, s)
    sp = n.setpoint(Mode.AUTO_LOITER, s._replace(pos_ned_m=(3.5, 4.0, -5.0)), False, DT_S)
    assert sp.pos_ned_m == (3.0, 4.0, -5.0) and sp.vel_ned_m_s == (0.0, 0.0, 0.0)
    assert sp.yaw_rad == pytest.approx(-1.0)
    assert n.setpoint(Mode.AUTO_LOITER, s, landed=True, dt_s=DT_S) is None


def test_land_holds_horizontal_position_and_descends_at_land_speed():
    n = nav(MPC_LAND_SPEED=0.9)
    s = VehicleState.at_rest((2.0, 1.0, -6.0))
    n.enter(Mode.AUTO_LAND, s)
    sp = n.setpoint(Mode.AUTO_LAND, s, landed=False, dt_s=DT_S)
    assert sp.pos_ned_m[:2] == (2.0, 1.0) and math.isnan(sp.pos_ned_m[2])
    assert math.isnan(sp.vel_ned_m_s[0]) and math.isnan(sp.vel_ned_m_s[1])
    assert sp.vel_ned_m_s[2] == pytest.approx(0.9), "down is positive in NED"
    assert n.setpoint(Mode.AUTO_LAND, s, landed=True, dt_s=DT_S) is None


def fly_rtl(n: Navigator, s: VehicleState, steps: int = 5000):
    """Run RTL with the ideal follower; return the phases seen (in order) and the last state."""
    n.enter(Mode.AUTO_RTL, s)
    phases, max_up_m = [n.rtl_phase], -s.pos_ned_m[2]
    for _ in range(steps):
        landed = s.pos_ned_m[2] >= 0.0
        sp = n.setpoint(Mode.AUTO_RTL, s, landed=landed, dt_s=DT_S)
        if n.rtl_phase != phases[-1]:
            phases.append(n.rtl_phase)
        if sp is None:
            break
        s = follow(sp, s)
        s = s._replace(pos_ned_m=(*s.pos_ned_m[:2], min(0.0, s.pos_ned_m[2])))
        max_up_m = max(max_up_m, -s.pos_ned_m[2])
    return phases, s, max_up_m, sp


def test_rtl_climbs_to_return_alt_flies_home_and_lands():
    n = nav(RTL_RETURN_ALT=8.0, MPC_XY_CRUISE=5.0)
    phases, s, max_up_m, last_sp = fly_rtl(n, VehicleState.at_rest((20.0, -10.0, -3.0)))
    assert phases == ["climb", "return", "land"]
    assert max_up_m == pytest.approx(8.0, abs=0.35)
    assert math.hypot(*s.pos_ned_m[:2]) < 0.35, "lands at home (local origin)"
    assert last_sp is None and s.pos_ned_m[2] == 0.0


def test_rtl_above_return_alt_returns_at_its_own_altitude():
    n = nav(RTL_RETURN_ALT=5.0)
    s = VehicleState.at_rest((10.0, 0.0, -12.0))
    n.enter(Mode.AUTO_RTL, s)
    n.setpoint(Mode.AUTO_RTL, s, landed=False, dt_s=DT_S)
    assert n.rtl_phase == "return"
    sp = n.setpoint(Mode.AUTO_RTL, s, landed=False, dt_s=DT_S)
    assert sp.pos_ned_m[2] == pytest.approx(-12.0), "no descent before reaching home"
    assert sp.vel_ned_m_s[0] == pytest.approx(-5.0), "toward home at MPC_XY_CRUISE"


def test_reposition_target_is_held():
    n = nav()
    s = VehicleState.at_rest((0.0, 0.0, -3.0))
    n.enter(Mode.AUTO_LOITER, s)
    n.hold_at((5.0, 5.0, -4.0), 1.0)
    sp = n.setpoint(Mode.AUTO_LOITER, s, landed=False, dt_s=DT_S)
    assert sp.pos_ned_m == (5.0, 5.0, -4.0) and sp.yaw_rad == 1.0
