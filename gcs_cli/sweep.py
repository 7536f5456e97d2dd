"""Run a study on Dask (`gcs sweep`, docs/sweeps.md): one task per point, the GCS the only writer
of the trial store.

On this machine a LocalCluster of --workers processes (default: this machine's cores), one
thread each, so each worker flies one campaign at a time with its own plant + offboard pair
pinned to its own core (gcs_cli/sweep_worker.py); with --scheduler tcp://HOST:PORT the
workers of an existing cluster (`dask scheduler`, `dask worker`, dask-jobqueue). Points are
recorded as they finish, in any order; their numbers do not depend on that order or on the
number of workers. Ctrl-C cancels what is in flight, marks those points interrupted and
leaves every recorded point whole; a rerun of the study id flies the unfinished points.
"""
from __future__ import annotations

import dataclasses
import logging
import math
import os
import sys
import time
from typing import Any

from gcs_cli import sweep_store
from gcs_cli.connection import GcsError

SCHEDULER_TIMEOUT_S = 10.0


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else \
        (os.cpu_count() or 1)


class SweepProgress:
    """The study on one line: points done / failed / left, rate, time left. On a terminal
    rewritten in place; otherwise a line at most every 10 s and at the end."""

    def __init__(self, sid: str, total: int, already: int, out=None):
        self.out = out if out is not None else sys.stderr
        self.tty = self.out.isatty()
        self.sid, self.total, self.already = sid, total, already
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self._last = -math.inf
        self._shown = 0

    def line(self) -> str:
        n = self.done + self.failed
        left = self.total - self.already - n
        wall = time.monotonic() - self.t0
        rate = n / wall * 60.0 if wall > 0 and n else math.nan
        eta = left / (rate / 60.0) if n and rate > 0 else math.nan
        eta_text = "-" if not math.isfinite(eta) else \
            f"{eta:.0f} s" if eta < 120 else f"{eta / 60:.1f} min"
        return (f"study {self.sid}: {self.already + self.done}/{self.total} done, "
                f"{self.failed} failed, {left} left, "
                f"{'-' if not math.isfinite(rate) else f'{rate:.1f}'} points/min, "
                f"time left {eta_text}")

    def show(self, final: bool = False) -> None:
        now = time.monotonic()
        if self.tty:
            text = self.line()
            self.out.write("\r" + text.ljust(self._shown) + ("\n" if final else ""))
            self._shown = 0 if final else len(text)
        elif final or now - self._last >= 10.0:
            self.out.write(self.line() + "\n")
            self._last = now
        self.out.flush()


@dataclasses.dataclass
class Outcome:
    study_id: str
    total: int
    flown: int
    done: int
    failed: int
    skipped: int
    wall_s: float
    startup_s: float


def _client(workers: int | None, scheduler: str | None):
    """(client, cluster or None): a LocalCluster of `workers` processes, or the scheduler's."""
    import dask
    from distributed import Client, LocalCluster
    dask.config.set({"distributed.scheduler.allowed-failures": 2})   # a killed worker: retried
    if scheduler:
        try:
            return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise GcsError(f"--scheduler {scheduler}: no Dask scheduler answers within "
                           f"{SCHEDULER_TIMEOUT_S:g} s ({type(exc).__name__}); fix: start "
                           "`dask scheduler` there (docs/sweeps.md), or drop --scheduler to "
                           "use this machine's cores") from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None,
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _tasks(study, indices: list[int], fly_infeasible: bool) -> tuple[list[dict], list[dict]]:
    """(tasks to fly, results of points refused by the planner before flying)."""
    from gcs_cli import sweep_scenario
    from gcs_cli.args import check_airframe
    from mavcore.model.trajectories import summarize
    verdicts: dict[Any, str] = {}
    derived: dict[Any, str | None] = {}
    tasks, refused = [], []
    for i in indices:
        point = study.points[i]
        values = {**study.base, **point.params}
        spec = study.spec(point)
        key = (spec.traj, tuple(sorted(spec.traj_set.items())), spec.airframe)
        if key not in verdicts:
            summary = summarize(spec.trajectory(), check_airframe(spec.airframe, "airframe"))
            verdicts[key] = "" if summary.feasible else summary.verdict
        if verdicts[key] and not fly_infeasible:
            refused.append({"index": i, "status": "failed", "worker": None, "wall_s": 0.0,
                            "reason": f"not flown: the planner says {verdicts[key]} (fly it "
                                      "with base.fly_infeasible = true)"})
            continue
        skey = (spec.scenario, *(values.get(k) for k in sweep_scenario.OVERRIDES))
        if skey not in derived:
            derived[skey] = sweep_scenario.derive(spec.scenario, values)
        tasks.append({"index": i, "spec": dataclasses.asdict(spec),
                      "scenario_toml": derived[skey], "tlogs": study.tlogs})
    return tasks, refused


