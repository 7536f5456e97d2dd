"""Square reference of seed 003, Table 2 ("The reference trajectories of the position and yaw
angle"), Case 1 of sec. 4.

Table 2 is garbled in the PDF extraction: the numbers come out as one run
``[0.6,0.6,0.6] [0.3,0.6,0.6] [0.3,0.3,0.6] [0.6,0.3,0.6] [0.6,0.6,0.6] [0.6,0.6,0.0]
[0.5] rad [0.0] rad``, a unit column ``m m m m m m`` and a "Time(s)" column
``0 10 20 30 40 50 0 50``.  Our reconstruction (z up, m):

    t = 0 s  [0.6, 0.6, 0.6]      t = 10 s [0.3, 0.6, 0.6]      t = 20 s [0.3, 0.3, 0.6]
    t = 30 s [0.6, 0.3, 0.6]      t = 40 s [0.6, 0.6, 0.6]      t = 50 s [0.6, 0.6, 0.0]
    psi_d = 0.5 rad from t = 0 s, 0.0 rad from t = 50 s

i.e. one lap of a 0.3 m square at 0.6 m altitude, one waypoint every 10 s, then a landing, yaw
0.5 rad until the landing.  The paper starts on the ground at (0, 0, 0) with level attitude and
commands these values as steps (Fig. 4).  Its run length is not stated (we hold the last row for
10 s, duration 60 s).  z = 0 is the ground here, so base_altitude_m defaults to 0.

Profiles:
- ``profile = "step"``: the table as given, piecewise constant, every derivative reported 0
  (the jumps are not differentiable: this profile is for comparison with the paper, not for
  feed-forward).  ``jumps_s()`` gives the row times, so summarize() reports the speed,
  acceleration, tilt and thrust there as unbounded instead of the samples' zeros.
- ``profile = "smooth"`` (default): at each row time t_i the reference moves from the previous
  row to row i in blend_s seconds along p(tau) = 126 tau^5 - 420 tau^6 + 540 tau^7 - 315 tau^8
  + 70 tau^9 (tau = (t - t_i) / blend_s), then rests there until t_(i+1).  This polynomial is
  the lowest order with velocity, acceleration, jerk and snap all zero at both ends, so all
  derivatives to snap are continuous (the 5th derivative jumps at the ends) and the vehicle is
  at rest at every waypoint.  It starts moving at the table's switching time (causal: it never
  anticipates a row).  Yaw blends the same way.  Row 0 has no predecessor: start_sample() is row
  0 at rest, and the offboard process flies there from the ground first.
Frame: seed z-up -> NED in base.sample_from_zup.
"""
from __future__ import annotations

from dataclasses import dataclass

from . import jets
from .base import ReferenceSample, TrajectoryBase, TrajectoryError, sample_from_zup
from .fields import param, validate

_SRC = "003 Table 2"
# Table 2 rows (x, y, z up, m), one every segment_s seconds from t = 0 (reconstruction above).
WAYPOINTS_ZUP_M = ((0.6, 0.6, 0.6), (0.3, 0.6, 0.6), (0.3, 0.3, 0.6),
                   (0.6, 0.3, 0.6), (0.6, 0.6, 0.6), (0.6, 0.6, 0.0))
# Rest-to-rest polynomial with zero derivatives to 4th order at both ends ("smooth" profile).
_BLEND = jets.poly_tables((0.0, 0.0, 0.0, 0.0, 0.0, 126.0, -420.0, 540.0, -315.0, 70.0))


@dataclass(frozen=True)
class SquareParams:
    profile: str = param("smooth", "smooth (9th-order rest-to-rest blends) or step (the table)",
                         "chosen; step = the paper", choices=("smooth", "step"))
    segment_s: float = param(10.0, "time between rows of Table 2", _SRC, low=0.0, strict=True)
    blend_s: float = param(5.0, "smooth profile: time to move between rows (<= segment_s)",
                           "chosen", low=0.0, strict=True)
    yaw_zup_rad: float = param(0.5, "yaw of rows 0-4, seed frame (about up)", _SRC)
    final_yaw_zup_rad: float = param(0.0, "yaw of the last row (t = 50 s)", _SRC)
    base_altitude_m: float = param(0.0, "added to Table 2's z (up)", "chosen: z is above ground")
    duration_s: float = param(60.0, "length (last row held for one segment)", "chosen: not given",
                              low=0.0, strict=True)

    def __post_init__(self) -> None:
        validate(self, "square")
        if self.blend_s > self.segment_s:
            raise TrajectoryError(f"square: blend_s={self.blend_s:g} must be <= segment_s="
                                  f"{self.segment_s:g}")


class Square(TrajectoryBase):
    name = "square"
    Params = SquareParams
    source = _SRC

    def __init__(self, params: SquareParams) -> None:
        super().__init__(params)
        p = params
        last = len(WAYPOINTS_ZUP_M) - 1
        self._yaws = tuple(p.final_yaw_zup_rad if i == last else p.yaw_zup_rad
                           for i in range(last + 1))
        self._smooth = p.profile == "smooth"

    def jumps_s(self) -> tuple[float, ...]:
        """Step profile: the times of rows 1.. within the duration (each a jump); smooth: ()."""
        if self._smooth:
            return ()
        p = self.params
        return tuple(i * p.segment_s for i in range(1, len(WAYPOINTS_ZUP_M))
                     if i * p.segment_s <= p.duration_s)

    def _evaluate(self, t_s: float) -> ReferenceSample:
        p = self.params
        i = min(int(t_s // p.segment_s), len(WAYPOINTS_ZUP_M) - 1)
        x1, y1, z1 = WAYPOINTS_ZUP_M[i]
        yaw1 = self._yaws[i]
        tau = (t_s - i * p.segment_s) / p.blend_s
        if not self._smooth or i == 0 or tau >= 1.0:
            return sample_from_zup(t_s, jets.const(x1), jets.const(y1), jets.const(z1),
                                   jets.const(yaw1), p.base_altitude_m)
        x0, y0, z0 = WAYPOINTS_ZUP_M[i - 1]
        yaw0 = self._yaws[i - 1]
        s = jets.poly_of_time(_BLEND, tau, p.blend_s)
        return sample_from_zup(t_s, jets.affine(s, x1 - x0, x0), jets.affine(s, y1 - y0, y0),
                               jets.affine(s, z1 - z0, z0), jets.affine(s, yaw1 - yaw0, yaw0),
                               p.base_altitude_m)
