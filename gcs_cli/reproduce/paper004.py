"""Seed 004 (payload: fixed-time observer, barrier Lyapunov funnel, NTSMC): its comparison table,
ISE and IAE per axis, the largest funnel violation and the settling time, for 004's FTC and
BSMC, in torque mode and attitude mode.

Setting: seed004 airframe (m_Q 2.0 kg), scenario seed004_helix (0.6 kg payload on a 0.8 m cable,
the trial reset 0.25 m north of the reference: e_px(0) = 0.25 m), 004's helix for 25 s, 100 Hz,
one trial (the laws do not learn), as `gcs compare --test payload-helix`
(docs/controllers/results-seed004.md). The measures are the payload's (offboard/metrics.py,
PayloadAccumulator), in 004's units: ISE x 1e-3 m^2 s, IAE x 1e-2 m s; 004's x, y, z are our
north, west, up (the CSV keeps the raw SI values per NED axis)."""
from __future__ import annotations

from gcs_cli.reproduce.core import Column, Row, Table

# 004's table: ISE x/y/z (x 1e-3), IAE x/y/z (x 1e-2), max violation (m), settling (s)
PAPER = {"ftc": ((12.5, 11.8, 9.6), (5.2, 4.9, 4.1), "none", 3.2),
         "bsmc": ((45.7, 48.2, 52.1), (18.9, 20.3, 22.5), 0.08, 7.8)}
AXES = (("x", "N"), ("y", "E"), ("z", "D"))
COLUMNS = tuple([Column(f"ISE {a}", f"PISE_{n}", None, ".1f", 1e3) for a, n in AXES]
                + [Column(f"IAE {a}", f"PIAE_{n}", None, ".1f", 1e2) for a, n in AXES]
                + [Column("max violation m", "PVIOL", None, ".3f"),
                   Column("settling s", "PSETTLE", None, ".2f")])
LAWS = (("ftc_004", "FTC (004's law), torque mode", "ftc"),
        ("bsmc_004", "BSMC (004's comparison), torque mode", "bsmc"),
        ("ftc_004_att", "FTC, attitude mode (ours)", "ftc"),
        ("bsmc_004_att", "BSMC, attitude mode (ours)", "bsmc"))


def _paper(key: str) -> dict:
    ise, iae, viol, settle = PAPER[key]
    out = {f"ISE {a}": v for (a, _), v in zip(AXES, ise)}
    out.update({f"IAE {a}": v for (a, _), v in zip(AXES, iae)})
    out.update({"max violation m": viol, "settling s": settle})
    return out


ROWS = tuple(Row(id=f"004-{law.replace('_004', '').replace('_', '')}", label=f"{label} "
                 f"(`{law}`)", traj="helix", controller=law, airframe="seed004",
                 scenario="seed004_helix",
                 paper=_paper(key) if law in ("ftc_004", "bsmc_004") else {},
                 setting="seed004, seed004_helix (0.6 kg on 0.8 m, e_px(0) = 0.25 m), helix 25 s, "
                         "100 Hz",
                 deviation="004's rotor and cable model replaced by the plant's physics; "
                           + ("004 flies its laws in torque mode only" if law.endswith("_att")
                              else "as 004 otherwise"))
             for law, label, key in LAWS)
TABLES = (Table("004", "table", "004: ISE (x 1e-3 m^2 s) / IAE (x 1e-2 m s) per axis, funnel "
                "violation, settling", COLUMNS, ROWS,
                note="Cells: ours [004's]; 004's x, y, z are our north, west, up. The PID and "
                     "SE(3) baselines are not in this table: they fly the vehicle, not the "
                     "payload, so the payload measures of a payload law are not theirs to have."),)
