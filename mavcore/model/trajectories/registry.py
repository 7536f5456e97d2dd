"""The registry of trajectory kinds: build one from a kind name and CLI overrides, or from a spec.

``make_trajectory("lemniscate", {"rate_rad_s": "0.5"})`` is what the GCS does with
``--set rate_rad_s=0.5``; ``to_spec()`` / ``from_spec()`` carry the same thing as JSON to the
offboard process.  Every error is a TrajectoryError naming the valid kinds or keys.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Mapping

from .attitude import AttSine, AttStep
from .base import Trajectory, TrajectoryBase, TrajectoryError
from .helix import Helix
from .lemniscate import Lemniscate
from .fields import ParamInfo, convert, did_you_mean, param_table
from .quintic import Quintic
from .simple import Circle, Hover
from .square import Square

KINDS: dict[str, type[TrajectoryBase]] = {
    cls.name: cls for cls in (Lemniscate, Helix, Square, Quintic, Circle, Hover, AttStep, AttSine)}


def _kind_class(kind: Any) -> type[TrajectoryBase]:
    if not isinstance(kind, str) or kind not in KINDS:
        raise TrajectoryError(f"unknown trajectory kind {kind!r}{did_you_mean(str(kind), KINDS)};"
                              f" valid kinds: {', '.join(KINDS)}")
    return KINDS[kind]


def describe(kind: str) -> tuple[ParamInfo, ...]:
    """The parameter table of one kind (name, default, doc, seed source, choices)."""
    return param_table(_kind_class(kind).Params)


def typed_overrides(kind: str, overrides: Mapping[str, Any]) -> dict[str, Any]:
    """overrides with each value in its field's type, as make_trajectory reads them: numbers as
    float, choices as str (``{"radius_m": "1.5"}`` -> ``{"radius_m": 1.5}``). What a store or a
    configuration should record of ``--set key=value``. Raises TrajectoryError as
    make_trajectory does for an unknown kind or key or a value of the wrong type."""
    cls = _kind_class(kind)
    fields = {f.name: f for f in dataclasses.fields(cls.Params)}
    out: dict[str, Any] = {}
    for key, raw in overrides.items():
        if key not in fields:
            raise TrajectoryError(f"{kind}: unknown parameter {key!r}{did_you_mean(key, fields)}"
                                  f"; valid keys: {', '.join(fields)}")
        value = convert(kind, fields[key], raw)
        if fields[key].metadata["choices"] is None and isinstance(value, int) and \
                not isinstance(value, bool):
            value = float(value)   # validate() keeps numbers as float
        out[key] = value
    return out


def make_trajectory(kind: str, overrides: Mapping[str, str | float] | None = None,
                    base_altitude_m: float | None = None) -> Trajectory:
    """Build a trajectory of ``kind`` from its defaults, overridden by ``overrides``.

    overrides: parameter name -> value; strings (from ``--set key=value``) are converted to the
    field's type.  base_altitude_m (m, up), when given, sets the kind's ``base_altitude_m``
    parameter unless overrides set it too (the explicit key wins).
    Raises TrajectoryError for an unknown kind or key, or an invalid value.
    """
    cls = _kind_class(kind)
    fields = {f.name: f for f in dataclasses.fields(cls.Params)}
    values: dict[str, Any] = {}
    if base_altitude_m is not None:
        if "base_altitude_m" not in fields:
            raise TrajectoryError(f"{kind}: has no base altitude; valid keys: {', '.join(fields)}")
        values["base_altitude_m"] = base_altitude_m
    values.update(typed_overrides(kind, overrides or {}))
    return cls(cls.Params(**values))


def from_spec(spec: Mapping[str, Any]) -> Trajectory:
    """Inverse of ``to_spec()``: {"kind": str, "params": {name: value}} -> Trajectory."""
    if not isinstance(spec, Mapping):
        raise TrajectoryError(f"trajectory spec must be a mapping, not {type(spec).__name__}")
    extra = set(spec) - {"kind", "params"}
    if extra or "kind" not in spec:
        raise TrajectoryError(f"trajectory spec needs keys 'kind' and optional 'params', got "
                              f"{sorted(spec)}")
    params = spec.get("params", {})
    if not isinstance(params, Mapping):
        raise TrajectoryError(f"trajectory spec 'params' must be a mapping, not {params!r}")
    return make_trajectory(spec["kind"], params)
