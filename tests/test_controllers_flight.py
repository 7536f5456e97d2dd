"""Every law flies seed000 (pure physics + the plant's onboard cascade, studies.harness) in calm air:
hover, a 1 m step and the seed 000 lemniscate (about 2 m altitude)."""
from __future__ import annotations

import pytest

from helpers.references import lemniscate_000
from offboard.controllers import CONTROLLERS, make_controller
from studies.harness import FunctionTrajectory, simulate
from mavcore.model.airframe import load_airframe
from mavcore.model.state import VehicleState

AF = load_airframe("seed000")
W = AF.hover_rotor_rad_s
HOLD = (0.0, 0.0, -2.0)

# Lemniscate RMSE bounds (m) over one 10 s period, calm air, per law: 1.3-1.9x what each law
# measured when written (docs/controllers/results-seed000.md, "Calm air"), so a regression shows.
LEMNISCATE_RMSE_M = {"baseline_pid": 0.55, "baseline_se3": 0.3, "se3_torque": 0.3, "smc": 0.3,
                     "smc_torque": 0.3, "sm_ailc": 0.3, "sm_ailc_torque": 0.3,
                     "ab_position": 0.3, "pd_ilc": 2.2, "spd_ilc": 2.2}


def _fly(name, traj, duration_s, state0=None):
    return simulate(make_controller(name, AF), traj, "seed000", "calm", 0, duration_s,
                    state0=state0)


# Laws written for another seed's airframe and gains fly their own seed's tests instead.
OTHER_AIRFRAME_LAWS = {"ab_abftsmc": "test_controllers_003.py", "smc_003": "test_controllers_003.py",
                       "ibs_003": "test_controllers_003.py", "stsmc_003": "test_controllers_003.py"}
OTHER_AIRFRAME_LAWS.update({n: "test_controllers_002*.py" for n in CONTROLLERS
                            if n.endswith("_002")})
OTHER_AIRFRAME_LAWS.update({n: "test_controllers_004.py" for n in CONTROLLERS
                            if n.endswith(("_004", "_004_att"))})
OTHER_AIRFRAME_LAWS["lqr"] = "test_gcs_reproduce.py"   # 001's Table 3 baseline (seed001)
SEED000_LAWS = sorted(set(CONTROLLERS) - set(OTHER_AIRFRAME_LAWS))


def test_bounds_cover_every_law():
    """Every discovered law is flown here (seed000) or in its own seed's test file."""
    assert set(LEMNISCATE_RMSE_M) == set(SEED000_LAWS)


@pytest.mark.parametrize("name", SEED000_LAWS)
def test_hover_holds_within_10_cm(name):
    r = _fly(name, FunctionTrajectory(lambda t: HOLD), 4.0)
    assert not r.diverged
    assert r.max_pos_err_m < 0.1, r.max_pos_err_m


@pytest.mark.parametrize("name", SEED000_LAWS)
def test_step_1m_settles_with_bounded_overshoot(name):
    s0 = VehicleState.at_rest(HOLD, 0.0, (W,) * 4)
    r = _fly(name, FunctionTrajectory(lambda t: (1.0, 0.0, -2.0)), 8.0, s0)
    xs = [p[0] for p in r.pos_ned_m]
    assert max(xs) < 1.3, max(xs)                                  # overshoot < 30 %
    assert abs(xs[-1] - 1.0) < 0.1, r.pos_ned_m[-1]
    assert max(abs(p[2] + 2.0) for p in r.pos_ned_m) < 0.3         # altitude kept


@pytest.mark.parametrize("name", SEED000_LAWS)
def test_lemniscate_rmse_bounded(name):
    r = _fly(name, lemniscate_000(), 10.0)
    assert not r.diverged
    assert r.rmse_pos_m < LEMNISCATE_RMSE_M[name], r.rmse_pos_m
