"""RotorPy 3 on the side-by-side circle job (benchmarks/common.py), as a reference.

RotorPy's own stock pieces: ``Environment`` with the crazyflie ``Multirotor``, ``SE3Control`` and
``ThreeDCircularTraj``; default sim_rate 100 Hz (physics and control at the same rate).  Wall time
covers ``Environment.run`` only (the stepping loop plus RotorPy's own result merging), not imports
or construction.  Prints one JSON line: rtf, us_per_step, rmse_m, rmse_after_5s_m (without the start transient).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from benchmarks.common import (CIRCLE_DURATION_S, CIRCLE_FREQ_HZ, CIRCLE_HEIGHT_M,
                               CIRCLE_RADIUS_M, emit)


def run(sim_rate_hz: int = 100, duration_s: float = CIRCLE_DURATION_S) -> dict:
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    hover = float(np.sqrt(quad_params["mass"] * 9.81 / (4 * quad_params["k_eta"])))
    x0 = {"x": np.array([CIRCLE_RADIUS_M, 0.0, CIRCLE_HEIGHT_M]), "v": np.zeros(3),
          "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3), "wind": np.zeros(3),
          "rotor_speeds": np.full(4, hover)}
    traj = ThreeDCircularTraj(center=np.array([0.0, 0.0, CIRCLE_HEIGHT_M]),
                              radius=np.array([CIRCLE_RADIUS_M, CIRCLE_RADIUS_M, 0.0]),
                              freq=np.array([CIRCLE_FREQ_HZ, CIRCLE_FREQ_HZ, 0.0]))
    env = Environment(vehicle=Multirotor(quad_params, initial_state=x0),
                      controller=SE3Control(quad_params), trajectory=traj, sim_rate=sim_rate_hz)
    wall0 = time.perf_counter()
    result = env.run(t_final=duration_s, terminate=False)
    wall = time.perf_counter() - wall0
    err = np.linalg.norm(result["state"]["x"] - result["flat"]["x"], axis=1)
    steps = len(result["time"]) - 1
    sim_s = float(result["time"][-1])
    return {"rtf": sim_s / wall, "us_per_step": wall / steps * 1e6, "sim_s": sim_s,
            "rmse_m": float(np.sqrt(np.mean(err ** 2))),
            "rmse_after_5s_m": float(np.sqrt(np.mean(err[result["time"] >= 5.0] ** 2))),
            "rate_hz": sim_rate_hz,
            "exit": str(result["exit"].value)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rate-hz", type=int, default=100)
    ap.add_argument("--duration-s", type=float, default=CIRCLE_DURATION_S)
    args = ap.parse_args()
    emit(run(args.rate_hz, args.duration_s))


if __name__ == "__main__":
    main()
