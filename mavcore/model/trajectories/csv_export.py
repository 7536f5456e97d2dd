"""The trajectory library's one I/O function: write a sampled trajectory as CSV.

Columns (world NED, SI units): t_s, pos_n_m, pos_e_m, pos_d_m, vel_n_m_s ... snap_d_m_s4,
yaw_rad, yaw_rate_rad_s, yaw_acc_rad_s2; floats written with repr() so they read back exactly.
"""
from __future__ import annotations

import csv
from pathlib import Path

from .base import Trajectory
from .summary import samples

_VECTORS = (("pos", "m"), ("vel", "m_s"), ("acc", "m_s2"), ("jerk", "m_s3"), ("snap", "m_s4"))
CSV_COLUMNS = (("t_s",) + tuple(f"{q}_{axis}_{unit}" for q, unit in _VECTORS for axis in "ned")
               + ("yaw_rad", "yaw_rate_rad_s", "yaw_acc_rad_s2"))


def to_csv(traj: Trajectory, path: str | Path, dt_s: float = 0.01) -> int:
    """Write traj sampled every dt_s (s) to path with a header row; returns the row count."""
    rows = samples(traj, dt_s)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for s in rows:
            w.writerow([repr(s.t_s), *(repr(v) for vec in s[1:6] for v in vec),
                        repr(s.yaw_rad), repr(s.yaw_rate_rad_s), repr(s.yaw_acc_rad_s2)])
    return len(rows)
