"""Ours on the side-by-side circle job: our physics + the onboard cascade, no link in the loop.

Same job as benchmarks/rotorpy_circle.py (benchmarks/common.py): a horizontal circle of
radius 1 m at 0.2 Hz, 1 m above ground, 20 simulated seconds, starting at rest on the circle with
rotors at hover speed, no wind.  The vehicle is ours (x500 by default; RotorPy flies its
crazyflie), the controller is the plant's onboard PX4-style cascade
(sitl_plant.firmware.control.cascade.Cascade: position 50 Hz -> attitude -> rate -> mixer, called
at 250 Hz as the firmware does) fed with the circle's position, velocity and acceleration
(feed-forward, as RotorPy's SE3Control gets its flat outputs).  Physics: RK4 at 1 kHz
(dynamics.step_n, 4 steps per control tick).  Prints one JSON line: rtf, us_per_step (per control
tick), rmse_m (position error norm at the control ticks) and rmse_after_5s_m (without
the start transient).
"""
from __future__ import annotations

import argparse
import math
import time

from benchmarks.common import CIRCLE_DURATION_S, circle_ref_ned, emit, rmse

PHYSICS_DT_S = 1e-3


def run(duration_s: float = CIRCLE_DURATION_S, control_hz: int = 250,
        airframe: str = "x500") -> dict:
    from sitl_plant.firmware.control.cascade import Cascade
    from sitl_plant.physics import dynamics
    from mavcore.model.airframe import load_airframe

    model = load_airframe(airframe)
    cascade = Cascade.for_airframe(model)
    sub = int(round(1.0 / (control_hz * PHYSICS_DT_S)))
    ctrl_dt = sub * PHYSICS_DT_S
    ticks = int(round(duration_s / ctrl_dt))
    state = dynamics.hover_state(model, circle_ref_ned(0.0).pos_ned_m)
    step_n, update = dynamics.step_n, cascade.update_position
    errors = []
    t = 0.0
    wall0 = time.perf_counter()
    for k in range(ticks):
        t = k * ctrl_dt
        ref = circle_ref_ned(t)
        p = state.pos_ned_m
        errors.append(math.dist(p, ref.pos_ned_m))
        cmd = update(ref.pos_ned_m, ref.vel_ned_m_s, ref.acc_ned_m_s2, 0.0, 0.0, state, ctrl_dt)
        state = step_n(state, cmd, PHYSICS_DT_S, sub, model)
    wall = time.perf_counter() - wall0
    sim_s = ticks * ctrl_dt
    return {"rtf": sim_s / wall, "us_per_step": wall / ticks * 1e6, "sim_s": sim_s,
            "rmse_m": rmse(errors), "rmse_after_5s_m": rmse(errors[int(5.0 / ctrl_dt):]),
            "rate_hz": control_hz, "airframe": airframe,
            "backend": dynamics.BACKEND}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration-s", type=float, default=CIRCLE_DURATION_S)
    ap.add_argument("--control-hz", type=int, default=250)
    ap.add_argument("--airframe", default="x500")
    args = ap.parse_args()
    emit(run(args.duration_s, args.control_hz, args.airframe))


if __name__ == "__main__":
    main()
