"""Seed 003 laws (ab_abftsmc, smc_003, ibs_003, stsmc_003) on the pure physics (studies.harness):
003 Table 2 square (smooth profile, first 30 s: three legs) in 003's case 1 and case 2 (+-30 %),
hover, adaptive gains bounded, and the pieces of the attitude loop (eqs. 39-50)."""
from __future__ import annotations

import functools
import math

import pytest

from offboard.controllers import make_controller
from offboard.controllers.abftsmc import (TABLE3_ATT, AbftsmcGains, CommandFilter, gamma_fts,
                                          sig)
from offboard.controllers.base import ReferenceSample, VehicleEstimate
from studies.harness import FunctionTrajectory, simulate
from mavcore.model.trajectories import make_trajectory
from mavcore.model.airframe import load_airframe

AF = load_airframe("seed003")
LAWS_003 = ("ab_abftsmc", "smc_003", "ibs_003", "stsmc_003")
CASES = ("seed003_case1", "seed003_case2", "seed003_case2_minus30")
DURATION_S = 30.0
# (RMSE bound, bound on the max error after t = 10 s) in m, per scenario and law: 1.5-2.5x what
# each law measured when written (python -m studies.report_seed003 prints the 60 s figures).
# Case 2's RMSE is dominated by the first seconds (an unknown +-30 % mass); the late max shows
# whether the law then tracks the square.
BOUNDS_M = {
    ("seed003_case1", "ab_abftsmc"): (0.002, 0.005),      # measured 0.0008, 0.0024
    ("seed003_case1", "smc_003"): (0.001, 0.002),         # 0.0002, 0.0007
    ("seed003_case1", "ibs_003"): (0.002, 0.006),         # 0.0009, 0.0027
    ("seed003_case1", "stsmc_003"): (0.005, 0.01),        # 0.0022, 0.0038
    ("seed003_case2", "ab_abftsmc"): (0.2, 0.2),          # 0.128, 0.115
    ("seed003_case2", "smc_003"): (0.27, 0.3),            # 0.181, 0.185
    ("seed003_case2", "ibs_003"): (0.18, 0.05),           # 0.117, 0.025
    ("seed003_case2", "stsmc_003"): (0.045, 0.015),       # 0.029, 0.0065
    ("seed003_case2_minus30", "ab_abftsmc"): (0.2, 0.2),  # 0.127, 0.115
    ("seed003_case2_minus30", "smc_003"): (0.27, 0.3),    # 0.181, 0.184
    ("seed003_case2_minus30", "ibs_003"): (0.17, 0.03),   # 0.114, 0.011
    ("seed003_case2_minus30", "stsmc_003"): (0.04, 0.035),  # 0.027, 0.017
}


@functools.lru_cache(maxsize=None)
def _fly(law: str, scenario: str):
    ctrl = make_controller(law, AF)
    return ctrl, simulate(ctrl, make_trajectory("square"), "seed003", scenario, 0, DURATION_S)


def test_bounds_cover_every_law_and_case():
    assert set(BOUNDS_M) == {(c, law) for c in CASES for law in LAWS_003}


@pytest.mark.parametrize("scenario", CASES)
@pytest.mark.parametrize("law", LAWS_003)
def test_square_tracked_within_bound(law, scenario):
    _, r = _fly(law, scenario)
    assert not r.diverged
    rmse_max, late_max = BOUNDS_M[(scenario, law)]
    late = max(math.dist(p, q) for t, p, q in zip(r.t_s, r.pos_ned_m, r.ref_pos_ned_m)
               if t >= 10.0)
    assert r.rmse_pos_m < rmse_max, r.rmse_pos_m
    assert late < late_max, late
    cmds = [r.thrust_n, *zip(*r.torque_frd_nm)]
    assert all(v - v == 0.0 for seq in cmds for v in seq)          # no NaN / inf


@pytest.mark.parametrize("law", LAWS_003)
def test_hover_holds_within_1_cm(law):
    hold = (0.0, 0.0, -1.0)
    r = simulate(make_controller(law, AF), FunctionTrajectory(lambda t: hold, lambda t: 0.3),
                 "seed003", "seed003_case1", 0, 4.0)
    assert r.max_pos_err_m < 0.01, r.max_pos_err_m
    q = r.q_wxyz[-1]
    assert abs(2.0 * math.atan2(q[3], q[0]) - 0.3) < 0.01       # yaw held (level vehicle)


@pytest.mark.parametrize("scenario", CASES)
def test_ab_abftsmc_adaptive_gains_bounded(scenario):
    ctrl, _ = _fly("ab_abftsmc", scenario)
    g = ctrl.gains
    assert all(0.0 <= k <= g.k_hat_max_rad_s2 for k in ctrl.k_hat)
    assert all(0.0 <= c <= g.c_hat_max_1_s for c in ctrl.position.c_hat)
    # (50) and (26) only grow: under case 2's persistent disturbance they must have grown
    if scenario != "seed003_case1":
        assert max(ctrl.k_hat) > 1.0 and ctrl.position.c_hat[2] > g.c_hat0_1_s[2] + 1.0


def test_defaults_are_table3():
    g = AbftsmcGains()
    for name, value in TABLE3_ATT.items():
        assert getattr(g, name) == value
    assert g.c1_1_s == (3.227,) * 3 and g.gamma == (2.0,) * 3


def test_gamma_of_eq41_is_continuous_and_odd():
    r, mu = 2.4429 / 4.3864, 0.01
    inside, _ = gamma_fts(mu * (1 - 1e-9), r, mu)
    outside, _ = gamma_fts(mu * (1 + 1e-9), r, mu)
    assert abs(inside - outside) < 1e-8
    assert gamma_fts(-0.3, r, mu)[0] == -gamma_fts(0.3, r, mu)[0] == -sig(0.3, r)
    assert gamma_fts(0.0, r, mu) == (0.0, mu ** (r - 1))            # no singularity at e = 0


def test_command_filter_reaches_a_step_with_its_derivatives():
    f = CommandFilter(30.0)
    f.update((0.0, 0.0), 0.01)
    for _ in range(100):
        x, v, a = f.update((0.2, -0.1), 0.01)
    assert abs(x[0] - 0.2) < 1e-4 and abs(x[1] + 0.1) < 1e-4
    assert abs(v[0]) < 1e-3 and abs(a[0]) < 1e-2


@pytest.mark.parametrize("law", LAWS_003)
def test_attitude_error_gives_restoring_torque(law):
    """A vehicle rolled right (+phi FRD), pitched up and yawed right of a level reference at
    yaw 0 gets torques that turn it back (each axis negative)."""
    from mavcore.model.rotation import q_from_euler
    ctrl = make_controller(law, AF)
    ref = ReferenceSample(0.0, (0.0, 0.0, -1.0), (0.0,) * 3, (0.0,) * 3, (0.0,) * 3,
                          (0.0,) * 3, 0.0, 0.0, 0.0)
    est = VehicleEstimate(0.0, (0.0, 0.0, -1.0), (0.0,) * 3, q_from_euler(0.1, 0.1, 0.1),
                          (0.0,) * 3)
    tau = ctrl.update(est, ref, 0.01).torque_frd_nm
    assert all(t < 0.0 for t in tau), tau
