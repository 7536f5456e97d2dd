"""Acceptance: the `offboard` process (compid 191) flying trials, driven by a pymavlink GCS on the
plant's GCS link through the plant's routing, plant and offboard in lockstep.

Checked against docs/protocol.md (parameters of 191, command 31012 and its acks, the
NAMED_VALUE_FLOAT results, the learner memory, telemetry loss) and docs/architecture.md
(routing to compid 191, torque mode's HEARTBEAT base_mode). Airframe and trajectory are seed
000's (lemniscate, docs/controllers/results-seed000.md); the scenario is the feasible seed 000
disturbance of `gcs demo`. Every wait is bounded.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import signal
import struct
import time
from typing import NamedTuple

import pytest
from pymavlink import mavutil

from helpers.link import take_off
from helpers.trial import ABORT, ACCEPTED, CANCELLED, CMD_TRIAL, DENIED, LOAD, MAV, OFB, \
    SIM_RESET, STABILIZE, START, STATUS, TEMP_REJECTED, UNSUPPORTED, fly, \
    ofb_active, run_heartbeats, trial
from offboard import params as P
from offboard.controllers.sm_ailc import SEED000_AILC
from mavcore.spawn import (FULL_SPEED, start_offboard, start_plant, stop_plant, stop_process,
                           tail)

SCENARIO = "seed000_lemniscate_feasible"
RMSE_BOUND_M = 1.0   # a quarter of the lemniscate's 4 m half-width: "flies the figure"


def ailc_sets(law: str = "sm_ailc") -> list[str]:
    """--set arguments for the project's seed 000 AILC gains (the ones `gcs demo` flies)."""
    names = P.law_param_names(law)
    return [a for k, v in SEED000_AILC.items() if k in names
            for a in ("--set", f"{names[k]}={v}")]


class Rig(NamedTuple):
    plant: object
    offboard: object
    gcs: object


@pytest.fixture
def rig(sitl_plant_factory, mavlink_peer, tmp_path):
    """Factory (controller, *offboard_args, plant=None) -> Rig: a lockstep plant (seed000), an
    `offboard` on its API link, and a GCS peer that has heard 191 with telemetry."""
    procs = []

    def make(controller: str, *off_args: str, plant=None, scenario: str = SCENARIO) -> Rig:
        plant = plant or sitl_plant_factory(airframe="seed000", scenario=scenario, seed=0,
                                            speed_factor=FULL_SPEED, extra_args=["--lockstep"])
        off = start_offboard(tmp_path / f"ofb{len(procs)}", plant, [
            "--lockstep", "--controller", controller, "--traj", "lemniscate",
            "--airframe", "seed000", *off_args])
        procs.append(off.process)
        gcs = mavlink_peer(plant.gcs_url)
        # 191's HEARTBEAT is ACTIVE once it has the plant's ODOMETRY (lockstep running)
        assert gcs.wait("HEARTBEAT", 10.0, ofb_active, src=OFB) is not None, \
            f"no active HEARTBEAT from 191\n{tail(off.log_file)}{tail(off.stderr_file)}"
        return Rig(plant, off, gcs)

    yield make
    for proc in procs:
        stop_process(proc)


def ready_to_fly(r: Rig) -> None:
    take_off(r.gcs)
    result, texts = trial(r.gcs, LOAD)
    assert result == ACCEPTED, texts


# ---- (a)-(c) flying ------------------------------------------------------------------------
def test_smc_attitude_mode_flies_the_seed000_lemniscate(rig, record_property):
    r = rig("smc")
    ready_to_fly(r)
    t0 = time.monotonic()
    it = fly(r.gcs, 0)
    record_property("wall_s", time.monotonic() - t0)
    assert it.result == ACCEPTED, it.texts
    record_property("rmse_m", it.rmse)
    print(f"smc RMSE {it.rmse:.3f} m, max {it.metrics['EMAX_POS']:.3f} m")
    assert it.metrics["ITER"] == 0 and it.metrics["DUR"] == pytest.approx(10.0, abs=0.05)
    assert 0.0 < it.rmse < RMSE_BOUND_M, it.metrics
    assert it.metrics["EMAX_POS"] >= it.rmse
    assert any(t.startswith("iter 0: rmse") for t in it.texts), it.texts
    hbs = run_heartbeats(it)
    assert len(hbs) >= int(it.metrics["DUR"]) - 1 and all(h.base_mode & STABILIZE for h in hbs), \
        [h.base_mode for h in hbs]   # attitude setpoints: attitude is controlled


