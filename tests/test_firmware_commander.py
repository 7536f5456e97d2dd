"""Unit: the commander state machine (arming, modes, auto-disarm, offboard-loss failsafe).

Expected behaviour is PX4's (src/modules/commander/: Commander.cpp, UserModeIntention.cpp,
ModeUtil/mode_requirements.cpp, failsafe/failsafe.cpp) and docs/architecture.md "The wire
contract". Time is in µs of sim time.
"""
from __future__ import annotations

import pytest

from pymavlink.dialects.v20 import common as mavlink
from pymavlink.dialects.v20.common import (MAV_RESULT_ACCEPTED, MAV_RESULT_DENIED,
                                           MAV_RESULT_TEMPORARILY_REJECTED)

from mavcore.wire import FORCE_MAGIC
from sitl_plant.firmware.commander import SEVERITY_CRITICAL, Commander, VehicleView
from mavcore.px4_mode import Mode
from mavcore.params.store import ParamStore
from sitl_plant.firmware.paramdefs import PLANT_PARAMS

S = 1_000_000  # µs per second
OK = VehicleView(landed=True, offboard_fresh=False, offboard_is_position=False,
                 manual_fresh=False, local_position_ok=True, global_position_ok=True,
                 home_ok=True, battery_ok=True, sensors_ok=True)
FLYING = OK._replace(landed=False)


class Rig:
    """A commander with PX4's default parameters and a record of its STATUSTEXTs."""

    def __init__(self, **params: float):
        self.params = ParamStore(PLANT_PARAMS, params)
        self.texts: list[tuple[int, str]] = []
        self.c = Commander(self.params, lambda sev, text: self.texts.append((sev, text)))

    def last_text(self) -> str:
        return self.texts[-1][1] if self.texts else ""

    def armed_in_air(self, mode: Mode = Mode.AUTO_LOITER, t_us: int = 0) -> Commander:
        assert self.c.arm_disarm(True, False, t_us, OK) == MAV_RESULT_ACCEPTED
        self.c.update(t_us + 1000, FLYING)
        assert self.c.request_mode(mode, FLYING._replace(offboard_fresh=True)) == \
            MAV_RESULT_ACCEPTED
        return self.c


def test_boots_disarmed_in_hold_and_standby():
    r = Rig()
    assert (r.c.armed, r.c.mode) == (False, Mode.AUTO_LOITER)
    assert r.c.system_status(OK) == mavlink.MAV_STATE_STANDBY


# ---- arming --------------------------------------------------------------------------------
REFUSALS = [
    ("sensor", Mode.AUTO_LOITER, OK._replace(sensors_ok=False, sensor_reason="gyro failure"),
     "gyro failure"),
    ("battery", Mode.AUTO_LOITER, OK._replace(battery_ok=False), "low battery"),
    ("not landed", Mode.AUTO_LOITER, FLYING, "not landed"),
    ("manual without input", Mode.POSCTL, OK, "manual control"),
    ("offboard without stream", Mode.OFFBOARD, OK, "offboard"),
    ("no global position", Mode.AUTO_LOITER, OK._replace(global_position_ok=False),
     "global position"),
    ("rtl", Mode.AUTO_RTL, OK, "does not allow arming"),
    ("land", Mode.AUTO_LAND, OK, "does not allow arming"),
]


@pytest.mark.parametrize("why, mode, view, reason", REFUSALS, ids=[r[0] for r in REFUSALS])
def test_arming_refused_with_reason_and_temporarily_rejected(why, mode, view, reason):
    r = Rig()
    assert r.c.request_mode(mode, OK) == MAV_RESULT_ACCEPTED   # always accepted while disarmed
    assert r.c.arm_disarm(True, False, 0, view) == MAV_RESULT_TEMPORARILY_REJECTED
    assert not r.c.armed
    sev, text = r.texts[-1]
    assert sev == SEVERITY_CRITICAL and text.startswith("Arming denied: ")
    assert reason in text
    assert r.c.system_status(view) == mavlink.MAV_STATE_UNINIT


