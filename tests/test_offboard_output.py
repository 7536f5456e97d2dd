"""offboard/output.py: what leaves the offboard is always finite and in range, and says so."""
from __future__ import annotations

import math

import pytest

from offboard.controllers import AttitudeCommand, TorqueCommand
from offboard.output import AttitudeOut, TorqueOut, normalise
from mavcore.model.airframe import load_airframe

AF = load_airframe("seed000")
NAN, INF = math.nan, math.inf


def test_in_range_commands_pass_unchanged():
    half = 0.5 * AF.max_total_thrust_n
    out = normalise(AttitudeCommand(half, (2.0, 0.0, 0.0, 0.0), 0.3), AF)
    assert out == AttitudeOut((1.0, 0.0, 0.0, 0.0), pytest.approx(0.5), 0.3, False)
    tau = tuple(0.5 * t for t in AF.max_torque_frd_nm)
    out = normalise(TorqueCommand(half, tau), AF)
    assert out == TorqueOut(pytest.approx((0.5, 0.5, 0.5)), pytest.approx(0.5), False)


@pytest.mark.parametrize("thrust, want", [(NAN, AF.hover_throttle), (INF, AF.hover_throttle), (-1.0, 0.0),
                                          (1e6, 1.0)])
def test_thrust_is_clamped_and_counted(thrust, want):
    out = normalise(AttitudeCommand(thrust, (1.0, 0.0, 0.0, 0.0), 0.0), AF)
    assert out.thrust_norm == pytest.approx(want) and out.clamped


@pytest.mark.parametrize("q", [(NAN, 0, 0, 0), (0.0, 0.0, 0.0, 0.0), (INF, 0, 0, 1)])
def test_unusable_quaternion_becomes_level(q):
    out = normalise(AttitudeCommand(1.0, q, NAN), AF)
    assert out.q_wxyz == (1.0, 0.0, 0.0, 0.0) and out.yaw_rate_ff_rad_s == 0.0 and out.clamped


def test_torques_are_clamped_per_axis():
    out = normalise(TorqueCommand(1.0, (NAN, 1e3, -1e3)), AF)
    assert out.torque_norm_frd == (0.0, 1.0, -1.0) and out.clamped
