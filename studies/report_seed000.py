"""Seed 000 results: position RMSE per iteration per law, beside 000's Table 4.

    python -m studies.report_seed000            # print the markdown tables

Setting: seed000 airframe (model = plant, no mismatch), offboard at 100 Hz (torque-mode laws
smc_torque / sm_ailc_torque at TORQUE_RATE_HZ, 250 Hz, unless a row says otherwise), firmware at 250 Hz,
physics at 1 kHz (studies.harness); 000's lemniscate (mavcore.model.trajectories 'lemniscate') about
2 m altitude, one 10 s period per trial (000 gives no trial length), 8 trials k = 0..7, the
scenario clock restarting each trial so the disturbance repeats exactly.

Two initial states: the harness's (studies.harness.run_campaign: the reference's position and
velocity, *level*, rotors at hover speed) and 000's convergence assumption x~_k(0) = 0 (000
sec. 4, assumption 3 and conclusion 2): also the reference's flat-output attitude and the rotor
speed of its thrust. The lemniscate starts with a 4.7 m/s^2 lateral acceleration (26 deg of
tilt); from level, the seed000 airframe needs ~0.4 s to tilt (0.49 N m on 0.042 kg m^2), which
no feed-forward shortens.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any

from offboard.controllers import CONTROLLERS, REGISTRY, make_controller
from studies.reporting import add_write_flag, refuse_write
from offboard.controllers.sm_ailc import (IDEAL_ACTUATOR_AILC, PAPER_AILC, SEED000_AILC,
                                          TORQUE_RATE_HZ)
from offboard.controllers.smc import DISTURBED_TORQUE_GAINS, PAPER_GAINS, SMC_V1_GAINS
from studies.feasibility import required_rotor_speed_rad_s, rotor_demand
from studies.harness import _flat_attitude, initial_state, run_campaign
from mavcore.model.trajectories import make_trajectory
from sitl_plant.environment import load_scenario
from mavcore.model.airframe import GRAVITY_M_S2, load_airframe

SCENARIOS = (("seed000_lemniscate_feasible",
              "FEASIBLE: 000's d(t) with torque channels scaled to ~46 % of authority (not the paper)"),
             ("seed000_lemniscate",
              "AS IN THE PAPER: d(t) torques 9-18x the airframe's torque authority"))
PAPER_TABLE4 = {0: 0.25, 3: 0.08, 7: 0.02}
ITERATIONS, DURATION_S = 8, 10.0
FEASIBLE = SCENARIOS[0][0]

# (label, law, gains[, offboard rate Hz: default _rate(law)]) of the learning campaigns; the
# feedback-only laws fly k = 0 only.
LEARNING = [
    ("sm_ailc (SEED000_AILC)", "sm_ailc", SEED000_AILC),
    ("sm_ailc (SEED000_AILC, previous SMC: no integral)", "sm_ailc",
     {**SEED000_AILC, **SMC_V1_GAINS}),
    ("sm_ailc_torque (defaults: TORQUE_GAINS, TORQUE_AILC; 250 Hz)", "sm_ailc_torque", {}),
    ("sm_ailc_torque (DISTURBED_TORQUE_GAINS; 250 Hz)", "sm_ailc_torque", DISTURBED_TORQUE_GAINS),
    ("sm_ailc_torque (defaults at 100 Hz)", "sm_ailc_torque", {}, 100.0),
    ("pd_ilc (defaults: Q 0.4 Hz, u_1, u_x, u_y stored)", "pd_ilc", {}),
    ("spd_ilc (defaults: Q 0.4 Hz, s(k) = min(k, 1.25))", "spd_ilc", {}),
    ("pd_ilc (Q 0.4 Hz, angle inputs stored too)", "pd_ilc", {"learn_attitude": True}),
    ("sm_ailc (000 gains: K_P 0.1, K_D 10, mu 1)", "sm_ailc", PAPER_AILC),
    ("sm_ailc (000 gains incl. SMC lambda 2, eta 5, Phi 0.1)", "sm_ailc",
     {**PAPER_AILC, **PAPER_GAINS}),
    ("pd_ilc (as printed: no Q filter, all inputs stored)", "pd_ilc",
     {"q_cutoff_hz": 0.0, "learn_attitude": True}),
    ("spd_ilc (as printed: no Q filter, all stored, s(k) = k)", "spd_ilc",
     {"q_cutoff_hz": 0.0, "learn_attitude": True, "s_max": 1e9}),
]
FLAT_START = LEARNING[:8]
# 000's unlimited-actuator stand-in (mavcore/model/airframes/seed000_ideal.toml): 000's x~(0) = 0
# start, run to IDEAL_ITERATIONS to see that the error stays down.
IDEAL, IDEAL_ITERATIONS = "seed000_ideal", 14
IDEAL_SCENARIOS = ("seed000_lemniscate", "seed000_lemniscate_feasible", "calm")
IDEAL_ROWS = [LEARNING[0], ("sm_ailc (IDEAL_ACTUATOR_AILC: schedule off, mu 1e6)", "sm_ailc",
                             IDEAL_ACTUATOR_AILC), LEARNING[8], LEARNING[9]]


def _rate(law: str, rate_hz: float | None = None) -> float:
    """Offboard rate of a row: its own, else TORQUE_RATE_HZ for the torque-mode SMC laws
    (their defaults were chosen there, sm_ailc.md), else 100 Hz."""
    return rate_hz or (TORQUE_RATE_HZ if law in ("smc_torque", "sm_ailc_torque") else 100.0)


def _factory(law: str, af, gains: dict, rate_hz: float):
    """The law as the offboard node builds it: a learner's grid is the control period."""
    grid = {"sample_dt_s": 1.0 / rate_hz} if law.startswith("sm_ailc") else {}
    return lambda: make_controller(law, af, **{**grid, **gains})


