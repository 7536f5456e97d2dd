"""Scenario: the environment of one simulated flight, summed from wind and disturbance components.

``Scenario.sample(t_s, dt_s, state) -> ExternalInput`` is called once per integration step of the
caller (the plant: once per chunk of at most one control period, held over it; the physics
benchmark: every 1 kHz step) with t_s = scenario time since the last reset (docs/architecture.md,
"Time" (reset)). Each call advances the stochastic components by dt_s, so a caller must call it
exactly once per step it integrates.
``reset(seed)`` restarts the clock-free components and every noise stream from the seed: same
scenario + same seed -> bit-identical sequence.

Model mismatch (seed 003 sec. 4.2, case 2: +-30 % on m and Ixx, Iyy, Izz): the plant flies the
airframe ``apply_mismatch(airframe)`` while the controllers keep the nominal one.

Faults (seed 002 sec. 5: 0.2 rad roll bias at t = 10 s) are parsed and exposed as data only; the
component that injects them lives elsewhere.
"""
from __future__ import annotations

import dataclasses
from typing import NamedTuple, Sequence

import numpy as np

from sitl_plant.environment.expr import Expression
from sitl_plant.environment.models import Disturbance, Wind
from mavcore.model.payload import PayloadParams
from mavcore.model.state import NO_EXTERNAL, ZERO3, ExternalInput, Vec3, VehicleState


class Mismatch(NamedTuple):
    """Plant / controller-model mismatch: true = nominal * scale (dimensionless)."""

    mass_scale: float = 1.0
    inertia_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)

    @property
    def is_identity(self) -> bool:
        return self.mass_scale == 1.0 and self.inertia_scale == (1.0, 1.0, 1.0)


class Fault(NamedTuple):
    """A scheduled fault, data only: from time_s on, ``channel`` suffers ``type`` of ``value``.

    type: "bias" (add value), "drift" (add value * (t - time_s)), "scale" (multiply by value),
    "stuck" (hold value).  unit: the unit of value ("rad", "rad/s", "m", "1", ...).
    duration_s: how long it lasts (inf = to the end of the trial).
    """

    time_s: float
    channel: str
    type: str
    value: float
    unit: str
    duration_s: float = float("inf")


class Scenario:
    """A loaded scenario; build it with :func:`sitl_plant.environment.load_scenario`."""

    def __init__(self, *, name: str, description: str, seed: int,
                 signals: Sequence[tuple[str, Expression]] = (),
                 winds: Sequence[Wind] = (), disturbances: Sequence[Disturbance] = (),
                 mismatch: Mismatch = Mismatch(), faults: Sequence[Fault] = (),
                 airframe: str | None = None, base_altitude_m: float | None = None,
                 as_in_paper: bool = True, source: str = "",
                 payload: PayloadParams | None = None,
                 payload_reset_offset_ned_m: Vec3 = ZERO3,
                 payload_disturbances: Sequence[Disturbance] = ()) -> None:
        self.name = name
        self.description = description
        self.airframe = airframe
        self.base_altitude_m = base_altitude_m
        self.mismatch = mismatch
        self.faults = tuple(faults)
        self.as_in_paper = as_in_paper
        self.source = source
        self.signal_names = tuple(n for n, _ in signals)
        self._signal_fns = [e for _, e in signals]
        self._signals = [0.0] * len(self._signal_fns)
        self._winds = list(winds)
        self._dists = list(disturbances)
        # Seed 004's cable-suspended payload ([payload] table): what the physics attaches, the
        # shift of vehicle and payload at every trial reset, and the forces on the payload.
        self.payload = payload
        self.payload_reset_offset_ned_m = tuple(payload_reset_offset_ned_m)
        self._pdists = list(payload_disturbances)
        self._empty = not (self._signal_fns or self._winds or self._dists or self._pdists)
        self.seed = int(seed)
        self.reset(seed)

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, seed={self.seed})"

    @property
    def is_empty(self) -> bool:
        return self._empty

    def reset(self, seed: int | None = None) -> None:
        """Restart every noise stream and filter state from ``seed`` (None: the current seed)."""
        if seed is not None:
            self.seed = int(seed)
        streams = [s for e in self._signal_fns for s in e.noise]
        for comp in (*self._winds, *self._dists, *self._pdists):
            streams.extend(comp.streams)
        # One child per stream, in file order: adding a later component leaves earlier ones'
        # sequences unchanged.
        for stream, child in zip(streams, np.random.SeedSequence(self.seed).spawn(len(streams))):
            stream.reset(child)
        for comp in (*self._winds, *self._dists, *self._pdists):
            comp.reset()

    def sample(self, t_s: float, dt_s: float, state: VehicleState) -> ExternalInput:
        """Environment over the step [t_s, t_s + dt_s).

        t_s: scenario time since the last reset (s); dt_s: the physics step (s), by which the
        stochastic components advance; state: the vehicle state at t_s (NED / FRD).
        Returns wind (NED, m/s), additive force (NED, N) and torque (body FRD, N*m).
        """
        if self._empty:
            return NO_EXTERNAL
        sig = self._signals
        for i, fn in enumerate(self._signal_fns):
            sig[i] = fn(t_s, sig)
        wn = we = wd = 0.0
        for w in self._winds:
            a, b, c = w.wind(t_s, dt_s, state)
            wn += a
            we += b
            wd += c
        wind = (wn, we, wd)
        if not self._dists:
            return ExternalInput(wind)
        acc = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        for d in self._dists:
            d.add(t_s, dt_s, state, wind, sig, acc)
        return ExternalInput(wind, (acc[0], acc[1], acc[2]), (acc[3], acc[4], acc[5]))

    def sample_with_payload(self, t_s: float, dt_s: float,
                            state: VehicleState) -> tuple[ExternalInput, Vec3]:
        """As sample, and the external force on the payload (NED, N: the disturbances with
        target = "payload", seed 004's Delta_v) over the same step; the wind blows on both."""
        ext = self.sample(t_s, dt_s, state)
        if not self._pdists:
            return ext, ZERO3
        acc = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        for d in self._pdists:
            d.add(t_s, dt_s, state, ext.wind_ned_m_s, self._signals, acc)
        return ext, (acc[0], acc[1], acc[2])

    def apply_mismatch(self, airframe):
        """The plant's airframe: ``airframe`` with mass_kg and inertia_kg_m2 scaled by mismatch.

        Works on any frozen dataclass with ``mass_kg`` (kg) and ``inertia_kg_m2`` (3-tuple,
        kg*m^2, body FRD principal axes); returns the same object when there is no mismatch.
        """
        if self.mismatch.is_identity:
            return airframe
        if not dataclasses.is_dataclass(airframe) or isinstance(airframe, type):
            raise TypeError(f"apply_mismatch needs a dataclass instance, got {airframe!r}")
        names = {f.name for f in dataclasses.fields(airframe)}
        missing = {"mass_kg", "inertia_kg_m2"} - names
        if missing:
            raise TypeError(f"apply_mismatch: {type(airframe).__name__} has no "
                            f"{', '.join(sorted(missing))}")
        inertia = tuple(float(i) * s for i, s in zip(airframe.inertia_kg_m2,
                                                     self.mismatch.inertia_scale))
        return dataclasses.replace(airframe, mass_kg=airframe.mass_kg * self.mismatch.mass_scale,
                                   inertia_kg_m2=inertia)