def test_sm_ailc_rmse_falls_over_five_iterations(rig, record_property):
    r = rig("sm_ailc", *ailc_sets())
    ready_to_fly(r)
    rmse = []
    for k in range(5):
        it = fly(r.gcs, k)
        assert it.result == ACCEPTED, (k, it.texts)
        assert it.metrics["ITER"] == k and math.isfinite(it.metrics["LRN_DU"])
        rmse.append(it.rmse)
    record_property("rmse_m", rmse)
    print("sm_ailc RMSE per iteration (m):", [f"{e:.3f}" for e in rmse])
    assert rmse[4] < 0.8 * rmse[0], rmse


def test_torque_mode_law_uses_actuator_control_target(rig, record_property):
    r = rig("smc_torque")
    ready_to_fly(r)
    it = fly(r.gcs, 0)
    assert it.result == ACCEPTED, it.texts
    record_property("rmse_m", it.rmse)
    print(f"smc_torque RMSE {it.rmse:.3f} m, max {it.metrics['EMAX_POS']:.3f} m")
    assert 0.0 < it.rmse < RMSE_BOUND_M, it.metrics
    hbs = run_heartbeats(it)
    # the first heartbeat of RUN may still report the hold law's attitude setpoint
    assert len(hbs) >= int(it.metrics["DUR"]) - 1 and not any(h.base_mode & STABILIZE for h in hbs[1:]), \
        [h.base_mode for h in hbs]


# ---- (d) parameters of 191 -----------------------------------------------------------------
def _param(gcs, timeout_s=2.0, name=None):
    return gcs.wait(None, timeout_s, lambda m: m.get_type() in ("PARAM_VALUE", "PARAM_ERROR")
                    and (name is None or m.param_id == name), src=OFB)


def test_parameters_of_191_through_the_plant(rig):
    gcs = rig("smc").gcs
    gcs.mav.param_request_list_send(*OFB)
    got, count, deadline = {}, None, time.monotonic() + 15.0
    while (count is None or len(got) < count) and time.monotonic() < deadline:
        m = _param(gcs)
        if m is not None and m.get_type() == "PARAM_VALUE":
            count = m.param_count
            got[m.param_index] = m.param_id
    assert count == len(P.OFFBOARD_PARAMS) and len(got) == count, (count, len(got))
    assert set(got.values()) == {p.name for p in P.OFFBOARD_PARAMS}

    default = next(p.default for p in P.OFFBOARD_PARAMS if p.name == "SMC_LAM_POS")
    gcs.mav.param_request_read_send(*OFB, b"SMC_LAM_POS", -1)
    m = _param(gcs, name="SMC_LAM_POS")
    assert m.get_type() == "PARAM_VALUE" and m.param_value == pytest.approx(default)

    gcs.mav.param_set_send(*OFB, b"SMC_LAM_POS", 3.5, MAV.MAV_PARAM_TYPE_REAL32)
    m = _param(gcs, name="SMC_LAM_POS")
    assert m.get_type() == "PARAM_VALUE" and m.param_value == pytest.approx(3.5)

    gcs.mav.param_set_send(*OFB, b"SMC_LAM_POS", -1.0, MAV.MAV_PARAM_TYPE_REAL32)
    m = _param(gcs, name="SMC_LAM_POS")
    assert m is not None and m.get_type() == "PARAM_ERROR" and m.error == 2, m
    gcs.mav.param_request_read_send(*OFB, b"SMC_LAM_POS", -1)
    m = _param(gcs, name="SMC_LAM_POS")
    assert m.get_type() == "PARAM_VALUE" and m.param_value == pytest.approx(3.5)

    # INT32 bytewise, as the plant's: OFB_CTRL selects a law by its declared value (15)
    assert P.LAW_VALUES["smc_torque"] == 15
    wire = struct.unpack("<f", struct.pack("<i", P.LAW_VALUES["smc_torque"]))[0]
    gcs.mav.param_set_send(*OFB, b"OFB_CTRL", wire, MAV.MAV_PARAM_TYPE_INT32)
    m = _param(gcs, name="OFB_CTRL")
    assert m.get_type() == "PARAM_VALUE" and m.param_type == MAV.MAV_PARAM_TYPE_INT32
    assert struct.unpack("<i", struct.pack("<f", m.param_value))[0] == \
        P.LAW_VALUES["smc_torque"]
    result, texts = trial(gcs, LOAD)
    assert result == ACCEPTED and any("smc_torque" in t for t in texts), texts

    # PREFLIGHT_STORAGE 2 (PX4's reset to defaults): every value as the process started, its
    # --controller smc included; no parameter file, so load (0) and save (1) are unsupported
    storage = MAV.MAV_CMD_PREFLIGHT_STORAGE
    assert trial(gcs, 1, command=storage)[0] == UNSUPPORTED
    result, texts = trial(gcs, 2, command=storage)
    assert result == ACCEPTED, texts
    for name, want in (("SMC_LAM_POS", default), ("OFB_CTRL", P.LAW_VALUES["smc"])):
        gcs.mav.param_request_read_send(*OFB, name.encode(), -1)
        m = _param(gcs, name=name)
        value = m.param_value if name != "OFB_CTRL" else \
            struct.unpack("<i", struct.pack("<f", m.param_value))[0]
        assert value == pytest.approx(want), (name, value, want)


