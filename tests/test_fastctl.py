"""The C control tick (firmware/control/_fastctl.c) against the pure-Python cascade.

Both run the same arithmetic, so motor commands, the rate integrator, the derivative filter, the
saturation flags and the status record must agree to rounding: over random open-loop ticks
(saturation, landed, NaN/inf inputs, yaw weight 0..1, set_gains, reset, mode switches) and over
closed-loop flights with the physics.  Skipped only where the extension is not built.
"""
from __future__ import annotations

import math
import os
import random
import subprocess
import sys
from array import array

import pytest

from sitl_plant.firmware.control import cascade as cmod
from sitl_plant.firmware.control.cascade import Cascade, gains_from_params
from sitl_plant.firmware.control.params import CONTROL_PARAMS
from sitl_plant.physics import dynamics as dyn
from mavcore.model.airframe import load_airframe
from mavcore.model.rotation import q_from_euler
from mavcore.model.state import VehicleState

pytestmark = pytest.mark.skipif(
    "c" not in cmod.BACKENDS, reason="C tick unavailable (_fastctl not built, or SITL_PURE_PYTHON=1)")
NAN, INF = math.nan, math.inf
TOL = 1e-12


def _pair(name="x500", values=None):
    af = load_airframe(name)
    return (Cascade.for_airframe(af, values, backend="python"),
            Cascade.for_airframe(af, values, backend="c"))


def _diff(a, b) -> float:
    """Largest |a_i - b_i| over flat sequences; NaN only matches NaN (else inf)."""
    worst = 0.0
    for x, y in zip(a, b, strict=True):
        if x != x or y != y:
            if not (x != x and y != y):
                return INF
            continue
        worst = max(worst, abs(x - y))
    return worst


def _flat_status(c: Cascade) -> list[float]:
    st = c.status
    out = [*st.q_sp_wxyz, st.thrust_norm, *st.rates_sp_frd_rad_s, *st.torque_norm_frd]
    m = st.mixer
    if m is not None:
        out += [*m.motor_cmd, *m.saturation_positive, *m.saturation_negative,
                *m.torque_allocated_norm, m.thrust_allocated_norm]
    return out


def _flat_state(c: Cascade) -> list[float]:
    pos, neg = c.rate.saturation
    return [*c.rate.integrator, *c.rate.angular_accel_frd_rad_s2, *pos, *neg]


def _random_value(rng: random.Random, lo: float, hi: float) -> float:
    r = rng.random()
    if r < 0.03:
        return rng.choice((NAN, INF, -INF))
    return rng.uniform(lo, hi)


def _random_state(rng: random.Random) -> VehicleState:
    if rng.random() < 0.05:
        q = rng.choice(((NAN, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), (INF, 1.0, 0.0, 0.0)))
    elif rng.random() < 0.05:   # thrust axis exactly opposite the setpoint's: the corner case
        q = (0.0, 1.0, 0.0, 0.0)
    else:
        q = tuple(rng.uniform(-1.0, 1.0) for _ in range(4))
    omega = tuple(_random_value(rng, -12.0, 12.0) for _ in range(3))
    return VehicleState((0.0, 0.0, -1.0), (0.0, 0.0, 0.0), q, omega, (0.0,) * 4)


def _random_params(rng: random.Random) -> dict[str, float]:
    """A random parameter table within the declared ranges (yaw weight and D cutoff often at
    their ends, where the laws branch)."""
    values = {p.name: rng.uniform(p.min, p.max) for p in CONTROL_PARAMS}
    values["MC_YAW_WEIGHT"] = rng.choice((0.0, 1e-5, 1.0, rng.random()))
    values["IMU_DGYRO_CUTOFF"] = rng.choice((0.0, 30.0, rng.uniform(0.0, 1000.0)))
    return values


def _tick(c: Cascade, kind: str, args: tuple):
    if kind == "attitude":
        return c.update_attitude(*args)
    if kind == "rates":
        return c.update_rates(*args)
    if kind == "torque":
        return c.update_torque(*args)
    return c.update_position(*args)


def _random_args(rng: random.Random, kind: str):
    s = _random_state(rng)
    thrust = _random_value(rng, -0.2, 1.2)
    dt = rng.choice((0.004, 0.004, 1e-5, 0.05, NAN, INF, rng.uniform(0.0, 0.03)))
    landed = rng.random() < 0.2
    if kind == "attitude":
        q_sp = tuple(_random_value(rng, -1.0, 1.0) for _ in range(4))
        ff = _random_value(rng, -3.0, 3.0)
        return (q_sp, thrust, ff, s, dt, landed)
    if kind == "rates":
        return (tuple(_random_value(rng, -15.0, 15.0) for _ in range(3)), thrust, s, dt, landed)
    if kind == "torque":
        return (tuple(_random_value(rng, -1.5, 1.5) for _ in range(3)), thrust)
    sp = tuple(_random_value(rng, -3.0, 3.0) for _ in range(3))
    return (sp, (NAN,) * 3, (NAN,) * 3, rng.uniform(-3.0, 3.0), NAN, s, dt, landed)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_ticks_agree_with_the_python_reference(seed):
    rng = random.Random(seed)
    py, c = _pair()
    kinds = ["attitude"] * 10 + ["rates"] * 3 + ["torque", "position"]
    saturated = landed = 0
    for n in range(1500):
        if rng.random() < 0.01:
            g = gains_from_params(_random_params(rng))
            py.set_gains(g)
            c.set_gains(g)
        if rng.random() < 0.01:
            py.reset()
            c.reset()
        kind = rng.choice(kinds)
        args = _random_args(rng, kind)
        a, b = _tick(py, kind, args), _tick(c, kind, args)
        assert _diff(a, b) <= TOL, (n, kind, a, b)
        assert _diff(_flat_state(py), _flat_state(c)) <= TOL, (n, kind)
        assert _diff(_flat_status(py), _flat_status(c)) <= TOL, (n, kind)
        assert py.status.position == c.status.position
        assert py.attitude_target == c.attitude_target or \
            _diff([*py.attitude_target[0], py.attitude_target[1]],
                  [*c.attitude_target[0], c.attitude_target[1]]) == 0.0
        saturated += any(c.rate.saturation[0] + c.rate.saturation[1])
        landed += kind in ("attitude", "rates") and args[-1]
    # The sequence really visited the branches it is meant to cover.
    assert saturated > 100 and landed > 100