def _feedback_only(af) -> list[str]:
    return [n for n in sorted(CONTROLLERS) if not (REGISTRY[n].learning or REGISTRY[n].payload)]


def flat_output_state(trajectory: Any, af):
    """000's x~(0) = 0: the reference's position, velocity, flat-output attitude (thrust along
    a_ref - g e3 at yaw_ref) and the rotor speed of the thrust m |a_ref - g e3| (body rates 0)."""
    ref0 = trajectory.sample(0.0)
    a = ref0.acc_ned_m_s2
    thrust_n = af.mass_kg * math.sqrt(a[0] ** 2 + a[1] ** 2 + (a[2] - GRAVITY_M_S2) ** 2)
    w = math.sqrt(thrust_n / (4.0 * af.k_thrust_n_s2))
    return initial_state(ref0, af, True)._replace(q_wxyz=_flat_attitude(ref0),
                                                   rotor_rad_s=(w, w, w, w))


def campaign_from(state0, factory, trajectory, scenario: str, airframe: str = "seed000",
                  iterations: int = ITERATIONS, rate_hz: float = 100.0) -> list:
    """The runs of a learning campaign from a given initial state."""
    return list(run_campaign(factory, trajectory, airframe, scenario, 0, DURATION_S, iterations,
                             rate_hz, state0=state0).runs)


def _gains(g: dict) -> str:
    return ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}" for k, v in g.items()) \
        or "defaults"


def _row(label: str, runs: list, gains: str, iterations: int = ITERATIONS) -> str:
    cells = ["diverged" if r.diverged else f"{r.rmse_pos_m:.3f}" for r in runs]
    cells += [""] * (iterations - len(cells))
    return f"| {label} | " + " | ".join(cells) + f" | {gains} |"


def _head(iterations: int = ITERATIONS) -> list[str]:
    return ["| law | " + " | ".join(f"k={k}" for k in range(iterations)) + " | gains |",
            "|" + "---|" * (iterations + 2),
            "| **000 Table 4** | " + " | ".join(
                f"~{PAPER_TABLE4[k]}" if k in PAPER_TABLE4 else "" for k in range(iterations))
            + " | 000 sec. 5 |"]


