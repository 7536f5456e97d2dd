"""Shared helpers of the benchmarks: the circle job, RMSE, fresh-process runs with JSON results.

Each benchmark module is also a script that prints one JSON object on its last stdout line, so
``python -m benchmarks`` runs every measurement in a fresh interpreter (no warm caches, no backend
chosen at import by an earlier measurement) and collects the results.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from typing import NamedTuple

# The side-by-side job with RotorPy (benchmarks/rotorpy_circle.py, its ThreeDCircularTraj):
# horizontal circle, radius 1 m, 0.2 Hz (1.26 m/s), 1 m above ground, 20 simulated seconds,
# starting at rest on the circle.
CIRCLE_RADIUS_M = 1.0
CIRCLE_FREQ_HZ = 0.2
CIRCLE_HEIGHT_M = 1.0
CIRCLE_DURATION_S = 20.0


class CircleRef(NamedTuple):
    """Circle reference at one time, NED (m, m/s, m/s^2)."""

    pos_ned_m: tuple[float, float, float]
    vel_ned_m_s: tuple[float, float, float]
    acc_ned_m_s2: tuple[float, float, float]


def circle_ref_ned(t_s: float) -> CircleRef:
    """RotorPy's ThreeDCircularTraj(center (0,0,1), radius (1,1,0), 0.2 Hz), ENU -> NED.

    RotorPy's world frame is ENU (x east, y north, z up), so north = y, east = x, down = -z:
    the same points flown in the same sense, starting at east = 1 m.
    """
    w = 2.0 * math.pi * CIRCLE_FREQ_HZ
    c, s = math.cos(w * t_s), math.sin(w * t_s)
    r = CIRCLE_RADIUS_M
    return CircleRef((r * s, r * c, -CIRCLE_HEIGHT_M), (r * w * c, -r * w * s, 0.0),
                     (-r * w * w * s, -r * w * w * c, 0.0))


def cpu_s(pid: int) -> float | None:
    """User + system CPU seconds of a process (Linux /proc; None elsewhere or once it is gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rmse(errors_m: list[float]) -> float:
    """Root mean square of a list of position error norms (m)."""
    return math.sqrt(math.fsum(e * e for e in errors_m) / max(len(errors_m), 1))


def emit(result: dict) -> None:
    """Print a benchmark result as the last stdout line (read by :func:`run_module`)."""
    print(json.dumps(result), flush=True)


def run_module(module: str, *args: str, env: dict | None = None, timeout_s: float = 120.0
               ) -> dict:
    """Run ``python -m module args`` in a fresh interpreter; return its JSON result line.

    On failure the result is {"error": text} so that one broken piece does not hide the others.
    """
    full_env = dict(os.environ, **(env or {}))
    try:
        proc = subprocess.run([sys.executable, "-m", module, *args], capture_output=True,
                              text=True, env=full_env, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return {"error": f"{module} timed out after {timeout_s} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        return {"error": f"{module} exit {proc.returncode}: " + " | ".join(tail)}
    return json.loads(lines[-1])
