"""Mission files of `gcs mission`: TOML parsed into typed step records, validated before flight.

Pure apart from reading the file: every problem is one MissionError naming the file, the step
number (1-based, in file order) and the key, with the valid keys and a did-you-mean.

    [mission]
    name = "demo"                 # optional: the file name
    description = "..."           # optional
    airframe = "x500"             # optional, used with --spawn (and for the feasibility check)
    scenario = "calm"             # optional, used with --spawn
    seed = 1                      # optional, used with --spawn

    [[step]]
    action = "takeoff"            # takeoff | goto | trajectory | hold | land | rtl | param
    altitude_m = 2.5

The standard steps (takeoff, goto, hold, land, rtl) are flown by the vehicle as a MAVLink
mission in Mission mode (consecutive ones as one mission); a trajectory is flown by the offboard
computer, a param step set by the GCS, between them (gcs_cli/mission_flight.py).

Positions are world NED about home (metres); times (timeout_s, seconds) are simulated seconds,
read from the vehicle's time_boot_ms, so a lockstep run faster than real time waits the same.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from collections import abc
from pathlib import Path
from typing import Any, Mapping

from gcs_cli.args import EXIT_FILES, EXIT_REFUSED, UsageError
from mavcore.model.trajectories import TrajectoryError, make_trajectory
from mavcore.model.trajectories.fields import did_you_mean


class MissionError(UsageError):
    """A mission file that cannot be flown as written; the message says where and the fix
    (exit 2: its content is wrong)."""


class MissionFileError(MissionError):
    """The mission file cannot be read (exit 3)."""

    exit_code = EXIT_FILES


class InfeasibleStepError(MissionError):
    """A trajectory step the planner finds the airframe cannot fly (exit 1, as `gcs plan`)."""

    exit_code = EXIT_REFUSED


def _opt(default: Any = None, *, low: float | None = None, strict: bool = False,
         choices: tuple[str, ...] | None = None, doc: str = "", factory=None) -> Any:
    meta = {"low": low, "strict": strict, "choices": choices, "doc": doc}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _req(*, low: float | None = None, strict: bool = False, choices=None, doc: str = "") -> Any:
    return dataclasses.field(metadata={"low": low, "strict": strict, "choices": choices,
                                       "doc": doc})


@dataclasses.dataclass(frozen=True)
class TakeoffStep:
    """Arm (if disarmed), take off to altitude_m above home (None: MIS_TAKEOFF_ALT), reach Hold."""
    altitude_m: float | None = _opt(low=0.5, strict=True, doc="m above home")
    timeout_s: float = _opt(30.0, low=0.0, strict=True, doc="sim s")


@dataclasses.dataclass(frozen=True)
class GotoStep:
    """DO_REPOSITION to the NED point (down_m, or alt_m = -down_m) and wait within tolerance_m."""
    north_m: float = _req(doc="m north of home")
    east_m: float = _req(doc="m east of home")
    down_m: float | None = _opt(doc="m below home (or give alt_m)")
    alt_m: float | None = _opt(doc="m above home (or give down_m)")
    yaw_deg: float | None = _opt(doc="heading, deg from north (None: keep)")
    tolerance_m: float = _opt(0.3, low=0.0, strict=True, doc="arrival radius, m")
    timeout_s: float = _opt(30.0, low=0.0, strict=True, doc="sim s")


START_MODES = {"fly-back": 1, "now": 0}


@dataclasses.dataclass(frozen=True)
class TrajectoryStep:
    """Fly a reference with the offboard computer (compid 191): parameters, LOAD, START k."""
    kind: str = _req(doc="trajectory kind (gcs plan --help)")
    set: Mapping[str, Any] = _opt(factory=dict, doc="{key = value} parameter overrides of "
                                  "the kind")
    controller: str | None = _opt(doc="control law (None: the offboard's current OFB_CTRL)")
    start: str = _opt("fly-back", choices=tuple(START_MODES), doc="fly to the start first")
    iterations: int = _opt(1, low=1, doc="iterations k = 0 .. iterations-1")
    timeout_s: float | None = _opt(low=0.0, strict=True, doc="sim s per iteration "
                                   "(None: duration + 60)")


@dataclasses.dataclass(frozen=True)
class HoldStep:
    """Switch to Hold and stay for `seconds` of simulated time."""
    seconds: float = _req(low=0.0, doc="sim s")


@dataclasses.dataclass(frozen=True)
class LandStep:
    """Land in place and wait for the auto-disarm."""
    timeout_s: float = _opt(60.0, low=0.0, strict=True, doc="sim s")


@dataclasses.dataclass(frozen=True)
class RtlStep:
    """Return to launch (RTL: rally points as RTL_TYPE says), land there and wait for the
    auto-disarm."""
    timeout_s: float = _opt(120.0, low=0.0, strict=True, doc="sim s")


@dataclasses.dataclass(frozen=True)
class ParamStep:
    """Set one parameter of the plant (compid 1) or the offboard computer (compid 191)."""
    name: str = _req(doc="parameter name")
    value: float = _req(doc="new value")
    component: str = _opt("plant", choices=("plant", "offboard"), doc="plant or offboard")


ACTIONS: dict[str, type] = {"takeoff": TakeoffStep, "goto": GotoStep,
                            "trajectory": TrajectoryStep, "hold": HoldStep, "land": LandStep,
                            "rtl": RtlStep, "param": ParamStep}
Step = TakeoffStep | GotoStep | TrajectoryStep | HoldStep | LandStep | RtlStep | ParamStep
# The steps the vehicle flies as a MAVLink mission in Mission mode (gcs_cli/mission_formats.py
# steps_to_items); the others (trajectory: the offboard's research laws; param) are the GCS's.
STANDARD = (TakeoffStep, GotoStep, HoldStep, LandStep, RtlStep)


@dataclasses.dataclass(frozen=True)
class MissionInfo:
    name: str
    description: str = ""
    airframe: str | None = None
    scenario: str | None = None
    seed: int | None = None


@dataclasses.dataclass(frozen=True)
class Mission:
    path: Path
    info: MissionInfo
    steps: tuple[Step, ...]


def action_of(step: Step) -> str:
    return next(a for a, cls in ACTIONS.items() if isinstance(step, cls))


def _type_ok(value: Any, hint: Any) -> str | None:
    """None when value fits the annotation, else the expected type's name."""
    allowed = set(typing.get_args(hint)) if typing.get_origin(hint) in (
        typing.Union, types.UnionType) else {hint}
    allowed.discard(type(None))
    if isinstance(value, bool):
        return None if bool in allowed else _name(allowed)
    if float in allowed and isinstance(value, (int, float)):
        return None if math.isfinite(value) else "a finite number"
    for t in allowed:
        base = typing.get_origin(t) or t
        if base is abc.Mapping and isinstance(value, dict) or base in (int, str) and \
                isinstance(value, base):
            return None
    return _name(allowed)


