"""The rows of `gcs reproduce`: what each flies, what it measures, how it is flown and read back.

A **row** is one campaign of `gcs trial run` (gcs_cli/campaign.py): plant + offboard spawned in
lockstep, the plant's sim reset before each iteration, every message in the iteration's tlog,
the offboard's NAMED_VALUE_FLOAT results in the store. Nothing is flown in-process: the numbers
are those a person gets with the row's own command (``Row.command``), which the report prints
beside it. A **table** is a paper's table (or a figure's numbers) as rows x columns; a column
reads one measure of one iteration k (``Column``), and each row carries the paper's value per
column where the paper prints one.

Measures of an iteration (``measures``): the offboard's metrics (RMSE_POS, RMSE_ATT, EMAX_POS,
the attitude-axis SET_/OVS_/IAE_ R P Y, ...) and, from its tlog, EX / EY / EZ (max |error| per
axis, m: LOCAL_POSITION_NED at 50 Hz of sim time against the reference), RX / RY / RZ (RMSE per
axis, m) and PHI / THETA / PSI (max |angle - reference heading| in degrees, ATTITUDE at 50 Hz;
the reference's roll and pitch are taken as 0, as on 001's take-off).

Each row has its own store directory (``<out>/store/<row id>``), so rows can fly in parallel
(``--jobs``) without sharing a database or a spawn's log directory.
"""
from __future__ import annotations

import dataclasses
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

PAPER_FILES = {"000": "000_5314f29cf5a23bf2.txt", "001": "001_2e913792265e8f5d.txt",
               "002": "002_012cba0d8ba4afb8.txt", "003": "003_9f1fad7e7b3396e8.txt",
               "004": "004_cf4a66b9fcae3b79.txt"}
TLOG_MEASURES = ("EX", "EY", "EZ", "RX", "RY", "RZ", "PHI", "THETA", "PSI")


@dataclass(frozen=True)
class Column:
    """One cell of a row: measure ``measure`` of iteration ``k`` (None: the last flown)."""

    name: str
    measure: str
    k: int | None = None
    fmt: str = ".3f"
    scale: float = 1.0     # shown as measure x scale (004's units: ISE x 1e3)


@dataclass(frozen=True)
class Row:
    """One campaign. ``gains`` by the law's field names (tuples allowed: they become the
    offboard parameters of each element); ``quick`` overrides for --quick (iterations,
    traj_set entries); ``paper`` column name -> the paper's value (number or text)."""

    id: str
    label: str
    traj: str
    controller: str
    airframe: str
    scenario: str
    iterations: int = 1
    traj_set: dict = field(default_factory=dict)
    gains: dict = field(default_factory=dict)
    rate_hz: float = 100.0
    seed: int | None = None
    quick_iterations: int | None = None
    quick_set: dict = field(default_factory=dict)
    paper: dict = field(default_factory=dict)
    setting: str = ""
    deviation: str = ""
    pending: str = ""       # not flown yet: why (e.g. its issue is being merged)

    def flown(self, quick: bool) -> "Row":
        """The row as --quick flies it (or as given)."""
        if not quick:
            return self
        return dataclasses.replace(self, iterations=self.quick_iterations or self.iterations,
                                   traj_set={**self.traj_set, **self.quick_set})

    def gain_params(self) -> dict[str, float]:
        """The gains as offboard parameters (PDI_KP0 = 0.1, ...)."""
        from offboard.params import LAW_SLOTS
        out: dict[str, float] = {}
        for name, value in self.gains.items():
            slots = [s for s in LAW_SLOTS if s.owner == self.controller and s.field == name]
            if not slots:
                raise ValueError(f"{self.id}: {self.controller} has no gain {name!r}")
            for s in slots:
                v = value[s.index] if s.index is not None else value
                out[s.pdef.name] = float(v)
        return out

    def spec(self):
        from gcs_cli.campaign import CampaignSpec
        return CampaignSpec(traj=self.traj, traj_set=dict(self.traj_set),
                            controller=self.controller, gains=self.gain_params(),
                            iterations=self.iterations, scenario=self.scenario, seed=self.seed,
                            airframe=self.airframe, reset="sim", rate_hz=self.rate_hz,
                            name=f"reproduce {self.id}: {self.label}")

    def command(self, store: str) -> str:
        """The `gcs` command that flies this row alone (as it was flown here)."""
        sets = "".join(f" --set {k}={_num(v)}" for k, v in self.traj_set.items())
        gains = "".join(f" --gain {k}={_num(v)}" for k, v in self.gain_params().items())
        seed = f" --seed {self.seed}" if self.seed is not None else ""
        return (f"gcs trial run --traj {self.traj}{sets} --controller {self.controller}{gains}"
                f" --iterations {self.iterations} --airframe {self.airframe} --scenario "
                f"{self.scenario}{seed} --rate-hz {_num(self.rate_hz)} --reset sim --spawn "
                f"--fly-infeasible --store {store}")


