"""Rate controller (PX4 rate_control): P/I/D/FF terms, anti-windup, limits, reset, NaN."""
import math

from sitl_plant.firmware.control.rate import RateController, RateGains

GAINS = RateGains(p=(0.15, 0.15, 0.2), i=(0.2, 0.2, 0.1), d=(0.003, 0.003, 0.0),
                  ff=(0.0, 0.0, 0.0), int_lim=(0.3, 0.3, 0.3), dgyro_cutoff_hz=0.0)


def test_proportional_term_has_the_sign_and_size_of_the_error():
    rc = RateController(GAINS)
    tau = rc.update((1.0, -0.5, 0.2), (0.0, 0.0, 0.0), 0.004)
    assert math.isclose(tau[0], 0.15 * 1.0)
    assert math.isclose(tau[1], 0.15 * -0.5)
    assert math.isclose(tau[2], 0.2 * 0.2)


def test_integrator_accumulates_then_is_limited():
    rc = RateController(GAINS)
    for _ in range(250):
        rc.update((0.5, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    # 1 s at 0.5 rad/s error with I 0.2 -> 0.1 (the i_factor is ~1 at this error).
    assert math.isclose(rc.integrator[0], 0.1, rel_tol=0.01)
    for _ in range(5000):
        rc.update((0.5, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    assert rc.integrator[0] == 0.3


def test_integrator_frozen_in_the_saturated_direction_only():
    rc = RateController(GAINS)
    rc.set_saturation((True, False, False), (False, False, False))
    for _ in range(100):
        rc.update((1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    assert rc.integrator[0] == 0.0
    for _ in range(100):
        rc.update((-1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    assert rc.integrator[0] < 0.0   # unwinding away from the saturation is allowed


def test_landed_freezes_the_integrator_and_reset_clears_it():
    rc = RateController(GAINS)
    rc.update((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), 0.004, landed=True)
    assert rc.integrator == (0.0, 0.0, 0.0)
    rc.update((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), 0.004)
    assert all(v > 0.0 for v in rc.integrator)
    rc.reset()
    assert rc.integrator == (0.0, 0.0, 0.0)


def test_derivative_acts_on_the_measurement_against_its_change():
    rc = RateController(GAINS)
    rc.update((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    tau = rc.update((0.0, 0.0, 0.0), (0.04, 0.0, 0.0), 0.004)   # 10 rad/s^2
    assert math.isclose(tau[0], 0.15 * -0.04 - 0.003 * 10.0, rel_tol=1e-9)
    # A setpoint step alone produces no derivative kick.
    rc.reset()
    rc.update((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    tau = rc.update((1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    assert math.isclose(tau[0], 0.15, rel_tol=1e-6)


def test_feed_forward_and_output_clamp():
    g = GAINS._replace(ff=(0.1, 0.0, 0.0))
    rc = RateController(g)
    tau = rc.update((2.0, 0.0, 0.0), (2.0, 0.0, 0.0), 0.004)
    assert math.isclose(tau[0], 0.2)
    tau = rc.update((100.0, -100.0, 100.0), (0.0, 0.0, 0.0), 0.004)
    assert tau[0] == 1.0 and tau[1] == -1.0 and tau[2] == 1.0


def test_nan_measurement_does_not_poison_the_state():
    rc = RateController(GAINS._replace(dgyro_cutoff_hz=30.0))
    rc.update((0.1, 0.0, 0.0), (math.nan, 0.0, 0.0), 0.004)
    assert all(math.isfinite(v) for v in rc.integrator)
    for _ in range(3):
        tau = rc.update((0.1, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    assert all(math.isfinite(v) for v in tau)
    assert all(math.isfinite(v) for v in rc.angular_accel_frd_rad_s2)
