"""Mixer: exact inverse of the physics' allocation when unsaturated (every airframe), the
torque-mode units, and PX4's airmode-off saturation priorities."""
import math

import pytest

from sitl_plant.firmware.control.mixer import Mixer
from mavcore.model.airframe import list_airframes, load_airframe

AIRFRAMES = list_airframes()


def _wrench(af, cmd):
    """[T N, tau N*m] that the physics produces from steady rotor thrusts u_i * T_max."""
    t = [u * af.max_thrust_per_rotor_n for u in cmd]
    return [sum(e * ti for e, ti in zip(row, t)) for row in af.effectiveness_matrix()]


@pytest.mark.parametrize("name", AIRFRAMES)
def test_round_trip_through_the_physics_effectiveness(name):
    af = load_airframe(name)
    mixer = Mixer.from_airframe(af, idle=0.05)
    thrust, torque = 0.55, (0.1, -0.15, 0.05)
    out = mixer.mix(thrust, torque)
    assert not any(out.saturation_positive + out.saturation_negative)
    w = _wrench(af, out.motor_cmd)
    assert math.isclose(w[0], thrust * af.max_total_thrust_n, rel_tol=1e-9)
    for i in range(3):
        assert math.isclose(w[i + 1], torque[i] * af.max_torque_frd_nm[i], rel_tol=1e-9,
                            abs_tol=1e-12)


@pytest.mark.parametrize("name", AIRFRAMES)
def test_unit_torque_is_max_torque_frd(name):
    # Normalised torque 1 on an axis is the torque with the positive rotors at T_max and the
    # others at 0: from a 0.5 collective that is exactly reachable without saturation.
    af = load_airframe(name)
    mixer = Mixer.from_airframe(af, idle=0.0)
    for axis in range(3):
        torque = [0.0, 0.0, 0.0]
        torque[axis] = 1.0
        out = mixer.mix(0.5, tuple(torque))
        # x: all four rotors at 0 or 1; '+' roll/pitch: one pair at 0 and 1, the other at 0.5.
        assert sorted(round(u, 9) for u in out.motor_cmd) in ([0.0, 0.0, 1.0, 1.0],
                                                             [0.0, 0.5, 0.5, 1.0])
        w = _wrench(af, out.motor_cmd)
        assert math.isclose(w[axis + 1], af.max_torque_frd_nm[axis], rel_tol=1e-9)


def _mixer():
    return Mixer.from_airframe(load_airframe("x500"), idle=0.05)


def test_idle_and_clamp():
    out = _mixer().mix(0.0, (0.0, 0.0, 0.0))
    assert out.motor_cmd == (0.05, 0.05, 0.05, 0.05)
    out = _mixer().mix(5.0, (3.0, -3.0, 3.0))
    assert all(0.05 <= u <= 1.0 for u in out.motor_cmd)


def test_thrust_is_never_raised_to_unsaturate():
    # Low collective with a large roll demand: airmode off keeps the collective (it may only
    # shrink) and cuts the roll differential instead.
    out = _mixer().mix(0.1, (0.8, 0.0, 0.0))
    assert out.thrust_allocated_norm <= 0.1 + 1e-9
    assert out.saturation_positive[0]
    assert 0.0 < out.torque_allocated_norm[0] < 0.8


def test_roll_pitch_before_yaw_and_collective_kept_at_high_thrust():
    m = _mixer()
    out = m.mix(0.9, (0.2, 0.0, 0.6))
    # Roll is delivered in full; yaw is what gets cut; the thrust drops only a little.
    assert math.isclose(out.torque_allocated_norm[0], 0.2, abs_tol=1e-6)
    assert out.torque_allocated_norm[2] < 0.6 and out.saturation_positive[2]
    assert not out.saturation_positive[0]
    assert 0.75 < out.thrust_allocated_norm <= 0.9 + 1e-9


def test_non_finite_inputs_give_finite_commands():
    m = _mixer()
    for t in (math.nan, math.inf, -math.inf):
        for tau in ((math.nan, 0.0, 0.0), (math.inf, -math.inf, math.nan), (0.1, 0.1, 0.1)):
            out = m.mix(t, tau)
            assert all(math.isfinite(u) and 0.0 <= u <= 1.0 for u in out.motor_cmd)