# ---- (e) protocol errors -------------------------------------------------------------------
def test_trial_protocol_errors(rig):
    r = rig("smc")
    gcs = r.gcs
    result, texts = trial(gcs, START, 0, SIM_RESET)
    assert result == TEMP_REJECTED and any("not armed" in t for t in texts), texts
    for bad in ((-1, SIM_RESET), (1.5, SIM_RESET), (math.nan, SIM_RESET), (0, 7)):
        result, texts = trial(gcs, START, *bad)
        assert result == DENIED and texts, (bad, texts)
    assert trial(gcs, 0, command=MAV.MAV_CMD_COMPONENT_ARM_DISARM)[0] == UNSUPPORTED
    assert trial(gcs, 99)[0] == DENIED        # unknown action of 31012
    assert trial(gcs, STATUS)[0] == ACCEPTED
    text = gcs.wait("STATUSTEXT", 2.0, src=OFB)       # sent after the ack
    assert text is not None and text.text.startswith("idle k=-1 clamp="), text

    ready_to_fly(r)
    seen = {"again": None, "abort": None}

    def abort_when_running(m):
        if m.get_type() == "NAMED_VALUE_FLOAT" and m.name == "T_RUN0" and \
                seen["abort"] is None:
            gcs.mav.command_long_send(*OFB, CMD_TRIAL, 0, START, 1, SIM_RESET, 0, 0, 0, 0)
            seen["again"] = "sent"
            gcs.mav.command_long_send(*OFB, CMD_TRIAL, 0, ABORT, 0, 0, 0, 0, 0, 0)
            seen["abort"] = "sent"
    it = fly(gcs, 0, on_msg=abort_when_running, skip=(TEMP_REJECTED,))
    assert seen["abort"] == "sent", "no T_RUN0 seen"
    acks = [m.result for m in it.msgs if m.get_type() == "COMMAND_ACK" and
            m.get_srcComponent() == 191 and m.command == CMD_TRIAL]
    # IN_PROGRESS of the START, TEMPORARILY_REJECTED of the second START (one runs), then the
    # first START's final ack: CANCELLED
    assert TEMP_REJECTED in acks and it.result == CANCELLED, acks
    assert "RMSE_POS" not in it.metrics
    ack = gcs.wait("COMMAND_ACK", 3.0, lambda m: m.command == CMD_TRIAL, src=OFB)
    assert ack is not None and ack.result == ACCEPTED    # the ABORT itself
    it = fly(gcs, 0)                                    # and the next START works
    assert it.result == ACCEPTED and math.isfinite(it.rmse), it.texts


