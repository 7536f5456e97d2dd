"""The fields of the trajectory kinds' parameter dataclasses, declared with their default, doc,
source and bounds: one table per kind feeds validation, the CLI (`--set key=value`), the spec and
docs/trajectories.md, as PX4 declares each parameter once in its *_params.yaml. (Not MAVLink
parameters: offboard/params.py maps these fields onto the offboard's PARAM_* table.)

Each kind's parameters are a frozen dataclass whose fields are declared with :func:`param`
(default, description, seed source, bounds or choices).  Numbers are stored as float, choices
as str; ``None`` marks a default that depends on another parameter and is resolved by the kind
(quintic: per segment) before validation, so a spec always holds concrete values.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from typing import Any, NamedTuple

from .base import TrajectoryError


def param(default: Any, doc: str, source: str = "chosen", *, low: float | None = None,
          strict: bool = False, choices: tuple[str, ...] | None = None) -> Any:
    """Declare one parameter: value must be >= low (> low if strict) or one of choices."""
    return dataclasses.field(default=default, metadata={
        "doc": doc, "source": source, "low": low, "strict": strict, "choices": choices})


class ParamInfo(NamedTuple):
    """One row of a kind's parameter table."""

    name: str
    default: Any
    doc: str
    source: str
    choices: tuple[str, ...] | None


def param_table(params_cls: type) -> tuple[ParamInfo, ...]:
    """The declared parameters of a Params dataclass, in declaration order."""
    return tuple(ParamInfo(f.name, f.default, f.metadata["doc"], f.metadata["source"],
                           f.metadata["choices"]) for f in dataclasses.fields(params_cls))


def did_you_mean(word: str, valid: tuple[str, ...] | list[str]) -> str:
    """' (did you mean 'x'?)' when a close match exists, else ''."""
    close = difflib.get_close_matches(word, list(valid), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def convert(kind: str, f: dataclasses.Field, raw: Any) -> Any:
    """A CLI string or a spec value -> the field's type (float or str choice), or raise."""
    choices = f.metadata["choices"]
    if choices is not None:
        if not isinstance(raw, str):
            raise TrajectoryError(f"{kind}: {f.name} must be one of {', '.join(choices)}, "
                                  f"not {raw!r}")
        return raw.strip()
    if isinstance(raw, str):
        try:
            return float(raw)
        except ValueError:
            raise TrajectoryError(f"{kind}: {f.name}={raw!r} is not a number") from None
    return raw


def validate(p: Any, kind: str) -> None:
    """Check every field of a Params instance; store numbers as float.  Call in __post_init__."""
    for f in dataclasses.fields(p):
        v = getattr(p, f.name)
        m = f.metadata
        if m["choices"] is not None:
            if v not in m["choices"]:
                hint = did_you_mean(str(v), m["choices"])
                raise TrajectoryError(f"{kind}: {f.name}={v!r} is not one of "
                                      f"{', '.join(m['choices'])}{hint}")
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise TrajectoryError(f"{kind}: {f.name}={v!r} is not a finite number")
        low = m["low"]
        if low is not None and (v < low or (m["strict"] and v == low)):
            raise TrajectoryError(f"{kind}: {f.name}={v!r} must be {'>' if m['strict'] else '>='}"
                                  f" {low:g}")
        object.__setattr__(p, f.name, float(v))
