"""A recorded campaign for the trial-store, plot and trial-view tests.

``build_campaign`` records a campaign whose tlogs hold real LOCAL_POSITION_NED messages following
a lemniscate with an error that shrinks with k, and whose RMSE_POS metric is computed from those
very samples.
"""
from __future__ import annotations

import math
from pathlib import Path

from gcs_cli.connection import mavutil
from gcs_cli.store import CampaignConfig, Store
from gcs_cli.tlog import TlogWriter
from mavcore.model.trajectories import make_trajectory

REPO = Path(__file__).resolve().parents[2]
RATE_HZ = 50.0
T0_UNIX_S = 1.7e9


def config(name="lem", iterations=3, controller="sm_ailc", scenario="seed000") -> CampaignConfig:
    traj = make_trajectory("lemniscate", {"duration_s": 4.0})
    return CampaignConfig(name=name, trajectory_spec=traj.to_spec(), controller=controller,
                          gains={"SMC_LAM_POS": 2.0}, scenario=scenario, seed=7,
                          airframe="seed000", reset_mode="sim_reset",
                          iterations_planned=iterations, config={"rate_hz": 100, "lockstep": True})


def write_iteration_tlog(path: Path, traj, sim_start_s: float, error_m: float) -> float:
    """LOCAL_POSITION_NED at RATE_HZ from 1 s before to 1 s after the reference, the vehicle
    displaced from the reference by error_m * (sin 2t, cos 3t, 0.5); returns the RMSE (m) over
    the reference's span as the offboard would report it."""
    mav = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    sq, n = 0.0, 0
    with TlogWriter(path, mav=mav) as w:
        for i in range(int((traj.duration_s + 2.0) * RATE_HZ) + 1):
            t = i / RATE_HZ - 1.0
            ref = traj.sample(t).pos_ned_m
            d = (error_m * math.sin(2 * t), error_m * math.cos(3 * t), 0.5 * error_m)
            p = [r + e for r, e in zip(ref, d)]
            boot_ms = int(round((sim_start_s + t) * 1000))
            w.write(mav.local_position_ned_encode(boot_ms, *p, 0.0, 0.0, 0.0),
                    t_unix_s=T0_UNIX_S + sim_start_s + t)
            if i % 25 == 0:
                w.write(mav.heartbeat_encode(2, 12, 0, 0, 4), t_unix_s=T0_UNIX_S + sim_start_s + t)
            # the float32 fields of the message are what a reader sees
            if 0.0 <= boot_ms / 1000 - sim_start_s <= traj.duration_s:
                sq += sum(e * e for e in d)
                n += 1
    return math.sqrt(sq / n)


def build_campaign(store: Store, iterations: int = 3, errors_m=None, **kw) -> int:
    """A finished campaign of `iterations` done iterations with tlogs, learner files, metrics."""
    cid = store.create_campaign(config(iterations=iterations, **kw))
    traj = make_trajectory("lemniscate", {"duration_s": 4.0})
    errors_m = errors_m or [0.25 * 0.5 ** k for k in range(iterations)]
    for k, err in enumerate(errors_m):
        start = 10.0 + 20.0 * k
        iid = store.begin_iteration(cid, k, start)
        tlog = store.tlog_path(cid, k)
        rmse = write_iteration_tlog(tlog, traj, start, err)
        learner = store.learner_path(cid, k)
        learner.write_text('{"format": "offboard-learner-v1"}')
        store.finish_iteration(iid, {"ITER": k, "RMSE_POS": rmse, "RMSE_ATT": rmse / 2,
                                     "EMAX_POS": 2 * rmse, "T_SETTLE": math.nan},
                               tlog, learner, start + traj.duration_s)
    store.finish_campaign(cid, "done", wall_s=12.5, sim_s=80.0)
    return cid
