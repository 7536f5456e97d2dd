"""Seeded noise streams for the 1 kHz loop: numpy draws in blocks, handed out as Python floats.

Each stochastic element of a scenario owns one stream.  The scenario spawns one child
:class:`numpy.random.SeedSequence` per stream from its seed, in file order, so the same scenario
and seed give a bit-identical sequence, and re-seeding (reset) restarts every stream.

Drawing one numpy scalar costs about a microsecond; a block of 1024 drawn at once and converted
with ``tolist()`` costs a few nanoseconds per value, which keeps ``Scenario.sample`` cheap.
"""
from __future__ import annotations

import numpy as np

BLOCK = 1024


class NoiseStream:
    """Uniform [0, 1) (``kind="uniform"``) or standard normal (``kind="normal"``) floats."""

    __slots__ = ("kind", "_rng", "_buf", "_i")

    def __init__(self, kind: str) -> None:
        if kind not in ("uniform", "normal"):
            raise ValueError(f"noise kind must be 'uniform' or 'normal', not {kind!r}")
        self.kind = kind
        self._rng: np.random.Generator | None = None
        self._buf: list[float] = []
        self._i = 0

    def reset(self, seed_seq: np.random.SeedSequence) -> None:
        """Restart the stream from ``seed_seq`` (a child of the scenario's seed)."""
        self._rng = np.random.Generator(np.random.PCG64(seed_seq))
        self._buf = []
        self._i = 0

    def next(self) -> float:
        i = self._i
        if i >= len(self._buf):
            self._refill()
            i = 0
        self._i = i + 1
        return self._buf[i]

    def _refill(self) -> None:
        if self._rng is None:
            raise RuntimeError("noise stream used before reset(seed): the scenario seeds it")
        draw = self._rng.random if self.kind == "uniform" else self._rng.standard_normal
        self._buf = draw(BLOCK).tolist()
