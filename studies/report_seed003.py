"""Seed 003 results: max position error, RMSE and control effort per law and scenario.

    python -m studies.report_seed003            # print the markdown tables

Setting: seed003 airframe as plant, its unscaled file as the offboard model (so the case 2
mismatch is unknown to every law), true state as the estimate, offboard at 100 Hz, firmware
mixer at 250 Hz, physics 1 kHz (studies.harness); 003 Table 2 square ('square', smooth profile,
60 s: one lap, landing at 50 s), started on the reference at (0.6, 0.6, 0.6) m (z up).
"""
from __future__ import annotations

import argparse
import sys
import time

from offboard.controllers import make_controller
from studies.reporting import add_write_flag, refuse_write
from studies.harness import simulate
from mavcore.model.trajectories import make_trajectory
from mavcore.model.airframe import load_airframe

SCENARIOS = ("seed003_case1", "seed003_case2", "seed003_case2_minus30")
DURATION_S = 60.0
# (label, law, gains): the four laws with their defaults, plus the literal variants.
RUNS = [("ab_abftsmc", "ab_abftsmc", {}),
        ("ab_abftsmc (c_hat bound 3, as ab_position)", "ab_abftsmc", {"c_hat_max_1_s": 3.0}),
        ("smc_003", "smc_003", {}),
        ("smc_003 (sign(s) in attitude, Phi_att = 0)", "smc_003", {"phi_att_rad_s": 0.0}),
        ("ibs_003", "ibs_003", {}),
        ("stsmc_003", "stsmc_003", {})]
# 003 sec. 4 gives no numbers for errors; what it says, per scenario (quoted in the doc).
PAPER = {"seed003_case1": "tracks in finite time; thrust, torques settle to (4.768, 0, 0, 0)",
         "seed003_case2": "AB-ABFTSMC best, 2-SMC robust, integral backstepping fails "
                          "(large oscillations)",
         "seed003_case2_minus30": "(003 says +-30 %, one figure set; sign not given)"}


def _adaptive(ctrl) -> str:
    k = getattr(ctrl, "k_hat", None)
    if k is None:
        return ""
    c = ctrl.position.c_hat
    return (f"k_hat {k[0]:.1f}/{k[1]:.1f}/{k[2]:.1f}, "
            f"c_hat {c[0]:.2f}/{c[1]:.2f}/{c[2]:.2f}")


def table(scenario: str, af) -> tuple[list[str], float]:
    traj = make_trajectory("square")
    lines = [f"003: {PAPER[scenario]}", "",
             "| law (gains) | max pos err (m) | pos RMSE (m) | att RMSE (rad) | thrust effort "
             "RMS (N) | torque effort RMS (N m) | adaptive gains at 60 s |",
             "|---|---|---|---|---|---|---|"]
    t0 = time.perf_counter()
    for label, law, gains in RUNS:
        ctrl = make_controller(law, af, **gains)
        r = simulate(ctrl, traj, "seed003", scenario, 0, DURATION_S)
        if r.diverged:
            lines.append(f"| {label} | diverged | | | | | |")
            continue
        lines.append(f"| {label} | {r.max_pos_err_m:.4f} | {r.rmse_pos_m:.4f} | "
                     f"{r.rmse_att_rad:.4f} | {r.effort_thrust_rms_n:.3f} | "
                     f"{r.effort_torque_rms_nm:.4f} | {_adaptive(ctrl)} |")
    return lines, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_write_flag(ap, "003")
    args = ap.parse_args(argv)
    refuse_write(ap, args, "003")
    af = load_airframe("seed003")
    out = []
    for scenario in SCENARIOS:
        lines, cost = table(scenario, af)
        out += [f"### `{scenario}`", "", *lines, "",
                f"({len(RUNS)} runs of {DURATION_S:.0f} s simulated in {cost:.1f} s wall)", ""]
    text = "\n".join(out)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