def test_arming_refused_in_termination():
    r = Rig()
    r.armed_in_air()
    r.c.terminate()
    r.c.arm_disarm(False, True, 0, FLYING)
    assert r.c.arm_disarm(True, False, 0, OK) == MAV_RESULT_TEMPORARILY_REJECTED
    assert r.last_text().startswith("Arming denied: ")


def test_manual_mode_arms_with_fresh_manual_control_and_offboard_with_a_stream():
    r = Rig()
    r.c.request_mode(Mode.POSCTL, OK)
    assert r.c.arm_disarm(True, False, 0, OK._replace(manual_fresh=True)) == MAV_RESULT_ACCEPTED
    r = Rig()
    r.c.request_mode(Mode.OFFBOARD, OK)
    assert r.c.arm_disarm(True, False, 0, OK._replace(offboard_fresh=True)) == \
        MAV_RESULT_ACCEPTED
    assert r.c.system_status(OK) == mavlink.MAV_STATE_ACTIVE


def test_force_arm_skips_the_checks():
    r = Rig()
    bad = OK._replace(battery_ok=False)
    assert r.c.arm_disarm(True, True, 0, bad) == MAV_RESULT_ACCEPTED and r.c.armed


def test_arm_and_disarm_when_already_there_are_accepted():
    r = Rig()
    assert r.c.arm_disarm(False, False, 0, OK) == MAV_RESULT_ACCEPTED
    r.c.arm_disarm(True, False, 0, OK)
    assert r.c.arm_disarm(True, False, 0, OK) == MAV_RESULT_ACCEPTED and r.c.armed


def test_disarm_in_air_denied_without_force_and_is_a_kill_with_force():
    r = Rig()
    c = r.armed_in_air()
    assert c.arm_disarm(False, False, 2 * S, FLYING) == MAV_RESULT_TEMPORARILY_REJECTED
    assert c.armed and "Disarming denied" in r.last_text()
    assert c.arm_disarm(False, True, 2 * S, FLYING) == MAV_RESULT_ACCEPTED
    assert not c.armed and c.killed
    assert c.system_status(FLYING) == mavlink.MAV_STATE_FLIGHT_TERMINATION
    assert FORCE_MAGIC == 21196


def test_disarm_on_ground_is_accepted_and_not_a_kill():
    r = Rig()
    r.c.arm_disarm(True, False, 0, OK)
    assert r.c.arm_disarm(False, False, S, OK) == MAV_RESULT_ACCEPTED
    assert not r.c.armed and not r.c.killed


# ---- modes ---------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", [m for m in Mode if m is not Mode.TERMINATION],
                         ids=lambda m: m.name)
def test_every_mode_is_accepted_while_disarmed(mode):
    r = Rig()
    assert r.c.request_mode(mode, OK) == MAV_RESULT_ACCEPTED and r.c.mode is mode


def test_unknown_mode_is_denied():
    assert Rig().c.request_mode(None, OK) == MAV_RESULT_DENIED


def test_armed_offboard_without_fresh_setpoints_is_refused():
    r = Rig()
    c = r.armed_in_air()
    assert c.request_mode(Mode.OFFBOARD, FLYING) == MAV_RESULT_TEMPORARILY_REJECTED
    assert c.mode is Mode.AUTO_LOITER
    assert "no offboard signal" in r.last_text()
    position_sp = FLYING._replace(offboard_fresh=True, offboard_is_position=True,
                                  local_position_ok=False)
    assert c.request_mode(Mode.OFFBOARD, position_sp) == MAV_RESULT_TEMPORARILY_REJECTED


def test_armed_manual_mode_without_manual_control_is_refused():
    c = Rig().armed_in_air()
    assert c.request_mode(Mode.POSCTL, FLYING) == MAV_RESULT_TEMPORARILY_REJECTED


