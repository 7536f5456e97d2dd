"""A full ILC campaign over the link, wall time against simulated time, start-up included.

`gcs trial run --spawn` as a user runs it: plant + offboard spawned in lockstep (unpaced:
gcs_cli/spawn.py asks for full speed), 8 iterations of
the 20 s seed 000 lemniscate with SM-AILC (--set duration_s=20), sim reset between iterations,
no plots. Target: <= 5 s wall for the whole command (the issue's figure). The CPU time of
each process (plant, offboard, gcs) is reported too: plant and offboard share one CPU, so their
sum is what the wall time follows.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

from benchmarks.common import cpu_s, emit


def run(iterations: int = 8, duration_s: float = 20.0) -> dict:
    store = tempfile.mkdtemp(prefix="bench-campaign-")
    cmd = [sys.executable, "-m", "gcs_cli.cli", "trial", "run", "--traj", "lemniscate",
           "--set", f"duration_s={duration_s:g}", "--controller", "sm_ailc", "--iterations",
           str(iterations), "--airframe", "seed000", "--scenario",
           "seed000_lemniscate_feasible", "--spawn", "--no-plots", "--store", store]
    t0 = time.perf_counter()
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, text=True)
        cpu = _follow_cpu(proc, t0 + 300)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            err.seek(0)
            return {"error": err.read().strip().splitlines()[-1:] or ["failed"]}
    export = subprocess.run([sys.executable, "-m", "gcs_cli.cli", "trial", "export", "1",
                             "--format", "json", "--store", store], capture_output=True,
                            text=True, timeout=60)
    rmse = []
    try:
        data = json.loads(export.stdout)
        rmse = [it["metrics"].get("RMSE_POS") for it in data.get("iterations", [])]
    except (ValueError, KeyError, AttributeError):
        pass
    sim_s = iterations * duration_s
    return {"wall_s": wall, "sim_s": sim_s, "sim_per_wall": sim_s / wall,
            "target_wall_s": 5.0, "rmse_pos_m": rmse, **cpu}


def _follow_cpu(proc: subprocess.Popen, deadline: float) -> dict:
    """Wait for proc; meanwhile sample the CPU time (cpu_s) of it and its children every
    20 ms, keeping each one's last reading; {"cpu_<plant|offboard|gcs>_s": seconds}."""
    last: dict[int, tuple[str, float]] = {}
    while proc.poll() is None:
        if time.perf_counter() > deadline:
            proc.kill()
            proc.wait()
            break
        for pid in _tree(proc.pid):
            cpu = cpu_s(pid)
            if cpu is None:
                continue
            if pid not in last:
                try:
                    with open(f"/proc/{pid}/cmdline", "rb") as f:
                        cmdline = f.read().decode(errors="replace")
                except OSError:
                    continue
                name = "gcs" if pid == proc.pid else ("plant" if "sitl_plant" in cmdline else
                                                      "offboard" if "offboard.cli" in cmdline
                                                      else "")
            else:
                name = last[pid][0]
            last[pid] = (name, cpu)
        time.sleep(0.02)
    out: dict[str, float] = {}
    for name, cpu in last.values():
        if name:
            out[f"cpu_{name}_s"] = out.get(f"cpu_{name}_s", 0.0) + cpu
    return out


def _tree(pid: int) -> list[int]:
    out = [pid]
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/children") as f:
                for child in f.read().split():
                    out += _tree(int(child))
    except OSError:
        pass
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--iterations", type=int, default=8)
    ap.add_argument("--duration-s", type=float, default=20.0)
    args = ap.parse_args()
    emit(run(args.iterations, args.duration_s))
