"""Cost of one control step per offboard law (µs), on a representative state and reference.

Each law is updated along a seed 000 lemniscate with the estimate 5 cm off the reference and a
slightly tilted, rotating attitude, so its branches see errors of a realistic size (no physics:
the law alone is timed); the timed loop replays these (estimate, reference) pairs through a fresh
instance of the law. Results: µs per update for every discovered law,
against the 10 ms (100 Hz) control period it must fit.
"""
from __future__ import annotations

import argparse
import time

from benchmarks.common import emit


def run(samples: int = 2000, repeats: int = 3) -> dict:
    from offboard.controllers import CONTROLLERS, REGISTRY, VehicleEstimate, make_controller
    from mavcore.model.trajectories import make_trajectory
    from mavcore.model.airframe import load_airframe
    from mavcore.model.payload import PayloadState

    airframe = load_airframe("seed000")
    traj = make_trajectory("lemniscate")
    dt = 0.01
    pairs = []
    for i in range(samples):   # a slightly perturbed path: errors of a few cm
        t = i * dt
        r = traj.sample(t)
        p = tuple(c + 0.05 for c in r.pos_ned_m)
        pairs.append((VehicleEstimate(t, p, r.vel_ned_m_s, (0.999, 0.02, -0.02, 0.03),
                                      (0.1, -0.1, 0.05)), r))
    # a payload law (seed 004) tracks the payload: the same path, the payload 0.8 m below
    payload_pairs = [(e._replace(payload=PayloadState(
        (e.pos_ned_m[0], e.pos_ned_m[1], e.pos_ned_m[2] + 0.8), e.vel_ned_m_s)), r)
        for e, r in pairs]
    out = {}
    for name in sorted(CONTROLLERS):
        best = float("inf")
        for _ in range(repeats):
            ctrl = make_controller(name, airframe)
            if REGISTRY[name].learning:
                ctrl.begin_iteration(0)
            run_pairs = pairs if not REGISTRY[name].payload else payload_pairs
            t0 = time.perf_counter()
            for est, ref in run_pairs:
                ctrl.update(est, ref, dt)
            best = min(best, (time.perf_counter() - t0) / samples * 1e6)
        out[name] = best
    worst = max(out.values())
    return {"us_per_update": out, "worst_us": worst, "period_us": dt * 1e6,
            "worst_fraction_of_period": worst / (dt * 1e6)}


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=2000)
    args = ap.parse_args()
    emit(run(args.samples))
