"""The true disturbance of a row's scenario, read from the plant's scenario file as data (as
gcs_cli/sweep_scenario.py reads it, without importing the plant), evaluated with the plant's own
expression code (mavcore.model.expr): what an estimate flown in that scenario is compared with,
and what the feasibility table of `gcs reproduce 000` flies the reference against.

Only what is exact from the file alone is read (docs/scenarios.md): [signals], and
[[disturbance]] tables of kind "expression" (force / torque units, no noise) or "step"
(force_n / torque_nm from start_s for duration_s), each with its frame (ned or zup) and sign.
A scenario with wind, a mismatch, a payload, noise or any other disturbance kind is not read
(None): its estimate is shown without an error number.
"""
from __future__ import annotations

import math
import tomllib
from typing import Callable

from mavcore.model.expr import Expression
from mavcore.model.state import ExternalInput

CHANNELS = ("force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z")
# zup -> NED / FRD per channel (sitl_plant/environment/models.py: x kept, y and z flipped)
ZUP_FLIP = (1.0, -1.0, -1.0, 1.0, -1.0, -1.0)


class FileScenario:
    """A scenario file's additive disturbance as the plant applies it: sample(t_s, dt_s, state)
    -> ExternalInput (t_s: scenario time, which restarts at each iteration's sim reset)."""

    def __init__(self, name: str, signals, channels, steps) -> None:
        self.name, self.signals, self.channels, self.steps = name, signals, channels, steps

    def apply_mismatch(self, airframe):
        return airframe    # a file with a [mismatch] is not read (see the module doc)

    def sample(self, t_s: float, dt_s: float = 0.0, state=None) -> ExternalInput:
        values: list[float] = []
        for _, e in self.signals:
            values.append(e(t_s, values))
        acc = [0.0] * 6
        for i, k, e in self.channels:
            acc[i] += k * e(t_s, values)
        for t0, t1, vec in self.steps:
            if t0 <= t_s < t1:
                acc = [a + b for a, b in zip(acc, vec)]
        return ExternalInput(force_ned_n=tuple(acc[:3]), torque_frd_nm=tuple(acc[3:]))


def read_scenario(scenario: str) -> FileScenario | None:
    """The scenario's disturbance (FileScenario), or None when the file does not fix it
    exactly (see the module doc)."""
    from gcs_cli.sweep_scenario import base_text
    doc = tomllib.loads(base_text(scenario))
    if doc.get("wind") or doc.get("payload") or doc.get("mismatch"):
        return None
    signals: list[tuple[str, Expression]] = []
    for name, text in doc.get("signals", {}).items():
        signals.append((name, Expression(str(text), tuple(n for n, _ in signals))))
    names = tuple(n for n, _ in signals)
    channels, steps = [], []
    for d in doc.get("disturbance", []):
        kind = d.get("kind", "expression")
        flip = ZUP_FLIP if d.get("frame", "ned") == "zup" else (1.0,) * 6
        sign = float(d.get("sign", 1))
        if kind == "step":
            vec = list(d.get("force_n", (0.0,) * 3)) + list(d.get("torque_nm", (0.0,) * 3))
            start = float(d.get("start_s", 0.0))
            steps.append((start, start + float(d.get("duration_s", math.inf)),
                          [sign * f * float(v) for f, v in zip(flip, vec)]))
        elif kind == "expression" and d.get("units", "force") == "force":
            for i, ch in enumerate(CHANNELS):
                if ch in d:
                    channels.append((i, sign * flip[i], Expression(str(d[ch]), names)))
        else:
            return None
    exprs = [e for _, e in signals] + [e for _, _, e in channels]
    if any(e.noise for e in exprs):
        return None
    return FileScenario(scenario, signals, channels, steps)


def true_torque(scenario: str) -> Callable[[float], tuple[float, float, float]] | None:
    """t_s -> the external torque (N m, FRD) the scenario applies, or None (not exact)."""
    s = read_scenario(scenario)
    return None if s is None else (lambda t: s.sample(t).torque_frd_nm)
