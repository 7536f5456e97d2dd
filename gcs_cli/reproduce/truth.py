"""The true disturbance of a row's scenario, read from the plant's scenario file as data (as
gcs_cli/sweep_scenario.py reads it, without importing the plant): what an estimate flown in
that scenario is compared with.

Only what is exact from the file alone is returned: no disturbance at all (zero), or step
disturbances (docs/scenarios.md: kind = "step", torque_nm from start_s for duration_s, frame
ned or zup, sign +-1). A scenario with any other disturbance, wind or process has no truth here
(None), and its estimate is shown without an error number.
"""
from __future__ import annotations

import math
import tomllib
from typing import Callable

# zup (FLU body) -> FRD for a torque: x kept, y and z flipped (sitl_plant/environment/models.py)
ZUP_TORQUE = (1.0, -1.0, -1.0)


def true_torque(scenario: str) -> Callable[[float], tuple[float, float, float]] | None:
    """t_s (scenario time, which restarts at each iteration's sim reset) -> the external torque
    (N m, FRD) the scenario applies, or None when the file does not fix it exactly."""
    from gcs_cli.sweep_scenario import base_text
    doc = tomllib.loads(base_text(scenario))
    if doc.get("wind") or doc.get("process") or doc.get("payload"):
        return None
    steps = []
    for d in doc.get("disturbance", []):
        if d.get("kind") != "step":
            return None
        flip = ZUP_TORQUE if d.get("frame", "ned") == "zup" else (1.0, 1.0, 1.0)
        sign = float(d.get("sign", 1))
        tau = tuple(sign * f * float(v) for f, v in zip(flip, d.get("torque_nm", (0, 0, 0))))
        start = float(d.get("start_s", 0.0))
        steps.append((start, start + float(d.get("duration_s", math.inf)), tau))

    def torque(t_s: float) -> tuple[float, float, float]:
        out = [0.0, 0.0, 0.0]
        for t0, t1, tau in steps:
            if t0 <= t_s < t1:
                out = [a + b for a, b in zip(out, tau)]
        return tuple(out)
    return torque
