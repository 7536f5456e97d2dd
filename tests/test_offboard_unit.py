"""Unit tests of the offboard's pure parts: the generated parameter table (offboard/params.py),
the trial state machine (offboard/trial.py) and the iteration metrics (offboard/metrics.py).

Checked against docs/protocol.md ("Parameters", "Results of an iteration") and the phase list in
offboard/trial.py's docstring. No sockets: the estimates are a scripted sequence.
"""
from __future__ import annotations

import dataclasses
import math

import pytest

from offboard import params as P
from offboard.controllers import (CONTROLLERS, REGISTRY, Gains, VehicleEstimate,
                                  make_controller)
from offboard.metrics import MetricsAccumulator
from mavcore.model.trajectories import KINDS, make_trajectory
from offboard.trial import (START_FLY_BACK, START_NOW, START_SIM_RESET, SETTLE_HOLD_S, Phase,
                            TrialRunner, hold_sample)
from mavcore.model.airframe import load_airframe

LEVEL = (1.0, 0.0, 0.0, 0.0)
ZERO3 = (0.0, 0.0, 0.0)
DEFAULTS = {p.name: p.default for p in P.OFFBOARD_PARAMS}


# ---- the parameter table ---------------------------------------------------------------------
def test_names_short_unique_and_in_range():
    names = [p.name for p in P.OFFBOARD_PARAMS]
    assert all(1 <= len(n) <= 16 for n in names), [n for n in names if len(n) > 16]
    assert len(names) == len(set(names))
    for p in P.OFFBOARD_PARAMS:
        assert p.type in ("INT32", "REAL32"), p
        assert p.min <= p.default <= p.max, p


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_every_trajectory_field_has_a_parameter(kind):
    fields = {f.name for f in dataclasses.fields(make_trajectory(kind).params)}
    slots = {s.field for s in P.KIND_SLOTS if s.owner == kind}
    assert slots == fields


def _gain_records(ctrl) -> list[Gains]:
    return [v for v in vars(ctrl).values() if isinstance(v, Gains)]


@pytest.mark.parametrize("law", P.LAW_NAMES)
def test_every_law_gain_has_a_parameter(law):
    ctrl = CONTROLLERS[law](load_airframe("x500"))
    records = _gain_records(ctrl)
    assert records, f"{law}: no Gains record found on the controller"
    # choice-valued gains stay at their default, and an empty tuple means "from the model"
    # (e.g. torque_max_frd_nm = ()): neither is a parameter (offboard/params.py)
    numeric = set()
    for g in records:
        for f in dataclasses.fields(g):
            v = getattr(g, f.name)
            values = v if isinstance(v, tuple) else (v,)
            if values and not any(isinstance(x, str) for x in values):
                numeric.add(f.name)
    assert set(P.law_param_names(law)) == numeric


@pytest.mark.parametrize("law", P.LAW_NAMES)
def test_law_gains_round_trip_through_the_defaults(law):
    """The default table rebuilds each law with exactly its default gains (tuples included)."""
    model = load_airframe("x500")
    gains = P.law_gains(law, DEFAULTS)
    rebuilt = make_controller(law, model, **gains)
    assert _gain_records(rebuilt) == _gain_records(CONTROLLERS[law](model))


def test_law_gains_reassembles_tuple_gains_from_changed_values():
    tuple_slots = [s for s in P.LAW_SLOTS if s.index is not None]
    assert tuple_slots, "no law has a tuple gain: this test checks nothing"
    law, field = tuple_slots[0].owner, tuple_slots[0].field
    mine = [s for s in tuple_slots if (s.owner, s.field) == (law, field)]
    values = dict(DEFAULTS)
    for s in mine:
        values[s.pdef.name] = s.pdef.default + 0.5 * (s.index + 1)
    gains = P.law_gains(law, values)
    assert gains[field] == tuple(s.pdef.default + 0.5 * (s.index + 1) for s in mine)
    ctrl = make_controller(law, load_airframe("x500"), **gains)
    assert any(getattr(g, field, None) == gains[field] for g in _gain_records(ctrl))


