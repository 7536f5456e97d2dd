"""The manual modes, orbit, follow-me and their failsafes in the closed loop (in-process, no
I/O: sitl_plant.closed_loop.ClosedLoop, as the plant steps it), with PX4's parameters and the
STATUSTEXTs PX4 sends (docs/flight-modes.md). Link-level checks with real clients are in
tests/test_link_flight_modes_*.py."""
from __future__ import annotations

import math
import re

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavcore.model.airframe import load_airframe
from mavcore.px4_mode import Mode
from sitl_plant.closed_loop import ClosedLoop
from sitl_plant.environment import load_scenario
from sitl_plant.firmware import manual_control as MC
from sitl_plant.firmware.manual_control import ManualInput

CENTRE = ManualInput(throttle=0.0)


class Loop(ClosedLoop):
    def __init__(self):
        super().__init__(load_airframe("x500"), load_scenario("calm", None))
        self.texts: list[str] = []

    def notify(self, severity, text):
        self.texts.append(text)

    def mode(self, mode):
        result = self.commander.request_mode(mode, self.view())
        if result == mavlink.MAV_RESULT_ACCEPTED:
            self.enter_mode(self.commander.mode)
            self.commander.mode_changed = False
        return result

    def fly(self, seconds, inp=CENTRE):
        end = self.sim_us + int(seconds * 1e6)
        while self.sim_us < end:
            if inp is not None:
                self.manual_control(inp)
            self.advance_to(self.sim_us + 20_000)

    def airborne(self, mode=Mode.POSCTL):
        """Armed in Position mode 5 m up, then in mode."""
        self.fly(0.1, ManualInput(throttle=-1.0))
        assert self.mode(Mode.POSCTL) == mavlink.MAV_RESULT_ACCEPTED
        assert self.commander.arm_disarm(True, False, self.sim_us, self.view()) == 0
        self.fly(3.0, ManualInput(throttle=0.8))
        self.fly(1.5)
        assert self.state.pos_ned_m[2] < -4.0
        if mode is not Mode.POSCTL:
            assert self.mode(mode) == mavlink.MAV_RESULT_ACCEPTED


@pytest.fixture
def loop():
    return Loop()


def test_manual_control_scaling_is_px4s():
    inp = MC.from_manual_control(500, -250, 1000, 1000)
    assert (inp.pitch, inp.roll, inp.throttle, inp.yaw) == (0.5, -0.25, 1.0, 1.0)
    assert MC.from_manual_control(0, 0, 500, 0).throttle == 0.0   # z 500: centre
    with pytest.raises(ValueError, match="outside"):
        MC.from_manual_control(1001, 0, 0, 0)


def test_rc_override_maps_channels_as_a_calibrated_transmitter(loop):
    rc = MC.RcChannels()
    rc.override([1500, 1500, 1500, 1500] + [65535] * 14)
    assert rc.sticks(loop.params) == ManualInput(0.0, 0.0, 0.0, 0.0, source=MC.SOURCE_RC)
    rc.override([2000, 1000, 0, 65535] + [0] * 14)    # 0 / UINT16_MAX: unchanged
    s = rc.sticks(loop.params)
    assert (s.roll, s.pitch, s.throttle) == (1.0, -1.0, 0.0)
    assert MC.accepts(MC.SOURCE_RC, 2) and not MC.accepts(MC.SOURCE_RC, 1)
    assert MC.accepts(MC.SOURCE_MAVLINK, 1) and not MC.accepts(MC.SOURCE_MAVLINK, 0)


def test_arming_in_manual_modes_needs_input_and_a_low_throttle(loop):
    loop.mode(Mode.STABILIZED)
    assert loop.commander.arm_disarm(True, False, 0, loop.view()) != 0
    assert "Arming denied: manual control lost" in loop.texts
    loop.fly(0.1, CENTRE)
    assert loop.commander.arm_disarm(True, False, loop.sim_us, loop.view()) != 0
    assert loop.texts[-1] == "Arming denied: high throttle"
    loop.mode(Mode.POSCTL)
    loop.fly(0.1, ManualInput(throttle=0.5))
    assert loop.commander.arm_disarm(True, False, loop.sim_us, loop.view()) != 0
    assert loop.texts[-1] == "Arming denied: throttle above center"
    loop.fly(0.1, CENTRE)
    assert loop.commander.arm_disarm(True, False, loop.sim_us, loop.view()) == 0


def test_position_mode_moves_with_the_stick_and_holds_when_centred(loop):
    loop.airborne()
    start = loop.state.pos_ned_m
    loop.fly(3.0, ManualInput(pitch=0.6, throttle=0.0))
    moved = loop.state.pos_ned_m
    assert moved[0] - start[0] > 3.0 and abs(moved[1] - start[1]) < 0.1
    loop.fly(3.0)
    stop = loop.state.pos_ned_m
    loop.fly(2.0)
    assert math.dist(stop, loop.state.pos_ned_m) < 0.1
    assert abs(loop.state.pos_ned_m[2] - start[2]) < 0.3


