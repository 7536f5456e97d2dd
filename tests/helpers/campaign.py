"""A campaign process seen from outside: the processes it spawned, its store's progress."""
from __future__ import annotations

import os
import sqlite3
from pathlib import Path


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
