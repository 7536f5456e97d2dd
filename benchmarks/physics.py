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

``--payload``: the same on airframe seed004 with seed 004's cable-suspended payload hanging
below it (the [payload] of scenario seed004_helix; ``sitl_plant.physics.payload.step_n``, the
joint 23-float state), and the rigid-body step of the same airframe timed in the same run (CPU
time, interleaved rounds):
``payload_over_rigid`` is the payload physics step's cost over the rigid one's (issue 13's
target: at most 2).
"""
from __future__ import annotations

import argparse
import time

from benchmarks.common import emit

DT_S = 1e-3


def run_payload(sim_s: float, scenario: str = "constant_wind", seed: int = 1) -> dict:
    """The --payload row (module docstring)."""
    from sitl_plant.environment import load_scenario
    from sitl_plant.physics import dynamics, payload
    from mavcore.model.airframe import load_airframe

    model = load_airframe("seed004")
    params = load_scenario("seed004_helix").payload
    scen = load_scenario(scenario, seed)
    u = model.hover_throttle * (model.mass_kg + params.mass_kg) / model.mass_kg
    cmd = (u, u, u, u)
    steps = int(round(sim_s / DT_S))
    pstep, rstep, sample = payload.step_n, dynamics.step, scen.sample_with_payload
    perf = time.perf_counter
    x0 = dynamics.hover_state(model, (0.0, 0.0, -50.0))
    p0 = payload.PayloadState((0.0, 0.0, -50.0 + params.cable_length_m + params.mass_kg * 9.80665
                               / params.cable_stiffness_n_m), (0.0, 0.0, 0.0))

    def loop(state, pl, n: int, with_env: bool = True, with_phys: bool = True):
        t = 0.0
        ext, force = dynamics.NO_EXTERNAL, (0.0, 0.0, 0.0)
        for _ in range(n):
            if with_env:
                ext, force = sample(t, DT_S, state)
            if with_phys:
                state, pl = pstep(state, pl, cmd, DT_S, 1, model, params, ext, force)
            t += DT_S
        return state, pl

    def rigid(state, n: int):
        ext = dynamics.NO_EXTERNAL
        for _ in range(n):
            state = rstep(state, cmd, DT_S, model, ext)
        return state

    t0 = perf()
    final, final_pl = loop(x0, p0, steps)
    wall = perf() - t0
    n_split = max(steps // 4, 1)
    scen.reset()
    t1 = perf()
    loop(x0, p0, n_split, with_phys=False)
    t_env = (perf() - t1) / n_split
    # physics alone, payload and rigid body interleaved in rounds, in CPU time (a loaded
    # machine's other processes then do not enter the ratio)
    t_pay = t_rig = 0.0
    cpu = time.process_time
    for _ in range(4):
        t2 = cpu()
        loop(x0, p0, n_split // 4 + 1, with_env=False)
        t3 = cpu()
        rigid(x0, n_split // 4 + 1)
        t4 = cpu()
        t_pay += t3 - t2
        t_rig += t4 - t3
    n_phys = 4 * (n_split // 4 + 1)
    return {"rtf": steps * DT_S / wall, "us_per_step": wall / steps * 1e6,
            "env_us_per_step": t_env * 1e6, "physics_us_per_step": t_pay / n_phys * 1e6,
            "rigid_physics_us_per_step": t_rig / n_phys * 1e6,
            "payload_over_rigid": t_pay / t_rig,
            "backend": dynamics.BACKEND, "scenario": scenario, "sim_s": steps * DT_S,
            "final_pos_ned_m": list(final.pos_ned_m),
            "final_payload_pos_ned_m": list(final_pl.pos_ned_m)}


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
    ap.add_argument("--payload", action="store_true",
                    help="seed004 with seed 004's payload, and its cost over the rigid step")
    args = ap.parse_args()
    emit(run_payload(args.sim_s, args.scenario) if args.payload else run(args.sim_s, args.scenario))


if __name__ == "__main__":
    main()
