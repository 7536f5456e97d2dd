"""Acceptance: seed 003's and seed 002's torque-mode laws flown by the `offboard` process over
the link, plant and offboard in lockstep, each trial from the plant's sim reset.

- AB-ABFTSMC (003 sec. 3, eqs. 15-50) on 003's Table 2 square, smooth profile, seed003 airframe,
  case 1 (docs/controllers/results-seed003.md): bounded RMSE over one lap, torque setpoints
  (the plant's OFFBOARD HEARTBEAT without the STABILIZE flag, docs/architecture.md), the effort
  and chattering results of docs/protocol.md.
- smb_pf_002 (002's hybrid) on an att_step (mavcore/model/trajectories/attitude.py): the node calls
  update_attitude; settling and overshoot within 002 Table 4's worst row; a law without an
  attitude entry point is refused at LOAD with the laws that can.

Helpers (trial, fly, run_heartbeats, ...) are tests/helpers/trial.py.
"""
from __future__ import annotations

import math
import struct

import pytest

from helpers.link import MAV, take_off
from helpers.trial import (ACCEPTED, DENIED, LOAD, OFB, STABILIZE, fly, ofb_active,
                           run_heartbeats, trial)
from offboard import params as P
from mavcore.spawn import FULL_SPEED, start_offboard, stop_process, tail

SQUARE_SIDE_M = 0.3      # 003 Table 2
PAPER_002_WORST = (2.5, 15.0)   # 002 Table 4, standard backstepping: settling (s), overshoot (%)


@pytest.fixture
def torque_rig(sitl_plant_factory, mavlink_peer, tmp_path):
    """Factory (airframe, scenario, *offboard_args) -> GCS peer that has heard an active 191."""
    procs = []

    def make(airframe: str, scenario: str, *off_args: str):
        plant = sitl_plant_factory(airframe=airframe, scenario=scenario, seed=0,
                                   speed_factor=FULL_SPEED, extra_args=["--lockstep"])
        off = start_offboard(tmp_path / f"ofb{len(procs)}", plant,
                             ["--lockstep", "--airframe", airframe, *off_args])
        procs.append(off.process)
        gcs = mavlink_peer(plant.gcs_url)
        assert gcs.wait("HEARTBEAT", 10.0, ofb_active, src=OFB) is not None, \
            f"no active HEARTBEAT from 191\n{tail(off.log_file)}{tail(off.stderr_file)}"
        return gcs

    yield make
    for proc in procs:
        stop_process(proc)


def test_ab_abftsmc_flies_the_003_square_in_torque_mode(torque_rig, record_property):
    smooth = P.KIND_SLOTS[[s.pdef.name for s in P.KIND_SLOTS].index("SQR_PROFILE")] \
        .choices.index("smooth")
    gcs = torque_rig("seed003", "seed003_case1", "--controller", "ab_abftsmc", "--traj",
                     "square", "--set", f"SQR_PROFILE={smooth}")
    take_off(gcs)
    result, texts = trial(gcs, LOAD)
    assert result == ACCEPTED and any("ab_abftsmc (torque mode) on square" in t
                                      for t in texts), texts
    it = fly(gcs, 0, timeout_s=60.0)
    assert it.result == ACCEPTED, it.texts
    m = it.metrics
    record_property("metrics", m)
    print(f"ab_abftsmc square: RMSE {m['RMSE_POS']:.4f} m, max {m['EMAX_POS']:.4f} m, "
          f"effort {m['EFFORT']:.5f} N m, chattering {m['CHAT']:.4f} N m")
    assert m["DUR"] == pytest.approx(60.0, abs=0.05)
    # a tenth of the square's side: it flies the square, not near it
    assert 0.0 < m["RMSE_POS"] < SQUARE_SIDE_M / 10 and m["EMAX_POS"] < SQUARE_SIDE_M / 2, m
    assert math.isfinite(m["EFFORT"]) and m["EFFORT"] > 0 and math.isfinite(m["CHAT"])
    assert "SET_R" not in m          # no attitude reference: no attitude-axis metrics
    hbs = run_heartbeats(it)
    # the first heartbeat of RUN may still report the hold law's attitude setpoint
    assert len(hbs) >= int(it.metrics["DUR"]) - 1 and not any(h.base_mode & STABILIZE for h in hbs[1:]), \
        [h.base_mode for h in hbs]


def test_smb_pf_002_flies_an_attitude_step_over_the_link(torque_rig, record_property):
    gcs = torque_rig("seed002", "calm", "--controller", "smb_pf_002", "--traj", "att_step",
                     "--rate-hz", "250")
    take_off(gcs)
    _set_law(gcs, "smc")       # a position law: cannot fly an attitude test
    result, texts = trial(gcs, LOAD)
    text = "".join(texts)     # the reason comes in 50-character STATUSTEXT chunks
    assert result == DENIED and "att_step needs a law with update_attitude" in text, texts
    assert all(law in text for law in ("backstepping_002", "smb_002", "smb_pf_002")), text

    _set_law(gcs, "smb_pf_002")
    result, texts = trial(gcs, LOAD)
    assert result == ACCEPTED and any("smb_pf_002 (torque mode) on att_step" in t
                                      for t in texts), texts
    it = fly(gcs, 0)
    assert it.result == ACCEPTED, it.texts
    m = it.metrics
    record_property("metrics", m)
    print(f"smb_pf_002 roll step over the link: settling {m['SET_R']:.2f} s, overshoot "
          f"{m['OVS_R']:.1f} %, IAE {m['IAE_R']:.3f} rad s, effort {m['EFFORT']:.4f} N m, "
          f"chattering {m['CHAT']:.3f} N m")
    assert 0.0 < m["SET_R"] < PAPER_002_WORST[0] and 0.0 <= m["OVS_R"] < PAPER_002_WORST[1], m
    assert 0.0 < m["IAE_R"] and math.isnan(m["SET_P"]) and math.isnan(m["OVS_Y"])
    assert m["IAE_P"] < m["IAE_R"] and m["IAE_Y"] < m["IAE_R"]   # the step is on roll
    hbs = run_heartbeats(it)
    assert len(hbs) >= int(it.metrics["DUR"]) - 1 and not any(h.base_mode & STABILIZE for h in hbs[1:]), \
        [h.base_mode for h in hbs]


def _set_law(gcs, law: str) -> None:
    """PARAM_SET OFB_CTRL (INT32, bytewise) on 191 and wait for its PARAM_VALUE."""
    wire = struct.unpack("<f", struct.pack("<i", P.LAW_VALUES[law]))[0]
    gcs.mav.param_set_send(*OFB, b"OFB_CTRL", wire, MAV.MAV_PARAM_TYPE_INT32)
    m = gcs.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == "OFB_CTRL", src=OFB)
    assert m is not None and struct.unpack("<i", struct.pack("<f", m.param_value))[0] == \
        P.LAW_VALUES[law]
