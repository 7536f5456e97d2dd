"""Figure-eight ("lemniscate") reference of seed 000, sec. 5 (simulation results).

Seed 000 sec. 5 (z up, psi_d = 0):
    x_d = 6 sin(pi t/5) cos(pi t/5) / (1 + sin^2(pi t/5))
    y_d = 4 cos(pi t/5) / (1 + sin^2(pi t/5))
    z_d = sin(pi t/5)
We write theta = w t with w = rate_rad_s (paper: pi/5 rad/s, period 10 s) and use the same w in
z, as the paper does.  The paper flies z through 0, so z is flown about base_altitude_m (chosen
2 m: the reference stays between 1 m and 3 m).  The paper's flight period T is not stated; the
default duration is one full figure-eight (2 pi / w = 10 s).

The start (x, y, z) = (0, 4, 0) is not at rest (x' = 6 w = 3.77 m/s): the offboard process must
fly to start_sample() first.  Frame: seed z-up -> NED in base.sample_from_zup.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import jets
from .base import ReferenceSample, TrajectoryBase, sample_from_zup
from .fields import param, validate

_SRC = "000 sec. 5"


@dataclass(frozen=True)
class LemniscateParams:
    rate_rad_s: float = param(math.pi / 5.0, "angular rate w of theta = w t", f"{_SRC} (pi/5)",
                              low=0.0, strict=True)
    x_scale_m: float = param(6.0, "coefficient of x_d (x spans +-0.354 of it)", _SRC,
                             low=0.0)
    y_scale_m: float = param(4.0, "coefficient of y_d (y spans +-1 of it)", _SRC, low=0.0)
    z_amplitude_m: float = param(1.0, "amplitude of z_d = A sin(w t)", _SRC, low=0.0)
    base_altitude_m: float = param(2.0, "altitude z is flown about (up)", "chosen: paper has 0")
    yaw_zup_rad: float = param(0.0, "constant yaw, seed frame (about up)", f"{_SRC} (psi_d = 0)")
    duration_s: float = param(10.0, "length; default one period 2 pi / w", "chosen: T not given",
                              low=0.0, strict=True)

    def __post_init__(self) -> None:
        validate(self, "lemniscate")


class Lemniscate(TrajectoryBase):
    name = "lemniscate"
    Params = LemniscateParams
    source = _SRC

    def __init__(self, params: LemniscateParams) -> None:
        super().__init__(params)
        p = params
        self._w, self._ax, self._ay = p.rate_rad_s, p.x_scale_m, p.y_scale_m
        self._az, self._base = p.z_amplitude_m, p.base_altitude_m
        self._yaw = jets.const(p.yaw_zup_rad)

    def _evaluate(self, t_s: float) -> ReferenceSample:
        s, c = jets.sin_cos_linear(self._w, t_s)
        inv_den = jets.div(jets.const(1.0), jets.affine(jets.mul(s, s), 1.0, 1.0))
        x = jets.affine(jets.mul(jets.mul(s, c), inv_den), self._ax)
        y = jets.affine(jets.mul(c, inv_den), self._ay)
        z = jets.affine(s, self._az)
        return sample_from_zup(t_s, x, y, z, self._yaw, self._base)
