"""Contract of every discovered offboard control law (offboard.controllers.CONTROLLERS)."""
from __future__ import annotations

import itertools
import math
import subprocess
import sys

import pytest

from offboard.controllers import CONTROLLERS, make_controller
from offboard.controllers.base import (AttitudeCommand, ReferenceSample, TorqueCommand,
                                       VehicleEstimate)
from mavcore.model.airframe import load_airframe
from mavcore.model.rotation import quat_from_euler

AIRFRAME = load_airframe("seed000")
Z3 = (0.0, 0.0, 0.0)
NAN, INF = math.nan, math.inf

EXPECTED = {"baseline_pid", "baseline_se3", "se3_torque", "smc", "smc_torque", "sm_ailc",
            "sm_ailc_torque", "pd_ilc", "spd_ilc", "ab_position"}


def _estimates() -> list[VehicleEstimate]:
    out = []
    for pos, vel, (r, p, y), w in itertools.product(
            [(0.0, 0.0, -2.0), (50.0, -80.0, -300.0)], [Z3, (15.0, -20.0, 8.0)],
            [(0, 0, 0), (0.5, -0.4, 3.0), (math.pi - 0.01, 0.2, -3.1), (0.1, math.pi / 2, 0)],
            [Z3, (8.0, -9.0, 5.0)]):
        out.append(VehicleEstimate(1.0, pos, vel, quat_from_euler(r, p, y), w))
    out.append(VehicleEstimate(1.0, (NAN, 0.0, INF), (NAN,) * 3, (NAN,) * 4, (INF, -INF, NAN)))
    out.append(VehicleEstimate(NAN, Z3, Z3, (0.0, 0.0, 0.0, 0.0), Z3))   # zero quaternion
    return out


def _refs() -> list[ReferenceSample]:
    return [ReferenceSample(1.0, (0.0, 0.0, -2.0), Z3, Z3, Z3, Z3, 0.0, 0.0, 0.0),
            ReferenceSample(1.0, (3.0, 1.0, -4.0), (2.0, -1.0, 0.5), (4.0, 3.0, -2.0),
                            (5.0, -5.0, 1.0), (20.0, 10.0, -5.0), 1.0, 0.5, 0.1),
            ReferenceSample(1.0, (NAN, 0.0, 0.0), (INF,) * 3, Z3, Z3, Z3, NAN, 0.0, 0.0)]


def _finite(cmd) -> bool:
    vals = [cmd.thrust_n] + list(cmd.q_sp_wxyz if isinstance(cmd, AttitudeCommand)
                                 else cmd.torque_frd_nm)
    if isinstance(cmd, AttitudeCommand):
        vals.append(cmd.yaw_rate_ff_rad_s)
    return all(v - v == 0.0 for v in vals)


def test_every_expected_law_is_discovered():
    assert EXPECTED <= set(CONTROLLERS)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_outputs_finite_and_typed_for_a_grid_of_states(name):
    ctrl = make_controller(name, AIRFRAME)
    assert ctrl.mode in ("attitude", "torque")
    want = AttitudeCommand if ctrl.mode == "attitude" else TorqueCommand
    for est, ref, dt in itertools.product(_estimates(), _refs(), (0.01, 0.0, NAN)):
        cmd = ctrl.update(est, ref, dt)
        assert isinstance(cmd, want), (name, type(cmd))
        assert _finite(cmd), (name, est, ref, cmd)
        assert 0.0 <= cmd.thrust_n <= AIRFRAME.max_total_thrust_n
        if isinstance(cmd, AttitudeCommand):
            assert abs(sum(v * v for v in cmd.q_sp_wxyz) - 1.0) < 1e-6


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_reset_restores_initial_behaviour(name):
    ctrl = make_controller(name, AIRFRAME)
    ests, ref = _estimates()[:12], _refs()[1]

    def run():
        return [ctrl.update(e._replace(t_s=0.01 * i), ref, 0.01) for i, e in enumerate(ests)]

    first = run()
    ctrl.reset()
    assert run() == first


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_gains_reject_unknown_names(name):
    with pytest.raises(TypeError, match="not_a_gain"):
        make_controller(name, AIRFRAME, not_a_gain=1.0)


def test_gains_are_frozen():
    ctrl = make_controller("smc", AIRFRAME)
    with pytest.raises(Exception):
        ctrl.gains.eta_pos = 1.0


def test_package_imports_without_pymavlink():
    code = ("import sys; sys.modules['pymavlink'] = None\n"
            "import offboard.controllers as c, studies.harness\n"
            "import offboard.controllers.learning, offboard.controllers.learner_io\n"
            "assert 'pymavlink' not in [m for m in sys.modules if sys.modules[m] is not None]\n"
            "print(len(c.CONTROLLERS))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.strip()) >= len(EXPECTED)