def _name(allowed: set) -> str:
    names = {float: "a number", int: "an integer", str: "a string", bool: "true or false"}
    return " or ".join(names.get(typing.get_origin(t) or t, "a table") for t in allowed)


def _build(cls: type, table: Mapping[str, Any], where: str) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    values = {}
    for key, value in table.items():
        if key not in fields:
            raise MissionError(f"{where}: unknown key {key!r}{did_you_mean(key, list(fields))};"
                               f" valid keys: {', '.join(fields)}")
        expected = _type_ok(value, hints[key])
        if expected is not None:
            raise MissionError(f"{where}: {key} = {value!r} must be {expected}")
        meta = fields[key].metadata
        if meta.get("choices") and value not in meta["choices"]:
            raise MissionError(f"{where}: {key} = {value!r} must be one of "
                               f"{', '.join(meta['choices'])}"
                               f"{did_you_mean(str(value), meta['choices'])}")
        low = meta.get("low")
        if low is not None and (value < low or meta["strict"] and value == low):
            raise MissionError(f"{where}: {key} = {value!r} must be "
                               f"{'>' if meta['strict'] else '>='} {low:g}")
        values[key] = value
    missing = [n for n, f in fields.items() if n not in values and
               f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    if missing:
        raise MissionError(f"{where}: missing {', '.join(missing)} (required for this action)")
    return cls(**values)


def _check_step(step: Step, where: str, laws: tuple[str, ...]) -> Step:
    if isinstance(step, GotoStep):
        if (step.down_m is None) == (step.alt_m is None):
            raise MissionError(f"{where}: give exactly one of down_m or alt_m")
        if step.alt_m is not None:
            step = dataclasses.replace(step, down_m=-step.alt_m, alt_m=None)
    if isinstance(step, TrajectoryStep):
        try:
            make_trajectory(step.kind, dict(step.set))
        except TrajectoryError as exc:
            raise MissionError(f"{where}: {exc}") from None
        if step.controller is not None and step.controller not in laws:
            raise MissionError(f"{where}: unknown controller {step.controller!r}"
                               f"{did_you_mean(step.controller, laws)}; valid: "
                               f"{', '.join(laws)}")
    return step


def parse_mission(data: Mapping[str, Any], path: Path, laws: tuple[str, ...]) -> Mission:
    """Validate a parsed TOML document; laws are the valid controller names."""
    extra = [k for k in data if k not in ("mission", "step")]
    if extra:
        raise MissionError(f"{path}: unknown table {extra[0]!r}"
                           f"{did_you_mean(extra[0], ['mission', 'step'])}; a mission has "
                           "[mission] and [[step]] tables")
    head = data.get("mission", {})
    if not isinstance(head, dict):
        raise MissionError(f"{path}: 'mission' must be a table ([mission])")
    info = _build(MissionInfo, {"name": path.stem, **head}, f"{path}: [mission]")
    steps = data.get("step")
    if not isinstance(steps, list) or not steps or not all(isinstance(s, dict) for s in steps):
        raise MissionError(f"{path}: no steps; add [[step]] tables with action = one of "
                           f"{', '.join(ACTIONS)}")
    out = []
    for n, table in enumerate(steps, 1):
        action = table.get("action")
        where = f"{path}: step {n}"
        if action not in ACTIONS:
            hint = did_you_mean(str(action), list(ACTIONS)) if action is not None else ""
            raise MissionError(f"{where}: " + (f"unknown action {action!r}{hint}" if action
                               is not None else "missing action") +
                               f"; valid actions: {', '.join(ACTIONS)}")
        where = f"{where} ({action})"
        body = {k: v for k, v in table.items() if k != "action"}
        out.append(_check_step(_build(ACTIONS[action], body, where), where, laws))
    return Mission(path, info, tuple(out))


def load_mission(path: str | Path, laws: tuple[str, ...]) -> Mission:
    """Read and validate a mission file; raises MissionError."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        raise MissionFileError(f"{path}: no such mission file (nor a shipped mission of that "
                               "name: `gcs mission --help` lists them)") from None
    except OSError as exc:
        raise MissionFileError(f"{path}: cannot read: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise MissionError(f"{path}: invalid TOML: {exc}; fix the syntax") from None
    return parse_mission(data, path, laws)
