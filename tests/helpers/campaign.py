"""A campaign process seen from outside: its command, the processes it spawned, its store's
progress and export."""
from __future__ import annotations

import json
import os
import re
import sqlite3
from pathlib import Path

from helpers.process import gcs
from offboard import params as P
from offboard.controllers.sm_ailc import SEED000_AILC

CAMPAIGN = ["trial", "run", "--traj", "lemniscate", "--controller", "sm_ailc",
            "--airframe", "seed000", "--scenario", "seed000_lemniscate_feasible", "--spawn",
            "--no-plots"]


def demo_gains() -> list[str]:
    """--gain arguments of the seed 000 AILC gains `gcs demo` flies."""
    names = P.law_param_names("sm_ailc")
    return [a for k, v in SEED000_AILC.items() if k in names
            for a in ("--gain", f"{names[k]}={v}")]


def export(store: Path, cid: int) -> dict:
    out = gcs("trial", "export", cid, "--format", "json", "--store", store)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def campaign_id(stdout: str) -> int:
    m = re.search(r"campaign (\d+) done", stdout)
    assert m, stdout
    return int(m.group(1))


def spawned_pids(store: Path) -> list[int]:
    """Processes whose command line names the store (the spawned plant and offboard log there)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit() and int(d.name) != os.getpid():
            try:
                cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
                state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            if str(store) in cmd and "gcs_cli.cli" not in cmd and state != "Z":
                out.append(int(d.name))
    return out


def count_iterations(db: Path, status: str) -> int:
    """Iterations of that status in the store's database, read-only (0 before it exists)."""
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1.0) as conn:
            return conn.execute("SELECT count(*) FROM iterations WHERE status = ?",
                                (status,)).fetchone()[0]
    except sqlite3.OperationalError:   # schema not created yet
        return 0
