"""Acceptance: the `gcs` CLI's campaign commands as a user runs them (subprocesses, --spawn in
lockstep on free loopback ports), the trial store they leave, and readable failures.

Checked against docs/protocol.md (results of an iteration), gcs_cli/store.py's layout and
recovery contract (WAL, SIGKILL leaves committed iterations intact, interrupted marked on open),
gcs_cli/tlog.py (tlogs readable by pymavlink's own mavlogdump.py) and gcs_cli/cli.py ("every
failure is one readable line naming the fix, and a non-zero exit").
"""
from __future__ import annotations

import io
import os
import re
import signal
import sqlite3
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

import pytest

from helpers.campaign import (CAMPAIGN, campaign_id, count_iterations, demo_gains, export,
                              spawned_pids)
from helpers.process import GCS, gcs, run_client
from gcs_cli.store import pid_alive
from mavcore.spawn import free_udp_ports

CHILD_GRACE_S = 5.0      # plant/offboard of a killed gcs: telemetry timeouts are ~1 s


def rmse_by_k(doc: dict) -> dict[int, float]:
    return {it["k"]: it["metrics"]["RMSE_POS"] for it in doc["iterations"]
            if it["status"] == "done"}


def mavlogdump() -> Path:
    for d in (Path(sys.executable).parent, Path(sysconfig.get_path("scripts"))):
        if (d / "mavlogdump.py").is_file():
            return d / "mavlogdump.py"
    pytest.fail("pymavlink's mavlogdump.py is not installed next to this python")


# ---- a campaign end to end -----------------------------------------------------------------
@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """3 iterations of `gcs trial run` with the demo's gains: (store, id, its output, export)."""
    store = tmp_path_factory.mktemp("campaign") / "store"
    t0 = time.monotonic()
    out = run_client([*GCS, *CAMPAIGN, "--iterations", "3", *demo_gains(), "--store",
                      str(store)], 60.0)
    wall_s = time.monotonic() - t0
    assert out.returncode == 0, out.stdout + out.stderr
    cid = campaign_id(out.stdout)
    print(f"gcs trial run, 3 iterations: {wall_s:.1f} s wall")
    return store, cid, out, export(store, cid)


def test_trial_run_prints_the_table_and_learns(campaign, record_property):
    _, cid, out, doc = campaign
    assert "Traceback" not in out.stderr
    assert re.search(r"^k\s+rmse m\s+att rad\s+max m", out.stdout, re.M), out.stdout
    assert len(re.findall(r"^\s*[012]\s+\d+\.\d{3}\s", out.stdout, re.M)) == 3, out.stdout
    rmse = rmse_by_k(doc)
    record_property("rmse_m", rmse)
    print("gcs trial run RMSE per iteration (m):", rmse)
    assert sorted(rmse) == [0, 1, 2] and rmse[2] < rmse[0], rmse
    assert doc["campaign"]["status"] == "done" and doc["campaign"]["controller"] == "sm_ailc"
    for it in doc["iterations"]:   # T_RUN0 and DUR place the run in sim time
        assert it["sim_start_s"] > 0 and it["sim_end_s"] == pytest.approx(
            it["sim_start_s"] + it["metrics"]["DUR"], abs=1e-3), it


def test_trial_show_and_list_read_it_back(campaign):
    store, cid, _, doc = campaign
    show = gcs("trial", "show", cid, "--store", store)
    assert show.returncode == 0, show.stderr
    assert f"campaign #{cid}" in show.stdout and "3 done of 3 planned" in show.stdout
    for it in doc["iterations"]:   # fixed decimals per metric: RMSE in mm
        assert f"{it['metrics']['RMSE_POS']:.3f}" in show.stdout
    listing = gcs("trial", "list", "--store", store)
    assert listing.returncode == 0, listing.stderr
    assert re.search(rf"^\s*{cid}\s.*sm_ailc.*3/3", listing.stdout, re.M), listing.stdout


