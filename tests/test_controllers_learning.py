"""ILC learners: memory on the sample grid, update laws, save/load, and learning in flight."""
from __future__ import annotations

import math

import pytest
from scipy import signal

from helpers.references import lemniscate_000
from offboard.controllers import make_controller
from offboard.controllers.learning import (AdaptivePdUpdate, IterativeLearner, OnlineUpdate,
                                           moving_average, zero_phase_lowpass)
from offboard.controllers.sm_ailc import SEED000_AILC
from studies.harness import run_campaign
from mavcore.model.airframe import load_airframe

AF = load_airframe("seed000")


def test_grid_index_and_feedforward_default_zero():
    lr = IterativeLearner(("x",), 0.01, OnlineUpdate())
    assert lr.index(0.0149) == 1 and lr.index(0.0151) == 2 and lr.index(-1.0) == 0
    assert lr.feedforward(3.0) == (0.0,)


def test_online_update_stores_applied_input():
    lr = IterativeLearner(("x", "z"), 0.1, OnlineUpdate())
    lr.begin_iteration(0)
    for i in range(5):
        lr.record(0.1 * i, (1.0, 2.0), (0.0, 0.0), (float(i), -float(i)))
    rep = lr.end_iteration()
    assert rep.samples == 5 and rep.iteration == 0
    assert lr.feedforward(0.3) == (3.0, -3.0)
    assert rep.error_rmse == (1.0, 2.0)
    assert math.isclose(rep.error_rmse_total, math.sqrt(5.0))


def test_adaptive_update_is_000s_law():
    upd = AdaptivePdUpdate((0.5,), (2.0,), mu=1.0, signed=True)
    lr = IterativeLearner(("z",), 0.1, upd)
    lr.begin_iteration(0)
    lr.record(0.0, (0.3,), (0.2,))
    lr.end_iteration()                       # e_{-1} = 0: De = -0.3, De_dot = -0.2
    expected = 0.5 * math.tanh(-0.3) * 0.3 + 2.0 * math.tanh(-0.2) * 0.2
    assert math.isclose(lr.feedforward(0.0)[0], expected)
    lr.begin_iteration(1)
    lr.record(0.0, (0.1,), (0.05,))
    rep = lr.end_iteration()                 # De = 0.3 - 0.1, De_dot = 0.2 - 0.05
    step = 0.5 * math.tanh(0.2) * 0.1 + 2.0 * math.tanh(0.15) * 0.05
    assert math.isclose(lr.feedforward(0.0)[0], expected + step)
    assert math.isclose(rep.update_rms[0], abs(step))


def test_moving_average_is_centred():
    assert moving_average([0.0, 3.0, 0.0, 0.0], 3) == [1.5, 1.0, 1.0, 0.0]


def test_zero_phase_lowpass_is_filtfilt():
    x = [math.sin(2 * math.pi * 0.3 * 0.01 * i) + 0.5 * math.sin(2 * math.pi * 4.0 * 0.01 * i)
         + 0.002 * i for i in range(600)]
    b, a = signal.butter(2, 1.0 / 50.0)
    ref = signal.filtfilt(b, a, x, padtype="odd", padlen=300)
    y = zero_phase_lowpass(x, 1.0, 0.01)
    assert max(abs(y[i] - ref[i]) for i in range(600)) < 1e-9
    # zero phase: the 0.3 Hz component passes with its peak in place, the 4 Hz one is removed
    assert max(abs(y[i] - math.sin(2 * math.pi * 0.3 * 0.01 * i) - 0.002 * i)
               for i in range(100, 500)) < 0.02


def test_online_update_q_filter_smooths_what_is_stored():
    lr = IterativeLearner(("x",), 0.01, OnlineUpdate(q_cutoff_hz=1.0))
    lr.begin_iteration(0)
    for i in range(600):        # 0.5 + a 20 Hz ripple, far above the 1 Hz cut-off
        lr.record(0.01 * i, (0.0,), (0.0,), (0.5 + math.sin(2 * math.pi * 20.0 * 0.01 * i),))
    lr.end_iteration()
    # (filtfilt-style odd padding keeps the end values, so the ends are left out)
    assert max(abs(lr.feedforward(0.01 * i)[0] - 0.5) for i in range(150, 450)) < 0.01


def test_save_load_round_trip(tmp_path):
    lr = IterativeLearner(("x", "y"), 0.01, AdaptivePdUpdate((1.0, 1.0), (0.5, 0.5)))
    for k in range(2):
        lr.begin_iteration(k)
        for i in range(50):
            lr.record(0.01 * i, (math.sin(i / 7), 0.1 * k), (math.cos(i / 5), -0.2))
        lr.end_iteration()
    path = str(tmp_path / "mem.json")
    lr.save(path)
    other = IterativeLearner(("x", "y"), 0.01, AdaptivePdUpdate((1.0, 1.0), (0.5, 0.5)))
    other.load(path)
    assert other.state() == lr.state()
    assert other.feedforward(0.33) == lr.feedforward(0.33)
    with pytest.raises(ValueError):
        IterativeLearner(("x",), 0.01, OnlineUpdate()).load(path)


def test_controller_memory_survives_reset():
    c = make_controller("sm_ailc", AF, **SEED000_AILC)
    res = run_campaign(lambda: c, lemniscate_000(), "seed000", "calm", 0, 2.0, 2)
    assert res.reports[1].u_rms[0] > 0.0
    before = c.learner.feedforward(1.0)
    c.reset()
    assert c.learner.feedforward(1.0) == before != (0.0, 0.0, 0.0)


@pytest.mark.parametrize("name", ["sm_ailc", "sm_ailc_torque"])
def test_position_rmse_falls_over_iterations_with_repeating_disturbance(name):
    res = run_campaign(lambda: make_controller(name, AF, **SEED000_AILC), lemniscate_000(),
                       "seed000", "seed000_lemniscate_feasible", 0, 10.0, 6)
    rmse = res.rmse_pos_m
    assert rmse[5] < 0.7 * rmse[0], rmse
    assert res.reports[5].error_rmse_total < 0.7 * res.reports[0].error_rmse_total
    assert not any(r.diverged for r in res.runs)


@pytest.mark.parametrize("name", ["pd_ilc", "spd_ilc"])
def test_online_ilc_rmse_falls(name):
    """001's online laws with their defaults (zero-phase Q filter, bounded s(k)): a real
    reduction by iteration 5 that holds to iteration 7."""
    res = run_campaign(lambda: make_controller(name, AF), lemniscate_000(),
                       "seed000", "seed000_lemniscate_feasible", 0, 10.0, 8)
    rmse = res.rmse_pos_m
    assert not any(r.diverged for r in res.runs), rmse
    assert rmse[5] < 0.7 * rmse[0], rmse
    assert max(rmse[5:]) < 0.7 * rmse[0], rmse


def test_spd_ilc_gain_scale_is_bounded():
    c = make_controller("spd_ilc", AF)
    scales = []
    for k in range(6):
        c.learner.iteration = k
        scales.append(c.gain_scale())
    assert scales[0] == 1.0 and scales == sorted(scales)
    assert max(scales) == c.gains.s_max < 2.0
