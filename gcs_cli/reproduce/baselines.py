"""The two baselines every position-level table carries: baseline_pid (PX4's cascade, with the
reference's velocity and acceleration as feed-forward, tuned: docs/controllers/baseline_pid.md)
and baseline_se3 (Lee et al. on SE(3)), each flown once (feedback only: every iteration alike)."""
from __future__ import annotations

import dataclasses

from gcs_cli.reproduce.core import Row

BASELINES = (("baseline_pid", "PID baseline (PX4 cascade, feed-forward)"),
             ("baseline_se3", "SE(3) baseline (Lee et al.)"))


def baselines(prefix: str, like: Row, setting: str = "") -> tuple[Row, ...]:
    """The two baseline rows flown as ``like`` (trajectory, airframe, scenario), once."""
    return tuple(dataclasses.replace(
        like, id=f"{prefix}-{law.split('_')[1]}", label=label, controller=law, gains={},
        iterations=1, quick_iterations=1, rate_hz=100.0, paper={},
        setting=setting or like.setting, deviation="not in the paper: the baseline a reviewer "
        "asks for (feedback only, so one iteration)") for law, label in BASELINES)
