"""Quintic time-scaled references of seed 001, sec. 5, eq. (27):

    f(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5,  tau = t / T,  f(0) = 0, f(1) = 1,
    f' = f'' = 0 at both ends (rest to rest),

applied to the paper's missions (z up, m):
- ``takeoff`` (sec. 5.1, eq. 30): X = Y = 0, Z = h_d f, h_d = 10 m, T = 5 s;
- ``xy_short`` / ``xy_long`` (sec. 5.2, eq. 32): X = Y = S f, Z = 0, S = 10 m / T = 5 s and
  S = 100 m / T = 15 s;
- ``line_3d`` (sec. 5.2, text after eq. 32): from A (0, 0, 0) to B (100, 100, 10) in 15 s, which
  we write X = Y = S f, Z = H f (the paper gives the end points, not the formula);
- ``circle`` (sec. 5.3, eq. 33): X = R cos(2 pi f + pi) + R, Y = R sin(2 pi f + pi), Z = 25,
  R = 20 m, T = 20 s (one lap starting and ending at rest).
Generic parameters: distance_m is S (or R), height_m is h_d (or the end Z of line_3d, or the
circle's Z); the segments that do not use one set it to 0.  Parameters left at None take the
segment's values.  The paper flies xy_short, xy_long and line_3d at Z = 0, which is the ground
in our plant: they are flown about base_altitude_m = 2 m (chosen); takeoff and circle keep the
paper's altitudes (base 0).
The paper gives no yaw reference for these missions: yaw is constant (0).
Frame: seed z-up -> NED in base.sample_from_zup.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from . import jets
from .base import ReferenceSample, TrajectoryBase, sample_from_zup
from .fields import param, validate

_SRC = "001 eq. 27"
_F = jets.poly_tables((0.0, 0.0, 0.0, 10.0, -15.0, 6.0))   # eq. (27)


class Segment(NamedTuple):
    duration_s: float
    distance_m: float
    height_m: float
    base_altitude_m: float
    source: str


SEGMENTS = {
    "takeoff": Segment(5.0, 0.0, 10.0, 0.0, "001 eq. 30"),
    "xy_short": Segment(5.0, 10.0, 0.0, 2.0, "001 eq. 32, S = 10 m, T = 5 s"),
    "xy_long": Segment(15.0, 100.0, 0.0, 2.0, "001 eq. 32, S = 100 m, T = 15 s"),
    "line_3d": Segment(15.0, 100.0, 10.0, 2.0, "001 sec. 5.2, A (0,0,0) to B (100,100,10)"),
    "circle": Segment(20.0, 20.0, 25.0, 0.0, "001 eq. 33"),
}


@dataclass(frozen=True)
class QuinticParams:
    segment: str = param("takeoff", "which mission of 001 sec. 5", _SRC,
                         choices=tuple(SEGMENTS))
    duration_s: float | None = param(None, "T of eq. 27 (None: the segment's)", "001 sec. 5",
                                     low=0.0, strict=True)
    distance_m: float | None = param(None, "S (translations) or R (circle); None: segment's",
                                     "001 sec. 5", low=0.0)
    height_m: float | None = param(None, "h_d, end Z of line_3d, or circle Z; None: segment's",
                                   "001 sec. 5")
    base_altitude_m: float | None = param(None, "added to Z (up); None: segment's",
                                          "chosen: 2 m where the paper flies Z = 0")
    yaw_zup_rad: float = param(0.0, "constant yaw, seed frame (about up)", "chosen: not given")

    def __post_init__(self) -> None:
        seg = SEGMENTS.get(self.segment)
        if seg is not None:   # an unknown segment is reported by validate()
            for key in ("duration_s", "distance_m", "height_m", "base_altitude_m"):
                if getattr(self, key) is None:
                    object.__setattr__(self, key, getattr(seg, key))
        validate(self, "quintic")


class Quintic(TrajectoryBase):
    name = "quintic"
    Params = QuinticParams
    source = _SRC

    def __init__(self, params: QuinticParams) -> None:
        super().__init__(params)
        self._yaw = jets.const(params.yaw_zup_rad)
        self._circle = params.segment == "circle"

    def _evaluate(self, t_s: float) -> ReferenceSample:
        p = self.params
        f = jets.poly_of_time(_F, t_s / p.duration_s, p.duration_s)
        if self._circle:
            s, c = jets.sin_cos(jets.affine(f, 2.0 * math.pi, math.pi))
            x = jets.affine(c, p.distance_m, p.distance_m)
            y = jets.affine(s, p.distance_m)
            z = jets.const(p.height_m)
        else:
            x = y = jets.affine(f, p.distance_m)
            z = jets.affine(f, p.height_m)
        return sample_from_zup(t_s, x, y, z, self._yaw, p.base_altitude_m)
