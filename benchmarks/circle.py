"""Ours on the side-by-side circle job: the plant's closed loop, no link in the loop.

Same job as benchmarks/rotorpy_circle.py (benchmarks/common.py): a horizontal circle of
radius 1 m at 0.2 Hz, 1 m above ground, 20 simulated seconds, starting at rest on the circle with
rotors at hover speed, no wind.  The vehicle is ours (x500 by default; RotorPy flies its
crazyflie) in the plant's own loop (sitl_plant.closed_loop.ClosedLoop: physics RK4 at 1 kHz,
dynamics.step_n over each control period, and the firmware at 250 Hz: commander, the onboard
PX4-style cascade position 50 Hz -> attitude -> rate -> mixer, battery, IMU), flying the circle
as an OFFBOARD position setpoint (TrajectorySetpoint) renewed every control tick with the
circle's position, velocity and acceleration (feed-forward, as RotorPy's SE3Control gets its
flat outputs).  Prints one JSON line: rtf, us_per_step (per control tick), rmse_m (position
error norm at the control ticks) and rmse_after_5s_m (without the start transient).
"""
from __future__ import annotations

import argparse
import math
import time

from benchmarks.common import CIRCLE_DURATION_S, circle_ref_ned, emit, rmse

PHYSICS_DT_S = 1e-3


def run(duration_s: float = CIRCLE_DURATION_S, control_hz: int = 250,
        airframe: str = "x500") -> dict:
    from mavcore.model.airframe import load_airframe
    from sitl_plant.closed_loop import ClosedLoop
    from sitl_plant.environment import load_scenario
    from sitl_plant.firmware.setpoints import TrajectorySetpoint
    from sitl_plant.physics import dynamics

    model = load_airframe(airframe)
    loop = ClosedLoop(model, load_scenario("calm"), physics_rate_hz=1.0 / PHYSICS_DT_S,
                      control_rate_hz=control_hz)
    ctrl_dt = loop.control_dt_us * 1e-6
    ticks = int(round(duration_s / ctrl_dt))
    loop.restart(dynamics.hover_state(model, circle_ref_ned(0.0).pos_ned_m))
    errors = []
    wall0 = time.perf_counter()
    for k in range(ticks):
        ref = circle_ref_ned(k * ctrl_dt)
        errors.append(math.dist(loop.state.pos_ned_m, ref.pos_ned_m))
        sp = TrajectorySetpoint(ref.pos_ned_m, ref.vel_ned_m_s, ref.acc_ned_m_s2, 0.0, 0.0)
        loop.fly_period(sp, (k + 1) * loop.control_dt_us, first=not k)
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
