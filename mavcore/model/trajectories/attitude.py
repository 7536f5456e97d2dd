"""Attitude tests of seed 002 as trajectory kinds: hold a hover point, command an attitude step
(``att_step``) or sinusoid (``att_sine``) on one Euler channel.

Source: 002_012cba0d8ba4afb8.txt, sec. 5 "simulation validation": "step changes and sinusoidal
attitude references" while hovering, metrics of Table 4 (settling time, overshoot, IAE). 002
gives neither step size, sinusoid nor timing; the defaults are those of the pure harness
(STEP_RAD, STEP_T_S, SINE_HZ below: 0.2 rad at t = 1 s, 0.5 Hz; docs/controllers/results-seed002.md).

These are ordinary trajectory kinds: ``sample(t)`` holds the hover point (north_m, east_m,
base_altitude_m up, yaw 0) for every t, so every law, the trial runner and the position metrics
work with them. The attitude reference itself comes from the extra method
``attitude(t_s, thrust_n) -> AttitudeReference`` (defined here), which the offboard node feeds
to laws that have ``update_attitude`` (docs/protocol.md, "Attitude tests"); it is
``AttitudeTest.reference`` (below), which the pure harness (studies/attitude_harness.py) flies
too, so the link test and the harness fly the same reference.

Deviation from the harness: the harness hovers at 2 km with thrust = weight. Over the link the
vehicle flies a few metres up, so the reference thrust is ``thrust_n / (cos(roll) cos(pitch))``
(vertical thrust stays at thrust_n: altitude is kept while tilted, 2 % more thrust at 0.2 rad).
The vehicle still accelerates sideways while tilted (g tan(0.2) = 2 m/s^2): a roll or pitch step
drifts about 25 m in 5 s, which is why duration_s is short; the position metrics of such a run
measure that drift, not tracking.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

from .base import ReferenceSample, TrajectoryBase, TrajectoryError, Vec3
from .fields import param, validate
from .simple import Hover, HoverParams

_SRC = "002 sec. 5"
_HARNESS = "chosen: 002 gives none; as studies/attitude_harness.py"
AXES = ("roll", "pitch", "yaw")
# 002 gives neither step size nor sinusoid: 0.2 rad at t = 1 s, 0.2 rad at 0.5 Hz
# (docs/controllers/results-seed002.md).
STEP_RAD, STEP_T_S, SINE_HZ = 0.2, 1.0, 0.5

ZERO3: Vec3 = (0.0, 0.0, 0.0)


class AttitudeReference(NamedTuple):
    """Desired attitude at t_s (s): Euler angles (rad), their rates (rad/s) and accelerations
    (rad/s^2), ZYX, body FRD -> NED; collective thrust (N, along body -z)."""

    t_s: float
    euler_rad: Vec3
    rates_rad_s: Vec3
    acc_rad_s2: Vec3
    thrust_n: float


def hold(t_s: float, euler_rad: Vec3, thrust_n: float) -> AttitudeReference:
    """A constant attitude (zero rate and acceleration)."""
    return AttitudeReference(t_s, euler_rad, ZERO3, ZERO3, thrust_n)


class AttitudeTest(NamedTuple):
    """A step (kind "step", at t0_s) or sinusoid (kind "sine", A sin(2 pi f (t - t0))) of
    amplitude_rad on channel axis (0 roll, 1 pitch, 2 yaw); the other channels hold 0."""

    kind: str
    axis: int
    amplitude_rad: float = STEP_RAD
    t0_s: float = STEP_T_S
    freq_hz: float = SINE_HZ

    def reference(self, t_s: float, thrust_n: float) -> AttitudeReference:
        ang, rate, acc = [0.0] * 3, [0.0] * 3, [0.0] * 3
        if t_s >= self.t0_s:
            if self.kind == "step":
                ang[self.axis] = self.amplitude_rad
            else:
                w = 2.0 * math.pi * self.freq_hz
                x = w * (t_s - self.t0_s)
                ang[self.axis] = self.amplitude_rad * math.sin(x)
                rate[self.axis] = self.amplitude_rad * w * math.cos(x)
                acc[self.axis] = -self.amplitude_rad * w * w * math.sin(x)
        return AttitudeReference(t_s, tuple(ang), tuple(rate), tuple(acc), thrust_n)


def _check_window(p: Any, kind: str) -> None:
    validate(p, kind)
    if p.t0_s >= p.duration_s:
        raise TrajectoryError(f"{kind}: t0_s={p.t0_s:g} must be before duration_s="
                              f"{p.duration_s:g}")


@dataclass(frozen=True)
class AttStepParams:
    axis: str = param("roll", "Euler channel (ZYX, FRD -> NED) that is stepped", _SRC,
                      choices=AXES)
    amplitude_rad: float = param(0.2, "step size", _HARNESS)
    t0_s: float = param(1.0, "time of the step (metrics from here on)", _HARNESS, low=0.0)
    north_m: float = param(0.0, "hover point, north", "chosen")
    east_m: float = param(0.0, "hover point, east", "chosen")
    base_altitude_m: float = param(5.0, "hover height above the NED origin (up)", "chosen")
    duration_s: float = param(6.0, "length (5 s after the step: > 4x the slowest settling of "
                              "docs/controllers/results-seed002.md; short because a tilt "
                              "drifts)", "chosen",
                              low=0.0, strict=True)

    def __post_init__(self) -> None:
        _check_window(self, "att_step")


@dataclass(frozen=True)
class AttSineParams:
    axis: str = param("roll", "Euler channel (ZYX, FRD -> NED) of the sinusoid", _SRC,
                      choices=AXES)
    amplitude_rad: float = param(0.2, "amplitude", _HARNESS)
    freq_hz: float = param(0.5, "frequency", _HARNESS, low=0.0, strict=True)
    t0_s: float = param(1.0, "start of the sinusoid (metrics from here on)", _HARNESS, low=0.0)
    north_m: float = param(0.0, "hover point, north", "chosen")
    east_m: float = param(0.0, "hover point, east", "chosen")
    base_altitude_m: float = param(5.0, "hover height above the NED origin (up)", "chosen")
    duration_s: float = param(10.0, "length", "chosen", low=0.0, strict=True)

    def __post_init__(self) -> None:
        _check_window(self, "att_sine")


class AttStep(TrajectoryBase):
    """Hover point as the position reference; a step on one Euler channel from attitude()."""

    name = "att_step"
    Params = AttStepParams
    source = _SRC
    shape = "step"     # AttitudeTest.kind

    def __init__(self, params: Any) -> None:
        super().__init__(params)
        p = params
        self.axis_index: int = AXES.index(p.axis)
        self._hover = Hover(HoverParams(p.north_m, p.east_m, p.base_altitude_m, 0.0,
                                        p.duration_s))
        self._test = None

    def _evaluate(self, t_s: float) -> ReferenceSample:
        return self._hover.sample(t_s)

    @property
    def metrics_from_s(self) -> float:
        """Start of the attitude metrics' window (s of trial time): the step or sine onset."""
        return self.params.t0_s

    @property
    def step_rad(self) -> float | None:
        """The step size (rad) for settling time and overshoot; None for a sinusoid."""
        return self.params.amplitude_rad if self.shape == "step" else None

    def attitude(self, t_s: float, thrust_n: float):
        """AttitudeReference at trial time t_s (s): Euler angles (rad) and their derivatives,
        ZYX body FRD -> NED; thrust (N) = thrust_n (hover) / (cos roll cos pitch)."""
        if self._test is None:
            p = self.params
            self._test = AttitudeTest(self.shape, self.axis_index, p.amplitude_rad, p.t0_s,
                                      getattr(p, "freq_hz", 0.0))
        ref = self._test.reference(t_s, thrust_n)
        roll, pitch = ref.euler_rad[0], ref.euler_rad[1]
        return ref._replace(thrust_n=thrust_n / (math.cos(roll) * math.cos(pitch)))


class AttSine(AttStep):
    """Hover point as the position reference; A sin(2 pi f (t - t0)) on one Euler channel."""

    name = "att_sine"
    Params = AttSineParams
    shape = "sine"


__all__ = ["AXES", "AttStep", "AttSine", "AttStepParams", "AttSineParams"]
