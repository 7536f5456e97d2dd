"""Studies on Dask: campaigns per minute with 1 and with 2 local workers, in one run, and the
scaling (docs/sweeps.md, `gcs sweep`).

The same study is flown twice through gcs_cli.sweep.run (LocalCluster, one plant + offboard
pair per worker, each pair pinned to its worker's core): N points of 2 iterations of a 10 s
seed 000 lemniscate with SM-AILC, a grid over AILC_MU. The rate counts the points from the
first submission to the last result (the cluster's start-up, ~1 s, is reported apart). Target:
>= 1.7x at 2 workers on 2 cores.
"""
from __future__ import annotations

import argparse
import io
import tempfile
import time

from benchmarks.common import emit

STUDY = """
[study]
id = "{sid}"
[base]
traj = "lemniscate"
set = {{ duration_s = {duration} }}
controller = "sm_ailc"
iterations = {iterations}
airframe = "seed000"
scenario = "seed000_lemniscate_feasible"
[grid]
gain.AILC_MU = {values}
"""


def run(points: int = 8, iterations: int = 2, duration_s: float = 10.0) -> dict:
    from gcs_cli import sweep, sweep_file
    from gcs_cli.store import Store
    out: dict = {}
    values = [10.0 + 10.0 * i for i in range(points)]
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as d, Store.open(d) as store:
        for workers in (1, 2):
            study = sweep_file.parse(STUDY.format(sid=f"w{workers}", duration=duration_s,
                                                  iterations=iterations, values=values))
            t0 = time.perf_counter()
            res = sweep.run(study, store, workers=workers, out=io.StringIO())
            wall = time.perf_counter() - t0
            if res.failed:
                return {"error": f"{res.failed} points failed with {workers} workers"}
            flying = wall - res.startup_s
            out[f"per_min_{workers}"] = points / flying * 60.0
            out[f"startup_s_{workers}"] = res.startup_s
            out[f"wall_s_{workers}"] = wall
    out["scaling"] = out["per_min_2"] / out["per_min_1"]
    out.update(points=points, iterations=iterations, duration_s=duration_s, target_scaling=1.7)
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=8)
    ap.add_argument("--iterations", type=int, default=2)
    ap.add_argument("--duration-s", type=float, default=10.0)
    args = ap.parse_args()
    emit(run(args.points, args.iterations, args.duration_s))
