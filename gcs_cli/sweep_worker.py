"""One point of a study, on a Dask worker: spawn a plant + offboard pair in lockstep on free
loopback ports, fly the campaign, return what the GCS stores (docs/sweeps.md).

The campaign is `gcs trial run --spawn`'s own (gcs_cli.campaign.run) into a scratch store in a
temporary directory of the worker, which is read back and deleted: the trial store is written
only by the GCS that runs the study. run_point never raises for a failed flight: a law that
diverges, a process that dies or a spawn that fails comes back as status "failed" with the
reason, and the study goes on.
"""
from __future__ import annotations

import contextlib
import io
import os
import shutil
import socket
import tempfile
import time
from pathlib import Path
from typing import Any

SCRATCH_PREFIX = "gcs-sweep-"


def _worker_cpu() -> int | None:
    """The CPU of this worker's pair: the worker's number (LocalCluster names its workers 0, 1,
    ...; `dask worker --name N` and --nworkers give N-0, N-1, ...) modulo this machine's
    CPUs; None (the spawner's default) when the worker has no number."""
    try:
        from distributed import get_worker
        name = str(get_worker().name)
    except (ImportError, ValueError):
        return None
    tail = name.rsplit("-", 1)[-1]
    if not tail.isdigit():
        return None
    cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    return cpus[int(tail) % len(cpus)] if cpus else None


def run_point(task: dict[str, Any]) -> dict[str, Any]:
    """task: {"index", "spec" (CampaignSpec fields), "scenario_toml" (str or None), "tlogs"}.
    Returns {"index", "status" done|failed, "reason", "iterations": [{"k", "status", "reason",
    "metrics", "sim_start_s", "sim_end_s", "tlog" (bytes, when asked)}], "campaign": {...},
    "worker", "wall_s"}."""
    from gcs_cli import campaign, spawn
    from gcs_cli.campaign import CampaignSpec
    from gcs_cli.connection import GcsError
    from gcs_cli.store import Store
    t0 = time.monotonic()
    cpu = _worker_cpu()
    scratch = Path(tempfile.mkdtemp(prefix=SCRATCH_PREFIX))
    result: dict[str, Any] = {"index": task["index"], "status": "failed", "reason": "",
                              "iterations": [], "campaign": None,
                              "worker": f"{socket.gethostname()}:{os.getpid()}"
                                        + (f" cpu {cpu}" if cpu is not None else "")}
    try:
        spec = CampaignSpec(**task["spec"])
        if task.get("scenario_toml"):
            path = scratch / f"point_{task['index']}.toml"
            path.write_text(task["scenario_toml"])
            spec.scenario = str(path)
        spawn.pin_cpu = cpu
        sink = io.StringIO()
        with Store.open(scratch / "store") as store:
            reason = ""
            try:
                with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
                    campaign.run(spec, store, None, spawn=True, out=sink)
            except GcsError as exc:
                reason = str(exc)
            except Exception as exc:   # anything else of this point: recorded, the study goes on
                reason = f"{type(exc).__name__}: {exc}"
            records = store.campaigns()
            if records:
                c = records[-1]
                result["campaign"] = {"airframe": c.airframe, "seed": c.seed,
                                      "wall_s": c.wall_s, "sim_s": c.sim_s,
                                      "status": c.status, "note": c.note}
                for it in store.iterations(c.id):
                    entry = {"k": it.k, "status": it.status, "reason": it.reason,
                             "metrics": dict(it.metrics), "sim_start_s": it.sim_start_s,
                             "sim_end_s": it.sim_end_s}
                    if task.get("tlogs") and it.tlog_path is not None and it.tlog_path.exists():
                        entry["tlog"] = it.tlog_path.read_bytes()
                    result["iterations"].append(entry)
                    if it.status != "done" and not reason:
                        reason = it.reason or f"iteration {it.k} {it.status}"
            done = result["iterations"] and all(i["status"] == "done"
                                                for i in result["iterations"])
            if not reason and not done:
                reason = "the campaign flew no iteration"
            failed_its = [i for i in result["iterations"] if i["status"] != "done"]
            if failed_its and failed_its[0]["reason"]:
                reason = f"k={failed_its[0]['k']}: {failed_its[0]['reason']}"
            result["status"] = "done" if done and not reason else "failed"
            result["reason"] = reason
    except Exception as exc:
        result["reason"] = f"{type(exc).__name__}: {exc}"
    finally:
        spawn.pin_cpu = None
        shutil.rmtree(scratch, ignore_errors=True)
    result["wall_s"] = time.monotonic() - t0
    return result