def _num(v: Any) -> str:
    return format(v, "g") if isinstance(v, float) else str(v)


@dataclass(frozen=True)
class Table:
    """A paper's table (or a figure's numbers) as rows x columns."""

    paper: str
    key: str                  # short id, unique within the paper (file names, CSV)
    title: str
    columns: tuple[Column, ...]
    rows: tuple[Row, ...]
    note: str = ""            # the setting shared by the rows and the paper's own statement
    plot: str = "error"       # error (|e| vs time), attitude (angle vs time), none
    rank: str = ""            # a column to rank the rows by (lowest first), below the table
    plot_estimate: bool = False   # also a PNG of the rows' streamed estimate against the truth
    # a table computed, not flown (000's feasibility): () -> (head, rows of cells as text)
    computed: Callable[[], tuple[list[str], list[list[str]]]] | None = None


@dataclass
class RowResult:
    row: Row
    iterations: list[dict] = field(default_factory=list)   # k -> measures
    failed: str = ""
    wall_s: float = 0.0
    store: str = ""
    campaign: int | None = None
    traces: dict = field(default_factory=dict)     # for the plots: t_s, value (last iteration)

    def value_of(self, measure: str) -> float:
        """A measure of the last iteration flown (NaN if none)."""
        return float(self.iterations[-1].get(measure, math.nan)) if self.iterations else math.nan

    def value(self, col: Column) -> float:
        if not self.iterations:
            return math.nan
        if col.k is None:
            its = self.iterations[-1]
        elif col.k < len(self.iterations):
            its = self.iterations[col.k]
        else:
            return math.nan
        return float(its.get(col.measure, math.nan)) * col.scale


