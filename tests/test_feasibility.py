"""studies.feasibility: rotor thrusts needed to fly a reference exactly."""
from __future__ import annotations

import dataclasses
import math

import pytest

from offboard.controllers.base import ReferenceSample
from studies.feasibility import required_rotor_speed_rad_s, rotor_demand
from studies.harness import FunctionTrajectory
from mavcore.model.airframe import load_airframe
from mavcore.model.state import ExternalInput

ZERO = (0.0, 0.0, 0.0)


def _hover(t_s: float) -> ReferenceSample:
    return ReferenceSample(t_s, (0.0, 0.0, -2.0), ZERO, ZERO, ZERO, ZERO, 0.0, 0.0, 0.0)


class _Torque:
    """A constant external torque (FRD, N m), the scenario interface rotor_demand uses."""

    def __init__(self, torque_frd_nm):
        self.torque = torque_frd_nm

    def apply_mismatch(self, airframe):
        return airframe

    def sample(self, t_s, dt_s, state):
        return ExternalInput(torque_frd_nm=self.torque)


def test_hover_is_feasible_and_each_rotor_carries_a_quarter_of_the_weight():
    af = load_airframe("seed000")
    d = rotor_demand(af, _hover, None, 0.0, 1.0, 0.01)
    assert d.time_infeasible_s == 0.0 and d.windows_s == ()
    assert d.thrust_rotor_n == pytest.approx(af.weight_n / 4.0, rel=1e-9)
    assert d.peak_ratio == pytest.approx(af.hover_throttle, rel=1e-9)
    assert required_rotor_speed_rad_s(d, af.k_thrust_n_s2) == pytest.approx(af.hover_rotor_rad_s)


def test_climb_demanding_more_than_t_max_is_flagged_for_its_whole_duration():
    af = dataclasses.replace(load_airframe("seed000"), drag_lin_n_s_m=ZERO)  # thrust = m (g - a)
    # 2 g upwards (NED -z) plus gravity: 3 m g = 23.5 N > 4 T_max = 16.2 N.
    acc = (0.0, 0.0, -2.0 * 9.80665)
    ref = lambda t: ReferenceSample(t, (0.0, 0.0, -2.0 - 9.80665 * t * t), (0.0, 0.0, acc[2] * t),
                                    acc, ZERO, ZERO, 0.0, 0.0, 0.0)
    d = rotor_demand(af, ref, None, 0.0, 1.0, 0.01)
    assert d.peak_ratio == pytest.approx(3.0 * af.weight_n / af.max_total_thrust_n, rel=1e-3)
    assert d.time_above_max_s == pytest.approx(d.span_s + 0.01, abs=1e-9)  # every grid point
    assert d.time_below_min_s == 0.0 and len(d.windows_s) == 1


def test_yaw_torque_beyond_the_thrust_split_needs_reversed_rotors():
    af = load_airframe("seed000")
    c = af.torque_per_thrust_m
    # Yaw torque c (T2 + T4 - T1 - T3); at hover thrust W its largest value with T_i >= 0 is
    # c W. 2 c W needs one rotor pair at W and the other at -W / 2 each.
    d = rotor_demand(af, _hover, _Torque((0.0, 0.0, -2.0 * c * af.weight_n)), 0.0, 0.5, 0.01)
    assert d.min_thrust_n == pytest.approx(-af.weight_n / 4.0, rel=1e-6)
    assert d.time_below_min_s == pytest.approx(d.time_infeasible_s) and d.time_below_min_s > 0


def test_constant_rate_turn_needs_only_the_weight_and_the_centripetal_force():
    af = load_airframe("seed000")
    r, w = 2.0, 1.0
    traj = FunctionTrajectory(lambda t: (r * math.cos(w * t), r * math.sin(w * t), -2.0))
    d = rotor_demand(af, traj.sample, None, 0.0, 2.0, 0.002)
    total = d.thrust_rotor_n.sum(axis=1)
    m = af.mass_kg
    drag = af.drag_lin_n_s_m[0] * r * w          # the drag along the velocity, also carried
    expect = math.sqrt((m * 9.80665) ** 2 + (m * r * w * w) ** 2 + drag ** 2)
    assert total == pytest.approx(expect, rel=2e-3)
    assert d.time_infeasible_s == 0.0
