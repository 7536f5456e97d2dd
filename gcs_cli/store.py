"""The ground station's trial store: one SQLite database plus the files of each iteration.

Layout of a store directory (default ``./gcs-trials/``; ``--store DIR`` or env ``GCS_STORE``)::

    trials.db                                  the database below (WAL journal)
    tlogs/<campaign_id>/iter_<k>.tlog          MAVLink telemetry of iteration k (gcs_cli/tlog.py)
    learners/<campaign_id>/iter_<k>.json       the learner's memory after iteration k
    logs/<time>/plant*.root/log/.../*.ulg      a spawned vehicle's flight logs (ULog, docs/logs.md)
    plots/<campaign_id>/*.png                  gcs_cli/plots.py

Schema (version 4, created on open; table ``schema_version`` holds the version; the tables and
their migrations are in gcs_cli/store_schema.py)::

    campaigns(id INTEGER PK, created_utc TEXT ISO 8601 'Z', name, status running|done|failed|
              interrupted|aborted, pid, host, trajectory_json, controller, gains_json, scenario, seed,
              airframe, reset_mode, iterations_planned, config_json, wall_s, sim_s, note)
    iterations(id INTEGER PK, campaign_id -> campaigns, k, status running|done|failed|
               interrupted|aborted, started_utc, finished_utc, sim_start_s, sim_end_s, tlog_path,
               learner_path, reason, ulog_path, UNIQUE(campaign_id, k))
    metrics(iteration_id -> iterations, name, value REAL, PRIMARY KEY(iteration_id, name))
    sweeps(id TEXT PK, created_utc, description, status running|done|failed|interrupted, pid,
           host, study_json, digest, points_planned, wall_s)           (version 2: studies)
    sweep_points(sweep_id -> sweeps, idx, params_json, status pending|done|failed|interrupted,
                 reason, campaign_id -> campaigns, worker, wall_s, finished_utc,
                 PRIMARY KEY(sweep_id, idx))

``ulog_path`` (version 3) is the vehicle's flight log the iteration was flown in: PX4 and the
plant log from arming to disarming, so one .ulg holds every iteration of a campaign, and
``sim_start_s`` .. ``sim_end_s`` (the vehicle's clock, the ULog's timestamps) find the
iteration in it. For a spawned plant it is the file itself (inside the store, kept relative);
for a connected vehicle the file on the vehicle as an ``mftp://[;comp=1]/log/...`` URI (the
MAVLink component-metadata notation of a file served over MAVLink FTP): it is still being
written while the vehicle stays armed, so it is not copied; ``gcs log download`` fetches it
after landing. NULL: not known (a vehicle without FTP, a store written before version 3).

``aborted`` (version 4): a process the campaign flew with (the spawned or connected plant or
offboard computer) died during the iteration; its reason says which, with its exit status.
An interrupted, failed or aborted campaign continues with `gcs trial resume ID`
(gcs_cli/resume.py) from its last finished iteration.

Older stores are migrated in place on open (gcs_cli/store_schema.py): version 1 (before
studies, `gcs sweep`) gets the two sweep tables, versions 1 and 2 the column
``iterations.ulog_path`` (NULL in the rows they hold), versions 1 to 3 the status ``aborted``,
and the version is set to 4; nothing else changes. A newer version is refused.

Metric names are those of docs/protocol.md ("Results of an iteration": RMSE_POS, RMSE_ATT,
EMAX_POS, ...). SQLite stores NaN as NULL; NULL reads back as NaN. Trajectory parameters (the
spec's ``params`` and the configuration's ``traj_set``, the ``--set`` overrides) are stored in
their fields' types (numbers as JSON numbers, choices as strings); stores written before that
hold the command line's strings (``"radius_m": "1.5"``), which are read back typed (the file is
not rewritten). File paths inside the store
are kept relative to it (the store can be moved) and returned absolute.

Every write is one ``BEGIN IMMEDIATE ... COMMIT`` with ``journal_mode=WAL`` and
``synchronous=FULL``: a campaign process killed (even SIGKILL) mid-iteration leaves every
committed iteration intact, and readers in other processes see the last commit while one process
writes. On every open, campaigns still ``running`` whose process (pid on this host) has ended are
marked ``interrupted`` together with their running iterations.
"""
from __future__ import annotations

import json
import math
import os
import socket
import sqlite3
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping, NamedTuple

from gcs_cli.args import EXIT_USAGE
from gcs_cli.store_schema import SCHEMA_VERSION, STATUSES, StoreError, migrate

__all__ = ["SCHEMA_VERSION", "STATUSES", "Store", "StoreError", "UnknownCampaignError"]

