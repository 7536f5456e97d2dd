"""`gcs reproduce` (gcs_cli/reproduce/): the papers' tables flown over the link.

The link-level test flies a reduced subset of `gcs reproduce all --quick` (one row of each of
000 Table 4, 001 Table 3 (the LQR at 001's largest Q, calm), 002's gust table (the particle filter's streamed estimate against the
true torque), 003 Case 1 and 004's table, spawned plant + offboard in lockstep; the whole
--quick run is one to two and a half minutes here depending on the load, too long for the
suite): the report folder has every paper's page, the CSV and the PNGs, the flown rows have
numbers and their command, 000's feasibility table is computed. The structure test then compares each committed page of docs/reproduction/ with the
fresh run's page (headings, table heads, row labels and ids), so the pages cannot rot.
"""
from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs_cli.reproduce import PAPERS, tables_of
from gcs_cli.reproduce.report import structure

ROOT = Path(__file__).resolve().parent.parent
ONLY = ("000-feasible-pid", "001-t3-q8-calm", "002-gust-smbpf-roll", "003-case1-ababftsmc",
        "004-bsmcatt")


def gcs(*args: str, timeout_s: float, cwd=None) -> subprocess.CompletedProcess:
    try:
        return subprocess.run([sys.executable, "-m", "gcs_cli.cli", *args], capture_output=True,
                              text=True, timeout=timeout_s, cwd=cwd)
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"gcs {args[:3]} did not finish within {timeout_s} s: {exc.stdout!r}",
                    pytrace=False)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    run = gcs("reproduce", "all", "--quick", "--only", ",".join(ONLY), "--jobs", "2", "--out",
              "rep", "--store", "store", timeout_s=240, cwd=out)
    assert run.returncode == 0, run.stderr[-3000:] + run.stdout[-3000:]
    return out, run


def test_quick_subset_flies_and_writes_the_report(quick_run):
    out, run = quick_run
    rep = out / "rep"
    for p in PAPERS:
        assert (rep / f"seed{p}.md").is_file(), p
    with open(rep / "cells.csv") as f:
        cells = list(csv.DictReader(f))
    flown = {c["row"]: c for c in cells if c["row"] in ONLY and c["column"] and c["ours"]}
    assert set(flown) == set(ONLY), sorted(flown)
    for row in ONLY:
        values = [float(c["ours"]) for c in cells if c["row"] == row and c["column"] and c["ours"]]
        assert values and all(math.isfinite(v) for v in values), row
        assert all(c["status"] == "done" for c in cells if c["row"] == row)
    # the tuned PID baseline on 000's feasible lemniscate: 0.28 m measured (PX4's own gains
    # gave 0.46 m, SE(3) 0.47 m); a bound that a return to the straw man fails
    pid = [c for c in cells if c["row"] == "000-feasible-pid" and c["column"] == "pos k=0"][0]
    assert float(pid["ours"]) < 0.35, pid
    # the printed table: ours [the paper's]
    assert "[0.0105]" in run.stdout and "[tracks in finite time]" in run.stdout, \
        run.stdout[-2000:]
    # 001 Table 3's LQR (Q = 1e8 I, Bryson's R) lifts off and tracks the 10 m take-off: max
    # |e_z| 0.014 m measured (001: 0.0105); one left on the ground has 10 m
    ez = [c for c in cells if c["row"] == "001-t3-q8-calm" and c["measure"] == "EZ"]
    assert ez and float(ez[0]["ours"]) < 0.05, ez
    # 002's particle filter: its streamed d_hat against the scenario's 0.5 N m step, a number
    # and a PNG (0.014 N m measured: the lag of the step; 0.5 would be no estimate at all)
    dest = [c for c in cells if c["row"] == "002-gust-smbpf-roll" and c["measure"] == "DEST_RMS"]
    assert dest and 0.0 < float(dest[0]["ours"]) < 0.1, dest
    assert (rep / "png" / "002-gust-estimate.png").stat().st_size > 1000
    # 000's feasibility, computed: 000's own d(t) needs reversed rotor thrust
    feas = [c for c in cells if c["table"] == "feasibility" and c["column"] == "time < 0 s"
            and c["row"] == "seed000 / seed000_lemniscate"]
    assert feas and float(feas[0]["ours"]) > 5.0, feas
    pages = {p: (rep / f"seed{p}.md").read_text() for p in PAPERS}
    for row in ONLY:
        page = pages[row[:3]]
        assert f"`{row}`" in page and f"--store store/{row}" in page, row
    assert "not flown (--only)" in pages["003"]      # the rows left out are named
    for png in ("000-table4", "001-table3", "002-gust", "003-case1", "004-table"):
        assert (rep / "png" / f"{png}.png").stat().st_size > 1000, png
    # each row's own store holds its campaign
    assert (out / "store" / "001-t3-q8-calm" / "trials.db").is_file()