# ---- (f) loss of telemetry -----------------------------------------------------------------
def test_plant_killed_offboard_stops_sending_and_keeps_running(mavlink_peer, tmp_path):
    plant = start_plant(tmp_path, airframe="seed000", scenario=SCENARIO, seed=0,
                        speed_factor=FULL_SPEED, extra_args=["--lockstep"])
    off = None
    try:
        off = start_offboard(tmp_path, plant, ["--lockstep", "--controller", "smc", "--traj",
                                               "lemniscate", "--airframe", "seed000"])
        gcs = mavlink_peer(plant.gcs_url)
        assert gcs.wait("HEARTBEAT", 10.0, ofb_active, src=OFB) is not None
        ready_to_fly(Rig(plant, off, gcs))

        def kill_when_running(m):
            if m.get_type() == "NAMED_VALUE_FLOAT" and m.name == "T_RUN0" and \
                    plant.process.poll() is None:
                plant.process.send_signal(signal.SIGKILL)
        fly(gcs, 0, timeout_s=3.0, on_msg=kill_when_running)
        assert plant.process.wait(5.0) == -signal.SIGKILL
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and "setpoints stopped" not in tail(off.log_file):
            time.sleep(0.1)
        log = tail(off.log_file, 20000)
        assert "plant telemetry lost, setpoints stopped" in log, log
        assert "iteration failed: plant telemetry lost" in log, log
        # listen where the plant was: heartbeats and lockstep requests, but no setpoint
        heard = mavutil.mavlink_connection(f"udpin:127.0.0.1:{plant.api_bind_port}")
        try:
            types, deadline = set(), time.monotonic() + 1.5
            while time.monotonic() < deadline:
                m = heard.recv_match(blocking=True, timeout=0.2)
                if m is not None:
                    types.add(m.get_type())
        finally:
            heard.close()
        assert "HEARTBEAT" in types and not types & {
            "SET_ATTITUDE_TARGET", "SET_ACTUATOR_CONTROL_TARGET",
            "SET_POSITION_TARGET_LOCAL_NED"}, types
        assert off.process.poll() is None, tail(off.stderr_file)
        assert "Traceback" not in tail(off.stderr_file) + log
    finally:
        if off is not None:
            assert stop_process(off.process) == 0
        stop_plant(plant)


# ---- (g) learner memory --------------------------------------------------------------------
def test_learner_memory_is_saved_and_loaded_by_a_new_process(rig, tmp_path, record_property):
    memory, after0 = tmp_path / "learner.json", tmp_path / "after0.json"
    r = rig("sm_ailc", "--memory", str(memory), *ailc_sets())
    ready_to_fly(r)
    first = fly(r.gcs, 0)
    assert first.result == ACCEPTED and memory.is_file(), first.texts
    shutil.copyfile(memory, after0)
    json.loads(after0.read_text())                      # a readable JSON document
    second = fly(r.gcs, 1)
    assert second.result == ACCEPTED and memory.read_bytes() != after0.read_bytes()

    # a new offboard on a new plant, loading the memory of after iteration 0
    r2 = rig("sm_ailc", "--memory", str(after0), *ailc_sets())
    assert "learner memory loaded" in tail(r2.offboard.log_file)
    ready_to_fly(r2)
    resumed = fly(r2.gcs, 1)
    assert resumed.result == ACCEPTED, resumed.texts
    record_property("rmse_m", [first.rmse, second.rmse, resumed.rmse])
    print(f"memory: fresh k=0 {first.rmse:.4f}, same process k=1 {second.rmse:.4f}, "
          f"new process k=1 {resumed.rmse:.4f}")
    assert resumed.rmse < first.rmse
    # not bit-equal: the START reaches the plant at a sim time set by the wall clock (battery,
    # hold before the reset differ), which moves iteration RMSEs by about 1 %
    assert resumed.rmse == pytest.approx(second.rmse, rel=0.05)


def test_fly_back_start_settles_then_runs(rig, record_property):
    """Start mode 1: from the takeoff hold (0, 0, -2.5) to the lemniscate's start (0, -4, -2)
    on the hold law, settle within OFB_SETTLE_TOL, then RUN. In calm air: under the seed 000
    disturbance (1 Hz, half the torque authority) the speed never stays under 0.1 m/s."""
    r = rig("smc", scenario="calm")
    ready_to_fly(r)
    it = fly(r.gcs, 0, mode=1)
    assert it.result == ACCEPTED, it.texts
    record_property("rmse_m", it.rmse)
    print(f"fly-back smc RMSE {it.rmse:.3f} m")
    assert 0.0 < it.rmse < RMSE_BOUND_M and it.metrics["DUR"] == pytest.approx(10.0, abs=0.05)
    assert [t for t in it.texts if "did not settle" in t] == []