DEFAULT_STORE_DIR = "gcs-trials"
STORE_ENV = "GCS_STORE"
DB_NAME = "trials.db"

MFTP = "mftp://"


class UnknownCampaignError(StoreError):
    """No campaign with that id (exit 2: a bad argument)."""

    exit_code = EXIT_USAGE


def typed_trajectory(spec: Mapping[str, Any], config: Mapping[str, Any]) -> tuple[dict, dict]:
    """(spec, config) with the trajectory parameters in their fields' types: the spec's params
    and config["traj_set"] (mavcore.model.trajectories.typed_overrides). A kind or key this
    version does not know is left as stored."""
    from mavcore.model.trajectories import TrajectoryError, typed_overrides
    spec, config = dict(spec), dict(config)
    kind = spec.get("kind")
    for holder, key in ((spec, "params"), (config, "traj_set")):
        values = holder.get(key)
        if isinstance(values, Mapping) and values:
            try:
                holder[key] = typed_overrides(kind, values)
            except TrajectoryError:
                pass
    return spec, config


@dataclass(frozen=True)
class CampaignConfig:
    """What a campaign flies. trajectory_spec is ``traj.to_spec()`` (docs/trajectories.md);
    gains map gain names to values; reset_mode names the START mode (docs/protocol.md: now,
    fly_back, sim_reset); config is the full configuration (JSON-able) for reproduction."""

    name: str
    trajectory_spec: Mapping[str, Any]
    controller: str
    gains: Mapping[str, float]
    scenario: str
    seed: int | None
    airframe: str
    reset_mode: str
    iterations_planned: int
    config: Mapping[str, Any] = field(default_factory=dict)
    note: str = ""


class CampaignRecord(NamedTuple):
    id: int
    created_utc: str
    name: str
    status: str
    pid: int | None
    host: str | None
    trajectory_spec: dict
    controller: str
    gains: dict
    scenario: str
    seed: int | None
    airframe: str
    reset_mode: str
    iterations_planned: int
    config: dict
    wall_s: float | None
    sim_s: float | None
    note: str

    @property
    def trajectory_kind(self) -> str:
        return str(self.trajectory_spec.get("kind", "?"))


class IterationRecord(NamedTuple):
    id: int
    campaign_id: int
    k: int
    status: str
    started_utc: str
    finished_utc: str | None
    sim_start_s: float | None
    sim_end_s: float | None
    tlog_path: Path | None      # absolute
    learner_path: Path | None   # absolute
    reason: str | None
    metrics: dict               # name -> float (NaN where the value is undefined)
    ulog_path: Path | str | None = None   # absolute Path, or an mftp:// URI on the vehicle


def utc_now() -> str:
    """ISO 8601 UTC with milliseconds and 'Z'."""
    t = time.time()
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int(t % 1 * 1000):03d}Z"


def default_store_dir() -> Path:
    return Path(os.environ.get(STORE_ENV) or DEFAULT_STORE_DIR)


def add_store_argument(parser) -> None:
    """Add ``--store DIR`` to an argparse parser (the one definition for all trial commands)."""
    parser.add_argument("--store", metavar="DIR", default=None,
                        help=f"trial store directory (default ${STORE_ENV} or ./{DEFAULT_STORE_DIR})")


