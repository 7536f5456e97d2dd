"""Trajectory library: reference trajectories of the seed papers, evaluated analytically.

Pure (no I/O except csv_export.to_csv, no pymavlink, no sitl_plant import until an airframe is
named in summarize).  The offboard controller calls ``traj.sample(t_s)`` every tick; the GCS
plans with ``make_trajectory`` / ``summarize`` and sends ``traj.to_spec()``.
See docs/trajectories.md for each kind, its formulas, parameters and seed sources.
"""
from .base import GRAVITY_M_S2, ReferenceSample, Trajectory, TrajectoryError
from .csv_export import CSV_COLUMNS, to_csv
from .fields import ParamInfo
from .registry import KINDS, describe, from_spec, make_trajectory, typed_overrides
from .summary import TrajectorySummary, sample_times, samples, summarize

__all__ = ["CSV_COLUMNS", "GRAVITY_M_S2", "KINDS", "ParamInfo", "ReferenceSample", "Trajectory",
           "TrajectoryError", "TrajectorySummary", "describe", "from_spec", "make_trajectory",
           "sample_times", "samples", "summarize", "to_csv", "typed_overrides"]
