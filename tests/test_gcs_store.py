"""The ground station's trial store (gcs_cli/store.py) and tlogs (gcs_cli/tlog.py): real SQLite
and real files in tmp dirs, a real process killed with SIGKILL mid-iteration, tlogs read back
with pymavlink and with the real mavlogdump.py.

The campaigns are those of tests/helpers/store.py (build_campaign).
"""
from __future__ import annotations

import math
import os
import shutil
import signal
import re
import sqlite3
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import pytest

from gcs_cli.connection import GcsError, mavutil
from gcs_cli.store import SCHEMA_VERSION, Store, StoreError
from gcs_cli.tlog import TlogWriter, read_tlog
from helpers.store import REPO, RATE_HZ, T0_UNIX_S, build_campaign, config, write_iteration_tlog
from mavcore.model.trajectories import make_trajectory


def test_round_trip(tmp_path):
    with Store.open(tmp_path / "s") as store:
        cid = build_campaign(store, iterations=2)
    with Store.open(tmp_path / "s", create=False) as store:
        (c,) = store.campaigns()
        assert (c.id, c.status, c.controller, c.seed, c.wall_s, c.sim_s) == \
            (cid, "done", "sm_ailc", 7, 12.5, 80.0)
        assert c.trajectory_kind == "lemniscate" and c.trajectory_spec["params"]["duration_s"] == 4
        assert c.gains == {"SMC_LAM_POS": 2.0} and c.config["lockstep"] is True
        its = store.iterations(cid)
        assert [(i.k, i.status) for i in its] == [(0, "done"), (1, "done")]
        assert its[1].metrics["ITER"] == 1.0 and math.isnan(its[0].metrics["T_SETTLE"])
        assert its[0].metrics["RMSE_POS"] > its[1].metrics["RMSE_POS"] > 0
        assert its[0].tlog_path == (tmp_path / "s" / "tlogs" / str(cid) / "iter_0.tlog").absolute()
        assert its[0].tlog_path.is_file() and its[0].learner_path.is_file()
        db = sqlite3.connect(tmp_path / "s" / "trials.db")
        assert db.execute("SELECT tlog_path FROM iterations WHERE k = 0").fetchone()[0] == \
            f"tlogs/{cid}/iter_0.tlog"   # relative: the store can be moved
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert db.execute("SELECT version FROM schema_version").fetchall() == [(SCHEMA_VERSION,)]


def test_state_errors(tmp_path):
    with pytest.raises(StoreError, match="no trial store at .*gcs trial run"):
        Store.open(tmp_path / "absent", create=False)
    with Store.open(tmp_path) as store:
        with pytest.raises(StoreError, match="no campaign 9 .*gcs trial list"):
            store.campaign(9)
        cid = store.create_campaign(config())
        iid = store.begin_iteration(cid, 0, 1.0)
        with pytest.raises(StoreError, match="already has iteration k=0 \\(running\\)"):
            store.begin_iteration(cid, 0, 2.0)
        store.fail_iteration(iid, "telemetry lost")
        with pytest.raises(StoreError, match="already failed"):
            store.finish_iteration(iid, {}, None, None, 3.0)
        retry = store.begin_iteration(cid, 0, 5.0)   # a failed k may be flown again
        store.finish_iteration(retry, {"RMSE_POS": 0.1}, None, None, 9.0)
        (it,) = store.iterations(cid)
        assert (it.id, it.status, it.sim_start_s, it.reason, it.tlog_path) == \
            (retry, "done", 5.0, None, None)
        store.begin_iteration(cid, 1, 10.0)
        store.finish_campaign(cid, "failed", 1.0, 2.0)
        its = store.iterations(cid)
        assert its[1].status == "interrupted" and "campaign ended (failed)" in its[1].reason
        with pytest.raises(StoreError, match="use one of done, failed, interrupted"):
            store.finish_campaign(cid, "running", 0, 0)
    with pytest.raises(GcsError):   # StoreError is a GcsError: the CLI prints it as one line
        Store.open(tmp_path / "absent", create=False)