def pid_alive(pid: int) -> bool:
    """Whether a process with this pid exists on this host (a zombie counts as ended)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True   # exists, owned by someone else
    try:  # Linux: a killed child not yet reaped is a zombie, it will never write again
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _nan_to_none(v: float) -> float | None:
    v = float(v)
    return None if math.isnan(v) else v


class Store:
    """A trial store directory. Open with ``Store.open(path)``; close with ``close()`` or a
    ``with`` block. One Store per process and thread (sqlite3 connections are not shared)."""

    def __init__(self, root: Path, conn: sqlite3.Connection):
        self.root = root
        self._db = conn

    # ---- opening -------------------------------------------------------------------------------
    @classmethod
    def open(cls, path: str | os.PathLike | None = None, create: bool = True) -> "Store":
        """Open (and with create, make) the store at path (None: $GCS_STORE or ./gcs-trials).
        Marks campaigns of ended processes interrupted. Raises StoreError with the fix."""
        root = Path(path) if path is not None else default_store_dir()
        db_path = root / DB_NAME
        if not db_path.exists() and not create:
            raise StoreError(f"no trial store at {root} (no {DB_NAME}): run `gcs trial run` "
                             f"first, or point --store DIR / ${STORE_ENV} at an existing store")
        try:
            root.mkdir(parents=True, exist_ok=True)
            # isolation_level=None: we issue BEGIN IMMEDIATE / COMMIT ourselves
            conn = sqlite3.connect(db_path, timeout=10.0, isolation_level=None)
            conn.execute("PRAGMA journal_mode=WAL")
            conn.execute("PRAGMA synchronous=FULL")
            conn.execute("PRAGMA foreign_keys=ON")
        except (OSError, sqlite3.Error) as exc:
            raise StoreError(f"cannot open the trial store {db_path}: {exc}; check the path "
                             "and its permissions, or pass another --store DIR") from None
        store = cls(root, conn)
        store._migrate()
        store.recover()
        return store

    def _migrate(self) -> None:
        migrate(self._db, self.root / DB_NAME)

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> "Store":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction: BEGIN IMMEDIATE takes the write lock up front, so two writers
        queue on busy_timeout instead of failing half-way."""
        self._db.execute("BEGIN IMMEDIATE")
        try:
            yield self._db
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    # ---- recovery ------------------------------------------------------------------------------
    def recover(self) -> list[int]:
        """Mark running campaigns whose process ended (same host) interrupted, with their running
        iterations. Returns the ids marked."""
        host = socket.gethostname()
        rows = self._db.execute("SELECT id, pid FROM campaigns WHERE status = 'running' AND "
                                "host = ?", (host,)).fetchall()
        dead = [(cid, pid) for cid, pid in rows if pid is None or not pid_alive(pid)]
        self._recover_sweeps(host)
        if not dead:
            return []
        with self._write() as db:
            for cid, pid in dead:
                db.execute("UPDATE iterations SET status = 'interrupted', finished_utc = ?, "
                           "reason = ? WHERE campaign_id = ? AND status = 'running'",
                           (utc_now(), f"process {pid} ended during the iteration", cid))
                db.execute("UPDATE campaigns SET status = 'interrupted' WHERE id = ? AND "
                           "status = 'running'", (cid,))
        return [cid for cid, _ in dead]

    def _recover_sweeps(self, host: str) -> None:
        """Studies still running whose GCS process ended: interrupted (their unfinished points
        stay pending, so the next `gcs sweep` of the id flies them)."""
        rows = self._db.execute("SELECT id, pid FROM sweeps WHERE status = 'running' AND "
                                "host = ?", (host,)).fetchall()
        dead = [sid for sid, pid in rows if pid is None or not pid_alive(pid)]
        if dead:
            with self._write() as db:
                db.executemany("UPDATE sweeps SET status = 'interrupted' WHERE id = ?",
                               [(sid,) for sid in dead])

    # ---- writes (the campaign runner) ----------------------------------------------------------
    def create_campaign(self, config: CampaignConfig) -> int:
        """Record a new running campaign of this process; returns its id."""
        if config.iterations_planned < 0:
            raise StoreError(f"iterations_planned={config.iterations_planned} must be >= 0")
        with self._write() as db:
            return self._insert_campaign(db, config, "running")

    @staticmethod
    def _insert_campaign(db: sqlite3.Connection, config: CampaignConfig, status: str,
                         wall_s: float | None = None, sim_s: float | None = None) -> int:
        """One campaigns row of this process (inside the caller's transaction); its id."""
        spec, full = typed_trajectory(config.trajectory_spec, config.config)
        row = (utc_now(), config.name, status, os.getpid(), socket.gethostname(),
               json.dumps(spec), config.controller,
               json.dumps(dict(config.gains)), config.scenario, config.seed, config.airframe,
               config.reset_mode, int(config.iterations_planned), json.dumps(full),
               config.note, wall_s, sim_s)
        cur = db.execute(
            "INSERT INTO campaigns (created_utc, name, status, pid, host, trajectory_json, "
            "controller, gains_json, scenario, seed, airframe, reset_mode, "
            "iterations_planned, config_json, note, wall_s, sim_s) VALUES "
            "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", row)
        return int(cur.lastrowid)

    def reopen_campaign(self, campaign_id: int) -> tuple[float, float]:
        """Mark a stored campaign running again, in this process (`gcs trial resume`); returns
        its wall and simulated seconds so far, which finish_campaign's should add to. StoreError
        when a live process on this host runs it."""
        with self._write() as db:
            row = db.execute("SELECT status, pid, host, wall_s, sim_s FROM campaigns WHERE "
                             "id = ?", (int(campaign_id),)).fetchone()
            if row is None:
                self.campaign(campaign_id)   # UnknownCampaignError, with the fix
            status, pid, host, wall_s, sim_s = row
            if status == "running" and host == socket.gethostname() and pid is not None and \
                    pid != os.getpid() and pid_alive(pid):
                raise StoreError(f"campaign {campaign_id} is being flown by process {pid}: "
                                 "wait for it, or stop it (Ctrl-C) first")
            db.execute("UPDATE campaigns SET status = 'running', pid = ?, host = ? WHERE id = ?",
                       (os.getpid(), socket.gethostname(), int(campaign_id)))
        return wall_s or 0.0, sim_s or 0.0

    def begin_iteration(self, campaign_id: int, k: int, sim_start_s: float) -> int:
        """Record iteration k of the campaign as running (committed at once); returns its id.
        sim_start_s: simulated time (s since the plant's boot) at which the reference's t = 0
        is flown (NaN: not known yet, give it to finish_iteration). A failed or interrupted k is replaced (a retry); a done or running k raises."""
        self.campaign(campaign_id)
        with self._write() as db:
            old = db.execute("SELECT id, status FROM iterations WHERE campaign_id = ? AND k = ?",
                             (campaign_id, k)).fetchone()
            if old is not None:
                if old[1] in ("done", "running"):
                    raise StoreError(f"campaign {campaign_id} already has iteration k={k} "
                                     f"({old[1]}); use the next k")
                db.execute("DELETE FROM iterations WHERE id = ?", (old[0],))
            cur = db.execute("INSERT INTO iterations (campaign_id, k, status, started_utc, "
                             "sim_start_s) VALUES (?, ?, 'running', ?, ?)",
                             (campaign_id, int(k), utc_now(), _nan_to_none(sim_start_s)))
            return int(cur.lastrowid)

    def finish_iteration(self, iteration_id: int, metrics: Mapping[str, float],
                         tlog_path: str | os.PathLike | None,
                         learner_path: str | os.PathLike | None, sim_end_s: float,
                         sim_start_s: float | None = None,
                         ulog_path: str | os.PathLike | None = None) -> None:
        """Mark the iteration done with its metrics and files, in one transaction. sim_start_s,
        when given, replaces the one of begin_iteration (the offboard reports when its RUN
        phase began only at the end). NaN times are stored as unknown (NULL). ulog_path: the
        vehicle's flight log (a local file, or an ``mftp://`` URI of a file on the vehicle)."""
        with self._write() as db:
            self._require_running(db, iteration_id)
            db.execute("UPDATE iterations SET status = 'done', finished_utc = ?, sim_end_s = ?, "
                       "tlog_path = ?, learner_path = ?, sim_start_s = COALESCE(?, sim_start_s), "
                       "ulog_path = ? WHERE id = ?",
                       (utc_now(), _nan_to_none(sim_end_s), self._rel(tlog_path),
                        self._rel(learner_path),
                        None if sim_start_s is None else _nan_to_none(sim_start_s),
                        self._rel(ulog_path), iteration_id))
            db.executemany("INSERT OR REPLACE INTO metrics VALUES (?, ?, ?)",
                           [(iteration_id, str(n), _nan_to_none(v)) for n, v in metrics.items()])

    def fail_iteration(self, iteration_id: int, reason: str,
                       status: str = "failed") -> None:
        """Mark the iteration failed (or interrupted, or aborted: a process died) with a reason
        for a person."""
        ended = STATUSES[2:]      # failed, interrupted, aborted
        if status not in ended:
            raise StoreError(f"fail_iteration status {status!r}: use {', '.join(ended[:-1])} "
                             f"or {ended[-1]}")
        with self._write() as db:
            self._require_running(db, iteration_id)
            db.execute("UPDATE iterations SET status = ?, finished_utc = ?, reason = ? "
                       "WHERE id = ?", (status, utc_now(), str(reason), iteration_id))

    def finish_campaign(self, campaign_id: int, status: str, wall_s: float,
                        sim_s: float) -> None:
        """Close the campaign (done, failed, interrupted or aborted) with its wall and simulated
        durations (s); iterations still running are marked interrupted."""
        if status not in STATUSES[1:]:
            raise StoreError(f"campaign status {status!r}: use one of {', '.join(STATUSES[1:])}")
        self.campaign(campaign_id)
        with self._write() as db:
            db.execute("UPDATE iterations SET status = 'interrupted', finished_utc = ?, "
                       "reason = ? WHERE campaign_id = ? AND status = 'running'",
                       (utc_now(), f"campaign ended ({status}) during the iteration",
                        campaign_id))
            db.execute("UPDATE campaigns SET status = ?, wall_s = ?, sim_s = ? WHERE id = ?",
                       (status, _nan_to_none(wall_s), _nan_to_none(sim_s), campaign_id))

    @staticmethod
    def _require_running(db: sqlite3.Connection, iteration_id: int) -> None:
        row = db.execute("SELECT status FROM iterations WHERE id = ?",
                         (iteration_id,)).fetchone()
        if row is None:
            raise StoreError(f"no iteration with id {iteration_id}: call begin_iteration first")
        if row[0] != "running":
            raise StoreError(f"iteration {iteration_id} is already {row[0]}")

    # ---- file paths ----------------------------------------------------------------------------
    def tlog_path(self, campaign_id: int, k: int) -> Path:
        """Where iteration k's tlog goes (directory created)."""
        return self._file("tlogs", campaign_id, f"iter_{int(k)}.tlog")

    def learner_path(self, campaign_id: int, k: int) -> Path:
        """Where the learner memory after iteration k goes (directory created)."""
        return self._file("learners", campaign_id, f"iter_{int(k)}.json")

    def plot_dir(self, campaign_id: int) -> Path:
        d = self.root / "plots" / str(int(campaign_id))
        d.mkdir(parents=True, exist_ok=True)
        return d

    def _file(self, kind: str, campaign_id: int, name: str) -> Path:
        d = self.root / kind / str(int(campaign_id))
        d.mkdir(parents=True, exist_ok=True)
        return d / name

    def _rel(self, path: str | os.PathLike | None) -> str | None:
        if path is None:
            return None
        if isinstance(path, str) and path.startswith(MFTP):
            return path          # a file on the vehicle
        p = Path(path).absolute()
        try:
            return str(p.relative_to(self.root.absolute()))
        except ValueError:
            return str(p)

    def _abs(self, stored: str | None) -> Path | None:
        return None if stored is None else (self.root / stored).absolute()

    def _file_or_uri(self, stored: str | None) -> Path | str | None:
        return stored if stored is not None and stored.startswith(MFTP) else self._abs(stored)

    # ---- reads ---------------------------------------------------------------------------------
    _CAMPAIGN_COLS = ("id, created_utc, name, status, pid, host, trajectory_json, controller, "
                      "gains_json, scenario, seed, airframe, reset_mode, iterations_planned, "
                      "config_json, wall_s, sim_s, note")

    @staticmethod
    def _campaign(row) -> CampaignRecord:
        r = list(row)
        for i in (6, 8, 14):
            r[i] = json.loads(r[i])
        r[6], r[14] = typed_trajectory(r[6], r[14])   # older stores: strings of --set
        return CampaignRecord(*r)

    def campaigns(self) -> list[CampaignRecord]:
        """Every campaign, oldest first."""
        rows = self._db.execute(f"SELECT {self._CAMPAIGN_COLS} FROM campaigns ORDER BY id")
        return [self._campaign(r) for r in rows.fetchall()]

    def campaign(self, campaign_id: int) -> CampaignRecord:
        """One campaign; StoreError naming the fix when the id is unknown."""
        row = self._db.execute(f"SELECT {self._CAMPAIGN_COLS} FROM campaigns WHERE id = ?",
                               (int(campaign_id),)).fetchone()
        if row is None:
            raise UnknownCampaignError(f"no campaign {campaign_id} in the store {self.root}: "
                                       f"`gcs trial list --store {self.root}` shows the ids")
        return self._campaign(row)

    def iterations(self, campaign_id: int) -> list[IterationRecord]:
        """The campaign's iterations by k, each with its metrics (one read transaction)."""
        self.campaign(campaign_id)
        self._db.execute("BEGIN")   # one snapshot: iterations and metrics agree
        try:
            rows = self._db.execute(
                "SELECT id, campaign_id, k, status, started_utc, finished_utc, sim_start_s, "
                "sim_end_s, tlog_path, learner_path, reason, ulog_path FROM iterations "
                "WHERE campaign_id = ? ORDER BY k", (int(campaign_id),)).fetchall()
            metrics: dict[int, dict] = {r[0]: {} for r in rows}
            for iid, name, value in self._db.execute(
                    "SELECT m.iteration_id, m.name, m.value FROM metrics m JOIN iterations i "
                    "ON i.id = m.iteration_id WHERE i.campaign_id = ?", (int(campaign_id),)):
                metrics[iid][name] = math.nan if value is None else float(value)
        finally:
            self._db.execute("COMMIT")
        return [IterationRecord(*r[:8], self._abs(r[8]), self._abs(r[9]), r[10], metrics[r[0]],
                                self._file_or_uri(r[11])) for r in rows]