def test_law_gains_scalar_and_bool_changes_reach_the_law():
    values = dict(DEFAULTS, SMC_LAM_POS=DEFAULTS["SMC_LAM_POS"] + 1.25, AILC_SIGNED_SCHE=1)
    assert P.law_gains("smc", values)["lambda_pos_1_s"] == pytest.approx(
        DEFAULTS["SMC_LAM_POS"] + 1.25)
    assert P.law_gains("sm_ailc", values)["signed_schedule"] is True


def test_bool_gains_are_declared_boolean_parameters():
    """Each bool gain's parameter is a declared boolean, every other one is not."""
    for s in P.LAW_SLOTS:
        ctrl = make_controller(s.owner, load_airframe("x500"))
        default = next(getattr(g, s.field) for g in _gain_records(ctrl)
                       if hasattr(g, s.field))
        assert s.pdef.boolean == isinstance(default, bool), s.pdef
    assert any(s.pdef.boolean for s in P.LAW_SLOTS), "no bool gain: this test checks nothing"


def test_law_gains_takes_booleans_from_the_declaration_not_the_text(monkeypatch):
    slot = next(s for s in P.LAW_SLOTS if s.pdef.name == "AILC_SIGNED_SCHE")
    monkeypatch.setattr(slot, "pdef", dataclasses.replace(slot.pdef, description="signed"))
    gains = P.law_gains("sm_ailc", dict(DEFAULTS, AILC_SIGNED_SCHE=1))
    assert gains["signed_schedule"] is True


def test_ofb_ctrl_selects_laws_by_their_declared_values():
    pdef = next(p for p in P.OFFBOARD_PARAMS if p.name == "OFB_CTRL")
    values = {n: REGISTRY[n].ofb_ctrl for n in P.LAW_NAMES}
    assert P.LAW_VALUES == values
    assert pdef.default == values["smc"]
    assert (pdef.min, pdef.max) == (min(values.values()), max(values.values()))
    listed = dict(item.split(" ") for item in pdef.description.split(": ", 1)[1].split(", "))
    assert {n: int(v) for v, n in listed.items()} == values
    for name, value in values.items():
        assert P.law_name(float(value)) == name
    with pytest.raises(ValueError, match="no control law"):
        P.law_name(float(max(values.values()) + 1))


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_trajectory_values_overrides_round_trip(kind):
    params = make_trajectory(kind).params
    changed = {}
    for f in dataclasses.fields(params):   # move every numeric field, pick another choice
        v = getattr(params, f.name)
        choices = f.metadata.get("choices")
        if choices:
            changed[f.name] = choices[(choices.index(v) + 1) % len(choices)]
        elif isinstance(v, float) and f.name == "duration_s":
            changed[f.name] = v * 1.5
    traj = make_trajectory(kind, changed)
    values = dict(DEFAULTS, **P.trajectory_values(kind, traj.params))
    got_kind, fields = P.trajectory_overrides(values)
    assert got_kind == kind
    assert make_trajectory(kind, fields).params == traj.params


# ---- the trial state machine -----------------------------------------------------------------
def est_at(t_s, pos=(0.0, 0.0, -2.0), vel=ZERO3) -> VehicleEstimate:
    return VehicleEstimate(t_s, tuple(pos), tuple(vel), LEVEL, ZERO3)


@pytest.fixture
def hover():
    """10 s hover at 2 m over home: start == every sample."""
    return make_trajectory("hover")


def test_idle_recaptures_the_hold_until_offboard(hover):
    r = TrialRunner(hover)
    s = r.step(est_at(0.0, (1.0, 2.0, -3.0)), 0.0, plant_offboard=False)
    assert s.phase is Phase.IDLE and s.ref.pos_ned_m == (1.0, 2.0, -3.0)
    s = r.step(est_at(0.1, (1.5, 2.0, -3.0)), 0.1, plant_offboard=False)
    assert s.ref.pos_ned_m == (1.5, 2.0, -3.0) and not s.want_offboard
    s = r.step(est_at(0.2, (9.0, 9.0, -9.0)), 0.2, plant_offboard=True)   # held in OFFBOARD
    assert s.ref.pos_ned_m == (1.5, 2.0, -3.0)


