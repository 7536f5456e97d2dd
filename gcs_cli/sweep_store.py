"""Studies in the trial store (tables sweeps and sweep_points, gcs_cli/store.py): the GCS that
runs a study is their only writer.

Each finished point is one transaction: its campaign (with the iterations and metrics the
worker returned, and the tlogs when asked) and the point's status, so a killed GCS leaves every
recorded point whole and the others pending. A point's campaign is an ordinary campaign of the
store (`gcs trial show ID`), named "sweep STUDY point N".
"""
from __future__ import annotations

import json
import math
import os
import socket
from dataclasses import asdict
from typing import Any, NamedTuple

from gcs_cli.args import UsageError
from gcs_cli.connection import GcsError
from gcs_cli.store import CampaignConfig, Store, StoreError, _nan_to_none, pid_alive, utc_now

UNFINISHED = ("pending", "interrupted")


class SweepRecord(NamedTuple):
    id: str
    created_utc: str
    description: str
    status: str
    pid: int | None
    host: str | None
    study: dict
    digest: str
    points_planned: int
    wall_s: float | None


class PointRecord(NamedTuple):
    idx: int
    params: dict
    status: str
    reason: str | None
    campaign_id: int | None
    worker: str | None
    wall_s: float | None
    iterations: list[dict]     # [{"k", "status", "metrics"}] of its campaign, by k


class UnknownSweepError(StoreError):
    """No study with that id (exit 2: a bad argument)."""

    exit_code = UsageError.exit_code


_COLS = ("id, created_utc, description, status, pid, host, study_json, digest, points_planned, "
         "wall_s")


def _sweep(row) -> SweepRecord:
    r = list(row)
    r[6] = json.loads(r[6])
    return SweepRecord(*r)


def sweeps(store: Store) -> list[SweepRecord]:
    return [_sweep(r) for r in store._db.execute(
        f"SELECT {_COLS} FROM sweeps ORDER BY created_utc, id").fetchall()]


def sweep(store: Store, sid: str) -> SweepRecord:
    row = store._db.execute(f"SELECT {_COLS} FROM sweeps WHERE id = ?", (sid,)).fetchone()
    if row is None:
        known = [s.id for s in sweeps(store)]
        raise UnknownSweepError(f"no study {sid!r} in the store {store.root}: `gcs sweep list "
                                f"--store {store.root}` shows the ids"
                                + (f" ({', '.join(known[:8])})" if known else ""))
    return _sweep(row)


def begin(store: Store, study, retry_failed: bool = False) -> tuple[bool, list[int]]:
    """Record the study as running in this process (new, or again: a rerun); returns (new,
    the point indices still to fly). A rerun must be of the same definition (its digest)."""
    from gcs_cli.sweep_file import as_dict
    host, pid = socket.gethostname(), os.getpid()
    with store._write() as db:
        row = db.execute("SELECT digest, status, pid, host FROM sweeps WHERE id = ?",
                         (study.id,)).fetchone()
        new = row is None
        if new:
            db.execute("INSERT INTO sweeps (id, created_utc, description, status, pid, host, "
                       "study_json, digest, points_planned) VALUES (?, ?, ?, 'running', ?, ?, "
                       "?, ?, ?)", (study.id, utc_now(), study.description, pid, host,
                                    json.dumps(as_dict(study), default=str), study.digest(),
                                    len(study.points)))
            db.executemany("INSERT INTO sweep_points (sweep_id, idx, params_json, status) "
                           "VALUES (?, ?, ?, 'pending')",
                           [(study.id, p.index, json.dumps(p.params)) for p in study.points])
        else:
            digest, status, opid, ohost = row
            if digest != study.digest():
                raise UsageError(f"study {study.id!r} is in the store with another definition "
                                 "(other base, grid, draws or seed); fix: give the changed "
                                 "study a new id (--id NEW or [study] id), or run the file it "
                                 "was started with")
            if status == "running" and ohost == host and opid != pid and opid is not None \
                    and pid_alive(opid):
                raise GcsError(f"study {study.id!r} is being run by process {opid}; fix: wait "
                               "for it, or stop it (Ctrl-C) and run this again")
            db.execute("UPDATE sweeps SET status = 'running', pid = ?, host = ? WHERE id = ?",
                       (pid, host, study.id))
        wanted = UNFINISHED + (("failed",) if retry_failed else ())
        todo = [r[0] for r in db.execute(
            f"SELECT idx FROM sweep_points WHERE sweep_id = ? AND status IN "
            f"({', '.join('?' * len(wanted))}) ORDER BY idx", (study.id, *wanted))]
    return new, todo


