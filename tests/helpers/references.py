"""Reference trajectories the pure-harness tests fly (studies.harness.FunctionTrajectory)."""
from __future__ import annotations

import math

from studies.harness import FunctionTrajectory


def lemniscate_000(base_altitude_m: float = 2.0) -> FunctionTrajectory:
    """000 sec. 5 reference, NED (north = x_d, east = -y_d, down = -(base + z_d))."""
    w = math.pi / 5.0

    def p(t: float):
        s, c = math.sin(w * t), math.cos(w * t)
        return (6 * s * c / (1 + s * s), -4 * c / (1 + s * s), -(base_altitude_m + s))
    return FunctionTrajectory(p)
