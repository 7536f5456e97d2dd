"""Wind and disturbance components that a Scenario sums each step (pure, no I/O).

Two small protocols (docs/scenarios.md, "Models"):

- a *wind* component: ``wind(t_s, dt_s, state) -> (n, e, d)`` air velocity in NED, m/s;
- a *disturbance* component: ``add(t_s, dt_s, state, wind_ned_m_s, signals, acc)`` adds into
  ``acc = [F_n, F_e, F_d, tau_x, tau_y, tau_z]`` (force NED in N, torque body FRD in N*m).

Both expose ``streams`` (the noise streams they own, re-seeded by the scenario) and ``reset()``
(called after re-seeding).  Components take plain floats: this runs at up to 1 kHz.

Paper frames: the seed papers write the dynamics with z up (000 eqs. of sec. 2, 001 eqs. 2-7,
002 eq. of motion, 003 eq. 8, 004's helix with z = 0.1 t + 1).  A component given
``frame = "zup"`` reads its vectors as world x-north / y-west / z-up and body x-forward / y-left /
z-up (FLU) and converts with the rotation by pi about x, (x, y, z) -> (x, -y, -z), in
:func:`zup_to_ned_frd` and nowhere else.
"""
from __future__ import annotations

import math
from typing import Protocol, Sequence

from sitl_plant.environment.expr import Expression
from sitl_plant.environment.noise import NoiseStream
from sitl_plant.environment.processes import Filter
from mavcore.model.state import Vec3, VehicleState

# Channel order of the accumulator and of the files' force_x .. torque_z keys.
CHANNELS = ("force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z")
# Per-channel sign of the z-up (NWU world / FLU body) -> NED / FRD rotation by pi about x.
_ZUP_FLIP = (1.0, -1.0, -1.0, 1.0, -1.0, -1.0)
FRAMES = ("ned", "zup")


def zup_to_ned_frd(frame: str, channel: int) -> float:
    """Sign that takes channel ``channel`` (index in CHANNELS) from ``frame`` to NED / FRD."""
    return _ZUP_FLIP[channel] if frame == "zup" else 1.0


class Wind(Protocol):
    streams: list[NoiseStream]

    def reset(self) -> None: ...
    def wind(self, t_s: float, dt_s: float, state: VehicleState) -> Vec3: ...


class Disturbance(Protocol):
    streams: list[NoiseStream]

    def reset(self) -> None: ...
    def add(self, t_s: float, dt_s: float, state: VehicleState, wind_ned_m_s: Vec3,
            signals: list, acc: list) -> None: ...


class ConstantWind:
    """Steady wind, NED m/s."""

    def __init__(self, ned_m_s: Vec3) -> None:
        self.ned_m_s = tuple(float(v) for v in ned_m_s)
        self.streams: list[NoiseStream] = []

    def reset(self) -> None:
        pass

    def wind(self, t_s, dt_s, state):
        return self.ned_m_s


class StepWind:
    """Step gust: ``ned_m_s`` for start_s <= t < start_s + duration_s, else zero."""

    def __init__(self, start_s: float, duration_s: float, ned_m_s: Vec3) -> None:
        self.start_s, self.end_s = start_s, start_s + duration_s
        self.ned_m_s = tuple(float(v) for v in ned_m_s)
        self.streams: list[NoiseStream] = []

    def reset(self) -> None:
        pass

    def wind(self, t_s, dt_s, state):
        return self.ned_m_s if self.start_s <= t_s < self.end_s else (0.0, 0.0, 0.0)


