"""Per-update cost of seed 002's disturbance particle filter against the 4 ms control period.

    python -m benchmarks.particle_filter [--updates N] [--particles 100,500,1000] [--period-ms 4]

Times ``ParticleDisturbanceEstimator.update`` (offboard/controllers/pf_estimator.py) on a
synthetic rigid body (seed002 inertia, 0.5 N m roll step, 0.002 rad/s gyro noise) for the
Rao-Blackwellized filter (002) and the plain bootstrap filter, at each particle count, and the
whole smb_pf_002 law update (100 particles). Prints a table (cost, cost / control period) and,
as its last line, one JSON object (benchmarks.common.emit) whose "ratio_100" is the RBPF cost at
100 particles over the period; "us_per_update_100" is the headline figure.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from benchmarks.common import emit
from offboard.controllers import make_controller
from mavcore.model.trajectories.attitude import hold
from offboard.controllers.base import VehicleEstimate
from offboard.controllers.pf_estimator import ParticleDisturbanceEstimator, PfConfig
from mavcore.model.airframe import load_airframe


def _inputs(n: int, dt: float) -> list[tuple[tuple[float, ...], tuple[float, ...]]]:
    """(gyro, torque) pairs of a rigid body under a 0.5 N m roll step (precomputed: the timing
    covers the filter only)."""
    inertia, k = np.array([0.03, 0.03, 0.04]), np.full(3, 0.01)
    rng = np.random.default_rng(3)
    w, out = np.zeros(3), []
    for i in range(n):
        d = np.array([0.5 if i * dt >= 0.2 else 0.0, 0.0, 0.0])
        tau = np.array([-0.3 * w[0], 0.05 * math.sin(i * dt), 0.0])
        w = w + dt * (tau - np.cross(w, inertia * w) - k * w + d) / inertia
        out.append((tuple(w + 0.002 * rng.standard_normal(3)), tuple(tau)))
    return out


def time_filter(particles: int, rb: bool, updates: int, dt: float) -> float:
    """Median over 5 blocks of the wall time per update (us)."""
    est = ParticleDisturbanceEstimator((0.03, 0.03, 0.04), (0.01,) * 3,
                                       PfConfig(particles=particles, rao_blackwellized=rb))
    data = _inputs(updates, dt)
    blocks = []
    for _ in range(5):
        est.reset()
        t0 = time.perf_counter()
        for w, tau in data:
            est.update(w, tau, dt)
        blocks.append((time.perf_counter() - t0) / updates * 1e6)
    return sorted(blocks)[2]


def time_law(updates: int, dt: float) -> float:
    ctrl = make_controller("smb_pf_002", load_airframe("seed002"))
    data = _inputs(updates, dt)
    ref = hold(0.0, (0.1, 0.0, 0.0), 14.7)
    t0 = time.perf_counter()
    for k, (w, _) in enumerate(data):
        ctrl.update_attitude(VehicleEstimate(k * dt, (0.0, 0.0, -10.0), (0.0,) * 3,
                                             (1.0, 0.0, 0.0, 0.0), w), ref, dt)
    return (time.perf_counter() - t0) / updates * 1e6


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.particle_filter",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=1000)
    ap.add_argument("--particles", default="100,500,1000")
    ap.add_argument("--period-ms", type=float, default=4.0)
    args = ap.parse_args(argv)
    dt, period_us = args.period_ms * 1e-3, args.period_ms * 1e3
    result: dict[str, float] = {"period_us": period_us}
    print(f"{'filter':<8} {'particles':>9} {'us/update':>10} {'/period':>8}")
    for rb in (True, False):
        label = "RBPF" if rb else "plain"
        for n in (int(x) for x in args.particles.split(",")):
            us = time_filter(n, rb, args.updates, dt)
            key = f"{'' if rb else 'plain_'}us_per_update_{n}"
            result[key] = us
            result[key.replace("us_per_update", "ratio")] = us / period_us
            print(f"{label:<8} {n:>9} {us:>10.1f} {us / period_us:>8.3f}")
    law_us = time_law(args.updates, dt)
    result["law_smb_pf_002_us"] = law_us
    print(f"smb_pf_002 update_attitude (100 particles): {law_us:.1f} us = "
          f"{law_us / period_us:.3f} of the {args.period_ms:g} ms period")
    emit(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