@pytest.mark.parametrize("mode", [Mode.ALTCTL, Mode.STABILIZED, Mode.ACRO])
def test_other_manual_modes_fly_from_the_sticks(loop, mode):
    loop.airborne(mode)
    v0 = loop.state.vel_ned_m_s[1]
    if mode is Mode.ACRO:    # a roll rate for a moment, then centred: the tilt stays
        loop.fly(0.2, ManualInput(roll=0.3, throttle=0.0))
        loop.fly(0.8)
    else:                    # a tilt while the stick is out
        loop.fly(1.0, ManualInput(roll=0.3, throttle=0.0))
    assert loop.state.vel_ned_m_s[1] > v0 + 0.3     # rolled right: moving east


HOLD_TEXT = "Failsafe activated: entering Hold for 5 seconds"    # COM_FAIL_ACT_T 5


def test_manual_control_loss_with_hold_holds_at_once(loop):
    loop.params.set("NAV_RCL_ACT", 1)
    loop.airborne()
    loop.fly(0.4, None)                  # less than COM_RC_LOSS_T = 0.5 s: nothing
    assert loop.commander.mode is Mode.POSCTL and "Manual control lost" not in loop.texts
    loop.fly(0.3, None)
    assert loop.commander.mode is Mode.AUTO_LOITER and loop.commander.failsafe
    assert loop.texts[-2:] == ["Manual control lost", "Failsafe activated"]
    loop.fly(0.1)
    assert re.fullmatch(r"Manual control regained after 0\.[5-9] s", loop.texts[-1])
    assert loop.commander.mode is Mode.AUTO_LOITER


@pytest.mark.parametrize("action,mode", [(2, Mode.AUTO_RTL), (3, Mode.AUTO_LAND)])
def test_manual_control_loss_holds_com_fail_act_t_then_takes_nav_rcl_act(loop, action, mode):
    loop.params.set("NAV_RCL_ACT", action)
    loop.airborne()
    loop.fly(0.4, None)
    assert loop.commander.mode is Mode.POSCTL and "Manual control lost" not in loop.texts
    loop.fly(0.3, None)
    assert loop.commander.mode is Mode.AUTO_LOITER and loop.commander.failsafe
    assert loop.texts[-2:] == ["Manual control lost", HOLD_TEXT]
    loop.fly(0.1)             # regained: the action stays (PX4 clears it on a mode change)
    assert re.fullmatch(r"Manual control regained after 0\.[5-9] s", loop.texts[-1])
    loop.fly(4.0, None)
    assert loop.commander.mode is Mode.AUTO_LOITER, "action before COM_FAIL_ACT_T"
    loop.fly(1.0, None)                  # 5 s after the loss (0.5 s into the first 0.7 s)
    assert loop.commander.mode is mode and loop.texts[-1] == "Failsafe activated"


def test_a_mode_picked_during_the_failsafe_hold_takes_over(loop):
    loop.airborne()                       # NAV_RCL_ACT 2: Return after the Hold
    loop.fly(0.7, None)
    assert loop.commander.mode is Mode.AUTO_LOITER and loop.texts[-1] == HOLD_TEXT
    loop.fly(0.1)
    assert loop.mode(Mode.POSCTL) == mavlink.MAV_RESULT_ACCEPTED
    loop.fly(6.0)
    assert loop.commander.mode is Mode.POSCTL and not loop.commander.failsafe


def test_com_fail_act_t_zero_acts_at_once(loop):
    loop.params.set("COM_FAIL_ACT_T", 0.0)
    loop.airborne()
    loop.fly(0.7, None)
    assert loop.commander.mode is Mode.AUTO_RTL
    assert loop.texts[-2:] == ["Manual control lost", "Failsafe activated"]


def test_manual_control_loss_disabled_keeps_the_mode_centred(loop):
    loop.params.set("NAV_RCL_ACT", 0)
    loop.airborne()
    here = loop.state.pos_ned_m
    loop.fly(2.0, None)
    assert loop.commander.mode is Mode.POSCTL and "Manual control lost" in loop.texts
    assert "Failsafe activated" not in loop.texts
    assert math.dist(here, loop.state.pos_ned_m) < 0.3


def test_data_link_loss(loop):
    loop.params.set("NAV_DLL_ACT", 0)      # PX4's default: announced only
    loop.airborne()
    loop.gcs_heartbeat_us = loop.sim_us
    loop.fly(9.0)
    assert "Connection to ground station lost" not in loop.texts
    loop.fly(1.5)
    assert loop.texts[-1] == "Connection to ground station lost"   # NAV_DLL_ACT 0: no action
    assert loop.commander.mode is Mode.POSCTL
    loop.gcs_heartbeat_us = loop.sim_us
    loop.fly(0.1)
    assert loop.texts[-1] == "GCS connection regained"
    loop.params.set("NAV_DLL_ACT", 3)      # Land, after the COM_FAIL_ACT_T Hold
    loop.fly(10.5)
    assert loop.commander.mode is Mode.AUTO_LOITER and loop.texts[-1] == HOLD_TEXT
    loop.fly(5.0)
    assert loop.commander.mode is Mode.AUTO_LAND and loop.commander.failsafe


