"""Pure harness of seed 004: a payload law flying the plant's closed loop with its cable-suspended
payload, without a link, and 004's table from it.

    python -m studies.payload_harness                 # 004's table, both modes, 25 s
    python -m studies.payload_harness --duration 12   # shorter runs

The loop is the plant's own (sitl_plant.closed_loop.ClosedLoop with the scenario's [payload]:
the joint vehicle + payload physics of sitl_plant/physics/payload.py, elastic one-sided cable,
at 1 kHz; the firmware at 250 Hz), on airframe seed004 and scenario seed004_helix (004's test:
0.6 kg on 0.8 m, Delta_v on the payload, e_px(0) = 0.25 m as the reset offset). The harness
plays the offboard node in lockstep, as studies/harness.py does for vehicle laws:

- the trial reset is the node's "sim" reset at the reference's start, the payload's position:
  ``plant_reset_state`` (31010 to the reference's position, heading and velocity, 31013 into its
  acceleration) through ``ClosedLoop.restart``, which places the payload there plus the
  scenario's offset (0.25 m north) and the vehicle above it along its thrust axis;
- every offboard period (100 Hz by default): ``law.update`` on the estimate the node builds
  from the wire (the firmware's vehicle estimate and the payload's true state, component 169's
  ODOMETRY: ``VehicleEstimate`` with ``payload``), the command normalised with the model
  airframe (studies.harness.firmware_setpoint), ``ClosedLoop.fly_period`` to the next tick;
- 004's indices by the offboard's own accumulator (offboard/metrics.py, PayloadAccumulator:
  per-axis ISE and IAE of the payload error, the largest excursion beyond 004's funnel
  +-kappa(t), settling to 2 % of the final bound), so the numbers are computed as over the link.

The law starts at the restart itself; over the link it starts one control period later (the
node flies the reset period with its hold law, docs/closed-loop.md "Harness and link"), and the
wire carries float32: the two tables agree to a few per cent, not bit for bit.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any, NamedTuple

from mavcore.model.airframe import load_airframe
from mavcore.model.payload import PayloadState
from mavcore.model.trajectories import make_trajectory
from offboard.controllers import make_controller
from offboard.controllers.base import VehicleEstimate
from offboard.metrics import PayloadAccumulator, PayloadMetrics
from sitl_plant.environment import load_scenario
from studies.harness import closed_loop, firmware_setpoint, plant_reset_state

AIRFRAME = "seed004"
SCENARIO = "seed004_helix"
DIVERGED_ERR_M = 20.0           # a run is stopped (and marked diverged) beyond this error
# 004's two laws in both modes; the offboard rate of each (docs/controllers/results-seed004.md)
LAWS = (("ftc_004", 100.0), ("bsmc_004", 100.0), ("ftc_004_att", 100.0),
        ("bsmc_004_att", 100.0))
# 004's table (gcs_cli/compare_payload.py holds the same numbers for `gcs compare`)
PAPER_004 = {"ftc": ((12.5, 11.8, 9.6), (5.2, 4.9, 4.1), 0.0, 3.2),
             "bsmc": ((45.7, 48.2, 52.1), (18.9, 20.3, 22.5), 0.08, 7.8)}


class PayloadRun(NamedTuple):
    """One run, sampled at every offboard update."""

    controller: str
    mode: str
    t_s: tuple[float, ...]
    payload_ned_m: tuple[tuple[float, float, float], ...]
    vehicle_ned_m: tuple[tuple[float, float, float], ...]
    ref_ned_m: tuple[tuple[float, float, float], ...]
    metrics: PayloadMetrics | None
    violations: Any                 # the law's own ViolationReport (per axis)
    diverged: bool
    finite: bool                    # every recorded vehicle and payload state finite

    @property
    def error_m(self) -> list[tuple[float, float, float]]:
        return [tuple(p[i] - r[i] for i in range(3))   # type: ignore[misc]
                for p, r in zip(self.payload_ned_m, self.ref_ned_m)]

    def rmse_m(self) -> float:
        e = self.error_m
        return math.sqrt(sum(c * c for x in e for c in x) / max(1, len(e)))


def _finite(v) -> bool:
    return all(x - x == 0.0 for x in v)


def fly(controller: Any, duration_s: float = 25.0, control_rate_hz: float = 100.0,
        scenario: str = SCENARIO, trajectory: Any = None, seed: int = 0,
        airframe: str = AIRFRAME, start: str = "reference") -> PayloadRun:
    """Fly a PayloadController for duration_s on airframe and scenario (seed).

    trajectory: the payload's reference (default 004's helix of that length). start:
    "reference" (the node's trial reset at the reference's start) or "ground" (the loop as it
    boots: vehicle and payload resting on the ground, cable slack; the law flies from there).
    """
    af = load_airframe(airframe)
    loop = closed_loop(af, load_scenario(scenario, seed), seed)
    if loop.payload_params is None:
        raise ValueError(f"scenario {scenario!r} has no [payload] table: a payload law needs one")
    traj = trajectory if trajectory is not None else make_trajectory(
        "helix", {"duration_s": duration_s})
    if start == "reference":
        loop.restart(plant_reset_state(traj.sample(0.0), loop.model))
    elif start != "ground":
        raise ValueError(f"start must be 'reference' or 'ground', got {start!r}")
    model = af
    f_max, tau_max = model.max_total_thrust_n, model.max_torque_frd_nm
    acc = PayloadAccumulator.for_law(controller)
    off_ms = max(1, int(round(1000.0 / control_rate_hz)))
    total_ms = int(round(duration_s * 1000.0))
    rec: dict[str, list] = {k: [] for k in ("t", "p", "v", "r")}
    diverged, finite, ms = False, True, 0
    while ms < total_ms:
        t = ms * 1e-3
        ref = traj.sample(t)
        e, pl = loop.est, loop.payload
        est = VehicleEstimate(t, e.pos_ned_m, e.vel_ned_m_s, e.q_wxyz, e.omega_frd_rad_s,
                              PayloadState(tuple(pl.pos_ned_m), tuple(pl.vel_ned_m_s)))
        cmd = controller.update(est, ref, off_ms * 1e-3)
        p, rp = pl.pos_ned_m, ref.pos_ned_m
        s = loop.state
        ok = _finite(p) and _finite(s.pos_ned_m) and _finite(s.q_wxyz)
        finite = finite and ok
        err = max(abs(p[i] - rp[i]) for i in range(3)) if ok else math.inf
        if not err < DIVERGED_ERR_M:
            diverged = True
            break
        acc.add(t, p, rp)
        rec["t"].append(t), rec["p"].append(tuple(p)), rec["v"].append(tuple(s.pos_ned_m))
        rec["r"].append(tuple(rp))
        nxt = min(total_ms, ms + off_ms)
        loop.fly_period(firmware_setpoint(cmd, f_max, tau_max), loop.reset_us + nxt * 1000,
                        first=not ms)
        ms = nxt
    report = controller.violation_report() if hasattr(controller, "violation_report") else None
    return PayloadRun(getattr(controller, "name", type(controller).__name__),
                      getattr(controller, "mode", "?"), tuple(rec["t"]), tuple(rec["p"]),
                      tuple(rec["v"]), tuple(rec["r"]), None if diverged else acc.result(),
                      report, diverged, finite)


def run_campaign(controller: Any, iterations: int, duration_s: float = 10.0,
                 control_rate_hz: float = 100.0, **kw: Any) -> tuple[list[PayloadRun], list]:
    """iterations runs of one learning law from the same reset (the scenario re-seeded each
    time, so the disturbance repeats): reset, begin_iteration(k), fly, end_iteration()."""
    runs, reports = [], []
    for k in range(iterations):
        controller.reset()
        controller.begin_iteration(k)
        runs.append(fly(controller, duration_s, control_rate_hz, **kw))
        reports.append(controller.end_iteration())
    return runs, reports


def paper_row(law: str):
    for key, row in PAPER_004.items():
        if law.startswith(key):
            return row
    return None


def row(label: str, m: PayloadMetrics | None) -> str:
    if m is None:
        return f"| {label} | diverged | | | | | | | |"
    ise = " | ".join(f"{v * 1e3:.2f}" if v < 1e-3 else f"{v * 1e3:.1f}" for v in m.ise_m2_s)
    iae = " | ".join(f"{v * 1e2:.1f}" for v in m.iae_m_s)
    viol = "none" if m.violation_ticks == 0 else f"{m.max_violation_m:.3f} m"
    settle = "never" if not math.isfinite(m.settling_time_s) else f"{m.settling_time_s:.2f}"
    return f"| {label} | {ise} | {iae} | {viol} | {settle} |"


def table(duration_s: float, laws=LAWS) -> tuple[list[str], float]:
    af = load_airframe(AIRFRAME)
    lines = ["| law | ISE x | ISE y | ISE z | IAE x | IAE y | IAE z | max violation | "
             "settling (s) |", "|---|---|---|---|---|---|---|---|---|"]
    t0 = time.perf_counter()
    for law, rate in laws:
        run = fly(make_controller(law, af), duration_s, rate)
        lines.append(row(f"{law} ({run.mode}, {rate:.0f} Hz)", run.metrics))
        p = paper_row(law)
        if p is not None:
            lines.append(f"| 004 {law.split('_')[0].upper()} | "
                         + " | ".join(f"{v:g}" for v in p[0]) + " | "
                         + " | ".join(f"{v:g}" for v in p[1]) + " | "
                         + ("none" if p[2] == 0 else f"{p[2]:g} m") + f" | ~{p[3]:g} |")
    return lines, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=25.0, metavar="S",
                    help="run length (s of sim time; default 25: the helix's two turns)")
    args = ap.parse_args(argv)
    if not args.duration > 0:
        print("payload_harness: --duration must be > 0 s, e.g. --duration 25", file=sys.stderr)
        return 2
    lines, cost = table(args.duration)
    print(f"Seed 004 on the closed loop ({AIRFRAME}, {SCENARIO}, {args.duration:g} s): ISE x 1e-3 "
          "m^2 s, IAE x 1e-2 m s; x, y, z = north, west, up")
    print("\n".join(lines))
    print(f"\n({len(LAWS)} runs simulated in {cost:.1f} s wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