def _tlog_measures(store, campaign, it, traj, row: Row) -> tuple[dict, dict]:
    """EX..RZ, PHI, THETA, PSI of one iteration from its tlog, with the traces; for an attitude
    test SET, OVS, IAE_AX (the stepped axis's metrics) and EATT_MAX / EATT_END (max |error| of
    that axis from 3 s after the step on, once it has settled, mean error over the last second, rad)."""
    import numpy as np
    from gcs_cli.connection import PLANT_COMPID, GcsError
    from gcs_cli.plots import iteration_track
    from gcs_cli.tlog import read_tlog
    out: dict[str, float] = {}
    trace: dict = {}
    if it.sim_start_s is not None and math.isfinite(it.sim_start_s):
        # T_RUN0 comes as a float32 of seconds (a few µs off at tens of seconds of sim time,
        # which moves the reference under each sample); in lockstep it is a whole number of
        # milliseconds, as the samples' time_boot_ms: rounded so, the measures do not depend
        # on how long the pair had flown before the row
        it = it._replace(sim_start_s=round(it.sim_start_s * 1000.0) / 1000.0)
    attitude = row.traj.startswith("att_")
    axis = ("roll", "pitch", "yaw").index(row.traj_set.get("axis", "roll")) if attitude else 0
    if attitude:
        letter = "RPY"[axis]
        for name, key in (("SET", "SET_"), ("OVS", "OVS_"), ("IAE_AX", "IAE_")):
            out[name] = float(it.metrics.get(key + letter, math.nan))
    try:   # the tlog is read once for every measure (it was parsed three times)
        msgs = read_tlog(it.tlog_path, ("LOCAL_POSITION_NED", "ATTITUDE", "NAMED_VALUE_FLOAT"))
        tr = iteration_track(campaign, it, traj, msgs)
    except GcsError:   # a failed iteration has no track: its cells are '-'
        return out, trace
    err = tr.pos_ned_m - tr.ref_ned_m
    for i, a in enumerate("XYZ"):
        out[f"E{a}"] = float(np.max(np.abs(err[:, i])))
        out[f"R{a}"] = float(np.sqrt(np.mean(err[:, i] ** 2)))
    trace["t_s"], trace["err_m"] = tr.t_s.tolist(), tr.err_m.tolist()
    start = it.sim_start_s
    rows = [(m.time_boot_ms / 1000.0 - start, m.roll, m.pitch, m.yaw)
            for m in (r.msg for r in msgs)
            if m.get_type() == "ATTITUDE" and m.get_srcComponent() == PLANT_COMPID]
    rows = [r for r in rows if 0.0 <= r[0] <= traj.duration_s]
    if rows:
        def wrap(a):
            return (a + math.pi) % (2 * math.pi) - math.pi
        out["PHI"] = math.degrees(max(abs(r[1]) for r in rows))
        out["THETA"] = math.degrees(max(abs(r[2]) for r in rows))
        out["PSI"] = math.degrees(max(abs(wrap(r[3] - traj.sample(r[0]).yaw_rad))
                                      for r in rows))
        trace["att_t_s"] = [r[0] for r in rows]
        trace["att_rad"] = [r[1:] for r in rows]
        if attitude:
            ref = [traj.attitude(r[0], 1.0).euler_rad[axis] for r in rows]
            e = [wrap(r[1 + axis] - x) for r, x in zip(rows, ref)]
            t0 = float(row.traj_set.get("t0_s", 1.0))
            after = [abs(x) for r, x in zip(rows, e) if r[0] >= t0 + 3.0]
            last = [x for r, x in zip(rows, e) if r[0] >= rows[-1][0] - 1.0]
            out["EATT_MAX"] = max(after) if after else math.nan
            out["EATT_END"] = sum(last) / len(last) if last else math.nan
            trace["att_ref"] = ref
    out.update(_estimate(msgs, it, traj, row, trace))
    return out, trace


def _estimate(msgs, it, traj, row: Row, trace: dict) -> dict[str, float]:
    """A law's own disturbance estimate, as the offboard streamed it during RUN
    (NAMED_VALUE_FLOAT DHAT_X/Y/Z, N m FRD, docs/protocol.md), against the scenario's true
    torque (truth.py): DEST_RMS, the RMS over the run of |d_hat - d| (N m), and the traces."""
    from gcs_cli.connection import OFFBOARD_COMPID
    from gcs_cli.reproduce.truth import true_torque
    samples: dict[float, list] = {}
    for r in msgs:
        m = r.msg
        if m.get_type() != "NAMED_VALUE_FLOAT":
            continue
        name = m.name.decode() if isinstance(m.name, bytes) else m.name
        if m.get_srcComponent() != OFFBOARD_COMPID or not name.startswith("DHAT_"):
            continue
        t = m.time_boot_ms / 1000.0 - it.sim_start_s
        if 0.0 <= t <= traj.duration_s:
            samples.setdefault(t, [math.nan] * 3)["XYZ".index(name[-1])] = m.value
    if not samples:
        return {}
    ts = sorted(samples)
    trace["dhat_t_s"], trace["dhat_nm"] = ts, [samples[t] for t in ts]
    truth = true_torque(row.scenario)
    if truth is None:
        return {}
    trace["dtrue_nm"] = [truth(t) for t in ts]
    err = [sum((a - b) ** 2 for a, b in zip(samples[t], truth(t))) for t in ts]
    return {"DEST_RMS": math.sqrt(sum(err) / len(err))}


# A row that fails for one of these reasons failed for the machine (a starved process on a
# loaded machine), not for its physics: it is flown once more, on a fresh pair.
TRANSIENT = ("telemetry lost", "no answer for parameter", "no COMMAND_ACK", "no confirmation",
             "no progress from the offboard", "no vehicle heartbeat", "could not start",
             "low battery")