def test_iterations_reference_the_vehicles_flight_log(tmp_path):
    """A spawned plant's .ulg inside the store (kept relative, so the store can be moved) or a
    connected vehicle's file as an mftp:// URI, read back as such."""
    root = tmp_path / "s"
    uri = "mftp://[;comp=1]/log/2026-12-17/08_15_02.ulg"
    with Store.open(root) as store:
        cid = store.create_campaign(config(iterations=3))
        ulg = root / "logs" / "x" / "plant0-1.root" / "log" / "2026-12-17" / "08_15_02.ulg"
        for k, ref in enumerate((ulg, uri, None)):
            iid = store.begin_iteration(cid, k, 10.0 * k)
            store.finish_iteration(iid, {}, None, None, 10.0 * k + 4, ulog_path=ref)
    shutil.move(root, tmp_path / "moved")
    with Store.open(tmp_path / "moved", create=False) as store:
        its = store.iterations(cid)
        assert its[0].ulog_path == (tmp_path / "moved" / ulg.relative_to(root)).absolute()
        assert its[1].ulog_path == uri and its[2].ulog_path is None


def test_a_version_2_store_is_migrated_in_place(tmp_path):
    """Before the flight-log column: the column is added (NULL in the rows already there), the
    rows and their files stay, the version becomes the current one."""
    with Store.open(tmp_path) as store:
        cid = build_campaign(store, iterations=1)
    db = sqlite3.connect(tmp_path / "trials.db")
    db.execute("ALTER TABLE iterations DROP COLUMN ulog_path")
    db.execute("UPDATE schema_version SET version = 2")
    db.commit()
    db.close()
    with Store.open(tmp_path) as store:
        assert store._db.execute("SELECT version FROM schema_version").fetchall() == \
            [(SCHEMA_VERSION,)]
        (it,) = store.iterations(cid)
        assert it.ulog_path is None and it.tlog_path.is_file() and it.metrics["RMSE_POS"] > 0
        iid = store.begin_iteration(cid, 1, 30.0)
        store.finish_iteration(iid, {}, None, None, 34.0, ulog_path="mftp://[;comp=1]/log/a.ulg")
        assert store.iterations(cid)[1].ulog_path == "mftp://[;comp=1]/log/a.ulg"


def _as_version_3(db_path) -> None:
    """Make the store's tables those of version 3: no status 'aborted' in their CHECKs (as
    SQLite would have stored the old statements)."""
    db = sqlite3.connect(db_path)
    rows = db.execute("SELECT name, sql FROM sqlite_master WHERE name IN "
                      "('campaigns', 'iterations')").fetchall()
    db.execute("PRAGMA writable_schema=ON")
    for name, sql in rows:
        old = re.sub(r",\s*'aborted'\)", ")", sql)
        assert old != sql and "'aborted'" not in old
        db.execute("UPDATE sqlite_master SET sql = ? WHERE name = ?", (old, name))
    db.execute("PRAGMA writable_schema=OFF")
    db.execute("UPDATE schema_version SET version = 3")
    db.commit()
    db.close()


def test_a_version_3_store_is_migrated_in_place(tmp_path):
    """Before the status 'aborted': campaigns and iterations are rebuilt with it allowed, every
    row, metric and file kept (no metric cascades away with the old table), the version
    becomes the current one, and an aborted iteration can then be written."""
    with Store.open(tmp_path) as store:
        cid = build_campaign(store, iterations=2)
        before = store.iterations(cid)
    _as_version_3(tmp_path / "trials.db")
    with sqlite3.connect(tmp_path / "trials.db") as db:   # the old CHECK holds
        with pytest.raises(sqlite3.IntegrityError):
            db.execute("UPDATE iterations SET status = 'aborted'")
    with Store.open(tmp_path) as store:
        assert store._db.execute("SELECT version FROM schema_version").fetchall() == \
            [(SCHEMA_VERSION,)]
        assert store._db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        assert store._db.execute("PRAGMA foreign_key_check").fetchall() == []
        assert store._db.execute("PRAGMA foreign_keys").fetchone()[0] == 1
        assert store.iterations(cid) == before and before[1].metrics["RMSE_POS"] > 0
        iid = store.begin_iteration(cid, 2, 50.0)
        store.fail_iteration(iid, "offboard (pid 1) died: killed by SIGKILL", status="aborted")
        store.finish_campaign(cid, "aborted", 1.0, 8.0)
        assert store.campaign(cid).status == "aborted"
        assert store.iterations(cid)[2].status == "aborted"
    with Store.open(tmp_path) as store:   # opened again: nothing to migrate, nothing lost
        assert [it.status for it in store.iterations(cid)] == ["done", "done", "aborted"]


def test_other_schema_version_is_refused(tmp_path):
    Store.open(tmp_path).close()
    db = sqlite3.connect(tmp_path / "trials.db")
    db.execute("UPDATE schema_version SET version = 99")
    db.commit()
    db.close()
    with pytest.raises(StoreError, match="schema version 99"):
        Store.open(tmp_path)


