"""smc / smc_torque: the integral sliding surface and the constant-rate reaching term (ours,
docs/controllers/smc.md) against 000 sec. 3.1's law (lambda_I = eps = 0)."""
from __future__ import annotations

import math

import pytest

from offboard.controllers import make_controller
from offboard.controllers.base import ModelParams, ReferenceSample, VehicleEstimate
from offboard.controllers.smc import PAPER_GAINS, SMC_V1_GAINS, reaching
from studies.harness import FunctionTrajectory, simulate
from mavcore.model.airframe import load_airframe
from mavcore.model.state import VehicleState

AF = load_airframe("seed000")
HOLD = (0.0, 0.0, -2.0)
NO_INTEGRAL = {"lambda_i_pos_1_s2": (0.0, 0.0, 0.0)}


def test_reaching_law_is_000s_with_eps_zero_and_bounded_with_eps():
    s, eta, alpha, phi = 0.05, 2.0, 0.5, 0.5
    assert math.isclose(reaching(s, eta, alpha, phi), eta * s ** alpha * s / phi)
    assert math.isclose(reaching(s, eta, alpha, phi, 1.0), (1.0 + eta * s ** alpha) * s / phi)
    assert math.isclose(reaching(-3.0, eta, alpha, phi, 1.0), -(1.0 + eta * 3.0 ** alpha))


def test_paper_and_v1_presets_switch_the_integral_off():
    for preset in (PAPER_GAINS, SMC_V1_GAINS):
        g = make_controller("smc", AF, **preset).gains
        assert g.lambda_i_pos_1_s2 == (0.0, 0.0, 0.0) and g.eps_pos_m_s2 == (0.0, 0.0, 0.0)


def _hover_z_error_m(law: str, gains: dict) -> float:
    """Mean altitude error (m, NED, + = low) over the last 2 s of an 8 s hover, flown with a
    model 0.1 kg lighter than the plant: a constant ~1 N shortfall in the thrust feed-forward
    (the size of 000's mean d_z on seed000)."""
    light = ModelParams.of(AF)._replace(mass_kg=AF.mass_kg - 0.1)
    w = AF.hover_rotor_rad_s
    r = simulate(make_controller(law, light, **gains), FunctionTrajectory(lambda t: HOLD),
                 "seed000", "calm", 0, 8.0, state0=VehicleState.at_rest(HOLD, 0.0, (w,) * 4))
    tail = [p[2] - HOLD[2] for t, p in zip(r.t_s, r.pos_ned_m) if t > 6.0]
    return sum(tail) / len(tail)


@pytest.mark.parametrize("law", ["smc", "smc_torque"])
def test_integral_surface_removes_constant_disturbance_offset(law):
    plain = _hover_z_error_m(law, NO_INTEGRAL)
    integral = _hover_z_error_m(law, {"lambda_i_pos_1_s2": (0.0, 0.0, 4.0)})
    assert plain > 0.1, plain                 # 000's surface: e = s / lambda with s != 0
    assert abs(integral) < 0.01, integral     # the integral takes the disturbance up


def test_anti_windup_integrates_only_near_the_surface():
    c = make_controller("smc", AF)
    ref = ReferenceSample(0.0, HOLD, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, 0.0, 0.0, 0.0)
    far = VehicleEstimate(0.0, (0.0, 0.0, 0.0), (0.0,) * 3, (1.0, 0.0, 0.0, 0.0), (0.0,) * 3)
    for _ in range(100):                      # 2 m low: |e_dot + lambda e| = 6 m/s > Phi
        c.update(far, ref, 0.01)
    assert c.integral[2] == 0.0
    near = far._replace(pos_ned_m=(0.0, 0.0, -1.95))
    for _ in range(100):                      # 5 cm low (e = -0.05 m): inside the layer
        c.update(near, ref, 0.01)
    assert -0.05 - 1e-9 <= c.integral[2] < -0.045   # int e dt over <= 1 s
    c.reset()
    assert c.integral == [0.0] * 6