# A shared pair flies many rows: its battery (which gates arming and the low-battery failsafe,
# not thrust: sitl_plant/closed_loop.py) gets this capacity (mAh, BAT1_CAPACITY's maximum), so a
# long group never runs it low; a row's own command spawns a vehicle with a full battery.
SHARED_BATTERY_MAH = 100000.0
# The lockstep's pace while a shared pair waits between campaigns (each campaign runs it at
# full speed while it flies): the pair idles cheaply, its telemetry stays light, and a fresh
# HEARTBEAT comes every quarter second.
IDLE_SPEED = 4.0
# What a row reads on the GCS link: HEARTBEAT (take-off, Hold, arming), the acks, PARAM_VALUEs,
# STATUSTEXT, the offboard's NAMED_VALUE_FLOAT results, and LOCAL_POSITION_NED and ATTITUDE at
# 50 Hz of sim time (each campaign asks for them: the tlog measures and the plots). The plant's
# other default GCS streams (PX4's "normal" set, docs/architecture.md) are read by nothing
# here, so a shared pair is asked not to send them (SET_MESSAGE_INTERVAL, interval -1: off).
UNREAD_STREAMS = ("SYS_STATUS", "SYSTEM_TIME", "GPS_RAW_INT", "ATTITUDE_QUATERNION",
                  "GLOBAL_POSITION_INT", "HOME_POSITION", "EXTENDED_SYS_STATE",
                  "BATTERY_STATUS", "ATTITUDE_TARGET", "POSITION_TARGET_LOCAL_NED",
                  "SERVO_OUTPUT_RAW", "VFR_HUD", "NAMED_VALUE_INT", "MISSION_CURRENT")


def _quiet(vehicle) -> None:
    """Stop the GCS link's streams no row reads (UNREAD_STREAMS), on the shared pair."""
    from gcs_cli.connection import mavlink
    for name in UNREAD_STREAMS:
        vehicle.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                        getattr(mavlink, f"MAVLINK_MSG_ID_{name}"), -1)


def _only_from(vehicle, plant_port: int) -> None:
    """The shared pair's GCS socket takes datagrams from its own plant only (a connected UDP
    socket): a free port can be between owners for a moment while pairs start and stop (ours
    and other programs'), and a plant still sending to it otherwise mixed its messages into a
    row's tlog, and heard our commands back (the connection answers every sender it heard)."""
    peer = ("127.0.0.1", plant_port)
    conn = vehicle.conn
    conn.port.connect(peer)
    conn.clients = {peer}
    conn.clients_last_alive = {peer: conn.clients_last_alive.get(peer, 0.0)}


def _reset_learner(vehicle) -> None:
    """A fresh learner and the parameters the shared offboard started with, before each row:
    the same law keeps its memory across LOADs, and a row sets only the gains it names, so a
    gain the row before set (001's K_on = 1.5) would otherwise fly in the next row too, and a
    row's numbers would depend on which rows shared its pair (PREFLIGHT_STORAGE 2: PX4's reset
    to defaults)."""
    from gcs_cli.connection import OFFBOARD_COMPID, GcsError, mavlink
    from mavcore.wire import ACT_RESET_LEARNER, CMD_TRIAL
    result = vehicle.command(mavlink.MAV_CMD_PREFLIGHT_STORAGE, 2, compid=OFFBOARD_COMPID)
    if result != mavlink.MAV_RESULT_ACCEPTED:
        raise GcsError(f"the shared offboard did not reset its parameters (MAV_RESULT {result})")
    vehicle.command(CMD_TRIAL, ACT_RESET_LEARNER, compid=OFFBOARD_COMPID)