class FilteredWind:
    """Three coloured-noise filters (Gauss-Markov or Dryden u/v/w) giving a wind vector.

    The filter outputs are along (u, v, w) = (towards heading_rad, its right, down); for
    Gauss-Markov heading_rad = 0 so (u, v, w) = (north, east, down).
    """

    def __init__(self, filters: Sequence[Filter], heading_rad: float = 0.0) -> None:
        self.filters = list(filters)
        self.cos_h, self.sin_h = math.cos(heading_rad), math.sin(heading_rad)
        self.stream = NoiseStream("normal")
        self.streams = [self.stream]

    def reset(self) -> None:
        for f in self.filters:
            f.reset(self.stream)

    def wind(self, t_s, dt_s, state):
        fu, fv, fw = self.filters
        s = self.stream
        u, v, w = fu.step(dt_s, s), fv.step(dt_s, s), fw.step(dt_s, s)
        return (u * self.cos_h - v * self.sin_h, u * self.sin_h + v * self.cos_h, w)


class ExpressionDisturbance:
    """Additive force / torque from per-channel expressions.

    ``gains[i]`` already folds the file's sign, the z-up -> NED/FRD flip and, for
    ``units = "acceleration"``, the (mismatched) mass or axis inertia, so a channel costs one
    expression call and one multiply.
    """

    def __init__(self, channels: Sequence[tuple[int, float, Expression]]) -> None:
        self.channels = [(i, k, e) for i, k, e in channels]
        self.streams = [s for _, _, e in self.channels for s in e.noise]

    def reset(self) -> None:
        pass

    def add(self, t_s, dt_s, state, wind_ned_m_s, signals, acc):
        for i, k, e in self.channels:
            acc[i] += k * e(t_s, signals)


class StepDisturbance:
    """Step force/torque: ``values`` (6, NED / FRD) for start_s <= t < start_s + duration_s."""

    def __init__(self, start_s: float, duration_s: float, values: Sequence[float]) -> None:
        self.start_s, self.end_s = start_s, start_s + duration_s
        self.nonzero = [(i, float(v)) for i, v in enumerate(values) if v != 0.0]
        self.streams: list[NoiseStream] = []

    def reset(self) -> None:
        pass

    def add(self, t_s, dt_s, state, wind_ned_m_s, signals, acc):
        if self.start_s <= t_s < self.end_s:
            for i, v in self.nonzero:
                acc[i] += v


class GaussMarkovDisturbance:
    """Gauss-Markov force / torque on chosen channels, ``gains`` folding sign and frame."""

    def __init__(self, channels: Sequence[tuple[int, float, Filter]]) -> None:
        self.channels = list(channels)
        self.stream = NoiseStream("normal")
        self.streams = [self.stream]

    def reset(self) -> None:
        for _, _, f in self.channels:
            f.reset(self.stream)

    def add(self, t_s, dt_s, state, wind_ned_m_s, signals, acc):
        s = self.stream
        for i, k, f in self.channels:
            acc[i] += k * f.step(dt_s, s)


class LinearDrag:
    """Linear drag F = -k_f * (v - wind) (NED), tau = -k_t * omega (FRD), seed 003 eqs. 8, 10.

    k_f in N/(m/s) per NED axis, k_t in N*m/(rad/s) per body axis.  Seed 003 gives equal
    coefficients on all axes (Table 1, k1..k6 = 5.567e-4), so the NED/body distinction of the
    diagonal does not matter for the shipped scenario.
    """

    def __init__(self, force_n_per_m_s: Vec3, torque_nm_per_rad_s: Vec3) -> None:
        self.kf = tuple(float(v) for v in force_n_per_m_s)
        self.kt = tuple(float(v) for v in torque_nm_per_rad_s)
        self.streams: list[NoiseStream] = []

    def reset(self) -> None:
        pass

    def add(self, t_s, dt_s, state, wind_ned_m_s, signals, acc):
        v, w, om = state.vel_ned_m_s, wind_ned_m_s, state.omega_frd_rad_s
        kf, kt = self.kf, self.kt
        acc[0] -= kf[0] * (v[0] - w[0])
        acc[1] -= kf[1] * (v[1] - w[1])
        acc[2] -= kf[2] * (v[2] - w[2])
        acc[3] -= kt[0] * om[0]
        acc[4] -= kt[1] * om[1]
        acc[5] -= kt[2] * om[2]