@pytest.mark.parametrize("action,expected", [
    (0, (Mode.POSCTL, "Critical battery level, land now")),
    (1, (Mode.AUTO_LOITER, HOLD_TEXT)),      # Return, after the COM_FAIL_ACT_T Hold
    (2, (Mode.AUTO_LOITER, HOLD_TEXT))])     # Land, after it
def test_battery_failsafe_takes_com_low_bat_act(loop, action, expected):
    loop.params.set("COM_LOW_BAT_ACT", action)
    loop.airborne()
    loop.battery = loop.battery._replace(remaining=0.2)
    loop.fly(0.1)
    assert not any("battery" in t for t in loop.texts)       # above BAT_LOW_THR: nothing
    loop.battery = loop.battery._replace(remaining=0.14)
    loop.commander.update(loop.sim_us, loop.view())
    assert loop.texts[-2:] == ["Low battery level", "Low battery level, return advised"]
    assert loop.commander.mode is Mode.POSCTL
    loop.battery = loop.battery._replace(remaining=0.06)
    loop.commander.update(loop.sim_us, loop.view())
    assert (loop.commander.mode, loop.texts[-1]) == expected
    assert loop.texts[-2] == "Low battery level"
    if action:
        loop.fly(5.1)
        assert loop.commander.mode is (Mode.AUTO_RTL, Mode.AUTO_LAND)[action - 1]
        assert loop.texts[-1] == "Failsafe activated"


def test_orbit_keeps_radius_and_speed_and_exits_to_hold(loop):
    loop.params.set("COM_RCL_EXCEPT", 2)     # the sticks are let go: no RC loss in auto modes
    loop.airborne(Mode.AUTO_LOITER)
    here = loop.state.pos_ned_m
    centre = (here[0] + 5.0, here[1])
    assert loop.orbit.command(-4.0, 2.0, 0, centre, None, loop.est) == ""
    assert loop.mode(Mode.ORBIT) == 0
    loop.fly(12.0, None)
    radii, speeds, swept, prev = [], [], 0.0, None
    while swept < 2 * math.pi:
        loop.advance_to(loop.sim_us + 20_000)
        p = loop.state.pos_ned_m
        a = math.atan2(p[1] - centre[1], p[0] - centre[0])
        if prev is not None:
            swept -= math.remainder(a - prev, math.tau)     # counter-clockwise: a decreases
        prev = a
        radii.append(math.hypot(p[0] - centre[0], p[1] - centre[1]))
        speeds.append(math.hypot(*loop.state.vel_ned_m_s[:2]))
    assert 3.5 < min(radii) and max(radii) < 4.5
    assert 1.8 < min(speeds) and max(speeds) < 2.2
    assert loop.mode(Mode.AUTO_LOITER) == 0 and not loop.orbit.active
    loop.fly(3.0, None)
    assert math.hypot(*loop.state.vel_ned_m_s[:2]) < 0.3


def test_orbit_refuses_a_radius_outside_its_range(loop):
    assert "MC_ORBIT_RAD_MAX" in loop.orbit.command(5000.0, 1.0, 0, None, None, loop.est)
    assert "yaw behaviour" in loop.orbit.command(5.0, 1.0, 7, None, None, loop.est)


def test_follow_target_keeps_distance_and_height_and_holds_when_lost(loop):
    loop.params.set("FLW_TGT_DST", 6.0)
    loop.params.set("COM_RCL_EXCEPT", 2)     # the sticks are let go: no RC loss in auto modes
    loop.airborne(Mode.AUTO_FOLLOW_TARGET)
    t0 = loop.sim_us
    for _ in range(1500):        # the target drives east at 2 m/s, reported at 10 Hz
        t = (loop.sim_us - t0) * 1e-6
        loop.follow.report((0.0, 2.0 * t, 0.0), (0.0, 2.0, 0.0), loop.sim_us)
        loop.advance_to(loop.sim_us + 100_000)
        if t > 20.0:
            p = loop.state.pos_ned_m
            assert abs((2.0 * t - p[1]) - 6.0) < 0.5 and abs(p[0]) < 0.5
            assert abs(-p[2] - 8.0) < 0.5
        if t > 25.0:
            break
    loop.fly(6.0, None)           # no reports: target lost, hold
    assert "Follow target lost: holding position" in loop.texts
    assert loop.commander.mode is Mode.AUTO_FOLLOW_TARGET
    assert math.hypot(*loop.state.vel_ned_m_s[:2]) < 0.5


def test_new_modes_are_advertised_truthfully():
    assert Mode.from_custom_mode(Mode.ORBIT.custom_mode) is Mode.ORBIT
    assert Mode.ORBIT.custom_mode == 0x01030000           # PX4 POSCTL / POSCTL_ORBIT
    assert Mode.from_main_sub(3, 0) is Mode.POSCTL
    assert Mode.from_custom_mode(0x08040000) is Mode.AUTO_FOLLOW_TARGET
