"""Closed loop on the pure physics, every shipped airframe with its own [params]: take off to
2.5 m and hold, step 2 m north, track a 20 deg roll setpoint, turn 90 deg in yaw while holding
position (rate+attitude 250 Hz, position 50 Hz, physics 1 kHz)."""
import math

import pytest

from sitl_plant.firmware.control.cascade import Cascade
from mavcore.model.rotation import q_from_euler, q_to_euler
from mavcore.model.airframe import list_airframes, load_airframe
from sitl_plant.physics.dynamics import step_n
from mavcore.model.state import VehicleState

NAN3 = (math.nan,) * 3
DT_S = 0.004
PHYSICS_DT_S = 0.001


def _fly(cascade, af, state, seconds, command):
    """Run `command(state) -> MotorCommand` for `seconds`; return the states after each tick."""
    out = []
    for _ in range(round(seconds / DT_S)):
        cmd = command(state)
        assert all(math.isfinite(u) and 0.0 <= u <= 1.0 for u in cmd)
        state = step_n(state, cmd, PHYSICS_DT_S, round(DT_S / PHYSICS_DT_S), af)
        out.append(state)
    return out


@pytest.fixture(scope="module", params=list_airframes())
def flight(request):
    """One flight per airframe: take-off, 2 m step, then the roll setpoint."""
    af = load_airframe(request.param)
    c = Cascade.for_airframe(af)

    def goto(north_m):
        return lambda s: c.update_position((north_m, 0.0, -2.5), NAN3, NAN3, 0.0, math.nan,
                                           s, DT_S)

    takeoff = _fly(c, af, VehicleState.at_rest(), 10.0, goto(0.0))
    step = _fly(c, af, takeoff[-1], 10.0, goto(2.0))
    q_sp = q_from_euler(math.radians(20.0), 0.0, 0.0)
    thrust = af.hover_throttle / math.cos(math.radians(20.0))
    roll = _fly(c, af, step[-1], 3.0, lambda s: c.update_attitude(q_sp, thrust, 0.0, s, DT_S))
    yaw = _fly(c, af, step[-1], 6.0, lambda s: c.update_position(
        (2.0, 0.0, -2.5), NAN3, NAN3, math.radians(90.0), math.nan, s, DT_S))
    return takeoff, step, roll, yaw


def test_takes_off_to_2_5_m_and_holds_within_0_1_m(flight):
    takeoff = flight[0]
    assert takeoff[0].pos_ned_m[2] <= 0.0
    hold = takeoff[round(6.0 / DT_S):]
    assert max(abs(s.pos_ned_m[2] + 2.5) for s in hold) < 0.1
    assert max(math.hypot(s.pos_ned_m[0], s.pos_ned_m[1]) for s in hold) < 0.1


def test_2_m_step_without_more_than_0_5_m_overshoot(flight):
    step = flight[1]
    assert max(s.pos_ned_m[0] for s in step) < 2.5
    assert all(abs(s.pos_ned_m[0] - 2.0) < 0.1 for s in step[round(7.0 / DT_S):])
    assert all(abs(s.pos_ned_m[2] + 2.5) < 0.3 for s in step)


def test_roll_setpoint_of_20_deg_is_tracked(flight):
    roll = flight[2]
    angles = [q_to_euler(s.q_wxyz) for s in roll]
    assert max(math.degrees(a[0]) for a in angles) < 25.0
    settled = angles[round(1.0 / DT_S):]
    assert all(abs(math.degrees(a[0]) - 20.0) < 1.0 for a in settled)
    assert all(abs(math.degrees(a[1])) < 1.0 for a in settled)


def test_yaw_setpoint_is_reached_while_holding_position(flight):
    yaw = flight[3]
    settled = yaw[round(4.0 / DT_S):]
    assert all(abs(math.degrees(q_to_euler(s.q_wxyz)[2]) - 90.0) < 2.0 for s in settled)
    # The yaw manoeuvre may cost altitude where the mixer trades thrust for yaw, not control.
    assert all(math.dist(s.pos_ned_m, (2.0, 0.0, -2.5)) < 0.5 for s in yaw)
