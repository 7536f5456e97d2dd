"""Seed 002 results: settling time / overshoot / IAE per law beside 002's Table 4.

    python -m studies.report_seed002            # print the markdown tables

Setting (studies/attitude_harness.py): seed002 airframe hovering (thrust = weight), law at 250 Hz
through ``update_attitude``, the plant's cascade/mixer at 250 Hz (torque mode), physics 1 kHz;
0.2 rad steps at t = 1 s on one channel per run, 15 s runs, metrics from the step on, 2 % band.
Conditions: calm; seed002_gust (0.5 N m roll step from 5 s); the 0.2 rad roll sensor bias of
seed002_gust's [[fault]] at 10 s (calm air). "mixer": the plant's actuators (1.25 / 1.25 /
0.16 N m); "ideal": explicitly labelled ideal-actuator mode of the harness (torque applied to the
rigid body directly, clamped at 002's +-5 N m; not the plant's actuators).
"""
from __future__ import annotations

import argparse
import math
import sys
import time

from studies.attitude_harness import AttitudeTest, recovery_time_s, simulate_attitude
from studies.reporting import add_write_flag, refuse_write
from offboard.controllers import make_controller
from offboard.controllers.backstepping002 import PAPER_TORQUE_MAX_NM
from mavcore.model.airframe import load_airframe

DURATION_S, GUST_T_S, FAULT_T_S = 15.0, 5.0, 10.0
# (label, law, 002 Table 4 row: settling roll s, overshoot pitch %, IAE yaw)
ROWS = (("standard backstepping", "backstepping_002", (2.5, 15.0, 0.45)),
        ("sliding-mode backstepping", "smb_002", (1.8, 8.0, 0.30)),
        ("hybrid (SMB + PF + u_R)", "smb_pf_002", (1.2, 3.0, 0.15)),
        ("fault-tolerant hybrid", "smb_ft_002", None))
IDEAL = {"torque_max_frd_nm": PAPER_TORQUE_MAX_NM, "pf_actuator_tau_s": 0.0}
AF = load_airframe("seed002")


def _f(x: float, spec: str = ".2f") -> str:
    return "never" if math.isinf(x) else ("n/a" if math.isnan(x) else format(x, spec))


def _run(law: str, test: AttitudeTest, condition: str, actuators: str, **gains):
    extra = IDEAL if actuators == "ideal" else {}
    return simulate_attitude(make_controller(law, AF, **extra, **gains), test, condition,
                             DURATION_S, actuators=actuators)


def table4(actuators: str) -> list[str]:
    lines = ["| law | settling roll (s) | overshoot pitch (%) | IAE yaw (rad s) | IAE roll | "
             "RMS torque roll (N m) | chattering roll (N m) | 002 Table 4 (s / % / IAE) |",
             "|---|---|---|---|---|---|---|---|"]
    for label, law, paper in ROWS:
        res = [_run(law, AttitudeTest("step", ax), "calm", actuators) for ax in range(3)]
        roll, pitch, yaw = res[0].axes[0], res[1].axes[1], res[2].axes[2]
        p = " / ".join(f"{v:g}" for v in paper) if paper else "(not in Table 4)"
        lines.append(f"| {label} (`{law}`) | {_f(roll.settling_time_s)} | "
                     f"{_f(pitch.overshoot_pct, '.1f')} | {_f(yaw.iae_rad_s, '.3f')} | "
                     f"{_f(roll.iae_rad_s, '.3f')} | {_f(roll.effort_rms_nm, '.3f')} | "
                     f"{_f(roll.chattering_nm, '.2f')} | {p} |")
    return lines


def gust(actuators: str) -> list[str]:
    lines = ["| law | max roll error after the gust (rad) | roll error at 15 s (rad) | "
             "IAE roll 5-15 s (rad s) | d_hat roll at 15 s (N m) |", "|---|---|---|---|---|"]
    for label, law, _ in ROWS:
        r = _run(law, AttitudeTest("step", 0), "gust", actuators)
        err = [(t, e) for t, e in zip(r.t_s, r.error(0)) if t >= GUST_T_S]
        dt = r.t_s[1] - r.t_s[0]
        lines.append(f"| {label} | {'DIVERGED ' if r.diverged else ''}"
                     f"{max(abs(e) for _, e in err):.3f} | {err[-1][1]:+.3f} | "
                     f"{sum(abs(e) for _, e in err) * dt:.3f} | {r.d_hat_frd_nm[-1][0]:.3f} |")
    return lines


def fault() -> list[str]:
    lines = ["| law | true roll recovery to < 0.02 rad (s after 10 s) | true roll error at 15 s "
             "(rad) | measured roll error at 15 s (rad) |", "|---|---|---|---|"]
    rows = [(label, law, {}) for label, law, _ in ROWS] + [
        ("fault-tolerant, Table 3 terms only (gamma_sensor_1_s = 0)", "smb_ft_002",
         {"gamma_sensor_1_s": 0.0})]
    for label, law, gains in rows:
        r = _run(law, AttitudeTest("step", 0), "fault", "mixer", **gains)
        meas = r.euler_meas_rad[-1][0] - r.euler_ref_rad[-1][0]
        lines.append(f"| {label} | {_f(recovery_time_s(r, 0, FAULT_T_S, 0.02))} | "
                     f"{r.error(0)[-1]:+.3f} | {meas:+.3f} |")
    return lines


def sine() -> list[str]:
    lines = ["| law | roll RMS error 3-15 s (rad) | max (rad) |", "|---|---|---|"]
    for label, law, _ in ROWS:
        r = _run(law, AttitudeTest("sine", 0), "calm", "mixer")
        e = [x for t, x in zip(r.t_s, r.error(0)) if t >= 3.0]
        lines.append(f"| {label} | {math.sqrt(sum(x * x for x in e) / len(e)):.4f} | "
                     f"{max(abs(x) for x in e):.4f} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_write_flag(ap, "002")
    args = ap.parse_args(argv)
    refuse_write(ap, args, "002")
    t0 = time.perf_counter()
    out = ["### Step responses, calm air, plant actuators (mixer)", "", *table4("mixer"), "",
           "### Step responses, calm air, IDEAL-ACTUATOR MODE (harness; +-5 N m, no rotor lag)",
           "", *table4("ideal"), "",
           "### 0.5 N m roll gust from 5 s (seed002_gust), roll step, plant actuators", "",
           *gust("mixer"), "",
           "### 0.5 N m roll gust, IDEAL-ACTUATOR MODE", "", *gust("ideal"), "",
           "### 0.2 rad roll sensor bias at 10 s (seed002_gust [[fault]], calm air), roll step",
           "", *fault(), "",
           "### Roll sinusoid 0.2 rad, 0.5 Hz, calm, plant actuators", "", *sine(), ""]
    out.append(f"(simulated in {time.perf_counter() - t0:.1f} s wall)")
    text = "\n".join(out)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
