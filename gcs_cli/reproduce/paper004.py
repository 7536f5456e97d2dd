"""Seed 004 (payload: fixed-time observer, barrier Lyapunov funnel, NTSMC): its ISE / IAE,
violation and settling table.

The hook for the payload work (issue 13): while it is being merged, the one row says so. To fill
it, give TABLES the table of `gcs compare --test payload-helix` as rows (ftc_004 and bsmc_004 on
the helix, seed004 airframe, seed004_helix scenario, torque mode 100 Hz) with 004's values in
each row's ``paper`` and the payload measures (offboard/metrics.py: ISE_N/E/D, IAE_N/E/D, PVIOL,
PSETTLE) as columns."""
from __future__ import annotations

from gcs_cli.reproduce.core import Column, Row, Table

PENDING = "the payload (issue 13) is being merged"
TABLES = (Table("004", "table", "004: ISE / IAE per axis, funnel violation, settling",
                (Column("ISE n", "ISE_N"), Column("IAE n", "IAE_N"), Column("violation", "PVIOL"),
                 Column("settling s", "PSETTLE", None, ".2f")),
                (Row(id="004-pending", label="ftc_004, bsmc_004 on the helix", traj="helix",
                     controller="ftc_004", airframe="seed004", scenario="seed004_helix",
                     pending=PENDING),),
                note=f"Pending: {PENDING}.", plot="none"),)
