"""Mission files of `gcs mission upload|download|plot`: QGroundControl `.plan`, QGC WPL 110
`.waypoints` (what MAVProxy's `wp save` writes) and the project's TOML missions, read into the
wire items of the three lists (gcs_cli.mission_transfer.WireItem) and written back from them.

Pure apart from reading and writing the file. Every problem is one MissionFormatError naming
the file, the item and the field (exit 2; a file that cannot be read: exit 3).

Round trips are exact: a value is read as the vehicle stores it (parameters and altitude as
float32, latitude and longitude as degE7 integers), and written as the shortest text that reads
back to the same value, so file -> vehicle -> file gives the same items, and a file this module
wrote comes back byte for byte.

- `.plan` (gcs_cli/mission_plan.py; QGC `src/MissionManager/PlanMasterController.cc`, `MissionController.cc`,
  `GeoFenceController.cc`, `RallyPointController.cc`): JSON with `mission.items` (SimpleItem:
  frame, command, params[7] with null for NaN, autoContinue, doJumpId), `geoFence.polygons`
  (inclusion, polygon [[lat, lon], ...]) and `geoFence.circles` (inclusion, circle {center,
  radius}), `rallyPoints.points` ([lat, lon, alt]). Checked as QGC loads a plan: fileType
  "Plan", version 1, groundStation a string (JsonHelper.cc validateExternalQGCJsonFile); mission
  version 2 with plannedHomePosition, items and firmwareType; items of the older forms (param1..4
  keys, a "coordinate") converted as MissionItem.cc does; geoFence and rallyPoints of version 1
  ignored as QGC ignores them, version 2 read. A DO_JUMP's param1 in a .plan is the doJumpId of
  its target: the first SimpleItem with that doJumpId (MissionController.cc
  _loadJsonMissionFileV2; none: "could not find doJumpId"), uploaded as that item's seq (QGC's
  sequence number less its home item, PlanManager.cc writeMissionItems). Written as QGC saves:
  doJumpId = the item's QGC sequence number (seq + 1, home is 0), a DO_JUMP's param1 its
  target's doJumpId. A ComplexItem (survey, structure scan, landing pattern) is refused.
- `.waypoints` (pymavlink `mavwp.py` MAVWPLoader.load/save): "QGC WPL 110", then one line per
  item: seq, current, frame, command, param1..4, x (lat), y (lon), z (alt), autocontinue,
  separated by tabs (any whitespace read). Mission items only.
- TOML (gcs_cli/mission_file.py): the standard steps (takeoff, goto, hold, land, rtl) become
  mission items about the vehicle's home (`steps_to_items`); a research step (trajectory,
  param) cannot be a mission item: fly such a file with `gcs mission FILE`.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from gcs_cli.args import EXIT_FILES, UsageError
from gcs_cli.mission_transfer import WireItem
from pymavlink.dialects.v20 import common as mavlink

WPL_HEADER = "QGC WPL 110"
SUFFIXES = (".plan", ".waypoints", ".toml")

FRAME_MISSION = mavlink.MAV_FRAME_MISSION
FRAME_GLOBAL = mavlink.MAV_FRAME_GLOBAL
FRAME_REL = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
_GLOBAL_FRAMES = {mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                  mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                  mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT}
_RELATIVE_FRAMES = {mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}

POLY_IN = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
POLY_OUT = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
CIRCLE_IN = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
CIRCLE_OUT = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
RALLY_POINT = mavlink.MAV_CMD_NAV_RALLY_POINT


class MissionFormatError(UsageError):
    """A mission, fence or rally file that cannot be uploaded as written (exit 2); the message
    names the file, the item and the field."""


class MissionFormatFileError(MissionFormatError):
    """The file cannot be read or written (exit 3)."""

    exit_code = EXIT_FILES


@dataclasses.dataclass
class Lists:
    """The three lists of a vehicle (or a file), and the home a .plan carries (lat, lon deg,
    alt m AMSL; None when unknown)."""

    mission: list[WireItem] = dataclasses.field(default_factory=list)
    fence: list[WireItem] = dataclasses.field(default_factory=list)
    rally: list[WireItem] = dataclasses.field(default_factory=list)
    home: tuple[float, float, float] | None = None

    def by_type(self) -> dict[str, list[WireItem]]:
        return {"mission": self.mission, "fence": self.fence, "rally": self.rally}


# ---- values as the vehicle stores them -------------------------------------------------------
def f32(value: float) -> float:
    """value as a float32 carries it, as the shortest decimal that reads back to it."""
    v = np.float32(value)
    return float(str(v)) if math.isfinite(v) else float(v)


def _num(v: float) -> float | int | None:
    """A JSON number for a float32 value: an integer when it is one, null for NaN (QGC)."""
    if not math.isfinite(v):
        return None
    v = f32(v)
    return int(v) if v.is_integer() and abs(v) < 2 ** 31 else v


def _text32(v: float) -> str:
    """A float32 value for a .waypoints column: MAVProxy's '%f' when it reads back to the same
    float32, else the shortest text that does; 'nan' for NaN."""
    if not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    v = f32(v)
    text = f"{v:f}"
    return text if f32(float(text)) == v else repr(v)


def _deg7(value: Any, where: str) -> int:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or \
            not math.isfinite(value):
        raise MissionFormatError(f"{where} = {value!r}: must be a finite number of degrees")
    return round(value * 1e7)


def _is_global(frame: int) -> bool:
    return frame in _GLOBAL_FRAMES


def item(frame: int, command: int, params: Sequence[float], lat: float | None = None,
         lon: float | None = None, alt: float = 0.0, autocontinue: int = 1) -> WireItem:
    """A wire item from degrees (global frames) with float32 values, as the vehicle stores it."""
    p = [f32(v) for v in params] + [math.nan] * (4 - len(params))
    x = round(lat * 1e7) if lat is not None else 0
    y = round(lon * 1e7) if lon is not None else 0
    return WireItem(frame, command, autocontinue, *p[:4], x, y, f32(alt))


def _param(value: Any, where: str) -> float:
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MissionFormatError(f"{where} = {value!r}: must be a number or null")
    return f32(value)


def _int_field(table: dict, key: str, where: str, default: Any = ...) -> int:
    value = table.get(key, default)
    if value is ...:
        raise MissionFormatError(f"{where}: missing field {key!r}")
    if isinstance(value, bool):
        return int(value)
    if not isinstance(value, int):
        raise MissionFormatError(f"{where}: {key} = {value!r} must be an integer")
    return value


def _deg(x: int) -> float:
    return x / 1e7


# ---- .waypoints -----------------------------------------------------------------------------
def read_waypoints(path: Path) -> list[WireItem]:
    lines = _read_text(path).splitlines()
    if not lines or not lines[0].strip().startswith("QGC WPL 110"):
        raise MissionFormatError(f"{path}: line 1 must be {WPL_HEADER!r} (a QGC WPL 110 "
                                 "waypoint file, as MAVProxy's `wp save` writes); fix the "
                                 "header")
    items: list[WireItem] = []
    names = ("seq", "current", "frame", "command", "param1", "param2", "param3", "param4",
             "x (latitude)", "y (longitude)", "z (altitude)", "autocontinue")
    for lineno, line in enumerate(lines[1:], 2):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cols = line.split()
        where = f"{path}: line {lineno} (item {len(items)})"
        if len(cols) != 12:
            raise MissionFormatError(f"{where}: {len(cols)} columns, a QGC WPL 110 line has 12 "
                                     f"({', '.join(names)})")
        values = []
        for name, text in zip(names, cols):
            try:
                values.append(float(text))
            except ValueError:
                raise MissionFormatError(f"{where}: {name} = {text!r} is not a number") \
                    from None
        ints = {}
        for k in (0, 1, 2, 3, 11):
            if not values[k].is_integer():
                raise MissionFormatError(f"{where}: {names[k]} = {cols[k]!r} must be an "
                                         "integer")
            ints[k] = int(values[k])
        if ints[0] != len(items):
            raise MissionFormatError(f"{where}: seq = {ints[0]} out of sequence, expected "
                                     f"{len(items)}; fix: number the items 0, 1, 2, ...")
        frame = ints[2]
        if _is_global(frame):
            x = _deg7(values[8], f"{where}: {names[8]}")
            y = _deg7(values[9], f"{where}: {names[9]}")
        else:
            x, y = (int(v) if math.isfinite(v) else 0 for v in values[8:10])
        items.append(WireItem(frame, ints[3], ints[11], *(f32(v) for v in values[4:8]), x, y,
                              f32(values[10])))
    return items


def waypoints_text(items: Sequence[WireItem]) -> str:
    out = [WPL_HEADER]
    for n, it in enumerate(items):
        if _is_global(it.frame):
            xy = (f"{_deg(it.x):.7f}", f"{_deg(it.y):.7f}")
        else:
            xy = (f"{it.x}", f"{it.y}")
        cols = [str(n), "1" if n == 0 else "0", str(it.frame), str(it.command),
                *(_text32(v) for v in (it.param1, it.param2, it.param3, it.param4)), *xy,
                _text32(it.z), str(it.autocontinue)]
        out.append("\t".join(cols))
    return "\n".join(out) + "\n"


def write_waypoints(path: Path, items: Sequence[WireItem]) -> None:
    _write_text(path, waypoints_text(items))


# ---- the project's TOML missions --------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class MappedItem:
    """A wire item made from a TOML step: the step's number (1-based) and its NED target."""

    item: WireItem
    step: int
    target_ned_m: tuple[float, float, float]


