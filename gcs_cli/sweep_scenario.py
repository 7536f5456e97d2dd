"""A study point's scenario: the base scenario file with the point's mismatch and disturbance
scale written into it (docs/sweeps.md, docs/scenarios.md for the format).

The GCS reads the plant's shipped scenario files as data (sitl_plant/scenarios/*.toml, found
where the installed package keeps them, without importing any plant module) or a file given
by path, and ships the derived text with the point's task: a worker on another machine writes
it into its scratch directory and starts its plant with it. The plant checks the file again.
"""
from __future__ import annotations

import importlib.util
import json
import math
import tomllib
from pathlib import Path
from typing import Any

from gcs_cli.args import FilesError, UsageError

OVERRIDES = ("mismatch.mass_scale", "mismatch.inertia_scale", "disturbance_scale")
CHANNELS = ("force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z")


def shipped_dir() -> Path | None:
    """Where the plant's shipped scenario files are (None when the plant is not installed)."""
    spec = importlib.util.find_spec("sitl_plant")   # a top-level package: nothing is imported
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(list(spec.submodule_search_locations)[0]) / "scenarios"


def base_text(name: str) -> str:
    """The text of a scenario: a shipped name or a path to a .toml file."""
    if name.endswith(".toml") or "/" in name:
        path = Path(name)
    else:
        d = shipped_dir()
        path = d / f"{name}.toml" if d is not None else Path(name)
        if d is not None and not path.is_file():
            from mavcore.model.trajectories.fields import did_you_mean
            names = sorted(p.stem for p in d.glob("*.toml"))
            raise UsageError(f"scenario {name!r}: unknown{did_you_mean(name, names)}; fix: use "
                             f"one of {', '.join(names)} or a path to a .toml file")
    try:
        return path.read_text()
    except OSError as exc:
        raise FilesError(f"scenario {name}: cannot read {path}: {exc.strerror or exc}; fix: "
                         "check the path") from None


def derive(name: str, values: dict[str, Any]) -> str | None:
    """The derived scenario's TOML text for a point's values, or None when the point changes
    nothing of the file (the plant is started with the name itself). UsageError naming the
    key when the base cannot take the change (a disturbance_scale of a non-expression
    disturbance)."""
    wanted = {k: values[k] for k in OVERRIDES if values.get(k) is not None}
    text = base_text(name)   # also checks that the scenario exists
    if not wanted:
        return None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UsageError(f"scenario {name}: not TOML: {exc}") from None
    if "mismatch.mass_scale" in wanted or "mismatch.inertia_scale" in wanted:
        mm = dict(data.get("mismatch", {}))
        for k in ("mass_scale", "inertia_scale"):
            if f"mismatch.{k}" in wanted:
                mm[k] = float(wanted[f"mismatch.{k}"])
        data["mismatch"] = mm
    scale = wanted.get("disturbance_scale")
    if scale is not None:
        out = []
        for i, dist in enumerate(data.get("disturbance", [])):
            if dist.get("kind", "expression") != "expression":
                raise UsageError(f"disturbance_scale: scenario {name} disturbance[{i}] is of "
                                 f"kind {dist['kind']!r}; fix: scale only expression "
                                 "disturbances (docs/scenarios.md), or drop disturbance_scale")
            dist = dict(dist)
            for ch in CHANNELS:
                if ch in dist:
                    dist[ch] = f"{float(scale)!r}*({dist[ch]})"
            out.append(dist)
        data["disturbance"] = out
    derived = dumps(data)
    if tomllib.loads(derived) != data:   # the emitter is small: never ship a changed file
        raise UsageError(f"scenario {name}: cannot rewrite it with the point's values; fix: "
                         "give the scenario as a file with the values in it")
    return derived


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "inf" if v == math.inf else "-inf" if v == -math.inf else \
            "nan" if math.isnan(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)   # a TOML basic string (JSON's escapes are TOML's)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{json.dumps(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def dumps(data: dict) -> str:
    """A TOML document of a scenario's shape: top-level values, tables, arrays of tables."""
    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, [v], False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v, True))
        else:
            lines.append(f"{json.dumps(k)} = {_value(v)}")
    for k, items, array in tables:
        for item in items:
            lines += ["", f"[[{json.dumps(k)}]]" if array else f"[{json.dumps(k)}]"]
            lines += [f"{json.dumps(kk)} = {_value(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"
