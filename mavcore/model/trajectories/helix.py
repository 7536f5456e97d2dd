"""Helix reference of seed 004, simulation section (after its parameter table): the payload path
    p_ld = (0.5 cos(0.5 t), 0.5 sin(0.5 t), 0.1 t + 1)   (m, z up).

Here it is the vehicle's reference (the payload itself belongs to the plant's payload model).
The seed's "+ 1" is our base_altitude_m.  The paper's run length is not stated; the default
25 s is two turns (4 pi / 0.5 = 25.1 s) rounded, ending at 3.5 m.  The start (0.5, 0, 1) moves
at 0.25 m/s sideways and 0.1 m/s up: fly to start_sample() first.
Frame: seed z-up -> NED in base.sample_from_zup.
"""
from __future__ import annotations

from dataclasses import dataclass

from . import jets
from .base import ReferenceSample, TrajectoryBase, sample_from_zup
from .fields import param, validate

_SRC = "004 simulation section"


@dataclass(frozen=True)
class HelixParams:
    radius_m: float = param(0.5, "radius of the horizontal circle", _SRC, low=0.0)
    rate_rad_s: float = param(0.5, "angular rate (positive: counter-clockwise seen from above, "
                              "z up)", _SRC)
    climb_rate_m_s: float = param(0.1, "vertical speed (up)", _SRC)
    base_altitude_m: float = param(1.0, "altitude at t = 0 (up)", f"{_SRC} (the + 1)")
    yaw_zup_rad: float = param(0.0, "constant yaw, seed frame (about up)", "chosen: not given")
    duration_s: float = param(25.0, "length (two turns at the defaults)", "chosen: not given",
                              low=0.0, strict=True)

    def __post_init__(self) -> None:
        validate(self, "helix")


class Helix(TrajectoryBase):
    name = "helix"
    Params = HelixParams
    source = _SRC

    def __init__(self, params: HelixParams) -> None:
        super().__init__(params)
        self._yaw = jets.const(params.yaw_zup_rad)

    def _evaluate(self, t_s: float) -> ReferenceSample:
        p = self.params
        s, c = jets.sin_cos_linear(p.rate_rad_s, t_s)
        z = (p.climb_rate_m_s * t_s, p.climb_rate_m_s, 0.0, 0.0, 0.0)
        return sample_from_zup(t_s, jets.affine(c, p.radius_m), jets.affine(s, p.radius_m), z,
                               self._yaw, p.base_altitude_m)
