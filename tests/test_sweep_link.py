"""`gcs sweep` flying real campaigns: each point a Dask task whose worker spawns its own plant +
offboard pair in lockstep on free loopback ports.

- a local cluster of 2 workers and of 1 worker give identical metrics for every point and
  iteration; a rerun of the id flies nothing;
- a real cluster started as separate processes (`dask scheduler`, two `dask worker`) on free
  loopback ports runs the same study with the same numbers, and a point that fails in flight
  is recorded with its reason while the study goes on;
- Ctrl-C (SIGINT to `gcs sweep`) leaves the store sound with the unfinished points marked, and
  the next run flies only those.

Tiny studies (2-3 points, 1-2 iterations of a 2 s lemniscate).
"""
from __future__ import annotations

import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs_cli import sweep_store
from gcs_cli.store import Store
from helpers.process import GCS, gcs, sigint_restored
from mavcore.spawn import free_udp_ports

STUDY = """
[study]
id = "{sid}"
[base]
traj = "lemniscate"
set = {{ duration_s = 2 }}
controller = "sm_ailc"
iterations = {iterations}
airframe = "seed000"
scenario = "seed000_lemniscate_feasible"
[grid]
gain.AILC_MU = {values}
"""


def _study(tmp_path: Path, sid: str, values: str = "[10, 50]", iterations: int = 2) -> Path:
    f = tmp_path / f"{sid}.toml"
    f.write_text(STUDY.format(sid=sid, values=values, iterations=iterations))
    return f


def _metrics(store_dir: Path, sid: str) -> list:
    with Store.open(store_dir) as store:
        return [(p.idx, p.status, [(it["k"], it["metrics"]) for it in p.iterations])
                for p in sweep_store.points(store, sid)]


def test_one_worker_and_two_give_identical_metrics_and_a_rerun_flies_nothing(tmp_path):
    store = tmp_path / "store"
    two = gcs("sweep", _study(tmp_path, "two"), "--workers", 2, "--store", store, "--no-plots",
              timeout_s=60)
    assert two.returncode == 0, two.stderr
    assert "2 done, 0 failed" in two.stdout and "2 workers" in two.stderr
    one = gcs("sweep", _study(tmp_path, "one"), "--workers", 1, "--store", store, "--no-plots",
              timeout_s=60)
    assert one.returncode == 0, one.stderr
    a, b = _metrics(store, "two"), _metrics(store, "one")
    assert [p[1] for p in a] == ["done", "done"]
    assert a == b   # every metric of every iteration, bit for bit
    assert a[0][2][0][1]["RMSE_POS"] != a[1][2][0][1]["RMSE_POS"] or \
        a[0][2][1][1]["RMSE_POS"] != a[1][2][1][1]["RMSE_POS"]   # the gain matters
    again = gcs("sweep", _study(tmp_path, "one"), "--store", store, "--no-plots", timeout_s=30)
    assert again.returncode == 0 and "2 of 2 points already in the store, 0 to fly" in \
        again.stderr, again.stderr
    shown = gcs("sweep", "show", "one", "--store", store)
    assert shown.returncode == 0 and "RMSE_POS (k=last)" in shown.stdout


def _start(args: list[str], log: Path) -> subprocess.Popen:
    return subprocess.Popen(args, stdout=open(log, "wb"), stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True)


def _stop(procs) -> None:
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def test_a_real_cluster_of_separate_processes_gives_the_same_numbers(tmp_path):
    dask = shutil.which("dask", path=os.path.dirname(sys.executable)) or "dask"
    port = free_udp_ports(1)[0]   # a free port number (TCP is free there too on loopback, as a rule)
    address = f"tcp://127.0.0.1:{port}"
    procs = [_start([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                     "--no-dashboard"], tmp_path / "scheduler.log")]
    try:
        for i in range(2):
            procs.append(_start([dask, "worker", address, "--nthreads", "1", "--nworkers", "1",
                                 "--name", f"w-{i}", "--no-dashboard", "--host", "127.0.0.1"],
                                tmp_path / f"worker{i}.log"))
        store = tmp_path / "store"
        # a third point whose plant process refuses its scenario file and exits (the GCS
        # does not read a scenario's content: the plant does)
        bad = tmp_path / "bad_scenario.toml"
        bad.write_text('description = "x"\nwindd = 1\n')
        f = _study(tmp_path, "cluster", "[10, 50]", iterations=1)
        f.write_text(f.read_text().replace('scenario = "seed000_lemniscate_feasible"\n', "")
                     + f'scenario = ["seed000_lemniscate_feasible", "{bad}"]\n')
        # a bound against a hang, not a timing check: 9 to 27 s here, and past 90 s once when
        # the suite shared its two cores with a busy loop
        out = gcs("sweep", f, "--scheduler", address, "--store", store, "--no-plots",
                  timeout_s=240)
        logs = "".join((tmp_path / n).read_text(errors="replace")[-1500:]
                       for n in ("scheduler.log", "worker0.log", "worker1.log"))
        assert out.returncode == 1, out.stderr + logs     # a failed point: exit 1
        assert "the cluster at " + address in out.stderr
        got = _metrics(store, "cluster")
        assert [p[1] for p in got] == ["done", "failed", "done", "failed"], got
        with Store.open(store) as s:
            pts = sweep_store.points(s, "cluster")
            assert "unknown key" in pts[1].reason and "could not start" in pts[1].reason
            assert "2 of 4 points failed" in out.stderr
            assert {p.worker.split(" cpu")[0] for p in pts if p.status == "done"}
        local = gcs("sweep", _study(tmp_path, "local", "[10, 50]", iterations=1), "--workers",
                    2, "--store", store, "--no-plots", timeout_s=60)
        assert local.returncode == 0, local.stderr
        assert [p[1:] for p in _metrics(store, "local")] == [got[0][1:], got[2][1:]]
    finally:
        _stop(procs)


def test_ctrl_c_leaves_the_store_sound_and_the_rerun_flies_the_rest(tmp_path):
    store = tmp_path / "store"
    f = _study(tmp_path, "cc", "[10, 20, 30]", iterations=2)
    proc = subprocess.Popen([*GCS, "sweep", str(f), "--workers", "1", "--store", str(store),
                             "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=sigint_restored)
    db = store / "trials.db"
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:   # until the first point is recorded
            if db.exists():
                try:
                    with sqlite3.connect(db, timeout=5) as c:
                        n = c.execute("SELECT COUNT(*) FROM sweep_points WHERE status = 'done'"
                                      ).fetchone()[0]
                except sqlite3.OperationalError:
                    n = 0
                if n >= 1:
                    break
            time.sleep(0.1)
        else:
            pytest.fail("no point recorded within 60 s")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    with Store.open(store) as s:
        assert s._db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        rec = sweep_store.sweep(s, "cc")
        pts = sweep_store.points(s, "cc")
        assert rec.status == "interrupted"
        done = [p.idx for p in pts if p.status == "done"]
        assert done and all(len(p.iterations) == 2 for p in pts if p.status == "done")
        left = [p.idx for p in pts if p.status in ("pending", "interrupted")]
        assert left and sorted(done + left) == [0, 1, 2]
    rerun = gcs("sweep", f, "--workers", 1, "--store", store, "--no-plots", timeout_s=60)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{len(done)} of 3 points already in the store, {len(left)} to fly" in rerun.stderr
    assert [p[1] for p in _metrics(store, "cc")] == ["done"] * 3
