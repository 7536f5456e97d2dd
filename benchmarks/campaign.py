"""A full ILC campaign over the link, wall time against simulated time, start-up included.

`gcs trial run --spawn` as a user runs it: plant + offboard spawned in lockstep, 8 iterations of
the 20 s seed 000 lemniscate with SM-AILC (--set duration_s=20), sim reset between iterations,
no plots. Target: <= 5 s wall for the whole command (the issue's figure).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time

from benchmarks.common import emit


def run(iterations: int = 8, duration_s: float = 20.0) -> dict:
    store = tempfile.mkdtemp(prefix="bench-campaign-")
    cmd = [sys.executable, "-m", "gcs_cli.cli", "trial", "run", "--traj", "lemniscate",
           "--set", f"duration_s={duration_s:g}", "--controller", "sm_ailc", "--iterations",
           str(iterations), "--airframe", "seed000", "--scenario",
           "seed000_lemniscate_feasible", "--spawn", "--no-plots", "--store", store]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1:] or ["failed"]}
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
            "target_wall_s": 5.0, "rmse_pos_m": rmse}


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--iterations", type=int, default=8)
    ap.add_argument("--duration-s", type=float, default=20.0)
    args = ap.parse_args()
    emit(run(args.iterations, args.duration_s))
