"""Contract of every discovered offboard control law (offboard.controllers.REGISTRY): its
pinned OFB_CTRL value, the Controller protocol, and each capability it declares
(AttitudeController, LearningController) really called, and declared exactly when present."""
from __future__ import annotations

import itertools
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

import offboard.controllers as registry
from offboard.controllers import (CONTROLLERS, REGISTRY, AttitudeController, Controller, Law,
                                  LearningController, PayloadController, attitude_laws, collect, law_of_ofb_ctrl,
                                  laws_implementing, make_controller)
from offboard.controllers.base import (AttitudeCommand, ReferenceSample, TorqueCommand,
                                       VehicleEstimate)
from offboard.controllers.learning import IterativeLearner, LearnerReport
from mavcore.model.airframe import load_airframe
from mavcore.model.payload import PayloadState
from mavcore.model.rotation import q_from_euler
from mavcore.model.trajectories.attitude import AttitudeReference

AIRFRAME = load_airframe("seed000")
Z3 = (0.0, 0.0, 0.0)
NAN, INF = math.nan, math.inf

EXPECTED = {"baseline_pid", "baseline_se3", "se3_torque", "smc", "smc_torque", "sm_ailc",
            "sm_ailc_torque", "pd_ilc", "spd_ilc", "ab_position"}

# OFB_CTRL of every law: stored campaigns, scripts and a GCS of another version select a law by
# this number. These are the values the laws had when OFB_CTRL was still the index into the
# sorted names. A new law adds its own line here; no existing line may ever change.
OFB_CTRL_VALUES = {
    "ab_abftsmc": 0, "ab_position": 1, "backstepping_002": 2, "baseline_pid": 3,
    "baseline_se3": 4, "ibs_003": 5, "pd_ilc": 6, "se3_torque": 7, "sm_ailc": 8,
    "sm_ailc_torque": 9, "smb_002": 10, "smb_ft_002": 11, "smb_pf_002": 12, "smc": 13,
    "smc_003": 14, "smc_torque": 15, "spd_ilc": 16, "stsmc_003": 17,
    "ftc_004": 18, "ftc_004_att": 19, "bsmc_004": 20, "bsmc_004_att": 21, "ftc_ilc_004": 22,
    "lqr": 23,
}
ATTITUDE_LAWS = {"backstepping_002", "smb_002", "smb_ft_002", "smb_pf_002"}
LEARNING_LAWS = {"pd_ilc", "spd_ilc", "sm_ailc", "sm_ailc_torque", "ftc_ilc_004"}
PAYLOAD_LAWS = {"ftc_004", "ftc_004_att", "bsmc_004", "bsmc_004_att", "ftc_ilc_004"}
# what each capability adds to Controller (the node calls exactly these)
MEMBERS = {AttitudeController: ("update_attitude",),
           LearningController: ("begin_iteration", "end_iteration", "learner"),
           PayloadController: ("payload_model",)}


def _with_payload(name: str, ests: list[VehicleEstimate]) -> list[VehicleEstimate]:
    """A payload law's estimates carry a payload (0.8 m below the vehicle, its velocity; NaN
    where the vehicle's is); the others' do not."""
    if name not in PAYLOAD_LAWS:
        return ests
    return [e._replace(payload=PayloadState((e.pos_ned_m[0], e.pos_ned_m[1], e.pos_ned_m[2] + 0.8),
                                            e.vel_ned_m_s)) for e in ests]


def _estimates() -> list[VehicleEstimate]:
    out = []
    for pos, vel, (r, p, y), w in itertools.product(
            [(0.0, 0.0, -2.0), (50.0, -80.0, -300.0)], [Z3, (15.0, -20.0, 8.0)],
            [(0, 0, 0), (0.5, -0.4, 3.0), (math.pi - 0.01, 0.2, -3.1), (0.1, math.pi / 2, 0)],
            [Z3, (8.0, -9.0, 5.0)]):
        out.append(VehicleEstimate(1.0, pos, vel, q_from_euler(r, p, y), w))
    out.append(VehicleEstimate(1.0, (NAN, 0.0, INF), (NAN,) * 3, (NAN,) * 4, (INF, -INF, NAN)))
    out.append(VehicleEstimate(NAN, Z3, Z3, (0.0, 0.0, 0.0, 0.0), Z3))   # zero quaternion
    return out


def _refs() -> list[ReferenceSample]:
    return [ReferenceSample(1.0, (0.0, 0.0, -2.0), Z3, Z3, Z3, Z3, 0.0, 0.0, 0.0),
            ReferenceSample(1.0, (3.0, 1.0, -4.0), (2.0, -1.0, 0.5), (4.0, 3.0, -2.0),
                            (5.0, -5.0, 1.0), (20.0, 10.0, -5.0), 1.0, 0.5, 0.1),
            ReferenceSample(1.0, (NAN, 0.0, 0.0), (INF,) * 3, Z3, Z3, Z3, NAN, 0.0, 0.0)]


