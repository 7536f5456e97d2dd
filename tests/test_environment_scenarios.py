"""Shipped scenarios: contract over list_scenarios(), the seed papers' formulas, determinism."""
import dataclasses
import math

import pytest

from mavcore.model.airframe import load_airframe
from mavcore.model.state import ExternalInput, VehicleState
from sitl_plant.environment import (DEFAULT_SCENARIO, Fault, Scenario, list_scenarios,
                                    load_scenario)

DT = 0.001
HOVER = VehicleState.at_rest((0.0, 0.0, -2.0))
MOVING = VehicleState((1.0, -2.0, -5.0), (2.0, -1.0, 0.5), (1.0, 0.0, 0.0, 0.0),
                      (0.3, -0.2, 0.1), (500.0, 500.0, 500.0, 500.0))
SEED_SCENARIOS = ["calm", "seed000_lemniscate", "seed001_wind", "seed002_gust", "seed003_case1",
                  "seed003_case2", "seed004_helix", "constant_wind", "gusty", "dryden_light",
                  "dryden_moderate"]


def _run(s: Scenario, n: int, state=HOVER) -> list[ExternalInput]:
    return [s.sample(k * DT, DT, state) for k in range(n)]


def test_required_scenarios_are_shipped_and_calm_is_default():
    assert set(SEED_SCENARIOS) <= set(list_scenarios())
    assert DEFAULT_SCENARIO == "calm" and load_scenario().is_empty


@pytest.mark.parametrize("name", list_scenarios())
def test_every_scenario_loads_and_samples_finite_floats(name):
    s = load_scenario(name)
    assert s.name == name and s.description
    assert s.airframe is None or isinstance(s.airframe, str)
    assert s.base_altitude_m is None or math.isfinite(s.base_altitude_m)
    for out in _run(s, 3000, MOVING):
        assert isinstance(out, ExternalInput)
        values = (*out.wind_ned_m_s, *out.force_ned_n, *out.torque_frd_nm)
        assert len(values) == 9
        assert all(type(v) is float and math.isfinite(v) for v in values), out
    s.reset()
    assert _run(s, 50, MOVING) == _run(load_scenario(name), 50, MOVING)


@pytest.mark.parametrize("name", ["seed001_wind", "gusty", "dryden_light"])
def test_same_seed_repeats_bit_identically_and_another_seed_differs(name):
    a, b = load_scenario(name, seed=42), load_scenario(name, seed=42)
    run_a = _run(a, 2000)
    assert run_a == _run(b, 2000)
    assert _run(load_scenario(name, seed=43), 2000) != run_a
    a.reset()                      # restart from the same seed
    assert _run(a, 2000) == run_a
    a.reset(43)                    # a new seed
    assert a.seed == 43 and _run(a, 2000) != run_a


@pytest.mark.parametrize("t", [0.0, 0.125, 0.25, 0.6, 1.75, 13.3])
def test_seed000_split_and_frame(t):
    out = load_scenario("seed000_lemniscate").sample(t, DT, HOVER)
    d = 10 + 20 * math.sin(2 * math.pi * t)
    # Paper (z up): z'' = ... - d_z/m with d_z = 0.1 d, phi'' = ... - d_phi/I_x with 0.15 d, etc.
    # NED/FRD: down = -(up), body y and z flip sign.
    assert out.force_ned_n == pytest.approx((0.0, 0.0, 0.1 * d), abs=1e-12)
    assert out.torque_frd_nm == pytest.approx((-0.15 * d, 0.15 * d, 0.1 * d), abs=1e-12)
    assert out.wind_ned_m_s == (0.0, 0.0, 0.0)


def test_seed000_flags():
    paper, feasible = load_scenario("seed000_lemniscate"), load_scenario("seed000_lemniscate_feasible")
    assert paper.as_in_paper and not feasible.as_in_paper
    assert paper.airframe == "seed000" and paper.base_altitude_m > 1.0  # z_d = sin dips to -1 m
    peak = feasible.sample(0.25, DT, HOVER)   # d = 30
    assert abs(peak.torque_frd_nm[0]) < abs(paper.sample(0.25, DT, HOVER).torque_frd_nm[0]) / 10


def test_seed001_eq29_structure_and_noise_range():
    s = load_scenario("seed001_wind", seed=9)
    for k, out in enumerate(_run(s, 2000)):
        t = k * DT
        big_d = out.torque_frd_nm[1]                 # d_theta = D, sign flips twice
        noise = big_d - (10 + 20 * math.sin(2 * math.pi * t))
        assert 0.0 <= noise < 1.0 + 1e-12            # rand() on [0, 1)
        assert out.torque_frd_nm[0] == pytest.approx(-big_d, rel=1e-12)
        assert out.torque_frd_nm[2] == pytest.approx(0.001 * big_d, rel=1e-12)
        assert out.force_ned_n[2] == pytest.approx(0.1 * big_d, rel=1e-12)
    xs = [o.force_ned_n[0] for o in _run(s, 3)]
    assert len(set(xs)) == 3                         # the Gauss-Markov x force moves


def test_seed002_step_gust_and_fault_record():
    s = load_scenario("seed002_gust")
    assert s.sample(4.999, DT, HOVER).torque_frd_nm == (0.0, 0.0, 0.0)
    assert s.sample(5.0, DT, HOVER).torque_frd_nm == (0.5, 0.0, 0.0)
    assert s.sample(60.0, DT, HOVER).torque_frd_nm == (0.5, 0.0, 0.0)
    assert s.faults == (Fault(time_s=10.0, channel="roll", type="bias", value=0.2, unit="rad"),)


