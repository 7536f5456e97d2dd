"""``python -m benchmarks``: every benchmark in one run, printed as one table (docs/benchmarks.md).

Each measurement runs in a fresh interpreter (benchmarks.common.run_module), one after the other
so that they do not compete for the CPU.  Columns:

- value: the absolute number (RTF = simulated seconds per wall second, or as the unit says);
- target: the project's target for that number, and value / target (for the campaign, a
  wall time, /target <= 1 meets it; for the x-real-time rows >= 1 does);
- vs RotorPy: value / RotorPy's RTF on the circle job, measured in this same run;
- per baseline: value / (baseline M steps/s), a machine-independent figure: on a machine twice
  as fast both scale together and this column stays put.

Every job runs --repeat times (default 3, each a fresh process) and the run with the median value
is shown.  Options: --quick (shorter runs, once each, for a smoke check), --only NAME[,NAME] (a subset), --json FILE
(also write all raw results), --profile DIR (lockstep runs also write py-spy / cProfile output).
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path
from typing import NamedTuple

from benchmarks.common import run_module


class Job(NamedTuple):
    name: str
    module: str
    args: tuple[str, ...]
    quick_args: tuple[str, ...]
    env: dict
    metric: str          # key of the JSON result shown in the value column
    unit: str
    target: float | None


JOBS = (
    Job("baseline", "benchmarks.baseline", (), (), {}, "steps_per_s", "steps/s", None),
    Job("physics_c", "benchmarks.physics", ("--sim-s", "60", "--scenario", "constant_wind"),
        ("--sim-s", "5", "--scenario", "constant_wind"), {}, "rtf", "x real time", 300.0),
    Job("physics_c_dryden", "benchmarks.physics", ("--sim-s", "60", "--scenario", "dryden_light"),
        ("--sim-s", "5", "--scenario", "dryden_light"), {}, "rtf", "x real time", 300.0),
    Job("physics_c_payload", "benchmarks.physics",
        ("--sim-s", "60", "--scenario", "constant_wind", "--payload"),
        ("--sim-s", "5", "--scenario", "constant_wind", "--payload"), {}, "rtf", "x real time",
        None),   # its target is the cost ratio under the table (issue 13: <= 2)
    Job("physics_python", "benchmarks.physics", ("--sim-s", "20", "--scenario", "constant_wind"),
        ("--sim-s", "2", "--scenario", "constant_wind"), {"SITL_PURE_PYTHON": "1"},
        "rtf", "x real time", 300.0),
    Job("lockstep_100hz", "benchmarks.lockstep", ("--rate-hz", "100", "--periods", "3000"),
        ("--rate-hz", "100", "--periods", "300"), {}, "rtf", "x real time", 100.0),
    Job("lockstep_250hz", "benchmarks.lockstep", ("--rate-hz", "250", "--periods", "5000"),
        ("--rate-hz", "250", "--periods", "500"), {}, "rtf", "x real time", 50.0),
    Job("lockstep_signed", "benchmarks.lockstep",
        ("--rate-hz", "100", "--periods", "3000", "--signed"),
        ("--rate-hz", "100", "--periods", "300", "--signed"), {}, "rtf", "x real time", 100.0),
    Job("lockstep_100hz_1cpu", "benchmarks.lockstep",
        ("--rate-hz", "100", "--periods", "3000", "--pin-cpu", "0"),
        ("--rate-hz", "100", "--periods", "300", "--pin-cpu", "0"), {}, "rtf", "x real time",
        100.0),
    Job("lockstep_250hz_1cpu", "benchmarks.lockstep",
        ("--rate-hz", "250", "--periods", "5000", "--pin-cpu", "0"),
        ("--rate-hz", "250", "--periods", "500", "--pin-cpu", "0"), {}, "rtf", "x real time",
        50.0),
    # The flight log's cost (issue 12): the same pinned lockstep runs with SDLOG_MODE -1, each
    # run alternating with its logging twin (FLIGHT_LOG_PAIRS); the ratios are under the table.
    Job("lockstep_100hz_1cpu_nolog", "benchmarks.lockstep",
        ("--rate-hz", "100", "--periods", "3000", "--pin-cpu", "0", "--no-flight-log"),
        ("--rate-hz", "100", "--periods", "300", "--pin-cpu", "0", "--no-flight-log"), {}, "rtf",
        "x real time", 100.0),
    Job("lockstep_250hz_1cpu_nolog", "benchmarks.lockstep",
        ("--rate-hz", "250", "--periods", "5000", "--pin-cpu", "0", "--no-flight-log"),
        ("--rate-hz", "250", "--periods", "500", "--pin-cpu", "0", "--no-flight-log"), {}, "rtf",
        "x real time", 50.0),
    Job("controllers", "benchmarks.controllers", (), ("--samples", "300"), {},
        "worst_us", "us per update (slowest law)", None),
    Job("particle_filter", "benchmarks.particle_filter", (), ("--updates", "200"), {},
        "us_per_update_100", "us per update (100 particles)", None),
    Job("campaign_8x20s", "benchmarks.campaign", (), ("--iterations", "2", "--duration-s", "10"),
        {}, "wall_s", "s wall (8 x 20 s lemniscate, start-up incl.)", 5.0),
    Job("sweep", "benchmarks.sweep", (), ("--points", "4", "--duration-s", "5"), {},
        "per_min_2", "campaigns/min", None),
    Job("soak", "benchmarks.soak", ("--iterations", "300", "--duration-s", "2"),
        ("--iterations", "40", "--duration-s", "2"), {}, "offboard_rss_growth_mb",
        "MB growth (offboard)", None),
    Job("rotorpy_circle", "benchmarks.rotorpy_circle", (), ("--duration-s", "5"), {},
        "rtf", "x real time", None),
    Job("ours_circle", "benchmarks.circle", (), ("--duration-s", "5"), {},
        "rtf", "x real time", None),
)
# (with the flight log, without it): their runs alternate, and the table's notes give the ratios.
FLIGHT_LOG_PAIRS = (("lockstep_100hz_1cpu", "lockstep_100hz_1cpu_nolog"),
                    ("lockstep_250hz_1cpu", "lockstep_250hz_1cpu_nolog"))
# Extra figures printed under the table: (job, key, label, unit).
DETAILS = (
    ("particle_filter", "us_per_update_500", "particle filter, 500 particles", "us per update"),
    ("particle_filter", "us_per_update_1000", "particle filter, 1000 particles",
     "us per update"),
    ("campaign_8x20s", "sim_per_wall", "campaign, sim time per wall time", "x"),
    ("campaign_8x20s", "cpu_plant_s", "campaign CPU, sitl-plant", "s"),
    ("campaign_8x20s", "cpu_offboard_s", "campaign CPU, offboard", "s"),
    ("campaign_8x20s", "cpu_gcs_s", "campaign CPU, gcs", "s"),
    ("sweep", "per_min_1", "sweep, campaigns per minute, 1 worker", "/min"),
    ("sweep", "per_min_2", "sweep, campaigns per minute, 2 workers", "/min"),
    ("sweep", "scaling", "sweep, 2 workers / 1 worker (target >= 1.7)", "x"),
    ("soak", "plant_rss_growth_mb", "soak, plant RSS growth (target: a few MB)", "MB"),
    ("soak", "gcs_rss_growth_mb", "soak, gcs RSS growth", "MB"),
    ("soak", "plant_fd_growth", "soak, plant open files growth", "fds"),
    ("soak", "offboard_fd_growth", "soak, offboard open files growth", "fds"),
    ("soak", "gcs_fd_growth", "soak, gcs open files growth", "fds"),
    ("controllers", "worst_fraction_of_period", "slowest law, share of the 10 ms period", ""),
    ("physics_c", "physics_us_per_step", "physics step, C backend", "us per 1 kHz step"),
    ("physics_c_payload", "physics_us_per_step", "physics step with the payload, C backend",
     "us per 1 kHz step"),
    ("physics_c_payload", "rigid_physics_us_per_step", "rigid-body step, same run (seed004)",
     "us per 1 kHz step"),
    ("physics_c_payload", "payload_over_rigid", "payload step / rigid-body step (target <= 2)",
     "x"),
    ("physics_python", "physics_us_per_step", "physics step, Python backend",
     "us per 1 kHz step"),
    ("physics_c", "env_us_per_step", "constant_wind sample", "us per step"),
    ("physics_c_dryden", "env_us_per_step", "dryden_light sample", "us per step"),
    ("rotorpy_circle", "rmse_m", "RotorPy circle position RMSE", "m"),
    ("ours_circle", "rmse_m", "ours circle position RMSE", "m"),
    ("rotorpy_circle", "rmse_after_5s_m", "RotorPy circle position RMSE after 5 s", "m"),
    ("ours_circle", "rmse_after_5s_m", "ours circle position RMSE after 5 s", "m"),
    ("rotorpy_circle", "us_per_step", "RotorPy", "us per control step"),
    ("ours_circle", "us_per_step", "ours", "us per control step"),
)


def _fmt(x: float | None, width: int, spec: str) -> str:
    return ("-" if x is None else format(x, spec)).rjust(width)


def table(results: dict[str, dict]) -> str:
    base = results.get("baseline", {}).get("steps_per_s")
    rotorpy = results.get("rotorpy_circle", {}).get("rtf")
    head = f"{'benchmark':<25} {'value':>10} {'unit':<12} {'target':>7} {'/target':>8} " \
           f"{'vs RotorPy':>10} {'per baseline':>12}"
    lines = [head, "-" * len(head)]
    for job in JOBS:
        res = results.get(job.name)
        if res is None:
            continue
        if "error" in res:
            lines.append(f"{job.name:<25} ERROR {res['error'][:100]}")
            continue
        v = res[job.metric]
        per_target = v / job.target if job.target else None
        vs_rp = v / rotorpy if rotorpy and job.unit.startswith("x real") else None
        per_base = v / (base / 1e6) if base and job.name != "baseline" else None
        lines.append(f"{job.name:<25} {_fmt(v, 10, '.4g')} {job.unit:<12} "
                     f"{_fmt(job.target, 7, '.0f')} {_fmt(per_target, 8, '.2f')} "
                     f"{_fmt(vs_rp, 10, '.2f')} {_fmt(per_base, 12, '.3g')}")
    lines.append("")
    for job in JOBS:
        r = results.get(job.name, {})
        if job.module == "benchmarks.lockstep" and "wall_us_per_period" in r:
            lines.append(f"  {job.name}: {r['wall_us_per_period']:.0f} us/period wall = peer code "
                         f"{r['peer_us_per_period']:.0f} + waiting for the plant "
                         f"{r['wait_us_per_period']:.0f}; CPU/period plant "
                         f"{r.get('plant_cpu_us_per_period', math.nan):.0f}, peer "
                         f"{r['peer_cpu_us_per_period']:.0f} us")
    for name, key, label, unit in DETAILS:
        value = results.get(name, {}).get(key)
        if value is not None:
            lines.append(f"  {label}: {value:.4g} {unit}")
    plain, signed = (results.get(n, {}).get("rtf") for n in ("lockstep_100hz",
                                                               "lockstep_signed"))
    if plain and signed:   # the cost of MAVLink 2 signing, measured in the same run
        lines.append(f"  lockstep 100 Hz, signed rate / unsigned rate: {signed / plain:.2f} "
                     "(1: signing costs nothing)")
    for on, off in FLIGHT_LOG_PAIRS:
        a, b = results.get(on, {}), results.get(off, {})
        if "rtf" in a and "rtf" in b:
            cpu = (a.get("plant_cpu_median_us"), b.get("plant_cpu_median_us"))
            cpu_ratio = f"{cpu[0]:.0f} / {cpu[1]:.0f} us = {cpu[0] / cpu[1]:.3f}" \
                if all(cpu) else "-"
            lines.append(f"  flight log on / off, {on}: RTF {a['rtf'] / b['rtf']:.3f}, plant "
                         f"CPU per period (median of the runs) {cpu_ratio}; runs alternated")
    if rotorpy and results.get("ours_circle", {}).get("rtf"):
        lines.append(f"  circle job RTF ours / RotorPy: "
                     f"{results['ours_circle']['rtf'] / rotorpy:.2f}")
    return "\n".join(lines)


def _median_run(job: Job, job_args: tuple[str, ...], repeat: int) -> dict:
    """Run a job `repeat` times; the result whose metric is the median (or the first error)."""
    return _median(job, [run_module(job.module, *job_args, env=job.env) for _ in range(repeat)])


def _median(job: Job, runs: list[dict]) -> dict:
    good = sorted((r for r in runs if "error" not in r), key=lambda r: r[job.metric])
    if not good:
        return runs[0]
    best = dict(good[len(good) // 2])
    best["runs"] = [r[job.metric] for r in good]
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", default=None, help="comma-separated job names")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--profile", type=Path, default=None, metavar="DIR")
    ap.add_argument("--repeat", type=int, default=None, help="runs per job (default 3, quick 1)")
    args = ap.parse_args(argv)
    repeat = args.repeat or (1 if args.quick else 3)
    wanted = set(args.only.split(",")) | {"baseline"} if args.only else None
    results: dict[str, dict] = {}
    by_name = {job.name: job for job in JOBS}
    twin = {on: by_name[off] for on, off in FLIGHT_LOG_PAIRS}

    def job_args(job: Job) -> tuple[str, ...]:
        a = job.quick_args if args.quick else job.args
        if args.profile is not None and job.module == "benchmarks.lockstep":
            a = (*a, "--profile", str(args.profile))
        return a

    t0 = time.perf_counter()
    for job in JOBS:
        if wanted is not None and job.name not in wanted or job.name in results:
            continue
        other = twin.get(job.name)
        if other is not None and (wanted is None or other.name in wanted):
            print(f"... {job.name} and {other.name}, alternating", file=sys.stderr, flush=True)
            runs: dict[str, list[dict]] = {job.name: [], other.name: []}
            for i in range(repeat):   # on, off, off, on, ...: both see the same load, and
                for j in ((job, other) if i % 2 == 0 else (other, job)):   # in either order
                    runs[j.name].append(run_module(j.module, *job_args(j), env=j.env))
            for j in (job, other):
                results[j.name] = _median(j, runs[j.name])
                cpu = sorted(r["plant_cpu_us_per_period"] for r in runs[j.name]
                             if r.get("plant_cpu_us_per_period") is not None)
                if cpu:
                    results[j.name]["plant_cpu_median_us"] = cpu[len(cpu) // 2]
            continue
        print(f"... {job.name}", file=sys.stderr, flush=True)
        results[job.name] = _median_run(job, job_args(job), repeat)
    total = time.perf_counter() - t0
    print(f"python {platform.python_version()} on {platform.machine()}, "
          f"{time.strftime('%Y-%m-%d %H:%M')}, total {total:.0f} s")
    print(table(results))
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=1))
    return 1 if any("error" in r for r in results.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