def test_land_is_always_allowed_while_armed():
    c = Rig().armed_in_air()
    hopeless = FLYING._replace(local_position_ok=False, global_position_ok=False,
                               home_ok=False)
    assert c.request_mode(Mode.AUTO_LAND, hopeless) == MAV_RESULT_ACCEPTED
    assert c.mode is Mode.AUTO_LAND


def test_rtl_needs_home_while_armed():
    c = Rig().armed_in_air()
    assert c.request_mode(Mode.AUTO_RTL, FLYING._replace(home_ok=False)) == \
        MAV_RESULT_TEMPORARILY_REJECTED
    assert c.request_mode(Mode.AUTO_RTL, FLYING) == MAV_RESULT_ACCEPTED


# ---- auto-disarm ---------------------------------------------------------------------------
def test_auto_disarm_after_landing_waits_com_disarm_land():
    r = Rig(COM_DISARM_LAND=2.0)
    c = r.armed_in_air(Mode.AUTO_LAND)
    c.update(5 * S, OK)            # touchdown
    c.update(6 * S, OK)
    assert c.armed, "disarmed before COM_DISARM_LAND"
    c.update(7 * S + 1000, OK)
    assert not c.armed
    assert c.mode is Mode.AUTO_LOITER, "PX4 reverts to the last armable mode after Land"
    assert "auto disarm on land" in r.last_text()


def test_land_from_offboard_reverts_to_offboard_after_the_auto_disarm():
    """PX4 (commander/UserModeIntention.cpp): NAV_LAND switches to Land (forced), which prevents
    arming and so is not stored as the mode after disarming; on disarm the intention becomes
    the last mode that allows arming, here Offboard, and while disarmed the failsafe selects no
    action (failsafe/framework.cpp getSelectedAction), so the vehicle reports OFFBOARD."""
    r = Rig(COM_DISARM_LAND=2.0)
    c = r.armed_in_air(Mode.OFFBOARD)
    assert c.request_mode(Mode.AUTO_LAND, FLYING) == MAV_RESULT_ACCEPTED
    for t in range(5, 9):
        c.update(t * S, OK)
    assert not c.armed and c.mode is Mode.OFFBOARD


def test_auto_disarm_on_land_off_with_minus_one():
    c = Rig(COM_DISARM_LAND=-1.0).armed_in_air(Mode.AUTO_LAND)
    for t in range(5, 40):
        c.update(t * S, OK)
    assert c.armed


def test_preflight_disarm_without_takeoff():
    r = Rig(COM_DISARM_PRFLT=10.0)
    r.c.arm_disarm(True, False, 0, OK)
    r.c.update(9 * S, OK)
    assert r.c.armed
    r.c.update(10 * S + 1000, OK)
    assert not r.c.armed and "preflight" in r.last_text()


def test_preflight_disarm_not_after_a_takeoff():
    r = Rig(COM_DISARM_PRFLT=10.0)
    r.c.arm_disarm(True, False, 0, OK)
    r.c.update(S, FLYING)          # airborne once: has flown
    r.c.update(20 * S, OK)         # landed in Hold: no preflight disarm
    assert r.c.armed


# ---- offboard loss -------------------------------------------------------------------------
def offboard_lost(action: int, fail_act_s: float = 1.0):
    r = Rig(NAV_RCL_ACT=action, COM_FAIL_ACT_T=fail_act_s)
    c = r.armed_in_air(Mode.OFFBOARD, t_us=0)
    c.update(2 * S, FLYING._replace(offboard_fresh=True))
    assert c.mode is Mode.OFFBOARD and not c.failsafe
    c.update(3 * S, FLYING)        # stream stopped
    return r, c


def test_offboard_loss_holds_with_critical_status_and_a_statustext():
    r, c = offboard_lost(2, 1.0)
    assert c.mode is Mode.AUTO_LOITER and c.failsafe
    assert c.system_status(FLYING) == mavlink.MAV_STATE_CRITICAL
    sev, text = r.texts[-1]
    assert sev == SEVERITY_CRITICAL and "offboard" in text.lower()
    c.update(3 * S + 900_000, FLYING)
    assert c.mode is Mode.AUTO_LOITER, "action before COM_FAIL_ACT_T"