def _begin(r, mode, t=0.0, pos=(3.0, 0.0, -2.0)):
    r.begin(0, mode, t, est_at(t, pos))


def test_switch_asks_for_offboard_until_the_plant_is_there(hover):
    r = TrialRunner(hover)
    _begin(r, START_FLY_BACK)
    for i in range(3):
        s = r.step(est_at(0.01 * i, (3.0, 0.0, -2.0)), 0.01 * i, plant_offboard=False)
        assert s.phase is Phase.SWITCH and s.want_offboard and not s.learning
        assert s.ref.pos_ned_m == (3.0, 0.0, -2.0)   # holds where it is
    s = r.step(est_at(0.05, (3.0, 0.0, -2.0)), 0.05, plant_offboard=True)
    assert s.phase is Phase.APPROACH and not s.want_offboard


def test_start_now_holds_the_start_during_the_switch(hover):
    r = TrialRunner(hover)
    _begin(r, START_NOW)
    s = r.step(est_at(0.0, (3.0, 0.0, -2.0)), 0.0, plant_offboard=False)
    assert s.ref.pos_ned_m == hover.start_sample().pos_ned_m
    s = r.step(est_at(0.01), 0.01, plant_offboard=True)
    assert s.phase is Phase.RUN and s.learning


def test_sim_reset_waits_for_the_ack_then_runs(hover):
    r = TrialRunner(hover)
    _begin(r, START_SIM_RESET)
    s = r.step(est_at(0.0), 0.0, plant_offboard=True)
    assert s.phase is Phase.RESET and s.want_reset
    for t in (0.01, 0.02):
        s = r.step(est_at(t), t, plant_offboard=True)
        assert s.phase is Phase.RESET and not s.want_reset and not s.learning
    r.reset_done(0.03)
    s = r.step(est_at(0.5), 0.5, plant_offboard=True)
    assert s.phase is Phase.RUN and s.learning and s.ref.t_s == 0.0   # t = 0 at the first tick
    s = r.step(est_at(0.6), 0.6, plant_offboard=True)
    assert s.ref.t_s == pytest.approx(0.1)


def test_approach_flies_to_the_start_settles_then_runs(hover):
    r = TrialRunner(hover, settle_tol_m=0.1, approach_speed_m_s=1.0, approach_timeout_s=30.0)
    start = hover.start_sample().pos_ned_m
    _begin(r, START_FLY_BACK, pos=(3.0, 0.0, -2.0))
    r.step(est_at(0.0, (3.0, 0.0, -2.0)), 0.0, plant_offboard=True)
    t, dt, first_run = 0.0, 0.01, None
    while t < 20.0:
        t += dt
        s = r.step(est_at(t, start), t, plant_offboard=True)   # a perfect follower at the start
        if s.phase is Phase.RUN:
            first_run = t
            break
        assert s.phase is Phase.APPROACH and not s.learning
    approach_T = max(2.0, 1.875 * 3.0 / 1.0)
    assert first_run is not None
    assert first_run == pytest.approx(approach_T + SETTLE_HOLD_S, abs=2 * dt)


def test_approach_times_out_when_it_never_settles(hover):
    r = TrialRunner(hover, settle_tol_m=0.1, approach_timeout_s=1.0)
    _begin(r, START_FLY_BACK, pos=(0.0, 0.0, -2.5))
    r.step(est_at(0.0, (0.0, 0.0, -2.5)), 0.0, plant_offboard=True)
    failed = ""
    for i in range(1, 600):
        s = r.step(est_at(0.01 * i, (0.0, 0.0, -2.5)), 0.01 * i, plant_offboard=True)
        failed = failed or s.failed
    assert "did not settle" in failed and r.phase is Phase.HOLD


