"""Baseline: a tiny fixed pure-Python workload, measured in the same run as the benchmarks.

Every other number is also printed divided by this one, so that results taken on different
machines (or on one machine under different load) can be compared: a faster interpreter or CPU
raises the baseline and the benchmarks together.  The workload is a plain-float RK4 of a damped
oscillator, the same kind of work as the physics step (float arithmetic and function calls, no
allocation-heavy containers).  Prints one JSON line: steps_per_s (the median of 5 repeats).
"""
from __future__ import annotations

import statistics
import time

from benchmarks.common import emit

STEPS = 100_000


def _f(x: float, v: float) -> tuple[float, float]:
    return v, -4.0 * x - 0.1 * v


def workload(steps: int = STEPS) -> float:
    """Integrate x'' = -4x - 0.1x' with RK4 at dt = 1 ms; returns x (so it cannot be skipped)."""
    x, v, h = 1.0, 0.0, 1e-3
    for _ in range(steps):
        k1x, k1v = _f(x, v)
        k2x, k2v = _f(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
        k3x, k3v = _f(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
        k4x, k4v = _f(x + h * k3x, v + h * k3v)
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return x


def run(repeats: int = 5) -> dict:
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        workload()
        rates.append(STEPS / (time.perf_counter() - t0))
    return {"steps_per_s": statistics.median(rates), "repeats": repeats}


if __name__ == "__main__":
    emit(run())