@pytest.mark.parametrize("paper", PAPERS)
def test_committed_page_has_the_structure_of_a_fresh_run(quick_run, paper):
    out, _ = quick_run
    committed = ROOT / "docs" / "reproduction" / f"seed{paper}.md"
    assert committed.is_file(), f"{committed.name} missing: run `gcs reproduce all` and commit"
    fresh = (out / "rep" / f"seed{paper}.md").read_text()
    assert structure(committed.read_text()) == structure(fresh)


@pytest.mark.parametrize("args, words", [
    (("reproduce", "005"), "unknown paper"),
    (("reproduce", "all", "--only", "nosuch-row"), "no such row"),
    (("reproduce", "000", "--jobs", "0"), "--jobs"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, words):
    run = gcs(*args, "--out", str(tmp_path / "rep"), timeout_s=60)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], lines
    assert not (tmp_path / "rep").exists()   # nothing written


def test_every_row_is_a_valid_campaign_with_its_command():
    ids = []
    for p in PAPERS:
        for t in tables_of(p):
            if t.computed is not None:   # 000's feasibility: computed, not flown
                head, rows = t.computed()
                assert len(head) > 1 and rows and all(len(r) == len(head) for r in rows)
                continue
            assert t.columns and t.rows, (p, t.key)
            for r in t.rows:
                ids.append(r.id)
                if r.pending:
                    continue
                r.spec().validate()
                cmd = r.command("S")
                assert cmd.startswith("gcs trial run ") and f"--controller {r.controller}" in cmd
                for name, value in r.gain_params().items():
                    assert f"--gain {name}=" in cmd
    # an id names one row (a row shown in two tables is the same campaign)
    assert len(set(ids)) >= 80


def test_the_scenario_read_as_data_is_the_plants():
    """truth.py (the GCS's reading of a scenario file) against the plant's own Scenario."""
    from gcs_cli.reproduce.truth import read_scenario
    from mavcore.model.state import VehicleState
    from sitl_plant.environment import load_scenario
    state = VehicleState.at_rest((0.0, 0.0, -2.0), 0.0)
    for name in ("seed000_lemniscate", "seed000_lemniscate_feasible", "seed002_gust_only",
                 "calm"):
        ours, plant = read_scenario(name), load_scenario(name, 0)
        for t in (0.0, 0.13, 0.37, 4.99, 5.0, 7.3):
            a, b = ours.sample(t, 1e-3, state), plant.sample(t, 1e-3, state)
            assert np.allclose(a.force_ned_n, b.force_ned_n) and \
                np.allclose(a.torque_frd_nm, b.torque_frd_nm), (name, t, a, b)
    assert read_scenario("seed001_wind_feasible") is None    # wind, noise: not read


def test_lqr_gain_on_the_linearised_model_grows_with_q():
    from mavcore.model.airframe import load_airframe
    from offboard.controllers import REGISTRY, make_controller
    from offboard.controllers.base import ModelParams
    from offboard.controllers.lqr import lqr_gain
    assert REGISTRY["lqr"].ofb_ctrl == 23
    model = ModelParams.of(load_airframe("seed001"))
    kz = []
    for q in (1e6, 1e7, 1e8):
        K = lqr_gain(model, q, 1e8)
        assert K.shape == (4, 12)
        kz.append(-K[0, 2])   # thrust per metre of altitude error (NED: down)
    assert kz[0] > 0 and kz[0] < kz[1] < kz[2], kz
    ctrl = make_controller("lqr", load_airframe("seed001"), q_exp=6.0)
    assert np.isfinite(np.array(ctrl.K)).all()


def test_lqr_is_stable_once_sampled_at_100_hz_for_001s_three_q():
    """Bryson's R (the default): the zero-order-hold loop at the 100 Hz control period has a
    spectral radius below 1 for Q = 1e6, 1e7, 1e8 I; R = 5e5 I in SI (the first choice, with
    which Table 3's rows never lifted off) is unstable once sampled for all three."""
    from mavcore.model.airframe import load_airframe
    from offboard.controllers.base import ModelParams
    from offboard.controllers.lqr import LqrGains, lqr_gain, sampled_radius
    model = ModelParams.of(load_airframe("seed001"))
    g = LqrGains()
    for q in (1e6, 1e7, 1e8):
        assert sampled_radius(model, lqr_gain(model, q, 10.0 ** g.r_exp, g.bryson), 0.01) < 1.0
        assert sampled_radius(model, lqr_gain(model, q, 5e5, bryson=False), 0.01) > 1.0


def test_ctrl_c_with_jobs_stops_promptly_and_leaves_the_stores_sound(tmp_path):
    """SIGINT to `gcs reproduce --jobs 2` while two pairs fly (one campaign has finished its
    first of five iterations): every campaign ends interrupted (none left running), each row's
    store passes SQLite's integrity check and keeps its finished iterations, and no spawned
    process outlives the command."""
    import os
    import signal
    import sqlite3
    import threading
    import time

    from helpers.process import sigint_restored
    proc = subprocess.Popen([sys.executable, "-m", "gcs_cli.cli", "reproduce", "001", "--jobs",
                             "2", "--only", "001-circle-pd,001-circle-spd", "--out",
                             str(tmp_path / "rep")],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"},
                            preexec_fn=sigint_restored)
    lines: list[str] = []
    first_row = threading.Event()

    def read() -> None:
        for line in proc.stdout:
            lines.append(line)
            if "k = 0 (1/5)" in line:   # a campaign is in its second iteration (stderr)
                first_row.set()
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert first_row.wait(120), "no iteration finished within 120 s: " + "".join(lines)
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
            reader.join(5)
        except subprocess.TimeoutExpired:
            pytest.fail("gcs reproduce did not stop within 30 s of Ctrl-C", pytrace=False)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    from gcs_cli.args import EXIT_INTERRUPTED
    out = "".join(lines)
    assert proc.returncode == EXIT_INTERRUPTED, out
    assert "interrupted after" in out, out
    store = tmp_path / "rep" / "store"
    dbs = sorted(store.glob("*/trials.db"))
    assert dbs, "no store written"
    statuses, done = [], 0
    for db in dbs:
        con = sqlite3.connect(db)
        try:
            assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok", db
            statuses += [s for (s,) in con.execute("SELECT status FROM campaigns")]
            assert not con.execute("SELECT 1 FROM iterations WHERE status = 'running'").fetchall()
            done += con.execute("SELECT count(*) FROM iterations WHERE status = 'done'").fetchone()[0]
        finally:
            con.close()
    assert "running" not in statuses and "interrupted" in statuses, statuses
    assert done >= 1     # the iteration that finished before the Ctrl-C is kept
    # nothing spawned for the run is left (their command lines name its log directory)
    deadline = time.monotonic() + 10.0
    while True:
        left = []
        for pid in os.listdir("/proc"):
            if pid.isdigit():
                try:
                    cmd = (Path("/proc") / pid / "cmdline").read_bytes()
                except OSError:
                    continue
                if str(store).encode() in cmd:
                    left.append(pid)
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert not left, left


@pytest.mark.parametrize("paper", ["000", "002", "003"])
def test_report_script_write_is_refused_and_the_page_kept(paper):
    page = ROOT / "docs" / "controllers" / f"results-seed{paper}.md"
    before = page.read_text()
    run = subprocess.run([sys.executable, "-m", f"studies.report_seed{paper}", "--write"],
                         capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and f"gcs reproduce {paper}" in lines[0], lines
    assert page.read_text() == before
    assert "generated by python -m" not in before