def _run_to_end(r, hover, err_m=0.0, dt=0.01, t0=0.0):
    start = hover.start_sample().pos_ned_m
    pos = (start[0] + err_m, start[1], start[2])
    _begin(r, START_NOW, t0, pos)
    t, finished, steps = t0, None, []
    while finished is None and t < t0 + hover.duration_s + 1.0:
        s = r.step(est_at(t, pos), t, plant_offboard=True)
        steps.append(s)
        finished = s.finished
        t += dt
    return finished, steps


def test_run_finishes_in_hold_with_the_metrics(hover):
    r = TrialRunner(hover, settle_tol_m=0.1)
    m, steps = _run_to_end(r, hover, err_m=0.3)
    assert m is not None and r.phase is Phase.HOLD
    assert m.iteration == 0 and m.samples == pytest.approx(hover.duration_s / 0.01, abs=2)
    assert m.rmse_pos_m == pytest.approx(0.3) and m.max_err_pos_m == pytest.approx(0.3)
    assert math.isnan(m.settling_time_s)
    assert m.duration_s == pytest.approx(hover.duration_s, abs=0.02)
    assert steps[-1].progress == 100 and not steps[-1].learning
    assert [s.progress for s in steps if s.phase is Phase.RUN] == sorted(
        s.progress for s in steps if s.phase is Phase.RUN)


def test_leaving_offboard_mid_run_fails_the_iteration(hover):
    r = TrialRunner(hover)
    _begin(r, START_NOW)
    for i in range(5):
        r.step(est_at(0.01 * i), 0.01 * i, plant_offboard=True)
    assert r.phase is Phase.RUN
    s = r.step(est_at(0.06), 0.06, plant_offboard=False)
    assert "left OFFBOARD" in s.failed and s.phase is Phase.IDLE and s.finished is None


def test_leaving_offboard_in_the_final_hold_is_not_a_failure(hover):
    r = TrialRunner(hover)
    m, _ = _run_to_end(r, hover)
    assert m is not None and r.phase is Phase.HOLD
    s = r.step(est_at(20.0), 20.0, plant_offboard=True)
    assert s.phase is Phase.HOLD and not s.failed
    s = r.step(est_at(20.01), 20.01, plant_offboard=False)
    assert s.phase is Phase.IDLE and not s.failed


def test_abort_returns_to_idle(hover):
    r = TrialRunner(hover)
    _begin(r, START_NOW)
    r.step(est_at(0.0), 0.0, plant_offboard=True)
    r.abort()
    s = r.step(est_at(0.01, (5.0, 5.0, -5.0)), 0.01, plant_offboard=True)
    assert s.phase is Phase.IDLE and s.ref.pos_ned_m == (5.0, 5.0, -5.0)


# ---- metrics on a known error signal ---------------------------------------------------------
def test_metrics_of_a_step_error():
    """|e| = 0.3 m for 1 s, then 0.05 m for 1 s, sampled at 100 Hz (200 ticks)."""
    dt, tol, bound = 0.01, 0.1, 0.2
    acc = MetricsAccumulator(4, settle_tol_m=tol, error_bound_m=bound)
    errs = [0.3] * 100 + [0.05] * 100
    for i, e in enumerate(errs):
        ref = hold_sample((0.0, 0.0, -2.0), 0.0, i * dt)
        # error split over two axes: |e| is the Euclidean norm
        pos = (e * 0.6, -e * 0.8, -2.0)
        acc.add(i * dt, 0.0 if i == 0 else dt, pos, ref, LEVEL, saturated=(i % 50 == 0))
    m = acc.result()
    assert m.iteration == 4 and m.samples == 200
    assert m.rmse_pos_m == pytest.approx(math.sqrt((100 * 0.09 + 100 * 0.0025) / 200))
    assert m.max_err_pos_m == pytest.approx(0.3)
    assert m.ise_m2_s == pytest.approx(99 * 0.09 * dt + 100 * 0.0025 * dt)
    assert m.iae_m_s == pytest.approx(99 * 0.3 * dt + 100 * 0.05 * dt)
    assert m.settling_time_s == pytest.approx(0.99)   # last tick above 0.1 m
    assert m.violations == 100 and m.saturations == 4
    assert m.duration_s == pytest.approx(1.99)
    assert m.rmse_att_rad == pytest.approx(0.0, abs=1e-12)   # level, hovering reference
    named = m.as_named_values()
    assert set(named) == {"ITER", "RMSE_POS", "RMSE_ATT", "EMAX_POS", "ISE", "IAE", "T_SETTLE",
                          "VIOL", "SAT", "DUR"}
    assert all(len(n) <= 10 for n in named)