def record(store: Store, study, result: dict[str, Any], spec, note: str = "") -> int | None:
    """One finished point (sweep_worker.run_point's result) in one transaction: its campaign
    (when it flew any iteration) and its status. Returns the campaign id."""
    point = study.points[result["index"]]
    camp = result.get("campaign")
    its = result.get("iterations") or []
    cid = None
    with store._write() as db:
        if camp is not None and its:
            config = CampaignConfig(
                name=f"sweep {study.id} point {point.index}",
                trajectory_spec=spec.trajectory().to_spec(), controller=spec.controller,
                gains=spec.gains, scenario=_scenario_label(spec.scenario, point.params),
                seed=camp.get("seed"), airframe=camp.get("airframe") or spec.airframe,
                reset_mode=spec.reset, iterations_planned=spec.iterations,
                config={**asdict(spec), "spawn": True, "sweep": study.id, "point": point.index,
                        "point_params": point.params, "worker": result.get("worker")},
                note=(f"study {study.id} point {point.index}: {point.label()}" +
                      (f"; {note}" if note else "")))
            status = "done" if result["status"] == "done" else "failed"
            cid = store._insert_campaign(db, config, status, _nan_to_none(camp.get("wall_s")
                                                                           or math.nan),
                                         _nan_to_none(camp.get("sim_s") or math.nan))
            for it in its:
                tlog = None
                if it.get("tlog") is not None:
                    tlog = store.tlog_path(cid, it["k"])
                    tlog.write_bytes(it["tlog"])
                cur = db.execute(
                    "INSERT INTO iterations (campaign_id, k, status, started_utc, finished_utc, "
                    "sim_start_s, sim_end_s, tlog_path, reason) VALUES "
                    "(?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (cid, it["k"], it["status"], utc_now(), utc_now(),
                     _nan_to_none(_num(it.get("sim_start_s"))),
                     _nan_to_none(_num(it.get("sim_end_s"))), store._rel(tlog), it.get("reason")))
                db.executemany("INSERT INTO metrics VALUES (?, ?, ?)",
                               [(cur.lastrowid, str(n), _nan_to_none(v))
                                for n, v in it["metrics"].items()])
        db.execute("UPDATE sweep_points SET status = ?, reason = ?, campaign_id = ?, worker = ?, "
                   "wall_s = ?, finished_utc = ? WHERE sweep_id = ? AND idx = ?",
                   ("done" if result["status"] == "done" else "failed",
                    result.get("reason") or None, cid, result.get("worker"),
                    result.get("wall_s"), utc_now(), study.id, point.index))
    return cid


def _num(v) -> float:
    return math.nan if v is None else float(v)


def _scenario_label(scenario: str, params: dict) -> str:
    parts = [f"{k.split('.')[-1]} {v:.4g}" for k, v in params.items()
             if k in ("mismatch.mass_scale", "mismatch.inertia_scale", "disturbance_scale")]
    return f"{scenario} [{', '.join(parts)}]" if parts else scenario


def mark(store: Store, sid: str, indices: list[int], status: str, reason: str) -> None:
    """Points left unfinished (in flight at Ctrl-C): interrupted, flown again by a rerun."""
    with store._write() as db:
        db.executemany("UPDATE sweep_points SET status = ?, reason = ? WHERE sweep_id = ? AND "
                       "idx = ? AND status IN ('pending', 'interrupted')",
                       [(status, reason, sid, i) for i in indices])


def finish(store: Store, sid: str, status: str, wall_s: float) -> None:
    with store._write() as db:
        db.execute("UPDATE sweeps SET status = ?, wall_s = COALESCE(wall_s, 0) + ? WHERE id = ?",
                   (status, wall_s, sid))


def points(store: Store, sid: str) -> list[PointRecord]:
    """Every point of the study with the metrics of its campaign's iterations (one snapshot)."""
    sweep(store, sid)
    db = store._db
    db.execute("BEGIN")
    try:
        rows = db.execute("SELECT idx, params_json, status, reason, campaign_id, worker, wall_s "
                          "FROM sweep_points WHERE sweep_id = ? ORDER BY idx", (sid,)).fetchall()
        its: dict[int, dict[int, dict]] = {}
        for cid, k, status, name, value in db.execute(
                "SELECT i.campaign_id, i.k, i.status, m.name, m.value FROM sweep_points p "
                "JOIN iterations i ON i.campaign_id = p.campaign_id LEFT JOIN metrics m ON "
                "m.iteration_id = i.id WHERE p.sweep_id = ?", (sid,)):
            it = its.setdefault(cid, {}).setdefault(k, {"k": k, "status": status, "metrics": {}})
            if name is not None:
                it["metrics"][name] = math.nan if value is None else float(value)
    finally:
        db.execute("COMMIT")
    return [PointRecord(r[0], json.loads(r[1]), r[2], r[3], r[4], r[5], r[6],
                        [its[r[4]][k] for k in sorted(its.get(r[4], {}))])
            for r in rows]
