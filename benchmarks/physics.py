"""Physics alone: simulated seconds per wall second at 1 kHz, x500, wind sampled every step.

The parts alone, not the closed loop (sitl_plant.closed_loop.ClosedLoop adds the firmware and
samples the environment once per control period; benchmarks/circle.py measures it): each 1 ms
step samples the scenario (``Scenario.sample``: constant mean wind + Dryden turbulence for
'dryden_light') and advances ``sitl_plant.physics.dynamics.step`` (RK4 with first-order rotor
lag, linear drag on the air-relative velocity, ground contact).  Motors are held at hover
throttle from a hover state at 50 m, so the vehicle drifts with the wind but stays in the air
(no controller is in the loop).

The backend is whatever ``dynamics.BACKEND`` picks at import: run with SITL_PURE_PYTHON=1 for the
pure-Python one (``python -m benchmarks`` does both, each in a fresh process).  Prints one JSON
line: rtf, us_per_step, and its split into scenario sampling and the physics step.
"""
from __future__ import annotations

import argparse
import time

from benchmarks.common import emit

DT_S = 1e-3


def run(sim_s: float, scenario: str = "dryden_light", airframe: str = "x500",
        seed: int = 1) -> dict:
    from sitl_plant.environment import load_scenario
    from sitl_plant.physics import dynamics
    from mavcore.model.airframe import load_airframe

    model = load_airframe(airframe)
    scen = load_scenario(scenario, seed)
    u = model.hover_throttle
    cmd = (u, u, u, u)
    steps = int(round(sim_s / DT_S))
    step, sample = dynamics.step, scen.sample
    perf = time.perf_counter

    def loop(state, n: int, with_env: bool = True, with_phys: bool = True):
        t = 0.0
        ext = dynamics.NO_EXTERNAL
        for _ in range(n):
            if with_env:
                ext = sample(t, DT_S, state)
            if with_phys:
                state = step(state, cmd, DT_S, model, ext)
            t += DT_S
        return state

    x0 = dynamics.hover_state(model, (0.0, 0.0, -50.0))
    t0 = perf()
    final = loop(x0, steps)
    wall = perf() - t0
    # The split: the same number of steps with only one of the two parts (environment state
    # frozen at x0 for the sampling-only loop; it does not change the cost).
    n_split = max(steps // 4, 1)
    scen.reset()
    t1 = perf()
    loop(x0, n_split, with_phys=False)
    t_env = (perf() - t1) / n_split
    t2 = perf()
    loop(x0, n_split, with_env=False)
    t_phys = (perf() - t2) / n_split
    return {"rtf": steps * DT_S / wall, "us_per_step": wall / steps * 1e6,
            "env_us_per_step": t_env * 1e6, "physics_us_per_step": t_phys * 1e6,
            "backend": dynamics.BACKEND, "scenario": scenario, "sim_s": steps * DT_S,
            "final_pos_ned_m": list(final.pos_ned_m)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim-s", type=float, default=60.0)
    ap.add_argument("--scenario", default="dryden_light")
    args = ap.parse_args()
    emit(run(args.sim_s, args.scenario))


if __name__ == "__main__":
    main()
