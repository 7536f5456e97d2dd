"""The trial store's schema and its migrations (gcs_cli/store.py is the store itself).

Version 4 (this one) allows the status ``aborted`` of campaigns and iterations: a process the
campaign flew with (the plant, the offboard computer) died during the iteration, and the row's
reason says which and how (docs/reliability.md, "Crash recovery"). Older stores are migrated in
place on open, in one transaction: version 1 gets the sweep tables, versions 1 and 2 the column
``iterations.ulog_path``, versions 1 to 3 have ``campaigns`` and ``iterations`` rebuilt with the
new CHECK constraint (SQLite cannot change a constraint in place: the rows are copied into a
new table that then takes the old one's name, as SQLite's documentation of ALTER TABLE
describes, with foreign keys off meanwhile so no metric row cascades away). Nothing else
changes. A newer version is refused.
"""
from __future__ import annotations

import sqlite3
from pathlib import Path

from gcs_cli.args import FilesError

SCHEMA_VERSION = 4
STATUSES = ("running", "done", "failed", "interrupted", "aborted")
ABORTED = "aborted"


class StoreError(FilesError):
    """A trial-store failure, with the fix (exit 3: the store cannot be read or written)."""


_SCHEMA = """
CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS campaigns (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    created_utc TEXT NOT NULL,
    name TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('running', 'done', 'failed', 'interrupted',
                                           'aborted')),
    pid INTEGER, host TEXT,
    trajectory_json TEXT NOT NULL, controller TEXT NOT NULL, gains_json TEXT NOT NULL,
    scenario TEXT NOT NULL, seed INTEGER, airframe TEXT NOT NULL, reset_mode TEXT NOT NULL,
    iterations_planned INTEGER NOT NULL, config_json TEXT NOT NULL,
    wall_s REAL, sim_s REAL, note TEXT NOT NULL DEFAULT '');
CREATE TABLE IF NOT EXISTS iterations (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id) ON DELETE CASCADE,
    k INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('running', 'done', 'failed', 'interrupted',
                                           'aborted')),
    started_utc TEXT NOT NULL, finished_utc TEXT,
    sim_start_s REAL, sim_end_s REAL, tlog_path TEXT, learner_path TEXT, reason TEXT,
    ulog_path TEXT,
    UNIQUE (campaign_id, k));
CREATE TABLE IF NOT EXISTS metrics (
    iteration_id INTEGER NOT NULL REFERENCES iterations(id) ON DELETE CASCADE,
    name TEXT NOT NULL, value REAL,
    PRIMARY KEY (iteration_id, name));
CREATE TABLE IF NOT EXISTS sweeps (
    id TEXT PRIMARY KEY, created_utc TEXT NOT NULL, description TEXT NOT NULL DEFAULT '',
    status TEXT NOT NULL CHECK (status IN ('running', 'done', 'failed', 'interrupted')),
    pid INTEGER, host TEXT, study_json TEXT NOT NULL, digest TEXT NOT NULL,
    points_planned INTEGER NOT NULL, wall_s REAL);
CREATE TABLE IF NOT EXISTS sweep_points (
    sweep_id TEXT NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
    idx INTEGER NOT NULL, params_json TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('pending', 'done', 'failed', 'interrupted')),
    reason TEXT, campaign_id INTEGER REFERENCES campaigns(id), worker TEXT, wall_s REAL,
    finished_utc TEXT,
    PRIMARY KEY (sweep_id, idx));
"""
# version -> what moving on from it did (tables: CREATE IF NOT EXISTS; columns: _COLUMNS)
MIGRATIONS = {1: "the sweep tables (gcs sweep) added",
              2: "iterations.ulog_path (the vehicle's flight log) added",
              3: "status 'aborted' (a spawned or connected process died) allowed"}
_COLUMNS = (("iterations", "ulog_path", "TEXT"),)   # added after version 1: ALTER TABLE if absent
# tables whose CHECK constraint gained 'aborted' in version 4: rebuilt when theirs lacks it
_REBUILT = ("campaigns", "iterations")


def _create_statement(table: str) -> str:
    for stmt in _SCHEMA.split(";"):
        if f"CREATE TABLE IF NOT EXISTS {table} (" in stmt:
            return stmt.strip()
    raise KeyError(table)


def _rebuild(db: sqlite3.Connection, table: str) -> None:
    """The table with this version's definition, every row kept (inside the caller's
    transaction, foreign keys off)."""
    sql = db.execute("SELECT sql FROM sqlite_master WHERE type = 'table' AND name = ?",
                     (table,)).fetchone()[0]
    if f"'{ABORTED}'" in sql:
        return
    cols = ", ".join(r[1] for r in db.execute(f"PRAGMA table_info({table})"))
    new = f"new_{table}"
    db.execute(_create_statement(table).replace(f"IF NOT EXISTS {table} (", f"{new} (", 1))
    db.execute(f"INSERT INTO {new} ({cols}) SELECT {cols} FROM {table}")
    db.execute(f"DROP TABLE {table}")
    db.execute(f"ALTER TABLE {new} RENAME TO {table}")


def migrate(db: sqlite3.Connection, db_path: Path) -> None:
    """Create the tables of a new store, or bring an older one to SCHEMA_VERSION (one
    transaction: a migration killed half-way leaves the store as it was). StoreError for a
    newer version."""
    db.execute("PRAGMA foreign_keys=OFF")   # no effect inside a transaction: set before it
    db.execute("BEGIN IMMEDIATE")
    try:
        for stmt in _SCHEMA.split(";"):
            if stmt.strip():
                db.execute(stmt)
        row = db.execute("SELECT version FROM schema_version").fetchone()
        if row is not None and row[0] not in MIGRATIONS and row[0] != SCHEMA_VERSION:
            raise StoreError(f"{db_path} has schema version {row[0]}, this gcs reads version "
                             f"{SCHEMA_VERSION}: use a matching gcs version or a new --store DIR")
        for table, column, ctype in _COLUMNS:   # a table of an older version lacks it
            have = {r[1] for r in db.execute(f"PRAGMA table_info({table})")}
            if column not in have:
                db.execute(f"ALTER TABLE {table} ADD COLUMN {column} {ctype}")
        for table in _REBUILT:
            _rebuild(db, table)
        broken = db.execute("PRAGMA foreign_key_check").fetchall()
        if broken:
            raise StoreError(f"{db_path}: {len(broken)} rows refer to rows that do not exist "
                             f"(first: {broken[0]}); the store was left as it was: open a copy "
                             "with sqlite3 to repair it, or use a new --store DIR")
        if row is None:
            db.execute("INSERT INTO schema_version VALUES (?)", (SCHEMA_VERSION,))
        elif row[0] in MIGRATIONS:
            db.execute("UPDATE schema_version SET version = ?", (SCHEMA_VERSION,))
    except BaseException:
        db.execute("ROLLBACK")
        raise
    else:
        db.execute("COMMIT")
    finally:
        db.execute("PRAGMA foreign_keys=ON")
