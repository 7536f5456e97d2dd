"""Crash recovery (docs/reliability.md, "Crash recovery"): the plant, the offboard or the GCS
killed at a random point of a campaign, the report of the death, the store, and `gcs trial
resume`, whose finished campaign equals an uninterrupted one.

Real processes throughout (`gcs trial run --spawn` in lockstep at full speed, SIGKILL by pid).
The kill point is drawn from a seeded generator (printed, so a failure can be replayed with
RESUME_SEED=N): after a random number of finished iterations, a random fraction of an
iteration's wall time later. The 2 s bound of the report is a failure bound, not a timing
measurement.
"""
from __future__ import annotations

import math
import os
import random
import signal
import sqlite3
import subprocess
import threading
import time
from pathlib import Path

import pytest

from gcs_cli.campaign import CampaignSpec, _campaign_config
from gcs_cli.store import Store
from helpers.campaign import count_iterations, spawned_pids
from helpers.process import GCS, gcs
from gcs_cli.crash import HEARTBEAT_LOST_S
from mavcore.spawn import start_offboard, stop_process

ITERATIONS = 4
CAMPAIGN = ["trial", "run", "--traj", "lemniscate", "--controller", "sm_ailc", "--airframe",
            "seed000", "--scenario", "seed000_lemniscate_feasible", "--seed", "0",
            "--no-plots", "--iterations", str(ITERATIONS), "--set", "duration_s=3"]
REPORT_BOUND_S = 2.0     # the promise: which process died, within 2 s of its death
RUN_TIMEOUT_S = 60.0
SEED = int(os.environ.get("RESUME_SEED", random.SystemRandom().randrange(10_000)))


def export(store: Path, cid: int = 1) -> dict:
    """The campaign as `gcs trial export --format json` has it (read in this process: opening
    the store marks a campaign of a dead gcs, as the command's open does); NaN as None, so
    that runs compare equal."""
    with Store.open(store, create=False) as s:
        its = s.iterations(cid)
        return {"campaign": {"status": s.campaign(cid).status},
                "iterations": [{"k": it.k, "status": it.status, "reason": it.reason,
                                "metrics": {n: None if math.isnan(v) else v
                                            for n, v in it.metrics.items()}} for it in its]}


def results(doc: dict) -> list:
    """(k, status, metrics) of every iteration: what an uninterrupted campaign is compared by,
    as tests/test_gcs_campaign.py's determinism test compares two campaigns."""
    return [(it["k"], it["status"], it["metrics"]) for it in doc["iterations"]]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> list:
    store = tmp_path_factory.mktemp("whole") / "store"
    out = gcs(*CAMPAIGN, "--spawn", "--store", store, timeout_s=RUN_TIMEOUT_S)
    assert out.returncode == 0, out.stdout + out.stderr
    got = results(export(store))
    assert [k for k, _, _ in got] == list(range(ITERATIONS))
    return got


