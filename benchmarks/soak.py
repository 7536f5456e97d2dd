"""Soak: a long learning campaign in lockstep, with the memory (RSS) and open file descriptors of
each process sampled as it flies; growth per process is reported (docs/reliability.md). A leak
shows as growth that keeps rising with the iterations; the target is flat: at most a few MB over
the run once start-up is over.

`gcs trial run --spawn` (plant + offboard in unpaced lockstep) flies N iterations of a short seed
000 lemniscate with SM-AILC, as a user runs a long campaign. Samples every 0.25 s of wall time:
VmRSS and the number of entries in /proc/PID/fd for the gcs process, the plant and the offboard.
Growth = the median of the last 10 % of samples minus the median of the samples taken when the
first 10 % of the iterations were done (start-up, imports and the first learner allocation
excluded), in MB and in fds.

    python -m benchmarks.soak --iterations 300 --duration-s 2
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from benchmarks.campaign import _tree
from benchmarks.common import emit


def _sample(pid: int) -> tuple[float, int] | None:
    """(RSS in MB, open fds) of pid, or None once it is gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            rss_kb = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
        return rss_kb / 1024.0, len(os.listdir(f"/proc/{pid}/fd"))
    except (OSError, StopIteration, ValueError):
        return None


def _name(pid: int, root: int) -> str:
    if pid == root:
        return "gcs"
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            cmd = f.read().decode(errors="replace")
    except OSError:
        return ""
    return "plant" if "sitl_plant" in cmd else "offboard" if "offboard.cli" in cmd else ""


def run(iterations: int, duration_s: float) -> dict:
    store = tempfile.mkdtemp(prefix="bench-soak-")
    cmd = [sys.executable, "-m", "gcs_cli.cli", "trial", "run", "--traj", "lemniscate",
           "--set", f"duration_s={duration_s:g}", "--controller", "sm_ailc", "--iterations",
           str(iterations), "--airframe", "seed000", "--scenario",
           "seed000_lemniscate_feasible", "--spawn", "--no-plots", "--store", store]
    samples: dict[str, list[tuple[float, float, int]]] = {}
    names: dict[int, str] = {}
    t0 = time.monotonic()
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, text=True)
        while proc.poll() is None:
            now = time.monotonic() - t0
            for pid in _tree(proc.pid):
                if pid not in names:
                    names[pid] = _name(pid, proc.pid)
                s = _sample(pid) if names[pid] else None
                if s is not None:
                    samples.setdefault(names[pid], []).append((now, *s))
            time.sleep(0.25)
        wall = time.monotonic() - t0
        if proc.returncode != 0:
            err.seek(0)
            return {"error": (err.read().strip().splitlines() or ["failed"])[-1]}
    out: dict = {"iterations": iterations, "duration_s": duration_s, "wall_s": wall}
    for name, rows in samples.items():
        n = len(rows)
        first = rows[max(1, n // 10):max(2, n // 5)]     # after start-up
        last = rows[-max(1, n // 10):]
        out[f"{name}_rss_start_mb"] = statistics.median(r[1] for r in first)
        out[f"{name}_rss_growth_mb"] = statistics.median(r[1] for r in last) - \
            out[f"{name}_rss_start_mb"]
        out[f"{name}_fd_growth"] = statistics.median(r[2] for r in last) - \
            statistics.median(r[2] for r in first)
        out[f"{name}_samples"] = n
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--duration-s", type=float, default=2.0)
    args = ap.parse_args()
    emit(run(args.iterations, args.duration_s))
