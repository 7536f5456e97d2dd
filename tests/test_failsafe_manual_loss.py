"""Unit: manual control loss outside the manual modes and the COM_FAIL_ACT_T Hold, as PX4's
commander (src/modules/commander/failsafe/failsafe.cpp checkStateAndMode, isFailsafeIgnored,
updateArmingState; failsafe/framework.cpp getSelectedAction, notifyUser): the pure commander
with PX4's default parameters, sim time in µs. The closed-loop flights of the same failsafes are
in tests/test_flight_modes.py."""
from __future__ import annotations

import pytest
from pymavlink.dialects.v20.common import MAV_RESULT_ACCEPTED

from mavcore.params.store import ParamStore
from mavcore.px4_mode import Mode
from sitl_plant.firmware.commander import Commander, VehicleView
from sitl_plant.firmware.failsafes import rc_loss_excepted
from sitl_plant.firmware.paramdefs import PLANT_PARAMS

S = 1_000_000
FLYING = VehicleView(landed=False, offboard_fresh=True, offboard_is_position=False,
                     manual_fresh=False, local_position_ok=True, global_position_ok=True,
                     home_ok=True, battery_ok=True, sensors_ok=True)
STICKS = FLYING._replace(manual_fresh=True)
HOLD_TEXT = "Failsafe activated: entering Hold for 5 seconds"


class Rig:
    def __init__(self, **params):
        self.texts: list[str] = []
        self.c = Commander(ParamStore(PLANT_PARAMS, params),
                           lambda sev, text: self.texts.append(text))

    def flying(self, mode: Mode, view_at_arming: VehicleView) -> Commander:
        """Armed (with or without manual input at that instant) and flying in mode; the view's
    manual_fresh says whether input came within COM_RC_LOSS_T (the closed loop's timing)."""
        c = self.c
        c.has_flown = True
        assert c.arm_disarm(True, True, 0, view_at_arming) == MAV_RESULT_ACCEPTED
        assert c.request_mode(mode, view_at_arming) == MAV_RESULT_ACCEPTED
        return c


