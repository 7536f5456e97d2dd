"""Seed 003 (AB-ABFTSMC): Case 1 (the square of Table 2) and Case 2 (d = 0.01 cos(0.1 t) m/s^2 on
position, 0.5 cos(0.7 t) rad/s^2 on attitude, +30 % and -30 % mass and inertia mismatch unknown to
the laws) for AB-ABFTSMC, SMC, integral backstepping and second-order SMC: RMSE per axis, and the
figures' qualitative claims as numbers (which law tracks best, by how much).

Setting: seed003 airframe (Table 1), the square with the smooth profile (60 s: one lap, landing
at 50 s; docs/controllers/results-seed003.md), 100 Hz, attitude laws in torque mode."""
from __future__ import annotations

from gcs_cli.reproduce.baselines import baselines
from gcs_cli.reproduce.core import Column, Row, Table

LAWS = (("ab_abftsmc", "AB-ABFTSMC (003's law)"), ("smc_003", "SMC"),
        ("ibs_003", "integral backstepping"), ("stsmc_003", "second-order SMC"))
COLUMNS = (Column("rmse x", "RX", None, ".4f"), Column("rmse y", "RY", None, ".4f"),
           Column("rmse z", "RZ", None, ".4f"), Column("rmse pos", "RMSE_POS", None, ".4f"),
           Column("max pos", "EMAX_POS", None, ".4f"), Column("rmse att rad", "RMSE_ATT", None,
                                                               ".4f"))
CASES = (("case1", "seed003_case1", "003 Case 1: Table 2 square, no disturbance",
          {"ab_abftsmc": "tracks in finite time"}),
         ("case2", "seed003_case2", "003 Case 2: disturbances, +30 % mass and inertia",
          {"ab_abftsmc": "best of the four", "stsmc_003": "robust",
           "ibs_003": "large oscillations"}),
         ("case2m30", "seed003_case2_minus30", "003 Case 2: disturbances, -30 % mass and inertia",
          {"ab_abftsmc": "best of the four (003: +-30 %, sign not given)"}))


def _rows(key: str, scenario: str, claims: dict) -> tuple[Row, ...]:
    rows = tuple(Row(id=f"003-{key}-{law.replace('_003', '').replace('_', '')}",
                     label=f"{label} (`{law}`)", traj="square", traj_set={"profile": "smooth"},
                     controller=law, airframe="seed003", scenario=scenario,
                     quick_set={"duration_s": 12.0},
                     paper={"rmse pos": claims[law]} if law in claims else {},
                     setting=f"seed003, {scenario}, smooth square 60 s, 100 Hz",
                     deviation="smooth blends between Table 2's waypoints (the table's steps "
                               "are not flyable); 003 prints no error numbers")
                 for law, label in LAWS)
    return rows + baselines(f"003-{key}", rows[0])


TABLES = tuple(Table("003", key, f"{title}: RMSE per axis (m)", COLUMNS,
                     _rows(key, scenario, claims), rank="rmse pos",
                     note="003 shows figures only; its claims are in the paper column, and the "
                          "ranking below the table puts them in numbers.")
               for key, scenario, title, claims in CASES)
