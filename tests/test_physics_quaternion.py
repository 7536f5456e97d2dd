"""Quaternion helpers (quaternion.py): convention body FRD -> NED, Hamilton, (w, x, y, z)."""
from __future__ import annotations

import math
import random

import pytest

from mavcore.model.rotation import (quat_angle_between, quat_conj, quat_from_axis_angle,
                                           quat_from_euler, quat_mul, quat_normalize,
                                           rotate_frd_to_ned, rotate_ned_to_frd)


def test_yaw_90_turns_body_forward_to_east():
    q = quat_from_euler(0.0, 0.0, math.pi / 2)
    assert rotate_frd_to_ned(q, (1.0, 0.0, 0.0)) == pytest.approx((0.0, 1.0, 0.0), abs=1e-15)


def test_pitch_up_points_body_forward_upwards():
    q = quat_from_euler(0.0, 0.3, 0.0)
    assert rotate_frd_to_ned(q, (1.0, 0.0, 0.0)) == pytest.approx(
        (math.cos(0.3), 0.0, -math.sin(0.3)))


def test_rotation_composes_and_inverts():
    rng = random.Random(5)
    for _ in range(50):
        a = quat_normalize(tuple(rng.uniform(-1, 1) for _ in range(4)))
        b = quat_normalize(tuple(rng.uniform(-1, 1) for _ in range(4)))
        v = tuple(rng.uniform(-3, 3) for _ in range(3))
        assert rotate_frd_to_ned(quat_mul(a, b), v) == pytest.approx(
            rotate_frd_to_ned(a, rotate_frd_to_ned(b, v)), abs=1e-12)
        assert rotate_ned_to_frd(a, rotate_frd_to_ned(a, v)) == pytest.approx(v, abs=1e-12)
        assert quat_angle_between(a, quat_mul(a, quat_conj(b))) == pytest.approx(
            quat_angle_between((1.0, 0.0, 0.0, 0.0), b), abs=1e-9)


@pytest.mark.parametrize("angle", [1e-9, 1e-4, 0.5, 3.0])
def test_angle_between_is_accurate_for_small_and_large_angles(angle):
    q0 = quat_from_euler(0.2, -0.3, 1.0)
    q1 = quat_mul(q0, quat_from_axis_angle((1.0, 2.0, -0.5), angle))
    assert quat_angle_between(q0, q1) == pytest.approx(angle, rel=1e-6)
    assert quat_angle_between(q0, tuple(-c for c in q1)) == pytest.approx(angle, rel=1e-6)


def test_zero_quaternion_is_rejected():
    with pytest.raises(ValueError):
        quat_normalize((0.0, 0.0, 0.0, 0.0))
