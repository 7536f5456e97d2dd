"""Reference samples, the Trajectory protocol, the seed-frame conversion and the boundary hold.

Frames: every ReferenceSample is in world **NED** (metres, seconds), yaw about the down axis
(rad, 0 = north, positive towards east), as the rest of the project (mavcore/model/state.py).
The seed papers write their references z up (000 sec. 5, 001 eqs. 30-33, 003 Table 2, 004's
simulation section).  As the environment loader does for disturbances (docs/scenarios.md,
"Frames"), we read a seed's x, y, z as north, west, up and convert with the rotation by pi about x::

    north = x,   east = -y,   down = -(z + base_altitude_m),   yaw_ned = -yaw_zup

in :func:`sample_from_zup` and nowhere else.  ``base_altitude_m`` lifts references that pass
through z = 0 (000's z_d = sin(pi t / 5)) off the ground; each kind records its value in params.

Outside [0, duration_s] a trajectory holds its boundary position and yaw with all derivatives
zero (see TrajectoryBase.sample); the hold is what a vehicle waiting at the start or resting at
the end should be told.  References that do not start at rest (lemniscate, helix, circle) jump
in velocity at t = 0: the offboard process must first fly to ``start_sample()``.
"""
from __future__ import annotations

import dataclasses
from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

from ..airframe import GRAVITY_M_S2
from .jets import Jet, derivatives

Vec3 = tuple[float, float, float]


class TrajectoryError(ValueError):
    """A trajectory kind, parameter, value or spec is invalid; the message names the fix."""


class ReferenceSample(NamedTuple):
    """Reference state at time t_s (s since trajectory start), world NED, SI units."""

    t_s: float
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    acc_ned_m_s2: Vec3
    jerk_ned_m_s3: Vec3
    snap_ned_m_s4: Vec3
    yaw_rad: float            # not wrapped: continuous in time (wrap the error, not the reference)
    yaw_rate_rad_s: float
    yaw_acc_rad_s2: float


@runtime_checkable
class Trajectory(Protocol):
    """What the offboard controller and the GCS need from every trajectory kind."""

    name: str                 # the kind, a key of KINDS
    duration_s: float
    params: Any               # frozen dataclass of the kind's parameters (units in field names)

    def sample(self, t_s: float) -> ReferenceSample:
        """Reference at t_s; outside [0, duration_s] the boundary state with zero derivatives."""
        ...

    def start_sample(self) -> ReferenceSample:
        """Position and yaw at t = 0, at rest: where to fly (and stop) before starting."""
        ...

    def to_spec(self) -> dict[str, Any]:
        """JSON-able {"kind": name, "params": {...}}; registry.from_spec inverts it."""
        ...


def _assemble(t_s: float, n: Jet, e: Jet, d: Jet, yaw: Jet) -> ReferenceSample:
    return ReferenceSample(t_s, (n[0], e[0], d[0]), (n[1], e[1], d[1]), (n[2], e[2], d[2]),
                           (n[3], e[3], d[3]), (n[4], e[4], d[4]), yaw[0], yaw[1], yaw[2])


def sample_from_ned(t_s: float, north: Jet, east: Jet, down: Jet, yaw: Jet) -> ReferenceSample:
    """Sample from Taylor jets (jets.py) already in NED (m) and yaw about down (rad)."""
    return _assemble(t_s, derivatives(north), derivatives(east), derivatives(down),
                     derivatives(yaw))


def sample_from_zup(t_s: float, x: Jet, y: Jet, z_up: Jet, yaw_zup: Jet,
                    base_altitude_m: float) -> ReferenceSample:
    """Sample from Taylor jets in a seed's frame (x north, y west, z up, m; yaw about up, rad).

    The one place seed (z-up) references become NED: north = x, east = -y,
    down = -(z + base_altitude_m), yaw = -yaw_zup (rotation by pi about x).
    """
    n = derivatives(x)
    y_d = derivatives(y)
    z_d = derivatives(z_up)
    w_d = derivatives(yaw_zup)
    # 0.0 - v rather than -v: a zero stays +0.0 (no "-0.0" in specs, logs and CSV files)
    return _assemble(t_s, n, (0.0 - y_d[0], 0.0 - y_d[1], 0.0 - y_d[2], 0.0 - y_d[3], 0.0 - y_d[4]),
                     (0.0 - z_d[0] - base_altitude_m, 0.0 - z_d[1], 0.0 - z_d[2], 0.0 - z_d[3],
                      0.0 - z_d[4]),
                     (0.0 - w_d[0], 0.0 - w_d[1], 0.0 - w_d[2], 0.0, 0.0))


_REST = (0.0, 0.0, 0.0)


def at_rest(s: ReferenceSample, t_s: float) -> ReferenceSample:
    """s's position and yaw at time t_s with every derivative zero."""
    return ReferenceSample(t_s, s.pos_ned_m, _REST, _REST, _REST, _REST, s.yaw_rad, 0.0, 0.0)


class TrajectoryBase:
    """Shared behaviour of the kinds: boundary hold, start sample, spec.

    A subclass sets ``name``, ``Params`` (frozen dataclass with ``duration_s``) and ``source``
    (seed document and equations) and implements ``_evaluate(t_s)`` for 0 <= t_s <= duration_s.
    """

    name: ClassVar[str]
    Params: ClassVar[type]
    source: ClassVar[str]

    def __init__(self, params: Any) -> None:
        if not isinstance(params, self.Params):
            raise TrajectoryError(f"{self.name}: params must be {self.Params.__name__}, "
                                  f"not {type(params).__name__}")
        self.params = params
        self.duration_s: float = params.duration_s
        self._edges: tuple[ReferenceSample, ReferenceSample] | None = None

    def _evaluate(self, t_s: float) -> ReferenceSample:   # pragma: no cover - abstract
        raise NotImplementedError

    def _boundary(self) -> tuple[ReferenceSample, ReferenceSample]:
        if self._edges is None:
            self._edges = (at_rest(self._evaluate(0.0), 0.0),
                           at_rest(self._evaluate(self.duration_s), self.duration_s))
        return self._edges

    def sample(self, t_s: float) -> ReferenceSample:
        """Reference at t_s (s); before 0 / after duration_s: the boundary state, at rest."""
        if 0.0 <= t_s <= self.duration_s:
            return self._evaluate(t_s)
        if t_s != t_s:
            raise TrajectoryError(f"{self.name}: sample time is NaN")
        edge = self._boundary()[0 if t_s < 0.0 else 1]
        return edge._replace(t_s=t_s)

    def start_sample(self) -> ReferenceSample:
        """Position and yaw at t = 0 with zero derivatives (fly here first)."""
        return self._boundary()[0]

    def jumps_s(self) -> tuple[float, ...]:
        """Times (s) in (0, duration_s] where the position or yaw jumps (a step: infinite speed
        and acceleration there, which sample() cannot report); () for a continuous reference.
        summarize() calls the peaks unbounded when there are any."""
        return ()

    def to_spec(self) -> dict[str, Any]:
        """JSON-able {"kind": ..., "params": {...}} (floats and strings only)."""
        return {"kind": self.name, "params": dataclasses.asdict(self.params)}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"
