"""The C accelerator (_fastdyn.c) against the pure-Python reference of dynamics.py.

Both implement the same arithmetic, so they must agree to rounding over seconds of flight,
including landing, resting on the ground and take-off.  Skipped only if the extension is not
built (python setup.py build_ext --inplace).
"""
from __future__ import annotations

import math
import random

import pytest

from sitl_plant.physics import dynamics as dyn
from mavcore.model.airframe import list_airframes, load_airframe
from mavcore.model.rotation import q_from_euler, q_normalize
from mavcore.model.state import ExternalInput, VehicleState

pytestmark = pytest.mark.skipif("c" not in dyn.BACKENDS,
                                reason="C extension sitl_plant.physics._fastdyn not built")
DT = 1e-3
WIND = ExternalInput((2.0, -1.5, 0.3), (0.2, -0.1, 0.4), (0.01, -0.02, 0.005))


def _max_diff(a: VehicleState, b: VehicleState) -> float:
    return max(abs(x - y) for x, y in zip(dyn.flatten_state(a), dyn.flatten_state(b)))


@pytest.mark.parametrize("name", list_airframes())
def test_derivative_agrees_at_random_states(name):
    model = load_airframe(name)
    c = dyn.coefficients(model)
    rng = random.Random(7)
    for _ in range(200):
        q = q_normalize(tuple(rng.uniform(-1, 1) for _ in range(4)))
        x = ([rng.uniform(-50, 50) for _ in range(6)] + list(q)
             + [rng.uniform(-10, 10) for _ in range(3)]
             + [rng.uniform(0, model.rotor_max_rad_s) for _ in range(4)])
        oc = [rng.uniform(0, model.rotor_max_rad_s) for _ in range(4)]
        e = [rng.uniform(-5, 5) for _ in range(9)]
        ref = dyn._deriv(x, oc, c, e)
        fast = dyn._fastdyn.derivative(x, oc, c, e, dyn._G)
        for a, b in zip(ref, fast):
            assert abs(a - b) <= 1e-12 * max(1.0, abs(a))


def _manoeuvre():
    """(command, steps) pieces: spin up on the ground, take off, turn hard, cut motors, fall,
    land tilted and rest (3.7 s in all)."""
    return [((0.3, 0.3, 0.3, 0.3), 300), ((0.9, 0.9, 0.9, 0.9), 700), ((0.9, 0.8, 0.85, 0.75), 200),
            ((1.0, 0.2, 0.9, 0.3), 200), ((0.2, 1.0, 0.3, 0.9), 200),
            ((0.0, 0.0, 0.0, 0.0), 1600), ((0.05, 0.05, 0.05, 0.05), 500)]


@pytest.mark.parametrize("name", ["x500", "seed001", "seed003"])
def test_backends_agree_through_flight_and_ground_contact(name):
    model = load_airframe(name)
    s_py = s_c = VehicleState.at_rest(yaw_rad=0.4)
    touched_down = took_off = False
    worst = 0.0
    for u, steps in _manoeuvre():
        for _ in range(steps // 50):
            s_py = dyn.py_step_n(s_py, u, DT, 50, model, WIND)
            s_c = dyn.c_step_n(s_c, u, DT, 50, model, WIND)
            worst = max(worst, _max_diff(s_py, s_c))
            took_off |= s_py.pos_ned_m[2] < -0.5
            touched_down |= took_off and s_py.pos_ned_m[2] == 0.0
    assert took_off and touched_down               # the run did exercise both regimes
    assert s_c.pos_ned_m[2] == 0.0
    # Bit-identical on x86-64 with glibc; 1e-12 leaves room for another libm's last ulp.
    assert worst < 1e-12
    assert type(s_c) is VehicleState


def test_c_step_n_validates_inputs():
    model = load_airframe("x500")
    s = VehicleState.at_rest((0.0, 0.0, -1.0), 0.0)
    with pytest.raises(ValueError):
        dyn.c_step_n(s, (0.5, 0.5, 0.5), DT, 1, model)             # three motors
    with pytest.raises(ValueError):
        dyn.c_step_n(s._replace(q_wxyz=(1.0, 0.0, 0.0)), (0.5,) * 4, DT, 1, model)
    with pytest.raises(ValueError):
        dyn.c_step_n(s, (0.5,) * 4, DT, -1, model)
    with pytest.raises(TypeError):
        dyn.c_step_n(s, (0.5, "x", 0.5, 0.5), DT, 1, model)


def test_tilted_start_on_ground_agrees():
    model = load_airframe("seed000")
    s = VehicleState((0.0, 0.0, 0.0), (0.5, 0.0, 0.2), q_from_euler(0.3, 0.2, 2.0),
                     (1.0, 0.0, -1.0), (0.0,) * 4)
    a = dyn.py_step_n(s, (0.0,) * 4, DT, 400, model)
    b = dyn.c_step_n(s, (0.0,) * 4, DT, 400, model)
    assert _max_diff(a, b) < 1e-12
    assert a.q_wxyz[1] == 0.0 and math.isclose(a.q_wxyz[0] ** 2 + a.q_wxyz[3] ** 2, 1.0)