def test_progress_uses_the_tables_k_and_no_percent_lines_off_a_terminal(campaign):
    """One numbering (k = 0 .. N-1, the tables'), and off a terminal only the result lines: no
    '0 %' line before each result (gcs_cli/campaign.py Progress)."""
    err = campaign[2].stderr
    lines = [ln.strip() for ln in err.splitlines() if ln.strip().startswith("k = ")]
    assert [ln.split(":")[0] for ln in lines] == ["k = 0 (1/3)", "k = 1 (2/3)", "k = 2 (3/3)"], err
    assert all("RMSE" in ln for ln in lines) and "%" not in err and "iteration" not in err, err


def test_every_tlog_reads_with_mavlogdump(campaign):
    script = mavlogdump()
    for it in campaign[3]["iterations"]:
        tlog = Path(it["tlog_path"])
        assert tlog.is_file() and Path(it["learner_path"]).is_file(), it
        dump = run_client([sys.executable, str(script), "--types", "LOCAL_POSITION_NED",
                           str(tlog)], 30.0)
        assert dump.returncode == 0, dump.stderr
        lines = [ln for ln in dump.stdout.splitlines() if "LOCAL_POSITION_NED" in ln]
        # 50 Hz asked for in sim time over a 10 s run (plus the reset and the final hold)
        assert len(lines) >= 400, (tlog, len(lines))


def test_every_iteration_references_the_vehicles_ulog(campaign):
    """One armed flight, one .ulg (docs/logs.md): every iteration names the spawned plant's log,
    inside the store; pyulog reads it (the plant closed it when it was stopped) and its sim
    time covers each iteration's run; `gcs trial show` names it."""
    from pyulog import ULog
    store, cid, _, doc = campaign
    paths = {it["ulog_path"] for it in doc["iterations"]}
    assert len(paths) == 1, paths
    ulg = Path(paths.pop())
    assert ulg.suffix == ".ulg" and ulg.is_file() and store.absolute() in ulg.parents, ulg
    log = ULog(str(ulg), ["vehicle_local_position"])
    stamps = log.get_dataset("vehicle_local_position").data["timestamp"]
    for it in doc["iterations"]:
        assert stamps[0] <= it["sim_start_s"] * 1e6 and it["sim_end_s"] * 1e6 <= stamps[-1], it
    show = gcs("trial", "show", cid, "--store", store)
    assert show.returncode == 0, show.stderr
    assert f"ulog {ulg} (t = " in show.stdout and "(missing)" not in show.stdout, show.stdout


def test_campaign_records_its_sim_time(campaign):
    doc = campaign[3]
    assert doc["campaign"]["wall_s"] > 0
    assert doc["campaign"]["sim_s"] == pytest.approx(
        sum(it["metrics"]["DUR"] for it in doc["iterations"]), rel=0.5)


def test_trial_run_default_gains_learn(tmp_path):
    store = tmp_path / "store"
    out = gcs(*CAMPAIGN, "--iterations", 3, "--store", store)
    assert out.returncode == 0, out.stdout + out.stderr
    rmse = rmse_by_k(export(store, campaign_id(out.stdout)))
    print("default gains RMSE per iteration (m):", rmse)
    assert rmse[2] < rmse[0], rmse