def run(study, store, workers: int | None = None, scheduler: str | None = None,
        retry_failed: bool = False, out=None) -> Outcome:
    """Fly the study's unfinished points and record them; returns what happened. Raises
    KeyboardInterrupt after recording the interruption."""
    from gcs_cli.sweep_worker import run_point
    out = out if out is not None else sys.stderr
    t0 = time.monotonic()
    new, todo = sweep_store.begin(store, study, retry_failed)
    total = len(study.points)
    progress = SweepProgress(study.id, total, total - len(todo), out)
    skipped = total - len(todo)
    if not new:
        print(f"study {study.id}: {skipped} of {total} points already in the store, "
              f"{len(todo)} to fly", file=out)
    status = "interrupted"
    pending: dict[Any, int] = {}
    client = cluster = None
    startup = 0.0
    try:
        tasks, refused = _tasks(study, todo, bool(study.base.get("fly_infeasible")))
        for r in refused:
            sweep_store.record(store, study, r, study.spec(study.points[r["index"]]))
            progress.failed += 1
        if tasks:
            t_start = time.monotonic()
            client, cluster = _client(workers or default_workers(), scheduler)
            startup = time.monotonic() - t_start
            n = len(client.scheduler_info().get("workers", {}))
            print(f"study {study.id}: {len(tasks)} points on "
                  f"{'the cluster at ' + scheduler if scheduler else 'this machine'}, "
                  f"{n} workers (Dask started in {startup:.1f} s)", file=out)
            from distributed import as_completed
            futures = [client.submit(run_point, t, key=f"sweep-{study.id}-{t['index']}-"
                                     f"{os.getpid()}-{time.monotonic_ns()}", pure=False)
                       for t in tasks]
            pending = {f: t["index"] for f, t in zip(futures, tasks)}
            progress.t0 = time.monotonic()
            progress.show()
            for fut in as_completed(futures):
                idx = pending[fut]
                try:
                    result = fut.result()
                except Exception as exc:   # KilledWorker (died too often), a lost scheduler
                    result = {"index": idx, "status": "failed", "worker": None,
                              "wall_s": None, "reason": f"task failed on the cluster: "
                                                        f"{type(exc).__name__}: {exc}"[:500]}
                sweep_store.record(store, study, result, study.spec(study.points[idx]))
                del pending[fut]
                if result["status"] == "done":
                    progress.done += 1
                else:
                    progress.failed += 1
                progress.show()
        status = "done" if progress.failed == 0 and not _any_failed(store, study.id) \
            else "failed"
    except KeyboardInterrupt:
        sweep_store.mark(store, study.id, list(pending.values()), "interrupted",
                         "Ctrl-C while the point was in flight")
        raise
    finally:
        sweep_store.finish(store, study.id, status, time.monotonic() - t0)
        if progress.done + progress.failed:
            progress.show(final=True)
        if client is not None:
            with _quiet():
                for fut in list(pending):
                    fut.cancel()
                client.close(timeout=5)
                if cluster is not None:
                    cluster.close(timeout=10)
    return Outcome(study.id, total, progress.done + progress.failed, progress.done,
                   progress.failed, skipped, time.monotonic() - t0, startup)


def _any_failed(store, sid: str) -> bool:
    return any(p.status == "failed" for p in sweep_store.points(store, sid))


class _quiet:
    """Closing a cluster after Ctrl-C: its own errors are not the user's."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return exc[0] is not None and not issubclass(exc[0], KeyboardInterrupt)