@pytest.mark.parametrize("action, mode", [(1, Mode.AUTO_LOITER), (2, Mode.AUTO_RTL),
                                          (3, Mode.AUTO_LAND), (5, Mode.TERMINATION)])
def test_offboard_loss_action_after_com_fail_act_t(action, mode):
    r, c = offboard_lost(action, 1.0)
    c.update(4 * S + 1000, FLYING)
    assert c.mode is mode
    if mode is Mode.TERMINATION:
        assert c.terminated and c.system_status(FLYING) == mavlink.MAV_STATE_FLIGHT_TERMINATION


def test_offboard_loss_rtl_without_home_lands():
    r, c = offboard_lost(2, 1.0)
    c.update(4 * S + 1000, FLYING._replace(home_ok=False))
    assert c.mode is Mode.AUTO_LAND


def test_offboard_loss_with_zero_delay_acts_at_once():
    r, c = offboard_lost(3, 0.0)
    assert c.mode is Mode.AUTO_LAND


def test_user_mode_change_during_failsafe_hold_cancels_the_action():
    r, c = offboard_lost(3, 1.0)
    assert c.request_mode(Mode.AUTO_LOITER, FLYING) == MAV_RESULT_ACCEPTED
    c.update(10 * S, FLYING)
    assert c.mode is Mode.AUTO_LOITER and not c.failsafe
    assert c.system_status(FLYING) == mavlink.MAV_STATE_ACTIVE


# ---- termination ---------------------------------------------------------------------------
def test_termination_needs_armed_and_latches():
    r = Rig()
    assert r.c.terminate() == MAV_RESULT_DENIED
    c = r.armed_in_air()
    assert c.terminate() == MAV_RESULT_ACCEPTED
    assert c.mode is Mode.TERMINATION and c.terminated
    assert c.system_status(FLYING) == mavlink.MAV_STATE_FLIGHT_TERMINATION
    assert c.request_mode(Mode.AUTO_LOITER, FLYING) == MAV_RESULT_TEMPORARILY_REJECTED
    assert c.mode is Mode.TERMINATION


def test_terminated_vehicle_disarms_after_hitting_the_ground():
    r = Rig(COM_DISARM_LAND=2.0)
    c = r.armed_in_air()
    c.terminate()
    c.update(5 * S, OK)
    c.update(7 * S + 1000, OK)
    assert not c.armed


# ---- PX4's auto-disarm rules (deviations found by these tests, now fixed) -------------------
PX4_AUTO_DISARM = ("PX4 Commander::handleAutoDisarm: `_param_com_disarm_land.get() > 0 && "
                   "_have_taken_off_since_arming` in every nav_state but an unfinished mission")


def test_com_disarm_land_zero_disables_landing_auto_disarm():
    c = Rig(COM_DISARM_LAND=0.0).armed_in_air(Mode.AUTO_LAND)
    for t in range(5, 30):
        c.update(t * S, OK)
    assert c.armed


@pytest.mark.parametrize("mode", [Mode.OFFBOARD, Mode.AUTO_LOITER], ids=lambda m: m.name)
def test_auto_disarm_after_landing_in_any_mode(mode):
    c = Rig(COM_DISARM_LAND=2.0).armed_in_air(mode)
    for t in range(5, 10):
        c.update(t * S, OK._replace(offboard_fresh=True))
    assert not c.armed


def test_preflight_disarm_also_in_offboard():
    r = Rig(COM_DISARM_PRFLT=10.0)
    fresh = OK._replace(offboard_fresh=True)
    r.c.request_mode(Mode.OFFBOARD, fresh)
    r.c.arm_disarm(True, False, 0, fresh)
    r.c.update(11 * S, fresh)
    assert not r.c.armed
