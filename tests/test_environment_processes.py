"""Statistics of the Gauss-Markov and Dryden processes, through Scenario.sample."""
import math

import numpy as np
import pytest

from sitl_plant.environment import load_scenario
from sitl_plant.environment import processes as proc
from sitl_plant.environment.noise import NoiseStream
from mavcore.model.state import VehicleState

STATE = VehicleState.at_rest((0.0, 0.0, -10.0))


def _winds(tmp_path, body: str, n: int, dt: float, seed: int = 5) -> np.ndarray:
    path = tmp_path / "s.toml"
    path.write_text('description = "test"\n' + body)
    s = load_scenario(path, seed=seed)
    return np.array([s.sample(k * dt, dt, STATE).wind_ned_m_s for k in range(n)])


def _autocorr(x: np.ndarray, lag: int) -> float:
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))


def test_gauss_markov_discretisation_is_exact():
    f = proc.gauss_markov(sigma=1.7, tau_s=0.4)
    ad, lq = f.discretise(0.01)
    a = math.exp(-0.01 / 0.4)
    assert ad[0, 0] == pytest.approx(a, rel=1e-12)
    assert lq[0, 0] ** 2 == pytest.approx(1.7 ** 2 * (1 - a * a), rel=1e-9)
    assert f.stationary_var() == pytest.approx(1.7 ** 2, rel=1e-12)


def test_gauss_markov_std_and_correlation_time(tmp_path):
    dt, tau = 0.01, 0.5
    w = _winds(tmp_path, f"""
[[wind]]
kind = "gauss_markov"
sigma_m_s = [1.0, 2.0, 0.5]
tau_s = {tau}
""", n=200_000, dt=dt)
    # 2000 s = 4000 correlation times: the std estimate is good to ~2 %.
    assert w.std(axis=0) == pytest.approx([1.0, 2.0, 0.5], rel=0.06)
    for axis in range(3):
        assert _autocorr(w[:, axis], round(tau / dt)) == pytest.approx(math.exp(-1), abs=0.05)
        assert _autocorr(w[:, axis], round(3 * tau / dt)) == pytest.approx(math.exp(-3), abs=0.05)


@pytest.mark.parametrize("sigma, length_m, v", [(1.3, 20.0, 5.0), (0.4, 300.0, 12.0)])
def test_dryden_filters_have_the_intensity_as_variance(sigma, length_m, v):
    for f in (proc.dryden_u(sigma, length_m, v), proc.dryden_vw(sigma, length_m, v)):
        assert f.stationary_var() == pytest.approx(sigma ** 2, rel=1e-9)
        ad, lq = f.discretise(0.002)
        # The discrete process keeps the continuous stationary covariance: P = Ad P Ad' + Qd.
        p = f.stationary_cov()
        assert ad @ p @ ad.T + lq @ lq.T == pytest.approx(p, rel=1e-7, abs=1e-12)


def test_dryden_variance_and_correlation_shape(tmp_path):
    dt, length_m, v = 0.01, 5.0, 10.0       # T = L / V = 0.5 s
    sig = (1.5, 1.0, 0.7)
    w = _winds(tmp_path, f"""
[[wind]]
kind = "dryden"
airspeed_m_s = {v}
heading_deg = 90.0
length_scales_m = [{length_m}, {length_m}, {length_m}]
sigmas_m_s = [{sig[0]}, {sig[1]}, {sig[2]}]
""", n=200_000, dt=dt)
    # heading 90 deg: u points east, v points south (-north), w down.
    u, vv, ww = w[:, 1], -w[:, 0], w[:, 2]
    assert [u.std(), vv.std(), ww.std()] == pytest.approx(sig, rel=0.06)
    lag = round(length_m / v / dt)
    # MIL-F-8785C correlations at separation L: R_u = e^-1, R_v = R_w = (1 - 1/2) e^-1.
    assert _autocorr(u, lag) == pytest.approx(math.exp(-1), abs=0.05)
    assert _autocorr(vv, lag) == pytest.approx(0.5 * math.exp(-1), abs=0.05)
    assert _autocorr(ww, lag) == pytest.approx(0.5 * math.exp(-1), abs=0.05)


def test_dryden_low_altitude_scales():
    # At 1000 ft the low-altitude model meets the high-altitude one: L = 1000 ft, sigma_u = sigma_w.
    (lu, lv, lw), (su, sv, sw) = proc.dryden_low_altitude(304.8, 15 * proc.KT_M_S)
    assert (lu, lv, lw) == pytest.approx((304.8, 304.8, 304.8), rel=1e-3)
    assert su == pytest.approx(sw, rel=1e-3) and sw == pytest.approx(0.1 * 15 * 0.514444)
    (lu, _, lw), (su, _, sw) = proc.dryden_low_altitude(10.0, 15 * proc.KT_M_S)
    assert lw == 10.0 and lu > 5 * lw and su > 1.5 * sw


def test_zero_dt_holds_the_state_and_jittered_dt_reuses_coefficients():
    f = proc.gauss_markov(sigma=1.0, tau_s=1.0)
    s = NoiseStream("normal")
    s.reset(np.random.SeedSequence(1))
    f.reset(s)
    y0 = f.step(0.0, s)
    assert f.step(0.0, s) == y0 and f.step(0.01, s) == y0   # returns y_k, then advances
    coef = f._coef
    f.step(0.01 * (1 + 1e-13), s)
    assert f._coef is coef
