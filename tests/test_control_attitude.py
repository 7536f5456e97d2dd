"""Attitude controller over a grid of attitudes, antipodal quaternions included (after PX4's
AttitudeControlTest): outputs finite, bounded, of the right sign, and the closed kinematic loop
converges from every grid point even when the state flips to its antipodal quaternion."""
import itertools
import math

import pytest

from sitl_plant.firmware.control.attitude import AttitudeController, AttitudeGains
from mavcore.model.rotation import (q_angle_between, q_canonical, q_conj, q_from_euler, q_mul,
                                    q_normalize)

ANGLES = [-math.pi + 1e-3, -2.0, -math.pi / 2, -0.5, 0.0, 0.5, math.pi / 2, 2.5]
GRID = [q_from_euler(r, p, y) for r, p, y in itertools.product(ANGLES[::2], ANGLES[1::2],
                                                                  ANGLES[::3])]
LIMITS = (math.radians(220), math.radians(220), math.radians(200))


def _neg(q):
    return (-q[0], -q[1], -q[2], -q[3])


def _axis_angle_q(w):
    a = math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
    if a < 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    s = math.sin(0.5 * a) / a
    return (math.cos(0.5 * a), w[0] * s, w[1] * s, w[2] * s)


def test_zero_error_gives_zero_rates():
    ac = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), 0.4, LIMITS))
    for q in GRID[:10]:
        assert all(abs(r) < 1e-9 for r in ac.update(q, q, 0.0))


def test_grid_bounded_finite_and_antipodal_invariant():
    ac = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), 0.4, LIMITS))
    for q_sp in GRID:
        for q in GRID:
            r = ac.update(q_sp, q, 0.0)
            assert all(math.isfinite(v) for v in r)
            assert all(abs(v) <= lim + 1e-12 for v, lim in zip(r, LIMITS))
            for other in (ac.update(_neg(q_sp), q, 0.0), ac.update(q_sp, _neg(q), 0.0)):
                assert all(abs(a - b) < 1e-9 for a, b in zip(r, other))


def test_rates_point_along_the_error_with_full_yaw_weight():
    # With MC_YAW_WEIGHT = 1 the law is K * 2 * canonical(q^-1 q_sp).xyz: for positive gains
    # the rate has a positive projection on the error axis, so the error angle decreases.
    ac = AttitudeController(AttitudeGains((5.0, 4.0, 3.0), 1.0, (1e6, 1e6, 1e6)))
    for q_sp in GRID:
        for q in GRID:
            e = q_canonical(q_mul(q_conj(q), q_sp))
            angle = q_angle_between(q, q_sp)
            if angle < 1e-6 or angle > math.pi - 1e-3:
                continue
            r = ac.update(q_sp, q, 0.0)
            assert r[0] * e[1] + r[1] * e[2] + r[2] * e[3] > 0.0
            q_next = q_normalize(q_mul(q, _axis_angle_q(tuple(1e-3 * v for v in r))))
            assert q_angle_between(q_next, q_sp) < angle


@pytest.mark.parametrize("yaw_weight", [0.4, 1.0])
def test_kinematic_loop_converges_from_every_grid_point(yaw_weight):
    # PX4's convergence test: rotate the state by the rate setpoint (1 s steps with small gains)
    # and flip it to its antipodal quaternion every step to catch unwinding.
    ac = AttitudeController(AttitudeGains((0.5, 0.6, 0.3), yaw_weight, (1e6, 1e6, 1e6)))
    for q_sp in GRID[::3]:
        for q0 in GRID[1::3]:
            q = q0
            for _ in range(150):
                q = _neg(q_normalize(q_mul(q, _axis_angle_q(ac.update(q_sp, q, 0.0)))))
                if q_angle_between(q, q_sp) < 1e-4:
                    break
            assert q_angle_between(q, q_sp) < 1e-4


def test_tilt_is_prioritised_over_yaw():
    # Reduced attitude (Brescianini 2013 sec. 3): with yaw weight 0 a mixed tilt + yaw error is
    # answered by the shortest tilt alone, about the axis e_z x e_z_d, with no yaw rate.
    q_sp = q_from_euler(0.5, 0.0, 1.0)
    q = (1.0, 0.0, 0.0, 0.0)
    r = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), 0.0, (1e6,) * 3)).update(q_sp, q)
    w, x, y, z = q_sp
    ez_d = (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))
    axis = (-ez_d[1], ez_d[0], 0.0)             # (0, 0, 1) x e_z_d
    assert abs(r[2]) < 1e-9
    assert abs(r[0] * axis[1] - r[1] * axis[0]) < 1e-9 and r[0] * axis[0] + r[1] * axis[1] > 0
    # The yaw part grows with the weight; MC_YAW_P / MC_YAW_WEIGHT keeps small-error yaw gain.
    yaw_only = q_from_euler(0.0, 0.0, 0.01)
    for weight in (0.2, 0.4, 1.0):
        ry = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), weight, (1e6,) * 3)).update(
            yaw_only, q)
        assert math.isclose(ry[2], 2.8 * 2 * math.sin(0.005 * weight) / weight, rel_tol=1e-6)


def test_yaw_rate_feed_forward_is_about_the_world_down_axis():
    ac = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), 0.4, (1e6,) * 3))
    q = q_from_euler(0.0, math.radians(30), 0.0)    # pitched: world z has a body x part
    r = ac.update(q, q, 1.0)
    assert math.isclose(r[2], math.cos(math.radians(30)), rel_tol=1e-9)
    assert math.isclose(r[0], -math.sin(math.radians(30)), rel_tol=1e-9)
    assert ac.update(q, q, math.nan) == (0.0, 0.0, 0.0)
