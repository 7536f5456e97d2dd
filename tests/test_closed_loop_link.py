"""One closed loop: the pure harness and the link fly the same campaign to the same RMSE.

A 3-iteration SM-AILC campaign on a 4 s seed 000 lemniscate (seed000, feasible scenario, seed 0,
100 Hz) is flown twice:

- over the link, as a user runs it: `gcs trial run --spawn` (sitl-plant and offboard processes
  in lockstep, "sim" reset; the trial store's per-iteration RMSE_POS);
- through the harness (studies.harness.run_campaign) from the state the plant's reset gives
  (31010 + 31013: on the reference, tilted into its 4.7 m/s^2 acceleration).

Both fly sitl_plant.closed_loop.ClosedLoop. They differ in how a trial starts: over the link the
node sends the reset with its hold law's setpoint for the first period and starts the law one
10 ms period later, on trial time t = 0 (the scenario clock already at 10 ms); the harness
starts the law at the reset itself. The node also scores the sample at t = duration (401 per
trial here), the harness stops before it (400), and the wire carries float32.

HARNESS_VS_LINK_M is the tolerance that start offset explains. Measured when written: the
harness differs from the link by 1.6, 7.4 and 5.0 mm at k = 0, 1, 2 (0.8 %, 6 %, 6 %; learning
amplifies the k = 0 difference); the same campaign flown on the ClosedLoop in-process with the
link's start (test_the_link_is_the_closed_loop_started_one_period_late) gives the link's RMSE
to 3e-8 m, so the offset (with the end sample: 0.2 mm of it) is all of the difference and the
float32 wire is below 1e-7 m. docs/closed-loop.md, "Harness and link", says the same.
"""
from __future__ import annotations

import json
import math
import sys

import pytest
from conftest import run_client

from mavcore.model.airframe import load_airframe
from mavcore.model.trajectories import make_trajectory
from mavcore.params.store import ParamStore
from offboard import params as P
from offboard.controllers import VehicleEstimate, make_controller
from offboard.metrics import MetricsAccumulator
from offboard.node import HOLD_LAW
from offboard.output import normalise
from offboard.trial import elapsed_s
from sitl_plant.environment import load_scenario
from sitl_plant.firmware.setpoints import AttitudeSetpoint
from studies.harness import closed_loop, initial_state, plant_reset_state, run_campaign

LAW, AIRFRAME, SCENARIO, SEED = "sm_ailc", "seed000", "seed000_lemniscate_feasible", 0
DURATION_S, ITERATIONS, RATE_HZ = 4.0, 3, 100.0
HARNESS_VS_LINK_M = 0.01      # the one-period start offset (module docstring)
LINK_REPRODUCED_M = 1e-6      # float32 on the wire (measured 3e-8 m)

AF = load_airframe(AIRFRAME)
TRAJECTORY = make_trajectory("lemniscate", {"duration_s": DURATION_S})


def _law():
    """The law as the offboard node builds it from its default parameters (offboard/node.py
    build(): the learner's grid is the control period)."""
    gains = P.law_gains(LAW, ParamStore(P.OFFBOARD_PARAMS).values)
    if "sample_dt_s" in gains:
        gains["sample_dt_s"] = 1.0 / RATE_HZ
    return make_controller(LAW, AF, **gains)


def _reset_state():
    return plant_reset_state(TRAJECTORY.sample(0.0),
                             load_scenario(SCENARIO, SEED).apply_mismatch(AF))


@pytest.fixture(scope="module")
def link_rmse_m(tmp_path_factory) -> list[float]:
    store = tmp_path_factory.mktemp("closed_loop_link") / "store"
    gcs = [sys.executable, "-m", "gcs_cli.cli"]
    out = run_client([*gcs, "trial", "run", "--traj", "lemniscate", "--set",
                      f"duration_s={DURATION_S:g}", "--controller", LAW, "--airframe", AIRFRAME,
                      "--scenario", SCENARIO, "--seed", str(SEED), "--rate-hz", f"{RATE_HZ:g}",
                      "--reset", "sim", "--iterations", str(ITERATIONS), "--spawn", "--no-plots",
                      "--store", str(store)], 120.0)
    assert out.returncode == 0, out.stdout + out.stderr
    doc = run_client([*gcs, "trial", "export", "1", "--format", "json", "--store", str(store)],
                     30.0)
    assert doc.returncode == 0, doc.stderr
    its = json.loads(doc.stdout)["iterations"]
    assert [it["k"] for it in its] == list(range(ITERATIONS)), its
    assert all(it["status"] == "done" for it in its), its
    return [it["metrics"]["RMSE_POS"] for it in its]