def _attitude_refs() -> list[AttitudeReference]:
    return [AttitudeReference(1.0, Z3, Z3, Z3, 14.7),
            AttitudeReference(1.0, (0.2, -0.1, 1.0), (0.5, -0.3, 0.2), (2.0, 1.0, -1.0), 20.0),
            AttitudeReference(1.0, (0.0, 0.2, 0.0), Z3, Z3, 0.0),
            AttitudeReference(1.0, (NAN, 0.0, INF), (NAN,) * 3, Z3, NAN)]


def _finite(cmd) -> bool:
    vals = [cmd.thrust_n] + list(cmd.q_sp_wxyz if isinstance(cmd, AttitudeCommand)
                                 else cmd.torque_frd_nm)
    if isinstance(cmd, AttitudeCommand):
        vals.append(cmd.yaw_rate_ff_rad_s)
    return all(v - v == 0.0 for v in vals)


def test_every_expected_law_is_discovered():
    assert EXPECTED <= set(CONTROLLERS)


# ---- stable OFB_CTRL values ---------------------------------------------------------------------
def test_ofb_ctrl_values_are_pinned():
    assert {name: rec.ofb_ctrl for name, rec in REGISTRY.items()} == OFB_CTRL_VALUES


@pytest.mark.parametrize("name", sorted(OFB_CTRL_VALUES))
def test_ofb_ctrl_value_selects_its_law(name):
    assert law_of_ofb_ctrl(OFB_CTRL_VALUES[name]) is REGISTRY[name]


def test_an_undeclared_ofb_ctrl_value_is_an_error():
    unused = max(OFB_CTRL_VALUES.values()) + 1
    with pytest.raises(ValueError, match=f"OFB_CTRL {unused} is no control law"):
        law_of_ofb_ctrl(unused)


def test_the_documented_values_are_the_declared_ones():
    doc = (Path(__file__).resolve().parent.parent / "docs" / "offboard.md").read_text()
    documented = {}
    for row in re.findall(r"^  \| (\d+ \|.*)\|$", doc, re.M):
        cells = [c.strip() for c in row.split("|")]
        for value, name in zip(cells[::2], cells[1::2]):
            documented[name.removesuffix(" (default)")] = int(value)
    assert documented == OFB_CTRL_VALUES


def _fake(name: str, value: int) -> Law:
    def factory(model_airframe, **gains):
        raise AssertionError("the registry must not build a law")
    return Law(name, value, factory)


def test_registry_refuses_a_value_declared_twice():
    with pytest.raises(RuntimeError, match="OFB_CTRL 7 declared by both 'a' and 'b'"):
        collect([("m1", _fake("a", 7)), ("m2", _fake("b", 7))])


def test_registry_refuses_a_name_declared_twice():
    with pytest.raises(RuntimeError, match="'a' registered twice \\(m1, m2\\)"):
        collect([("m1", _fake("a", 1)), ("m2", _fake("a", 2))])


def test_registry_refuses_what_is_not_a_law_record():
    with pytest.raises(TypeError, match="not a Law record"):
        collect([("m1", ("a", 1))])


def test_adding_a_law_changes_no_other_value():
    """A law whose name sorts first (the old scheme renumbered everything after it)."""
    records = [("m", rec) for rec in REGISTRY.values()] + [("new", _fake("aaa_new", 99))]
    grown = collect(records)
    assert {n: r.ofb_ctrl for n, r in grown.items() if n != "aaa_new"} == OFB_CTRL_VALUES


@pytest.mark.parametrize("value", [-1, 2**31, 1.0, True, "3"])
def test_law_record_takes_only_an_int32_value(value):
    with pytest.raises(ValueError, match="INT32"):
        Law("x", value, make_controller)


def test_law_record_takes_only_known_capabilities():
    with pytest.raises(ValueError, match="not capabilities"):
        Law("x", 1, make_controller, (Controller,))


# ---- declared capabilities ----------------------------------------------------------------------
def test_declared_capabilities():
    assert set(laws_implementing(AttitudeController)) == ATTITUDE_LAWS
    assert set(laws_implementing(LearningController)) == LEARNING_LAWS
    assert set(laws_implementing(PayloadController)) == PAYLOAD_LAWS
    assert {n for n, r in REGISTRY.items() if r.payload} == PAYLOAD_LAWS
    assert attitude_laws() == sorted(ATTITUDE_LAWS)
    assert {n for n, r in REGISTRY.items() if r.attitude} == ATTITUDE_LAWS
    assert {n for n, r in REGISTRY.items() if r.learning} == LEARNING_LAWS