def _ready_for_next(vehicle) -> bool:
    """After a campaign: True when the shared pair can fly the next row. Hovering armed in
    Hold at least half a metre up: as it is (the next campaign's take-off sees it flying). At
    rest on the ground, level (a row that landed, or never rose): disarmed here, so that the
    next campaign arms and takes off as on a fresh pair (left armed, the plant's auto-disarm on
    the ground could strike during the next row's set-up). Anything else (a crash, tilted or
    moving, no answer): False, and the next row gets a fresh pair. The last HEARTBEAT read is
    left in vehicle.last_heartbeat, which the next take-off reads."""
    from gcs_cli import action
    from gcs_cli.connection import PLANT_COMPID, GcsError, mavlink
    from mavcore.px4_mode import Mode

    def plant(m):
        return m.get_srcComponent() == PLANT_COMPID

    def heartbeat():
        hb = vehicle.recv("HEARTBEAT", 3.0, plant)
        if hb is not None:
            vehicle.last_heartbeat = hb
        return hb
    hb = heartbeat()
    pos = vehicle.recv("LOCAL_POSITION_NED", 3.0, plant)
    att = vehicle.recv("ATTITUDE", 3.0, plant)
    if hb is None or pos is None or att is None:
        return False
    armed = bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    if armed and Mode.from_custom_mode(hb.custom_mode) is Mode.AUTO_LOITER and pos.z < -0.5:
        return True
    at_rest = pos.z > -0.2 and math.hypot(pos.vx, pos.vy, pos.vz) < 0.2 and \
        max(abs(att.roll), abs(att.pitch)) < 0.1
    if not at_rest:
        return False
    if armed:
        try:
            action.disarm(vehicle, force=True)
        except GcsError:
            return False
        for _ in range(5):   # the disarm shows in a heartbeat after the ack
            hb = heartbeat()
            if hb is not None and not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
                return True
        return False
    return True


def fly_row(row: Row, store_dir: Path, vehicle=None, stop=None, watch=None) -> RowResult:
    """Fly one row in lockstep into its own store (on a pair spawned for it, or on the shared
    pair's open connection ``vehicle``, whose processes ``watch`` polls); the measures of every
    iteration."""
    import time
    from gcs_cli import campaign as C
    from gcs_cli.connection import GcsError
    from gcs_cli.store import Store
    res = RowResult(row, store=str(store_dir))
    if row.pending:
        res.failed = f"pending: {row.pending}"
        return res
    t0 = time.monotonic()
    store = Store.open(store_dir)
    try:
        try:
            if vehicle is not None:
                _reset_learner(vehicle)
            res.campaign = C.run(row.spec(), store, None, vehicle is None, out=io.StringIO(),
                                 vehicle=vehicle, stop=stop, watch=watch)
        except GcsError as exc:
            res.failed = str(exc).splitlines()[0]
            cids = [c.id for c in store.campaigns()]
            res.campaign = cids[-1] if cids else None
        if res.campaign is not None:
            camp = store.campaign(res.campaign)
            traj = row.spec().trajectory()
            its = [it for it in store.iterations(res.campaign) if it.status == "done"]
            for n, it in enumerate(its):
                m = dict(it.metrics)
                extra, trace = _tlog_measures(store, camp, it, traj, row)
                m.update(extra)
                if n == len(its) - 1:
                    res.traces = trace
                res.iterations.append(m)
    finally:
        store.close()
        res.wall_s = time.monotonic() - t0
    return res


def _fresh_store(store_dir: Path) -> None:
    """A row flown again starts from an empty store (its failed try is not its result)."""
    import shutil
    if store_dir.exists():
        shutil.rmtree(store_dir)


def fly_group(rows: list[Row], store_root: Path, on_done, stop, cpu: int | None = None
              ) -> list[RowResult]:
    """Rows of one airframe and scenario on one spawned plant + offboard (pinned to ``cpu``),
    one after the other (a campaign each on one connection, the learner reset between them);
    a row that leaves the pair failed, or the vehicle not hovering in Hold, gets a fresh pair
    for the next row. A row that failed for the machine (TRANSIENT) is flown once more."""
    from gcs_cli import param
    from gcs_cli.connection import GcsError, connect
    from gcs_cli.crash import SpawnWatch
    from gcs_cli.spawn import spawned
    out: list[RowResult] = []
    todo = [r for r in rows if not r.pending]
    retried: set[str] = set()
    for r in rows:
        if r.pending:
            out.append(fly_row(r, store_root / r.id))
            on_done(out[-1])

    def finish(row: Row, res: RowResult) -> bool:
        """Record res (or put the row back for its one retry); True if the pair is still good."""
        if res.failed and row.id not in retried and any(t in res.failed for t in TRANSIENT):
            retried.add(row.id)
            todo.insert(0, row)
            return False
        if row.id in retried:
            res.failed = res.failed and f"{res.failed} (also on a second try)"
        out.append(res)
        on_done(res)
        return not res.failed
    while todo and not stop():
        first = todo[0]
        try:
            with spawned(first.airframe, first.scenario, first.seed, cpu=cpu,
                         speed_factor=IDLE_SPEED,
                         log_dir=store_root / "logs" / first.id) as sp:
                vehicle = connect(sp.gcs_url, timeout_s=10.0)
                try:
                    _only_from(vehicle, sp.plant.gcs_bind_port)
                    param.set_(vehicle, "BAT1_CAPACITY", SHARED_BATTERY_MAH)
                    _quiet(vehicle)
                    while todo and not stop():
                        row = todo.pop(0)
                        if row.id in retried:
                            _fresh_store(store_root / row.id)
                        # the pair is ours: its death is seen by polling the processes,
                        # not by a silence that a loaded machine can fake
                        res = fly_row(row, store_root / row.id, vehicle, stop, SpawnWatch(sp))
                        if not finish(row, res) or not _ready_for_next(vehicle):
                            break   # a fresh pair for the next row
                finally:
                    vehicle.close()
        except GcsError as exc:
            row = todo.pop(0)
            finish(row, RowResult(row, failed=str(exc).splitlines()[0]))
    return out