def _link_start_campaign() -> list[float]:
    """The campaign as the offboard node flies it over the link (offboard/node.py tick, "sim"
    reset), on the ClosedLoop in-process: per iteration the plant's reset, one control period of
    the node's hold law computed for the reset state itself, then the law on trial time from
    t = 0 to t = duration inclusive, scored as the node scores it (MetricsAccumulator on the
    estimate); setpoints normalised as the node sends them."""
    loop = closed_loop(AF, load_scenario(SCENARIO, SEED), SEED)
    law, hold = _law(), make_controller(HOLD_LAW, AF)
    period_us = int(round(1e6 / RATE_HZ))
    dt = period_us * 1e-6
    s0 = TRAJECTORY.sample(0.0)
    rmse = []

    def send(cmd) -> None:
        out = normalise(cmd, AF)
        sp = AttitudeSetpoint(out.q_wxyz, out.thrust_norm, out.yaw_rate_ff_rad_s)
        if loop.commander.armed:
            loop.offboard_setpoint(sp)
        else:   # the first setpoint: the GCS armed and switched to OFFBOARD before the trial
            loop.fly_offboard(sp)

    for k in range(ITERATIONS):
        loop.restart(_reset_state())
        hold.reset()
        send(hold.update(VehicleEstimate(loop.sim_us * 1e-6, s0.pos_ned_m, s0.vel_ned_m_s,
                                         (math.cos(s0.yaw_rad / 2), 0.0, 0.0,
                                          math.sin(s0.yaw_rad / 2)), (0.0, 0.0, 0.0)), s0, dt))
        loop.advance_to(loop.sim_us + period_us)
        t0_s = loop.sim_us * 1e-6
        law.reset()
        law.begin_iteration(k)
        metrics = MetricsAccumulator(k)
        t = 0.0
        while t <= TRAJECTORY.duration_s + 1e-9:
            e = loop.est
            est = VehicleEstimate(t, e.pos_ned_m, e.vel_ned_m_s, e.q_wxyz, e.omega_frd_rad_s)
            ref = TRAJECTORY.sample(t)
            metrics.add(t, dt, est.pos_ned_m, ref, est.q_wxyz, False)
            send(law.update(est, ref, dt))
            loop.advance_to(loop.sim_us + period_us)
            t = elapsed_s(loop.sim_us * 1e-6, t0_s)
        law.end_iteration()
        rmse.append(metrics.result().rmse_pos_m)
    return rmse


def test_harness_and_link_agree_per_iteration(link_rmse_m):
    harness = run_campaign(_law, TRAJECTORY, AIRFRAME, SCENARIO, SEED, DURATION_S, ITERATIONS,
                           RATE_HZ, state0=_reset_state()).rmse_pos_m
    print("RMSE per iteration (m): link", link_rmse_m, "harness", list(harness))
    for k, (h, link) in enumerate(zip(harness, link_rmse_m)):
        assert abs(h - link) <= HARNESS_VS_LINK_M, (k, h, link)
    assert link_rmse_m[2] < link_rmse_m[0] and harness[2] < harness[0]   # both learn
    # the tolerance tells starts apart: from the harness's default level start the first
    # trial is off by far more than the offset explains
    level = run_campaign(_law, TRAJECTORY, AIRFRAME, SCENARIO, SEED, DURATION_S, 1, RATE_HZ,
                         state0=initial_state(TRAJECTORY.sample(0.0), AF, True)).rmse_pos_m
    assert abs(level[0] - link_rmse_m[0]) > 10 * HARNESS_VS_LINK_M, (level, link_rmse_m)


def test_the_link_is_the_closed_loop_started_one_period_late(link_rmse_m):
    """With the link's start reproduced in-process, what is left is the float32 wire."""
    reproduced = _link_start_campaign()
    print("RMSE per iteration (m): link", link_rmse_m, "in-process, link's start", reproduced)
    for k, (r, link) in enumerate(zip(reproduced, link_rmse_m)):
        assert abs(r - link) <= LINK_REPRODUCED_M, (k, r, link)