def _closed_loop(backend: str, name: str, seconds: float):
    """Physics at 1 kHz, attitude tick at 250 Hz: hover, then steps in roll/pitch/yaw large
    enough to saturate the mixer, a parameter change and a landing touch; returns the states."""
    af = load_airframe(name)
    c = Cascade.for_airframe(af, backend=backend)
    s = dyn.hover_state(af, (0.0, 0.0, -5.0))
    hover = af.hover_throttle
    out = []
    for k in range(int(seconds * 250)):
        t = k * 0.004
        if k == 300:
            c.set_gains(gains_from_params({**af.params, "MC_YAW_WEIGHT": 1.0,
                                           "MC_ROLLRATE_P": 0.3}))
        q_sp = q_from_euler(0.6 * math.sin(1.3 * t), -0.5 * math.sin(0.7 * t),
                               2.5 * (t > 0.8))
        thrust = hover * (1.0 + 0.6 * math.sin(2.1 * t))
        cmd = c.update_attitude(q_sp, thrust, 0.5 * math.cos(t), s, 0.004, landed=False)
        s = dyn.step_n(s, cmd, 0.001, 4, af)
        out.append((s, cmd, c.rate.integrator))
    return out


@pytest.mark.parametrize("name", ["x500", "seed001"])
def test_closed_loop_trajectories_identical(name):
    ref = _closed_loop("python", name, 3.0)
    fast = _closed_loop("c", name, 3.0)
    worst = 0.0
    for (sa, ca, ia), (sb, cb, ib) in zip(ref, fast, strict=True):
        worst = max(worst, _diff(dyn.flatten_state(sa), dyn.flatten_state(sb)),
                    _diff(ca, cb), _diff(ia, ib))
    assert worst <= 1e-9
    # The flight moved and saturated at some point (else the comparison proves little).
    assert max(abs(x.omega_frd_rad_s[2]) for x, _, _ in ref) > 1.0
    assert any(u in (1.0, load_airframe(name).params.get("MOT_IDLE", 0.05))
               for _, cmd, _ in ref for u in cmd)


def test_python_rate_update_continues_the_state_the_c_tick_left():
    """The state lives in the Python objects: a C tick followed by the Python law's update is
    the same as two Python ticks."""
    py, c = _pair()
    s = VehicleState.at_rest((0.0, 0.0, -2.0), 0.3, (0.0,) * 4)._replace(
        omega_frd_rad_s=(0.4, -0.2, 0.1))
    q_sp = q_from_euler(0.2, -0.1, 0.5)
    for _ in range(20):
        assert py.update_attitude(q_sp, 0.5, 0.0, s, 0.004) == c.update_attitude(
            q_sp, 0.5, 0.0, s, 0.004)
    assert any(c.rate.integrator)
    rates_sp = (1.0, -1.0, 0.5)
    assert py.rate.update(rates_sp, s.omega_frd_rad_s, 0.004) == \
        c.rate.update(rates_sp, s.omega_frd_rad_s, 0.004)
    assert py.rate.integrator == c.rate.integrator
    c.reset()
    assert c.rate.integrator == (0.0, 0.0, 0.0) and c.rate.saturation == ((False,) * 3,) * 2


def test_mixer_idle_change_reaches_the_c_tick():
    py, c = _pair()
    s = VehicleState.at_rest((0.0, 0.0, -2.0), 0.0, (0.0,) * 4)
    for m in (py.mixer, c.mixer):
        m.idle = 0.2
    args = ((1.0, 0.0, 0.0, 0.0), 0.0, 0.0, s, 0.004)
    assert py.update_attitude(*args) == c.update_attitude(*args) == (0.2,) * 4


def test_tick_rejects_buffers_of_the_wrong_shape():
    from sitl_plant.firmware.control import _fastctl
    good = [array("d", [0.0] * n) for n in (7, 17, 16, 33, 21)]
    _fastctl.Tick(*good)
    for i in range(5):
        bad = list(good)
        bad[i] = array("d", [0.0] * 3)
        with pytest.raises(ValueError):
            _fastctl.Tick(*bad)
    with pytest.raises(BufferError):
        _fastctl.Tick(*good[:4], b"x" * 168)      # read-only buffer
    with pytest.raises(ValueError):
        Cascade.for_airframe(load_airframe("x500"), backend="fortran")


def test_pure_python_is_selected_by_the_environment():
    code = ("from sitl_plant.firmware.control import cascade as c; "
            "print(c.BACKEND, c.BACKENDS, c._fastctl)")
    env = dict(os.environ, SITL_PURE_PYTHON="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[0] == "python" and out[-1] == "None"