def cost(row: Row) -> float:
    """A row's expected wall time, in units of one simulated second at 100 Hz (for grouping):
    its simulated seconds times the lockstep rate's share, and a few for take-off and set-up."""
    if row.pending:
        return 0.0
    duration = row.spec().trajectory().duration_s
    return row.iterations * duration * max(1.0, row.rate_hz / 100.0) + 8.0


def groups_of(rows: list[Row], jobs: int) -> list[list[Row]]:
    """The rows grouped by (airframe, scenario, seed), one spawned pair per group; with more
    than one job, a group costing more than a share of the whole is split (a spawn is cheap
    beside an unbalanced job), and the groups go costliest first (each job takes the next
    when it is free)."""
    groups: dict[tuple, list[Row]] = {}
    for r in rows:
        groups.setdefault((r.airframe, r.scenario, r.seed), []).append(r)
    out: list[list[Row]] = []
    share = sum(cost(r) for r in rows) / (3 * jobs) if jobs > 1 else math.inf
    for g in groups.values():
        chunk: list[Row] = []
        for r in g:
            if chunk and sum(cost(x) for x in chunk) + cost(r) > share:
                out.append(chunk)
                chunk = []
            chunk.append(r)
        out.append(chunk)
    return sorted(out, key=lambda g: -sum(cost(r) for r in g))


def run_rows(rows: list[Row], jobs: int, on_done: Callable[[RowResult], None],
             store_root: Path) -> list[RowResult]:
    """Fly the rows in groups (groups_of), ``jobs`` groups at a time, each job's pairs on its
    own CPU; on_done(result) as each row finishes.

    Ctrl-C: every running campaign marks itself interrupted (the store keeps every finished
    iteration; the running one is marked interrupted) within a fraction of a second, its pair
    is stopped, no new row starts, and KeyboardInterrupt propagates once all have stopped."""
    import os
    import queue
    import threading
    stop = threading.Event()
    lock = threading.Lock()

    def done(res: RowResult) -> None:
        with lock:
            on_done(res)
    order = groups_of(rows, jobs)
    results: list[RowResult] = []
    if jobs <= 1:
        for g in order:
            results += fly_group(g, store_root, done, stop.is_set)
    else:
        from concurrent.futures import ThreadPoolExecutor
        cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
        free: queue.Queue = queue.Queue()
        for i in range(jobs):
            free.put(cpus[-1 - i % len(cpus)] if cpus else None)

        def job(g: list[Row]) -> list[RowResult]:
            cpu = free.get()
            try:
                return fly_group(g, store_root, done, stop.is_set, cpu)
            finally:
                free.put(cpu)
        pool = ThreadPoolExecutor(max_workers=jobs)
        futures = [pool.submit(job, g) for g in order]
        try:
            for f in futures:
                while True:
                    try:
                        results += f.result(timeout=0.5)
                        break
                    except TimeoutError:
                        continue
        except BaseException:
            stop.set()
            for f in futures:
                f.cancel()
            pool.shutdown(wait=True)   # the running campaigns end (interrupted) and close
            raise
        pool.shutdown(wait=True)
    by_id = {r.row.id: r for r in results}
    return [by_id[r.id] for r in rows if r.id in by_id]