_CHILD = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, {repo!r})
    from gcs_cli.store import Store
    from helpers.store import config
    store = Store.open({root!r})
    cid = store.create_campaign(config(iterations=5))
    for k in range(3):
        iid = store.begin_iteration(cid, k, 10.0 * k)
        store.finish_iteration(iid, {{"RMSE_POS": 0.1 / (k + 1), "ITER": k}}, None, None,
                               10.0 * k + 4)
    store.begin_iteration(cid, 3, 30.0)
    print(cid, flush=True)
    time.sleep(60)
""")


def test_sigkill_mid_iteration_keeps_finished_iterations(tmp_path):
    root = tmp_path / "store"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(REPO / "tests")])}
    child = subprocess.Popen([sys.executable, "-c", _CHILD.format(repo=str(REPO), root=str(root))],
                             stdout=subprocess.PIPE, text=True, env=env)
    try:
        cid = int(child.stdout.readline())
        # a reader while the writer lives: the campaign is running, not taken for dead
        with Store.open(root, create=False) as reader:
            assert reader.campaign(cid).status == "running"
            assert [i.status for i in reader.iterations(cid)] == ["done"] * 3 + ["running"]
        child.send_signal(signal.SIGKILL)
    finally:
        child.kill()
        child.wait(10)
        child.stdout.close()
    assert child.returncode == -signal.SIGKILL
    db = sqlite3.connect(root / "trials.db")
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    db.close()
    with Store.open(root) as store:
        c = store.campaign(cid)
        its = store.iterations(cid)
    assert c.status == "interrupted" and c.pid == child.pid
    assert [(i.k, i.status) for i in its] == [(0, "done"), (1, "done"), (2, "done"),
                                              (3, "interrupted")]
    assert [i.metrics for i in its[:3]] == [{"RMSE_POS": 0.1 / (k + 1), "ITER": float(k)}
                                            for k in range(3)]
    assert its[3].reason == f"process {child.pid} ended during the iteration"
    assert its[3].metrics == {} and its[3].finished_utc is not None


def test_recovery_leaves_live_and_other_hosts_alone(tmp_path):
    with Store.open(tmp_path) as store:
        store.create_campaign(config(name="mine"))
        other = store.create_campaign(config(name="other host"))
        dead = store.create_campaign(config(name="dead"))
        store.begin_iteration(dead, 0, 0.0)
    db = sqlite3.connect(tmp_path / "trials.db")
    db.execute("UPDATE campaigns SET host = 'elsewhere', pid = 1 WHERE id = ?", (other,))
    # a pid that cannot be alive: above the kernel's pid_max
    db.execute("UPDATE campaigns SET pid = 2147483647 WHERE id = ?", (dead,))
    db.commit()
    db.close()
    with Store.open(tmp_path) as store:
        status = {c.name: c.status for c in store.campaigns()}
        assert status == {"mine": "running", "other host": "running", "dead": "interrupted"}
        assert store.iterations(dead)[0].reason == "process 2147483647 ended during the iteration"
        assert store.recover() == []


def _lemniscate_tlog(tmp_path) -> tuple[Path, int]:
    traj = make_trajectory("lemniscate", {"duration_s": 2.0})
    path = tmp_path / "t.tlog"
    write_iteration_tlog(path, traj, sim_start_s=3.0, error_m=0.1)
    return path, int((traj.duration_s + 2.0) * RATE_HZ) + 1


def test_tlog_round_trip_with_mavutil(tmp_path):
    path, n = _lemniscate_tlog(tmp_path)
    msgs = read_tlog(path, "LOCAL_POSITION_NED")
    assert len(msgs) == n
    assert [m.msg.time_boot_ms for m in msgs[:3]] == [2000, 2020, 2040]
    assert msgs[0].t_unix_s == pytest.approx(T0_UNIX_S + 2.0, abs=1e-5)
    assert msgs[0].msg.get_srcSystem() == 1 and msgs[0].msg.get_srcComponent() == 1
    # lemniscate start (x, y, z) = (0, 4, 0) z up at 2 m: NED (0, -4, -2) at t = 0
    at0 = next(m.msg for m in msgs if m.msg.time_boot_ms == 3000)
    assert (at0.x, at0.y, at0.z) == pytest.approx((0.0, -4.0 + 0.1, -2.0 + 0.05), abs=1e-5)
    everything = read_tlog(path)
    assert {m.msg.get_type() for m in everything} == {"LOCAL_POSITION_NED", "HEARTBEAT"}
    (tmp_path / "empty.tlog").write_bytes(b"")
    assert read_tlog(tmp_path / "empty.tlog") == []
    with pytest.raises(GcsError, match="not found"):
        read_tlog(tmp_path / "gone.tlog")


def test_tlog_writer_needs_packed_messages_or_a_packer(tmp_path):
    mav = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    msg = mav.heartbeat_encode(2, 12, 0, 0, 4)
    with TlogWriter(tmp_path / "a.tlog") as w:
        with pytest.raises(ValueError, match="never packed"):
            w.write(msg)
        frame = msg.pack(mav)
        w.write(frame, t_unix_s=T0_UNIX_S)     # raw bytes
        w.write(msg, t_unix_s=T0_UNIX_S + 1)   # packed now: its buffer is kept
    data = (tmp_path / "a.tlog").read_bytes()
    assert data == (int(T0_UNIX_S * 1e6).to_bytes(8, "big") + bytes(frame)
                    + int((T0_UNIX_S + 1) * 1e6).to_bytes(8, "big") + bytes(frame))


def _mavlogdump() -> str:
    found = shutil.which("mavlogdump.py") or os.path.join(sysconfig.get_path("scripts"),
                                                          "mavlogdump.py")
    if not os.path.isfile(found):
        pytest.fail("mavlogdump.py not found: install pymavlink into this interpreter's venv")
    return found


def test_tlog_read_by_mavlogdump(tmp_path):
    path, n = _lemniscate_tlog(tmp_path)
    out = subprocess.run([sys.executable, _mavlogdump(), "--types", "LOCAL_POSITION_NED",
                          str(path)], capture_output=True, text=True, timeout=60, check=True)
    lines = [ln for ln in out.stdout.splitlines() if "LOCAL_POSITION_NED" in ln]
    assert len(lines) == n
    assert "time_boot_ms : 2000," in lines[0] and "time_boot_ms : 3000," in lines[50]
    assert "y : -3.9" in lines[50]


def test_trajectory_parameters_are_typed_written_and_read(tmp_path):
    """Stores recorded `--set radius_m=1.5` as the string "1.5": a campaign is written with
    the fields' types, and an older store's strings read back typed without a rewrite."""
    import dataclasses
    import json
    traj = make_trajectory("circle", {"radius_m": 1.5})
    cfg = dataclasses.replace(config(), trajectory_spec=traj.to_spec(),
                              config={"traj": "circle", "traj_set": {"radius_m": "1.5"}})
    with Store.open(tmp_path / "s") as store:
        new = store.create_campaign(cfg)
        old = store.create_campaign(cfg)
    db = sqlite3.connect(tmp_path / "s" / "trials.db")
    stored = json.loads(db.execute("SELECT config_json FROM campaigns WHERE id = ?",
                                   (new,)).fetchone()[0])
    assert stored["traj_set"] == {"radius_m": 1.5}          # written typed
    legacy = {"traj": "circle", "traj_set": {"radius_m": "1.5", "heading": "tangent"}}
    spec = {"kind": "circle", "params": {**traj.to_spec()["params"], "period_s": "5"}}
    with db:   # as a store of the earlier version holds it
        db.execute("UPDATE campaigns SET config_json = ?, trajectory_json = ? WHERE id = ?",
                   (json.dumps(legacy), json.dumps(spec), old))
    db.close()
    with Store.open(tmp_path / "s") as store:
        c = store.campaign(old)
        assert c.config["traj_set"] == {"radius_m": 1.5, "heading": "tangent"}
        assert c.trajectory_spec["params"]["period_s"] == 5.0
        assert c.config["traj"] == "circle"
    db = sqlite3.connect(tmp_path / "s" / "trials.db")   # read typed, not rewritten
    assert json.loads(db.execute("SELECT config_json FROM campaigns WHERE id = ?",
                                 (old,)).fetchone()[0]) == legacy
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def test_a_kind_this_version_does_not_know_reads_as_stored(tmp_path):
    import dataclasses
    cfg = dataclasses.replace(config(), trajectory_spec={"kind": "spiral", "params": {"r": "2"}},
                              config={"traj_set": {"r": "2"}})
    with Store.open(tmp_path / "s") as store:
        c = store.campaign(store.create_campaign(cfg))
    assert c.trajectory_spec["params"] == {"r": "2"} and c.config["traj_set"] == {"r": "2"}