def test_linear_drag_opposes_air_relative_motion(tmp_path):
    path = tmp_path / "drag.toml"
    path.write_text('description = "drag"\n[[wind]]\nkind = "constant"\nned_m_s = [1.0, 0, 0]\n'
                    '[[disturbance]]\nkind = "linear_drag"\nforce_n_per_m_s = [0.1, 0.2, 0.3]\n'
                    'torque_nm_per_rad_s = 0.01\n')
    out = load_scenario(path).sample(1.0, DT, MOVING)   # air-relative velocity (1, -1, 0.5)
    assert out.force_ned_n == pytest.approx((-0.1 * 1.0, 0.2 * 1.0, -0.3 * 0.5))
    assert out.torque_frd_nm == pytest.approx((-0.003, 0.002, -0.001))


def test_seed003_case1_leaves_drag_to_the_airframe():
    s = load_scenario("seed003_case1")
    assert s.airframe == "seed003" and s.is_empty


@pytest.mark.parametrize("name, scale", [("seed003_case2", 1.3), ("seed003_case2_minus30", 0.7)])
@pytest.mark.parametrize("t", [0.0, 3.0, 17.5])
def test_seed003_case2_accelerations_on_the_true_plant(name, scale, t):
    s = load_scenario(name)
    out = s.sample(t, DT, MOVING)                    # no drag block: state does not matter
    m, inertia = 0.486 * scale, [i * scale for i in (3.827e-3, 3.827e-3, 7.6566e-3)]
    a, alpha = 0.01 * math.cos(0.1 * t), 0.5 * math.cos(0.7 * t)
    assert out.force_ned_n == pytest.approx((m * a, -m * a, -m * a), abs=1e-15)
    assert out.torque_frd_nm == pytest.approx(
        (inertia[0] * alpha, -inertia[1] * alpha, -inertia[2] * alpha), abs=1e-15)
    assert s.mismatch.mass_scale == scale and s.mismatch.inertia_scale == (scale,) * 3


@pytest.mark.parametrize("t", [0.0, 1.0, 7.7])
def test_seed004_delta_v_acts_on_the_payload(t):
    s = load_scenario("seed004_helix")
    out, on_payload = s.sample_with_payload(t, DT, HOVER)
    # Paper x, y, z (z up) read as north, west, up; the force is on the payload, not the vehicle.
    assert on_payload == pytest.approx(
        (0.2 * math.sin(0.8 * t), -0.1 * math.cos(0.6 * t), -0.15), abs=1e-12)
    assert out == ExternalInput() and s.sample(t, DT, HOVER) == ExternalInput()


def test_seed004_payload_is_the_papers():
    from mavcore.model.payload import PayloadParams
    s = load_scenario("seed004_helix")
    assert s.payload == PayloadParams(0.6, 0.8, (0.0, 0.0, 0.0), 0.05, 5000.0, 20.0)
    assert s.payload_reset_offset_ned_m == (0.25, 0.0, 0.0)      # e_px(0) = 0.25 m
    assert not s.is_empty


def test_a_scenario_without_payload_has_none():
    s = load_scenario("seed003_case1")
    assert s.payload is None and s.sample_with_payload(0.0, DT, HOVER)[1] == (0.0, 0.0, 0.0)


def test_gusty_step_gust_window():
    s = load_scenario("gusty")
    before, during, after = (s.sample(t, DT, HOVER) for t in (4.99, 5.0, 7.0))
    # The Gauss-Markov part moves little in 10 ms (tau 3 s); the 4 m/s east step dominates.
    assert during.wind_ned_m_s[1] - before.wind_ned_m_s[1] == pytest.approx(4.0, abs=0.3)
    assert after.wind_ned_m_s[1] - during.wind_ned_m_s[1] == pytest.approx(-4.0, abs=0.3)


@dataclasses.dataclass(frozen=True)
class _Airframe:
    name: str
    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]


def test_apply_mismatch_scales_a_frozen_dataclass():
    nominal = _Airframe("seed003", 0.486, (3.827e-3, 3.827e-3, 7.6566e-3))
    true = load_scenario("seed003_case2").apply_mismatch(nominal)
    assert true.mass_kg == pytest.approx(0.486 * 1.3)
    assert true.inertia_kg_m2 == pytest.approx((4.9751e-3, 4.9751e-3, 9.95358e-3))
    assert true.name == "seed003" and nominal.mass_kg == 0.486
    assert load_scenario("calm").apply_mismatch(nominal) is nominal
    with pytest.raises(TypeError, match="dataclass"):
        load_scenario("seed003_case2").apply_mismatch({"mass_kg": 1.0})


def test_apply_mismatch_on_the_project_airframe():
    nominal = load_airframe("seed003")
    true = load_scenario("seed003_case2_minus30").apply_mismatch(nominal)
    assert type(true) is type(nominal)
    assert true.mass_kg == pytest.approx(0.7 * nominal.mass_kg)
    assert true.inertia_kg_m2 == pytest.approx(tuple(0.7 * i for i in nominal.inertia_kg_m2))
    assert true.k_thrust_n_s2 == nominal.k_thrust_n_s2
