"""Unit: PX4 mode encoding in HEARTBEAT (custom_mode, base_mode) and decoding of mode requests.

Expected values are PX4's (src/modules/commander/px4_custom_mode.h: main mode in bits 16-23, sub
mode in bits 24-31; src/modules/mavlink/streams/HEARTBEAT.hpp with ModeUtil/control_mode.cpp for
base_mode), written out literally so that a change in mavcore.px4_mode cannot move the
expectation with it.
"""
from __future__ import annotations

import pytest

from mavcore.px4_mode import ARMING_BLOCKED, Mode

# mode: (custom_mode, base_mode disarmed), as PX4 sends them.
CONTRACT_TABLE = {
    Mode.MANUAL: (0x00010000, 81),
    Mode.ALTCTL: (0x00020000, 81),
    Mode.POSCTL: (0x00030000, 81),
    Mode.AUTO_READY: (0x01040000, 29),
    Mode.AUTO_TAKEOFF: (0x02040000, 29),
    Mode.AUTO_LOITER: (0x03040000, 29),
    Mode.AUTO_MISSION: (0x04040000, 29),
    Mode.AUTO_RTL: (0x05040000, 29),
    Mode.AUTO_LAND: (0x06040000, 29),
    Mode.ACRO: (0x00050000, 65),
    Mode.OFFBOARD: (0x00060000, 17),
    Mode.STABILIZED: (0x00070000, 81),
}


@pytest.mark.parametrize("mode", list(CONTRACT_TABLE), ids=lambda m: m.name)
def test_custom_and_base_mode_match_the_contract_table(mode):
    custom, base = CONTRACT_TABLE[mode]
    assert mode.custom_mode == custom
    assert mode.base_mode(armed=False) == base
    assert mode.base_mode(armed=True) == base | 128


def test_auto_land_custom_mode_is_the_decimal_value_clients_compare():
    assert Mode.AUTO_LAND.custom_mode == 100925440


def test_other_px4_modes_use_their_px4_numbers():
    assert (Mode.AUTO_FOLLOW_TARGET.main, Mode.AUTO_FOLLOW_TARGET.sub) == (4, 8)
    assert (Mode.AUTO_PRECLAND.main, Mode.AUTO_PRECLAND.sub) == (4, 9)
    assert Mode.TERMINATION.custom_mode == 10 << 16


@pytest.mark.parametrize("mode", list(Mode), ids=lambda m: m.name)
def test_every_mode_sets_custom_flag_and_never_hil(mode):
    for armed in (False, True):
        base = mode.base_mode(armed)
        assert base & 1, "MAVSDK decodes the mode only with base_mode bit 0"
        assert not base & 32, "HIL flag makes MAVSDK treat the vehicle as HITL"
        assert bool(base & 128) is armed
    assert mode.custom_mode & 0xFFFF == 0


@pytest.mark.parametrize("mode", list(Mode), ids=lambda m: m.name)
def test_round_trip_through_main_sub_and_custom_mode(mode):
    assert Mode.from_main_sub(mode.main, mode.sub) is mode
    assert Mode.from_custom_mode(mode.custom_mode) is mode


def test_auto_sub_mode_zero_means_hold():
    assert Mode.from_main_sub(4, 0) is Mode.AUTO_LOITER
    assert Mode.from_custom_mode(4 << 16) is Mode.AUTO_LOITER


@pytest.mark.parametrize("main_sub", [(0, 0), (8, 0), (11, 0), (4, 7), (4, 10), (255, 255)])
def test_unknown_main_or_auto_sub_mode_is_none(main_sub):
    assert Mode.from_main_sub(*main_sub) is None


def test_arming_is_blocked_in_rtl_land_and_termination_only():
    assert ARMING_BLOCKED == {Mode.AUTO_RTL, Mode.AUTO_LAND, Mode.TERMINATION, Mode.ORBIT}


def test_manual_modes_are_the_ones_needing_manual_control():
    manual = {m for m in Mode if m.is_manual}
    assert manual == {Mode.MANUAL, Mode.ALTCTL, Mode.POSCTL, Mode.ACRO, Mode.STABILIZED}