# ---- a campaign killed mid-iteration -------------------------------------------------------
@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    """A `gcs trial run` SIGKILLed while iteration >= 1 runs: (store, children alive after the
    grace period, their pids). Leftover children are killed by pid afterwards."""
    store = tmp_path_factory.mktemp("killed") / "store"
    db = store / "trials.db"
    proc = subprocess.Popen([*GCS, *CAMPAIGN, "--iterations", "8", *demo_gains(), "--store",
                             str(store)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and proc.poll() is None and not (
            count_iterations(db, "done") >= 1 and count_iterations(db, "running") == 1):
        time.sleep(0.02)
    children = spawned_pids(store)
    proc.send_signal(signal.SIGKILL)
    output = proc.communicate(timeout=10)[0].decode(errors="replace")
    assert proc.returncode == -signal.SIGKILL, f"gcs ended before the kill:\n{output}"
    assert len(children) == 2, children          # sitl-plant and offboard
    deadline = time.monotonic() + CHILD_GRACE_S
    while time.monotonic() < deadline and any(pid_alive(p) for p in children):
        time.sleep(0.2)
    alive = [p for p in children if pid_alive(p)]
    yield store, alive, children
    for pid in alive:
        os.kill(pid, signal.SIGKILL)


def test_killed_campaign_leaves_a_sound_store(killed):
    store, _, _ = killed
    with sqlite3.connect(f"file:{store / 'trials.db'}?mode=ro", uri=True) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    show = gcs("trial", "show", 1, "--store", store)       # reopens the store: recovery
    assert show.returncode == 0, show.stderr
    assert "interrupted" in show.stdout.splitlines()[1], show.stdout
    doc = export(store, 1)
    its = doc["iterations"]
    done = [it for it in its if it["status"] == "done"]
    assert done and [it["k"] for it in done] == list(range(len(done))), its
    for it in done:
        assert set(it["metrics"]) >= {"RMSE_POS", "EMAX_POS", "ISE", "DUR"}, it
        assert it["metrics"]["DUR"] > 9.9 and Path(it["tlog_path"]).is_file()
    stopped = [it for it in its if it["status"] != "done"]
    assert len(stopped) == 1 and stopped[0]["status"] == "interrupted", its
    assert stopped[0]["k"] == len(done) and "ended" in stopped[0]["reason"], stopped
    assert doc["campaign"]["status"] == "interrupted"


def test_killed_campaign_children_exit(killed):
    _, alive, children = killed
    assert not alive, f"still running {CHILD_GRACE_S:g} s after the kill: {alive} of {children}"


# ---- wrong input: one readable line, non-zero exit, no traceback ---------------------------
def _one_line_failure(out: subprocess.CompletedProcess, *words: str) -> str:
    assert out.returncode != 0, out.stdout
    assert "Traceback" not in out.stderr, out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, out.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_on_a_terminal_is_one_line_that_moves():
    """On a terminal each iteration is one line, rewritten in place as it flies (carriage
    returns, no newline until its result), then its result over it."""
    from gcs_cli.trial_client import Progress
    term = _Terminal()
    progress = Progress(8, out=term)
    for percent in (0, 40, 95):
        progress.update(0, percent)
    progress.done(0, "RMSE 0.1 m")
    text = term.getvalue()
    assert text.count("\n") == 1 and text.endswith("\n")
    frames = text.rstrip("\n").split("\r")[1:]
    assert [f.split("]")[-1].strip() for f in frames[:3]] == ["0 %", "40 %", "95 %"]
    assert frames[0].startswith("  k = 0 (1/8) [....") and "########" in frames[1]
    assert frames[3].rstrip() == "  k = 0 (1/8): RMSE 0.1 m"
    assert len(frames[3]) >= len(frames[2])     # blanks what is left of the progress line


def test_infeasible_reference_is_refused_before_anything_starts(tmp_path):
    """The planner's verdict (`gcs plan`) before the flight: refused with its reason and
    nothing spawned; --fly-infeasible flies it with a warning kept in the campaign's note. The
    store records the --set values typed."""
    store = tmp_path / "store"
    args = ("trial", "run", "--traj", "circle", "--set", "radius_m=2", "--set", "period_s=3",
            "--set", "duration_s=3", "--controller", "sm_ailc", "--airframe", "seed000",
            "--iterations", 1, "--spawn", "--no-plots", "--store", store)
    refused = gcs(*args)
    line = _one_line_failure(refused, "refusing to fly: infeasible on seed000: tilt 41.8 deg",
                             "--fly-infeasible", "gcs plan circle --set radius_m=2")
    assert refused.returncode == 1, line
    assert not store.exists()          # neither the store nor a plant's log directory
    flown = gcs(*args, "--fly-infeasible")
    assert flown.returncode == 0, flown.stdout + flown.stderr
    assert "warning: flying anyway (--fly-infeasible): infeasible on seed000" in flown.stderr
    doc = export(store, campaign_id(flown.stdout))
    assert doc["campaign"]["note"].startswith("flown although the planner said: infeasible")
    assert doc["campaign"]["config"]["traj_set"] == \
        {"radius_m": 2.0, "period_s": 3.0, "duration_s": 3.0}
    assert doc["campaign"]["trajectory_spec"]["params"]["radius_m"] == 2.0


def test_readable_failures(tmp_path):
    store = tmp_path / "store"
    from gcs_cli.store import Store
    Store.open(store).close()
    port = free_udp_ports(1)[0]
    cases = [
        ((*CAMPAIGN, "--set", "nope=1", "--store", store), ("nope", "valid keys")),
        ((*CAMPAIGN, "--gain", "AILC_MU=abc", "--store", store), ("AILC_MU", "not a number")),
        (("plan", "lemniscate", "--set", "nope=1"), ("nope",)),
        (("plan", "lemniscate", "--set", "rate_rad_s=5", "--airframe", "seed000"),
         ("infeasible", "seed000")),
        (("status", "--connect", "bogus://x", "--timeout", 1), ("bogus://x",)),
        (("mission", tmp_path / "missing.toml", "--spawn"), ("missing.toml",)),
        (("status", "--connect", f"udpin:127.0.0.1:{port}", "--timeout", 1),
         ("no vehicle heartbeat", str(port))),
        (("trial", "show", 999, "--store", store), ("999",)),
        (("trial", "show", 1, "--store", tmp_path / "nowhere"), ("no trial store",)),
    ]
    for args, words in cases:
        _one_line_failure(gcs(*args, timeout_s=30.0), *words)


def test_unknown_controller_is_a_usage_error(tmp_path):
    out = gcs("trial", "run", "--traj", "lemniscate", "--controller", "nope", "--spawn",
              "--store", tmp_path)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    errors = [ln for ln in out.stderr.splitlines() if "error:" in ln]
    assert len(errors) == 1 and "--controller" in errors[0] and "'nope'" in errors[0], \
        out.stderr
    assert not (tmp_path / "trials.db").exists()


def test_lockstep_campaigns_are_deterministic(tmp_path):
    """Lockstep trials are deterministic (the issue's promise): two campaigns differ in when,
    in sim time, the GCS's commands arrive (wall-clock dependent), yet every iteration's
    metrics agree exactly, learning included. Reset trials must carry nothing of the hover
    before them, and trial time must not depend on the absolute sim time."""
    runs = []
    for name in ("a", "b"):
        store = tmp_path / name
        out = gcs(*CAMPAIGN, "--iterations", 2, "--set", "duration_s=4", "--reset", "sim",
                  "--store", store, timeout_s=120.0)
        assert out.returncode == 0, out.stdout + out.stderr
        doc = export(store, 1)
        runs.append([(it["k"], it["metrics"]) for it in doc["iterations"]])
    assert len(runs[0]) == 2 and runs[0] == runs[1]
    assert runs[0][1][1]["RMSE_POS"] < runs[0][0][1]["RMSE_POS"]   # and it learned


def test_rate_set_by_the_gcs_becomes_the_lockstep_period(tmp_path):
    """`--rate-hz 250` reaches the offboard as OFB_RATE_HZ after start-up; the plant must then
    step 4 ms per setpoint, not keep the 10 ms of the offboard's default rate."""
    store = tmp_path / "store"
    out = gcs(*CAMPAIGN, "--iterations", 1, "--set", "duration_s=2", "--rate-hz", 250,
              "--store", store, timeout_s=120.0)
    assert out.returncode == 0, out.stdout + out.stderr
    logs = "".join(p.read_text() for p in store.glob("logs/*/plant*.log"))
    assert "Lockstep period now 4000 us" in logs, logs[-2000:]
