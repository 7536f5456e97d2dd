"""Circle and hover references, defined directly in NED (no seed frame involved).

``circle`` is the side-by-side benchmark job of benchmarks/common.py (circle_ref_ned): RotorPy's
ThreeDCircularTraj(center (0, 0, 1), radius 1 m, 0.2 Hz) read from ENU into NED,
    north = c_n + r sin(w t),  east = c_e + r cos(w t),  down = -h,  w = 2 pi / period_s,
i.e. it starts at east = +r moving north (anticlockwise seen from above).  It is not at rest at
t = 0: fly to start_sample() first.  heading = "fixed" keeps yaw_rad; "tangent" points the nose
along the velocity, yaw = yaw_rad - w t (heading atan2(v_e, v_n) at yaw_rad = 0).

``hover`` holds one point and yaw for duration_s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import jets
from .base import ReferenceSample, TrajectoryBase, sample_from_ned
from .fields import param, validate

_PEERS = "RotorPy circle job"   # benchmarks/common.py: the job flown beside RotorPy


@dataclass(frozen=True)
class CircleParams:
    radius_m: float = param(1.0, "radius", _PEERS, low=0.0)
    period_s: float = param(5.0, "time per lap (0.2 Hz)", _PEERS, low=0.0, strict=True)
    base_altitude_m: float = param(1.0, "height above the NED origin (up)", _PEERS)
    centre_north_m: float = param(0.0, "centre, north", _PEERS)
    centre_east_m: float = param(0.0, "centre, east", _PEERS)
    yaw_rad: float = param(0.0, "yaw (NED, about down); with tangent: yaw at t = 0", "chosen")
    heading: str = param("fixed", "fixed yaw, or tangent to the path", "chosen",
                         choices=("fixed", "tangent"))
    duration_s: float = param(20.0, "length", _PEERS, low=0.0, strict=True)

    def __post_init__(self) -> None:
        validate(self, "circle")


class Circle(TrajectoryBase):
    name = "circle"
    Params = CircleParams
    source = _PEERS

    def __init__(self, params: CircleParams) -> None:
        super().__init__(params)
        self._w = 2.0 * math.pi / params.period_s
        self._yaw_rate = -self._w if params.heading == "tangent" else 0.0
        self._down = jets.const(-params.base_altitude_m)

    def _evaluate(self, t_s: float) -> ReferenceSample:
        p = self.params
        s, c = jets.sin_cos_linear(self._w, t_s)
        yaw = (p.yaw_rad + self._yaw_rate * t_s, self._yaw_rate, 0.0, 0.0, 0.0)
        return sample_from_ned(t_s, jets.affine(s, p.radius_m, p.centre_north_m),
                               jets.affine(c, p.radius_m, p.centre_east_m), self._down, yaw)


@dataclass(frozen=True)
class HoverParams:
    north_m: float = param(0.0, "point, north", "chosen")
    east_m: float = param(0.0, "point, east", "chosen")
    base_altitude_m: float = param(2.0, "height above the NED origin (up)", "chosen")
    yaw_rad: float = param(0.0, "yaw (NED, about down)", "chosen")
    duration_s: float = param(10.0, "length", "chosen", low=0.0, strict=True)

    def __post_init__(self) -> None:
        validate(self, "hover")


class Hover(TrajectoryBase):
    name = "hover"
    Params = HoverParams
    source = "chosen"

    def __init__(self, params: HoverParams) -> None:
        super().__init__(params)
        p = params
        self._sample = sample_from_ned(0.0, jets.const(p.north_m), jets.const(p.east_m),
                                       jets.const(-p.base_altitude_m), jets.const(p.yaw_rad))

    def _evaluate(self, t_s: float) -> ReferenceSample:
        return self._sample._replace(t_s=t_s)
