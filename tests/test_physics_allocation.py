"""Motor order, spin directions and effectiveness / allocation matrices (allocation.py)."""
from __future__ import annotations

import math
import random

import pytest

from mavcore.model import allocation as al
from mavcore.model.airframe import list_airframes, load_airframe


@pytest.mark.parametrize("name", list_airframes())
def test_wrench_thrusts_wrench_round_trip(name):
    model = load_airframe(name)
    e, a = model.effectiveness_matrix(), model.allocation_matrix()
    rng = random.Random(3)
    for _ in range(100):
        wrench = (rng.uniform(0, 40), *(rng.uniform(-2, 2) for _ in range(3)))
        back = al.wrench_from_thrusts(e, al.thrusts_from_wrench(a, wrench))
        assert max(abs(x - y) for x, y in zip(back, wrench)) < 1e-12 * 40
        thrusts = tuple(rng.uniform(0, 10) for _ in range(4))
        again = al.thrusts_from_wrench(a, al.wrench_from_thrusts(e, thrusts))
        assert max(abs(x - y) for x, y in zip(again, thrusts)) < 1e-12 * 10


def test_plus_matches_the_seed_mixer_in_frd():
    l, c = 0.2, 0.015
    e = al.effectiveness_matrix("+", l, c)
    t = (1.0, 2.0, 3.0, 4.5)
    total, tx, ty, tz = al.wrench_from_thrusts(e, t)
    # Seed 001 eq. (8) / seed 000 section 2, written in FRD (allocation.py docstring).
    assert total == pytest.approx(sum(t))
    assert tx == pytest.approx(l * (t[3] - t[1]))
    assert ty == pytest.approx(l * (t[0] - t[2]))
    assert tz == pytest.approx(c * (-t[0] + t[1] - t[2] + t[3]))


def test_x_is_px4_quad_x():
    rotors = al.rotor_layout("x", math.sqrt(2.0))
    flat = [v for r in rotors for v in (r.x_frd_m, r.y_frd_m)]
    assert flat == pytest.approx([1, 1, -1, -1, 1, -1, -1, 1])   # FR, RL, FL, RR
    assert [r.spin for r in rotors] == [-1, -1, +1, +1]      # CCW, CCW, CW, CW
    e = al.effectiveness_matrix("x", math.sqrt(2.0), 0.016)
    # PX4: motor 1 (front-right, CCW) rolls left, pitches up and yaws right.
    assert e[1][0] < 0 and e[2][0] > 0 and e[3][0] > 0


def test_max_torque_uses_positive_rotors_at_full_thrust():
    x500 = load_airframe("x500")
    a = x500.arm_length_m / math.sqrt(2.0)
    t = x500.max_thrust_per_rotor_n
    assert x500.max_torque_frd_nm == pytest.approx((2 * a * t, 2 * a * t,
                                                    2 * x500.torque_per_thrust_m * t))
    seed = load_airframe("seed001")
    t = seed.max_thrust_per_rotor_n
    assert seed.max_torque_frd_nm == pytest.approx((seed.arm_length_m * t, seed.arm_length_m * t,
                                                    2 * seed.torque_per_thrust_m * t))


def test_singular_matrix_and_unknown_geometry_are_rejected():
    with pytest.raises(ValueError):
        al.invert4(((1, 1, 1, 1), (0, 0, 0, 0), (1, 0, 0, 0), (0, 1, 0, 0)))
    with pytest.raises(ValueError):
        al.rotor_layout("h", 0.2)