class Campaign:
    """A `gcs trial run` process whose stderr is read line by line as it comes, each line with
    the wall time it arrived."""

    def __init__(self, store: Path, *how: str):
        self.store = store
        self.proc = subprocess.Popen([*GCS, *CAMPAIGN, *(how or ("--spawn",)), "--store",
                                      str(store)],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     text=True)
        self.lines: list[tuple[float, str]] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stderr:
            self.lines.append((time.monotonic(), line.rstrip("\n")))

    def wait_done(self, n: int) -> None:
        """Until n iterations are committed (a failure if the campaign ends first)."""
        db = self.store / "trials.db"
        deadline = time.monotonic() + RUN_TIMEOUT_S
        while count_iterations(db, "done") < n:
            assert self.proc.poll() is None, f"the campaign ended before k = {n - 1} was " \
                f"done:\n" + self.text()
            assert time.monotonic() < deadline, "no progress:\n" + self.text()
            time.sleep(0.005)

    def finish(self) -> int:
        try:
            code = self.proc.wait(RUN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            pytest.fail("the campaign did not end after the kill:\n" + self.text())
        self._reader.join(5.0)
        return code

    def text(self) -> str:
        return "\n".join(line for _, line in self.lines)


def kill_point(rng: random.Random) -> tuple[int, float]:
    """After how many finished iterations (1 .. N-2, so one is left to resume) and how long
    after that (s of wall time: up to about half an iteration at full speed)."""
    return rng.randint(1, ITERATIONS - 2), rng.uniform(0.0, 0.08)


def to_kill_point(tmp_path: Path, tag: str, *how: str) -> Campaign:
    """A campaign (in tmp_path/store) followed to a kill point drawn for tag, said with the
    seed that replays it; its .after: the iterations finished before it."""
    after, delay = kill_point(random.Random(f"{SEED}-{tag}"))
    print(f"RESUME_SEED={SEED}: {tag} killed {delay:.3f} s after k = {after - 1} was done")
    run = Campaign(tmp_path / "store", *how)
    run.wait_done(after)
    time.sleep(delay)
    run.after = after
    return run


def finished_part(doc: dict, after: int) -> int:
    """How many iterations are done: k = 0 .. n-1, every one finished before the kill."""
    done = [it["k"] for it in doc["iterations"] if it["status"] == "done"]
    assert done == list(range(len(done))) and len(done) >= after, doc["iterations"]
    return len(done)


def _process(store: Path, name: str) -> int:
    module = {"sitl-plant": "sitl_plant.cli", "offboard": "offboard.cli"}[name]
    pids = [p for p in spawned_pids(store)
            if module in Path(f"/proc/{p}/cmdline").read_bytes().decode(errors="replace")]
    assert len(pids) == 1, (name, pids)
    return pids[0]


def resume_and_compare(store: Path, uninterrupted: list, first_k: int, *how: str) -> None:
    out = gcs("trial", "resume", 1, *how, "--store", store, "--no-plots",
              timeout_s=RUN_TIMEOUT_S)
    assert out.returncode == 0, out.stdout + out.stderr
    assert f"at k = {first_k} of {ITERATIONS}" in out.stdout, out.stdout
    doc = export(store)
    assert doc["campaign"]["status"] == "done"
    assert results(doc) == uninterrupted     # metrics identical: the memory came back exactly


@pytest.mark.parametrize("victim", ["sitl-plant", "offboard"])
def test_a_killed_process_is_reported_and_the_campaign_resumes(victim, uninterrupted,
                                                                tmp_path):
    run = to_kill_point(tmp_path, victim)
    store = run.store
    pid = _process(store, victim)
    os.kill(pid, signal.SIGKILL)
    killed = time.monotonic()
    code = run.finish()
    said = [(t, line) for t, line in run.lines
            if f"{victim} (pid {pid}) died: killed by SIGKILL" in line]
    assert said, run.text()
    assert said[0][0] - killed < REPORT_BOUND_S, run.text()
    assert "its last lines:" in said[0][1] and "    | " in run.text()   # its log's tail
    assert code == 1 and "`gcs trial resume 1 --spawn`" in run.lines[-1][1], run.text()
    doc = export(store)
    aborted = [it for it in doc["iterations"] if it["status"] == "aborted"]
    assert len(aborted) == 1 and victim in aborted[0]["reason"], doc["iterations"]
    assert doc["campaign"]["status"] == "aborted"
    done = finished_part(doc, run.after)
    assert aborted[0]["k"] == done     # the one that flew when it died
    resume_and_compare(store, uninterrupted, done)


def test_a_killed_gcs_leaves_a_sound_store_and_the_campaign_resumes(uninterrupted, tmp_path):
    run = to_kill_point(tmp_path, "gcs")
    store = run.store
    children = spawned_pids(store)
    run.proc.send_signal(signal.SIGKILL)
    assert run.finish() == -signal.SIGKILL, run.text()
    with sqlite3.connect(f"file:{store / 'trials.db'}?mode=ro", uri=True) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    for pid in children:     # they stop with their parent (mavcore.spawn: PR_SET_PDEATHSIG)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and Path(f"/proc/{pid}").exists() and \
                Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
            time.sleep(0.05)
    doc = export(store)      # the store's open marks the campaign of the dead gcs
    assert doc["campaign"]["status"] == "interrupted"
    resume_and_compare(store, uninterrupted, finished_part(doc, run.after))


def test_resume_with_connect_refuses_a_plant_flying_other_settings(sitl_plant, tmp_path):
    """The running plant (x500, calm) is not what the campaign flew (seed000, seed 000's
    scenario): exit 2 before anything moves, the campaign left as it was."""
    spec = CampaignSpec(traj="lemniscate", controller="sm_ailc", iterations=3,
                        scenario="seed000_lemniscate_feasible", seed=0, airframe="seed000")
    with Store.open(tmp_path) as store:
        cid = store.create_campaign(_campaign_config(spec, spawn=False))
        store.finish_campaign(cid, "aborted", 1.0, 0.0)
    out = gcs("trial", "resume", cid, "--connect", sitl_plant.gcs_url, "--store", tmp_path,
              "--no-plots")
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert out.returncode == 2 and len(lines) == 1, out.stdout + out.stderr
    assert "--airframe seed000" in lines[0] and "the running plant flies" in lines[0], lines
    with Store.open(tmp_path) as store:
        assert store.campaign(cid).status == "aborted"


def test_with_connect_a_dead_offboard_is_reported_and_a_restarted_one_resumes(
        sitl_plant_factory, uninterrupted, tmp_path):
    """A user's own pair (--connect): the GCS cannot poll a process it did not start, so the
    offboard's death is seen as its silence (HEARTBEAT_LOST_S); restarted with the same
    --memory file, which it saved after each iteration it finished, it resumes the campaign to
    the uninterrupted one's numbers."""
    plant = sitl_plant_factory(airframe="seed000", scenario="seed000_lemniscate_feasible",
                               seed=0, speed_factor="max")
    memory = tmp_path / "learner.json"
    offboard_args = ["--airframe", "seed000", "--lockstep", "--memory", str(memory)]
    off = start_offboard(tmp_path / "first", plant, offboard_args)
    try:
        run = to_kill_point(tmp_path, "connected offboard", "--connect", plant.gcs_url)
        off.process.kill()
        killed = time.monotonic()
        code = run.finish()
    finally:
        stop_process(off.process)
    said = [t for t, line in run.lines if "offboard (compid 191) died: nothing heard" in line]
    assert said and said[0] - killed < HEARTBEAT_LOST_S + REPORT_BOUND_S, run.text()
    assert code == 1 and "`gcs trial resume 1 --connect" in run.lines[-1][1], run.text()
    doc = export(run.store)
    assert doc["campaign"]["status"] == "aborted"
    # restarted without its memory file: refused before anything moves, with the fix
    off = start_offboard(tmp_path / "amnesic", plant, offboard_args[:-2])
    try:
        out = gcs("trial", "resume", 1, "--connect", plant.gcs_url, "--store", run.store,
                  "--no-plots", timeout_s=RUN_TIMEOUT_S)
    finally:
        stop_process(off.process)
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert out.returncode == 2 and len(lines) == 1, out.stdout + out.stderr
    assert "learner memory holds 0 iterations" in lines[0] and "--memory" in lines[0], lines
    assert export(run.store) == doc
    off = start_offboard(tmp_path / "again", plant, offboard_args)
    try:
        resume_and_compare(run.store, uninterrupted, finished_part(doc, run.after),
                           "--connect", plant.gcs_url)
    finally:
        stop_process(off.process)


def test_a_dead_processs_status_and_last_lines(tmp_path):
    """mavcore.spawn's report of a dead process: its returncode or signal for a person, and the
    last lines of a long log through the bounded ring (blank lines skipped)."""
    from mavcore.spawn import LAST_LINES, exit_status, last_lines
    assert exit_status(-signal.SIGKILL) == "killed by SIGKILL"
    assert exit_status(-signal.SIGSEGV) == "killed by SIGSEGV"
    assert exit_status(3) == "exit code 3" and exit_status(0) == "exit code 0"
    log = tmp_path / "x.log"
    log.write_text("".join(f"line {i}\n\n" for i in range(5000)))
    assert last_lines(log) == [f"line {i}" for i in range(5000 - LAST_LINES, 5000)]
    assert last_lines(tmp_path / "missing.log") == []