def test_capability_queries_build_no_law(monkeypatch):
    fakes = {n: Law(n, r.ofb_ctrl, _fake(n, r.ofb_ctrl).factory, r.implements)
             for n, r in REGISTRY.items()}
    monkeypatch.setattr(registry, "REGISTRY", fakes)
    assert attitude_laws() == sorted(ATTITUDE_LAWS)
    assert set(laws_implementing(LearningController)) == LEARNING_LAWS


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_declaration_matches_the_methods_present(name):
    """A law has a capability's members exactly when its record declares the capability, and
    its object's name is its registry name (the node keeps a learner's memory by that)."""
    rec, ctrl = REGISTRY[name], make_controller(name, AIRFRAME)
    assert ctrl.name == name
    assert isinstance(ctrl, Controller)
    for capability, members in MEMBERS.items():
        declared = capability in rec.implements
        assert isinstance(ctrl, capability) == declared, (name, capability.__name__)
        for member in members:
            assert hasattr(ctrl, member) == declared, (name, member)


@pytest.mark.parametrize("name", sorted(ATTITUDE_LAWS))
def test_update_attitude_outputs_finite_and_typed(name):
    ctrl = make_controller(name, AIRFRAME)
    want = AttitudeCommand if ctrl.mode == "attitude" else TorqueCommand
    for est, att, dt in itertools.product(_estimates(), _attitude_refs(), (0.004, 0.0, NAN)):
        cmd = ctrl.update_attitude(est, att, dt)
        assert isinstance(cmd, want), (name, type(cmd))
        assert _finite(cmd), (name, est, att, cmd)
        assert 0.0 <= cmd.thrust_n <= AIRFRAME.max_total_thrust_n


def _report_is_finite(report: LearnerReport) -> bool:
    vals = [*report.u_rms, *report.update_rms, *report.error_rmse, report.error_rmse_total]
    return all(v - v == 0.0 for v in vals)


@pytest.mark.parametrize("name", sorted(LEARNING_LAWS))
def test_learning_laws_learn_across_iterations(name):
    ctrl = make_controller(name, AIRFRAME)
    assert isinstance(ctrl.learner, IterativeLearner)
    ref = _refs()[1]
    est0 = _with_payload(name, _estimates())[0]
    for k in range(2):
        ctrl.reset()
        ctrl.begin_iteration(k)
        for i in range(40):
            cmd = ctrl.update(est0._replace(t_s=0.01 * i), ref._replace(t_s=0.01 * i), 0.01)
            assert _finite(cmd), (name, k, i, cmd)
        report = ctrl.end_iteration()
        assert isinstance(report, LearnerReport), (name, type(report))
        assert report.iteration == k and report.samples == 40, (name, report)
        assert len(report.u_rms) == len(ctrl.learner.channels)
        assert _report_is_finite(report), (name, report)
        assert ctrl.learner.iteration == k + 1
    assert any(v > 0.0 for v in report.u_rms), (name, "nothing learned from a constant error")
    memory = ctrl.learner.state()
    ctrl.reset()
    assert ctrl.learner.state() == memory, "reset() must keep the learner's memory"


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_outputs_finite_and_typed_for_a_grid_of_states(name):
    ctrl = make_controller(name, AIRFRAME)
    assert ctrl.mode in ("attitude", "torque")
    want = AttitudeCommand if ctrl.mode == "attitude" else TorqueCommand
    for est, ref, dt in itertools.product(_with_payload(name, _estimates()), _refs(),
                                          (0.01, 0.0, NAN)):
        cmd = ctrl.update(est, ref, dt)
        assert isinstance(cmd, want), (name, type(cmd))
        assert _finite(cmd), (name, est, ref, cmd)
        assert 0.0 <= cmd.thrust_n <= AIRFRAME.max_total_thrust_n
        if isinstance(cmd, AttitudeCommand):
            assert abs(sum(v * v for v in cmd.q_sp_wxyz) - 1.0) < 1e-6


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_reset_restores_initial_behaviour(name):
    ctrl = make_controller(name, AIRFRAME)
    ests, ref = _with_payload(name, _estimates())[:12], _refs()[1]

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
            "import offboard.controllers as c\n"
            "import offboard.controllers.learning, offboard.controllers.learner_io\n"
            "assert 'pymavlink' not in [m for m in sys.modules if sys.modules[m] is not None]\n"
            "print(len(c.CONTROLLERS))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.strip()) >= len(EXPECTED)


@pytest.mark.parametrize("name", sorted(PAYLOAD_LAWS))
def test_payload_laws_refuse_an_estimate_without_payload(name):
    ctrl = make_controller(name, AIRFRAME)
    with pytest.raises(ValueError, match="est.payload is None"):
        ctrl.update(_estimates()[0], _refs()[0], 0.01)