def table(scenario: str, af, flat: bool = False) -> tuple[list[str], float, int]:
    traj = make_trajectory("lemniscate", base_altitude_m=2.0)
    lines, trials, t0 = _head(), 0, time.perf_counter()
    if flat:
        state0 = flat_output_state(traj, af)
        for label, law, gains, *rate in FLAT_START:
            hz = _rate(law, *rate)
            runs = campaign_from(state0, _factory(law, af, gains, hz), traj, scenario, rate_hz=hz)
            lines.append(_row(label, runs, _gains(gains)))
            trials += len(runs)
        return lines, time.perf_counter() - t0, trials
    for law in _feedback_only(af):
        res = run_campaign(lambda: make_controller(law, af), traj, "seed000", scenario, 0,
                           DURATION_S, 1, _rate(law))
        lines.append(_row(f"{law} (feedback only)", list(res.runs), "defaults"))
        trials += 1
    for label, law, gains, *rate in LEARNING:
        hz = _rate(law, *rate)
        res = run_campaign(_factory(law, af, gains, hz), traj, "seed000", scenario, 0,
                           DURATION_S, ITERATIONS, hz)
        lines.append(_row(label, list(res.runs), _gains(gains)))
        trials += ITERATIONS
    return lines, time.perf_counter() - t0, trials


def feasibility_table(traj) -> list[str]:
    """Rotor thrusts the exact lemniscate needs (studies.feasibility), per airframe, scenario."""
    lines = ["| airframe | scenario | T_max (N) | time > T_max (s) | time < 0 (s) | infeasible (s) "
             "| peak T_i / T_max | lowest T_i (N) | rotor speed needed (rad/s) |",
             "|" + "---|" * 9]
    for name in ("seed000", IDEAL):
        af = load_airframe(name)
        for scenario in ("calm", FEASIBLE, SCENARIOS[1][0]):
            d = rotor_demand(af, traj.sample, load_scenario(scenario, 0), 0.0, DURATION_S)
            lines.append(f"| {name} | {scenario} | {d.t_max_n:.2f} | {d.time_above_max_s:.2f} | "
                         f"{d.time_below_min_s:.2f} | {d.time_infeasible_s:.2f} | "
                         f"{d.peak_ratio:.2f} | {d.min_thrust_n:.2f} | "
                         f"{required_rotor_speed_rad_s(d, af.k_thrust_n_s2):.0f} "
                         f"(has {af.rotor_max_rad_s:.0f}) |")
    return lines


def ideal_table(scenario: str, traj) -> tuple[list[str], float, int]:
    af = load_airframe(IDEAL)
    state0, lines, t0 = flat_output_state(traj, af), _head(IDEAL_ITERATIONS), time.perf_counter()
    for label, law, gains in IDEAL_ROWS:
        runs = campaign_from(state0, _factory(law, af, gains, 100.0), traj, scenario, IDEAL,
                             IDEAL_ITERATIONS)
        lines.append(_row(label, runs, _gains(gains), IDEAL_ITERATIONS))
    return lines, time.perf_counter() - t0, len(IDEAL_ROWS) * IDEAL_ITERATIONS


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_write_flag(ap, "000")
    args = ap.parse_args(argv)
    refuse_write(ap, args, "000")
    af = load_airframe("seed000")
    out = []
    cases = [(FEASIBLE, SCENARIOS[0][1] + "; harness start: level, hover rotors", False),
             (FEASIBLE, SCENARIOS[0][1] + "; 000's x~(0) = 0: flat-output attitude and thrust",
              True),
             (SCENARIOS[1][0], SCENARIOS[1][1] + "; harness start", False)]
    for scenario, label, flat in cases:
        lines, cost, trials = table(scenario, af, flat)
        out += [f"### `{scenario}` ({label})", "", "Position RMSE (m) per iteration k:", "",
                *lines, "", f"({trials} trials of {DURATION_S:.0f} s simulated in {cost:.1f} s "
                "wall)", ""]
    traj = make_trajectory("lemniscate", base_altitude_m=2.0)
    out += ["### Rotor thrusts needed to fly the lemniscate exactly (`studies.feasibility`)", "",
            f"Flat outputs along the reference, 1 ms grid, 0.002-{DURATION_S - 0.002:g} s; "
            "infeasible: some rotor above T_max or below 0 (rotors do not reverse).", "",
            *feasibility_table(traj), ""]
    for scenario in IDEAL_SCENARIOS:
        lines, cost, trials = ideal_table(scenario, traj)
        out += [f"### `{scenario}` on `{IDEAL}` (000's unlimited-actuator stand-in, NOT a real "
                "vehicle: rotor_max x2.19, T/W 9.9; 000's x~(0) = 0)", "",
                "Position RMSE (m) per iteration k:", "", *lines, "",
                f"({trials} trials of {DURATION_S:.0f} s simulated in {cost:.1f} s wall)", ""]
    text = "\n".join(out)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