def run(c: Commander, view: VehicleView, t0_s: float, t1_s: float) -> None:
    for k in range(int(t0_s * 50), int(t1_s * 50) + 1):
        c.update(k * S // 50, view)


def test_the_com_rcl_except_bits_are_px4s():
    assert not any(rc_loss_excepted(m, 31) for m in (Mode.POSCTL, Mode.ALTCTL, Mode.STABILIZED,
                                                       Mode.ACRO, Mode.MANUAL))
    assert rc_loss_excepted(Mode.AUTO_MISSION, 1) and not rc_loss_excepted(Mode.AUTO_MISSION, 6)
    for mode in (Mode.AUTO_LOITER, Mode.AUTO_TAKEOFF, Mode.AUTO_LAND, Mode.AUTO_RTL,
                 Mode.AUTO_FOLLOW_TARGET, Mode.ORBIT):
        assert rc_loss_excepted(mode, 2) and not rc_loss_excepted(mode, 5)
    assert rc_loss_excepted(Mode.OFFBOARD, 4) and not rc_loss_excepted(Mode.OFFBOARD, 3)


@pytest.mark.parametrize("mode", [Mode.AUTO_LOITER, Mode.OFFBOARD, Mode.ORBIT])
def test_manual_control_loss_in_an_auto_mode_holds_then_returns(mode):
    r = Rig()                                    # COM_RCL_EXCEPT 0, NAV_RCL_ACT 2 Return
    c = r.flying(mode, STICKS)                   # the sticks were there at arming
    run(c, STICKS, 0.0, 1.0)
    assert c.mode is mode and not c.failsafe
    run(c, FLYING, 1.02, 1.02)                   # no input for COM_RC_LOSS_T (the view's)
    assert c.mode is Mode.AUTO_LOITER and c.failsafe
    assert r.texts[-2:] == ["Manual control lost", HOLD_TEXT]
    run(c, FLYING, 1.04, 5.98)                   # COM_FAIL_ACT_T 5 s of Hold
    assert c.mode is Mode.AUTO_LOITER
    run(c, FLYING, 6.02, 6.1)
    assert c.mode is Mode.AUTO_RTL and r.texts[-1] == "Failsafe activated"


@pytest.mark.parametrize("mode,mask", [(Mode.AUTO_LOITER, 2), (Mode.OFFBOARD, 4),
                                       (Mode.ORBIT, 2), (Mode.AUTO_FOLLOW_TARGET, 2)])
def test_com_rcl_except_ignores_the_loss_in_its_modes(mode, mask):
    r = Rig(COM_RCL_EXCEPT=mask)
    c = r.flying(mode, STICKS)
    run(c, STICKS, 0.0, 1.0)
    run(c, FLYING, 1.02, 10.0)
    assert c.mode is mode and not c.failsafe
    assert "Manual control lost" in r.texts and not [t for t in r.texts if "Failsafe" in t]


def test_without_manual_input_at_arming_or_since_there_is_nothing_to_lose():
    r = Rig()
    c = r.flying(Mode.AUTO_LOITER, FLYING)      # armed without sticks (takeoff, orbit, mission)
    run(c, FLYING, 0.0, 10.0)
    assert c.mode is Mode.AUTO_LOITER and not c.failsafe and r.texts[-1].startswith("Armed")
    run(c, STICKS, 10.02, 10.5)                   # the sticks come, then go: now it counts
    run(c, FLYING, 10.52, 11.2)
    assert c.failsafe and r.texts[-2:] == ["Manual control lost", HOLD_TEXT]


def test_no_return_while_landing_or_returning():
    for mode in (Mode.AUTO_LAND, Mode.AUTO_RTL):
        r = Rig()
        c = r.flying(mode, STICKS)
        run(c, STICKS, 0.0, 1.0)
        run(c, FLYING, 1.02, 8.0)
        assert c.mode is mode and not c.failsafe and r.texts[-1] == "Manual control lost"


def test_a_worse_failsafe_during_the_hold_replaces_the_delayed_action():
    r = Rig(NAV_DLL_ACT=3)                          # data link loss: Land
    c = r.flying(Mode.AUTO_LOITER, STICKS)
    run(c, STICKS, 0.0, 1.0)
    run(c, FLYING, 1.02, 2.0)                       # manual control lost: Hold, then Return
    assert r.texts[-1] == HOLD_TEXT
    run(c, FLYING._replace(gcs_link_lost=True), 2.02, 3.0)   # then Land instead
    assert c.mode is Mode.AUTO_LOITER
    run(c, FLYING._replace(gcs_link_lost=True), 3.02, 7.0)
    assert c.mode is Mode.AUTO_LAND


def test_terminate_and_hold_are_not_delayed():
    for action, mode in ((5, Mode.TERMINATION), (1, Mode.AUTO_LOITER)):
        r = Rig(NAV_RCL_ACT=action)
        c = r.flying(Mode.POSCTL, STICKS)
        run(c, STICKS, 0.0, 1.0)
        run(c, FLYING, 1.02, 1.6)
        assert c.mode is mode and c.failsafe and HOLD_TEXT not in r.texts


def test_while_landing_no_hold_before_land_and_no_data_link_action():
    r = Rig(NAV_RCL_ACT=3, NAV_DLL_ACT=2)
    c = r.flying(Mode.AUTO_LAND, STICKS)
    run(c, STICKS, 0.0, 1.0)
    run(c, FLYING._replace(gcs_link_lost=True), 1.02, 8.0)
    assert c.mode is Mode.AUTO_LAND and HOLD_TEXT not in r.texts
    assert "Manual control lost" in r.texts and "Connection to ground station lost" in r.texts


def test_current_mode_says_what_a_person_picked_while_a_failsafe_flies():
    r = Rig()
    c = r.flying(Mode.POSCTL, STICKS)
    run(c, STICKS, 0.0, 1.0)
    assert c.intended_mode is Mode.POSCTL
    run(c, FLYING, 1.02, 7.0)                   # Hold, then Return
    assert (c.mode, c.intended_mode) == (Mode.AUTO_RTL, Mode.POSCTL)
    assert c.request_mode(Mode.AUTO_LOITER, FLYING) == MAV_RESULT_ACCEPTED
    assert c.intended_mode is Mode.AUTO_LOITER