def steps_to_items(steps: Sequence[tuple[int, Any]], start_ned_m: Sequence[float], geo,
                   takeoff_alt_m: float) -> list[MappedItem]:
    """The standard steps [(number, step)] as Mission-mode items about home, starting from
    start_ned_m: takeoff -> NAV_TAKEOFF over the start point, goto -> NAV_WAYPOINT (acceptance
    radius tolerance_m, hold SETTLE_S, yaw), hold -> NAV_LOITER_TIME where the vehicle is then,
    land -> NAV_LAND there, rtl -> NAV_RETURN_TO_LAUNCH. geo: mavcore.geo.Geo of home.
    Positions in GLOBAL_RELATIVE_ALT (altitude above home, as QGC plans), explicit
    everywhere, so a real PX4 flies the same items."""
    from gcs_cli.mission_file import GotoStep, HoldStep, LandStep, RtlStep, TakeoffStep
    from gcs_cli.mission_flight import SETTLE_S
    here = tuple(float(v) for v in start_ned_m)
    out: list[MappedItem] = []

    def at(ned) -> tuple[float, float]:
        lat_e7, lon_e7, _ = geo.to_global((ned[0], ned[1], 0.0))
        return lat_e7 * 1e-7, lon_e7 * 1e-7

    for number, s in steps:
        if isinstance(s, TakeoffStep):
            alt = s.altitude_m if s.altitude_m is not None else takeoff_alt_m
            here = (here[0], here[1], -alt)
            lat, lon = at(here)
            it = item(FRAME_REL, mavlink.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, math.nan), lat, lon, alt)
        elif isinstance(s, GotoStep):
            here = (s.north_m, s.east_m, s.down_m)
            lat, lon = at(here)
            it = item(FRAME_REL, mavlink.MAV_CMD_NAV_WAYPOINT,
                      (SETTLE_S, s.tolerance_m, 0, s.yaw_deg if s.yaw_deg is not None
                       else math.nan), lat, lon, -s.down_m)
        elif isinstance(s, HoldStep):
            lat, lon = at(here)
            it = item(FRAME_REL, mavlink.MAV_CMD_NAV_LOITER_TIME, (s.seconds, 0, 0, math.nan),
                      lat, lon, -here[2])
        elif isinstance(s, LandStep):
            lat, lon = at(here)
            here = (here[0], here[1], 0.0)
            it = item(FRAME_REL, mavlink.MAV_CMD_NAV_LAND, (0, 0, 0, math.nan), lat, lon, 0.0)
        elif isinstance(s, RtlStep):
            here = (0.0, 0.0, 0.0)
            it = item(FRAME_MISSION, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, (0, 0, 0, 0))
        else:
            raise TypeError(f"step {number}: not a standard step")
        out.append(MappedItem(it, number, here))
    return out


# ---- files ----------------------------------------------------------------------------------
def _read_text(path: Path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MissionFormatFileError(f"{path}: no such file; fix: check the path") from None
    except UnicodeDecodeError:
        raise MissionFormatError(f"{path}: not a text file (a .plan is JSON, a .waypoints "
                                 "QGC WPL 110 text)") from None
    except OSError as exc:
        raise MissionFormatFileError(f"{path}: cannot read: {exc.strerror}; fix: check the "
                                     "path and its permissions") from None


def _write_text(path: Path, text: str) -> None:
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise MissionFormatFileError(f"{path}: cannot write: {exc.strerror}; fix: check the "
                                     "path and its permissions") from None


def kind_of(path: Path, allowed: Sequence[str] = SUFFIXES) -> str:
    """The file's format by its suffix ('.plan', '.waypoints', '.toml'); a UsageError naming
    the formats otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix not in allowed:
        raise MissionFormatError(f"{path}: unknown mission file type {suffix or '(none)'!r}; "
                                 f"fix: use one of {', '.join(allowed)}")
    return suffix