def test_metrics_settled_from_the_start_and_no_bound():
    acc = MetricsAccumulator(0, settle_tol_m=0.1, error_bound_m=0.0)
    for i in range(10):
        acc.add(i * 0.1, 0.1, (0.05, 0.0, 0.0), hold_sample(ZERO3, 0.0), LEVEL, False)
    m = acc.result()
    assert m.settling_time_s == 0.0 and m.violations == 0
    assert m.rmse_pos_m == pytest.approx(0.05)


def test_attitude_error_of_a_tilt():
    """A 10 deg roll against a hovering reference is a 10 deg attitude error."""
    a = math.radians(10.0)
    q = (math.cos(a / 2), math.sin(a / 2), 0.0, 0.0)
    acc = MetricsAccumulator(0)
    acc.add(0.0, 0.0, ZERO3, hold_sample(ZERO3, 0.0), q, False)
    assert acc.result().rmse_att_rad == pytest.approx(a, rel=1e-6)


# ---- the learner memory file (--memory) ---------------------------------------------------
def _node(tmp_path, memory=None, **overrides):
    from mavcore.link import Endpoint
    from mavcore.spawn import free_udp_ports
    from offboard.node import NodeConfig, OffboardNode
    bind, plant = free_udp_ports(2)
    return OffboardNode(NodeConfig(bind=Endpoint("127.0.0.1", bind),
                                   plant=Endpoint("127.0.0.1", plant), airframe="seed000",
                                   memory=None if memory is None else str(memory),
                                   overrides=overrides))


def test_a_memory_file_goes_into_the_law_chosen_after_start_up(tmp_path):
    """`offboard --memory FILE` starts with its default law (not a learning one); a GCS then
    chooses sm_ailc (OFB_CTRL, then LOAD): the file's memory goes into that learner
    (`gcs trial resume` and a user's restarted offboard rely on it), and it is not overwritten
    before it was read."""
    memory = tmp_path / "learner.json"
    first = _node(tmp_path, memory, OFB_CTRL=P.LAW_VALUES["sm_ailc"])
    learner = first.controller.learner
    learner.iteration = 3
    learner.u = [[0.25 * (c + 1) + 1e-3 * i for i in range(50)] for c in range(len(learner.u))]
    first.close()                      # saves it
    saved = memory.read_bytes()
    second = _node(tmp_path, memory)
    try:
        assert not second.law.learning and memory.read_bytes() == saved
        second.params.set("OFB_CTRL", P.LAW_VALUES["sm_ailc"])
        second.build()                 # what the trial protocol's LOAD does
        assert second.controller.learner.state() == learner.state()
        from mavcore.wire import ACT_RESET_LEARNER, CMD_TRIAL
        reset = second.link.mav.command_long_encode(1, 191, CMD_TRIAL, 0, ACT_RESET_LEARNER,
                                                    0, 0, 0, 0, 0, 0)
        reset.pack(second.link.mav)    # (a received message knows its sender)
        second.on_command(reset)       # a learner reset: empty, not the file again
        assert second.controller.learner.state()["u"] != learner.state()["u"]
    finally:
        second.link.close()
