"""QGroundControl's `.plan` for `gcs mission` (gcs_cli/mission_formats.py's docstring says what
is read and written, item by item, and from which QGC source): read into the three lists of wire
items, and written back as QGC saves a plan."""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

from gcs_cli.mission_formats import (_RELATIVE_FRAMES, CIRCLE_IN, CIRCLE_OUT, FRAME_GLOBAL,
                                     FRAME_REL, POLY_IN, POLY_OUT, RALLY_POINT, Lists,
                                     MissionFormatError, _deg, _deg7, _int_field, _is_global,
                                     _num, _param, _read_text, _write_text, f32)
from gcs_cli.mission_transfer import WireItem
from pymavlink.dialects.v20 import common as mavlink


def read_plan(path: Path) -> Lists:
    text = _read_text(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MissionFormatError(f"{path}: not a QGroundControl .plan (invalid JSON at line "
                                 f"{exc.lineno} column {exc.colno}: {exc.msg}); fix the JSON"
                                 ) from None
    if not isinstance(data, dict) or data.get("fileType") != "Plan":
        raise MissionFormatError(f"{path}: fileType must be \"Plan\" (a QGroundControl .plan "
                                 "file); fix the file or save it again from QGroundControl")
    # QGC JsonHelper::validateExternalQGCJsonFile and PlanMasterController (plan version 1)
    if not isinstance(data.get("groundStation"), str):
        raise MissionFormatError(f"{path}: missing field 'groundStation' (a string, "
                                 "\"QGroundControl\" in the files it writes); fix the file")
    if _qt_int(data.get("version")) != 1:
        raise MissionFormatError(f"{path}: version = {data.get('version')!r}: a .plan file is "
                                 "version 1; fix the file or save it again from QGroundControl")
    out = Lists()
    mission = _table(data, "mission", f"{path}")
    if _qt_int(mission.get("version")) != 2:
        raise MissionFormatError(f"{path}: mission version = {mission.get('version')!r}: only "
                                 "version 2 (QGroundControl 3.2 and later) is read; fix: open "
                                 "and save the plan in QGroundControl")
    for key, kind in (("plannedHomePosition", list), ("items", list), ("firmwareType", float)):
        value = mission.get(key)
        if kind is float and (isinstance(value, bool) or not isinstance(value, (int, float))) \
                or kind is list and not isinstance(value, list):
            raise MissionFormatError(f"{path}: mission: missing field {key!r} "
                                     f"({'a number' if kind is float else 'an array'})")
    home = mission.get("plannedHomePosition")
    if isinstance(home, list) and len(home) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in home):
        out.home = (float(home[0]), float(home[1]), float(home[2]))
    items = mission.get("items", [])
    if not isinstance(items, list):
        raise MissionFormatError(f"{path}: mission.items must be a list")
    jump_ids: dict[int, int] = {}    # doJumpId -> seq, the first SimpleItem that has it
    for n, it in enumerate(items):
        where = f"{path}: mission item {n}"
        if not isinstance(it, dict):
            raise MissionFormatError(f"{where}: must be an object")
        it = _item_as_v3(it, where)
        if it.get("type") != "SimpleItem":
            raise MissionFormatError(
                f"{where}: type = {it.get('type')!r}: only SimpleItem is supported (a "
                "ComplexItem such as a survey or structure scan is planned by QGroundControl "
                "into simple items); fix: in QGroundControl, convert it to waypoints")
        frame = _int_field(it, "frame", where)
        command = _int_field(it, "command", where)
        params = it.get("params")
        if not isinstance(params, list) or len(params) != 7:
            raise MissionFormatError(f"{where}: params must be a list of 7 values (null for "
                                     f"NaN), got {params!r}")
        p = [_param(v, f"{where}: params[{k}]") for k, v in enumerate(params[:4])]
        jump_id = it.get("doJumpId", -1)
        if isinstance(jump_id, bool) or not isinstance(jump_id, (int, float)):
            raise MissionFormatError(f"{where}: doJumpId = {jump_id!r} must be a number")
        jump_ids.setdefault(_qt_int(jump_id), n)
        if _is_global(frame):
            x = _deg7(params[4], f"{where}: params[4] (latitude)")
            y = _deg7(params[5], f"{where}: params[5] (longitude)")
        else:
            x = _whole(params[4], f"{where}: params[4]")
            y = _whole(params[5], f"{where}: params[5]")
        z = _param(params[6], f"{where}: params[6] (altitude)")
        auto = it.get("autoContinue", True)
        if not isinstance(auto, bool):
            raise MissionFormatError(f"{where}: autoContinue = {auto!r} must be true or false")
        out.mission.append(WireItem(frame, command, int(auto), *p, x, y, z))
    out.mission = _resolve_jumps(out.mission, jump_ids, path)
    fence = data.get("geoFence", {})
    if not isinstance(fence, dict):
        raise MissionFormatError(f"{path}: geoFence must be an object")
    if "version" not in fence or _qt_int(fence.get("version")) == 1:
        fence = {}           # GeoFenceController::load ignores version 1 (and unversioned) data
    elif _qt_int(fence.get("version")) != 2:
        raise MissionFormatError(f"{path}: geoFence version = {fence.get('version')!r}: "
                                 "GeoFence supports version 2; fix the file")
    for n, poly in enumerate(fence.get("polygons", [])):
        where = f"{path}: geoFence polygon {n}"
        inclusion = _inclusion(poly, where)
        vertices = poly.get("polygon")
        if not isinstance(vertices, list) or len(vertices) < 3:
            raise MissionFormatError(f"{where}: polygon must list at least 3 [lat, lon] "
                                     f"vertices, got {vertices!r}")
        for k, v in enumerate(vertices):
            lat, lon = _latlon(v, f"{where} vertex {k}")
            out.fence.append(WireItem(FRAME_GLOBAL, POLY_IN if inclusion else POLY_OUT, 1,
                                      float(len(vertices)), 0.0, 0.0, 0.0, lat, lon, 0.0))
    for n, circ in enumerate(fence.get("circles", [])):
        where = f"{path}: geoFence circle {n}"
        inclusion = _inclusion(circ, where)
        body = circ.get("circle")
        if not isinstance(body, dict):
            raise MissionFormatError(f"{where}: missing field 'circle' ({{center, radius}})")
        lat, lon = _latlon(body.get("center"), f"{where} center")
        radius = body.get("radius")
        if isinstance(radius, bool) or not isinstance(radius, (int, float)) or \
                not math.isfinite(radius) or radius <= 0:
            raise MissionFormatError(f"{where}: radius = {radius!r} must be a number > 0 (m)")
        out.fence.append(WireItem(FRAME_GLOBAL, CIRCLE_IN if inclusion else CIRCLE_OUT, 1,
                                  f32(radius), 0.0, 0.0, 0.0, lat, lon, 0.0))
    rally = data.get("rallyPoints", {})
    if not isinstance(rally, dict):
        raise MissionFormatError(f"{path}: rallyPoints must be an object")
    if _qt_int(rally.get("version", 2)) == 1:
        rally = {}           # RallyPointController::load ignores version 1 data
    elif _qt_int(rally.get("version")) != 2:
        raise MissionFormatError(f"{path}: rallyPoints version = {rally.get('version')!r}: "
                                 "rally points of version 2 ([lat, lon, alt]) are read; fix "
                                 "the file")
    for n, pt in enumerate(rally.get("points", [])):
        where = f"{path}: rally point {n}"
        if not isinstance(pt, list) or len(pt) != 3:
            raise MissionFormatError(f"{where}: must be [lat, lon, alt], got {pt!r}")
        lat, lon = _latlon(pt[:2], where)
        alt = _param(pt[2], f"{where}: alt")
        if not math.isfinite(alt):
            raise MissionFormatError(f"{where}: alt = {pt[2]!r} must be a finite number (m)")
        out.rally.append(WireItem(FRAME_REL, RALLY_POINT, 1, 0.0, 0.0, 0.0, 0.0, lat, lon, alt))
    return out


def _item_as_v3(it: dict, where: str) -> dict:
    """A mission item of an older .plan in today's form, as QGroundControl converts it on load
    (MissionItem.cc _convertJsonV1ToV2: param1..param4 keys into params, type "missionItem";
    _convertJsonV2ToV3: coordinate [lat, lon, alt] appended to params as params[4..6])."""
    if "type" not in it:
        raise MissionFormatError(f"{where}: missing field 'type' (\"SimpleItem\")")
    it = dict(it)
    if "params" not in it and all(f"param{k}" in it for k in (1, 2, 3, 4)):
        it["params"] = [it.pop(f"param{k}") for k in (1, 2, 3, 4)]
        if it["type"] == "missionItem":
            it["type"] = "SimpleItem"
    if "coordinate" in it:
        coord = it.pop("coordinate")
        if not isinstance(coord, list) or len(coord) != 3 or not isinstance(it.get("params"),
                                                                            list):
            raise MissionFormatError(f"{where}: coordinate = {coord!r} must be [lat, lon, alt] "
                                     "(with params of 4 values)")
        it["params"] = list(it["params"]) + coord
    return it


def _qt_int(value: Any) -> int | None:
    """A JSON number as Qt's QJsonValue::toInt reads it (None for anything else)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        return None
    return int(value) if float(value).is_integer() else None


def _resolve_jumps(mission: list[WireItem], jump_ids: dict[int, int],
                   path: Path) -> list[WireItem]:
    """A DO_JUMP's param1 in a .plan is its target's doJumpId; QGroundControl finds the first
    SimpleItem with that doJumpId and jumps to its sequence number (MissionController.cc
    _loadJsonMissionFileV2, "Could not find doJumpId"), which on a PX4 vehicle (no home item
    uploaded) is the item's index here (PlanManager.cc writeMissionItems takes 1 off it)."""
    out = []
    for n, it in enumerate(mission):
        if it.command == mavlink.MAV_CMD_DO_JUMP:
            target = jump_ids.get(int(it.param1)) if math.isfinite(it.param1) else None
            if target is None:
                raise MissionFormatError(
                    f"{path}: mission item {n}: params[0] = {_num(it.param1)!r}: could not find "
                    "doJumpId (a DO_JUMP's param1 is the doJumpId of the item it jumps to); "
                    "fix: give that item's doJumpId")
            it = dataclasses.replace(it, param1=float(target))
        out.append(it)
    return out


def _table(data: dict, key: str, where: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise MissionFormatError(f"{where}: {key} must be an object")
    return value


def _whole(value: Any, where: str) -> int:
    v = _param(value, where)
    return int(v) if math.isfinite(v) else 0


def _inclusion(table: Any, where: str) -> bool:
    if not isinstance(table, dict):
        raise MissionFormatError(f"{where}: must be an object")
    value = table.get("inclusion", True)
    if not isinstance(value, bool):
        raise MissionFormatError(f"{where}: inclusion = {value!r} must be true or false")
    return value


def _latlon(value: Any, where: str) -> tuple[int, int]:
    if not isinstance(value, list) or len(value) != 2:
        raise MissionFormatError(f"{where}: must be [lat, lon], got {value!r}")
    return _deg7(value[0], f"{where}: lat"), _deg7(value[1], f"{where}: lon")


def plan_document(lists: Lists) -> dict:
    """The .plan JSON of three lists, as QGroundControl writes it."""
    items = []
    for n, it in enumerate(lists.mission):
        p1 = it.param1 + 1.0 if it.command == mavlink.MAV_CMD_DO_JUMP and \
            math.isfinite(it.param1) else it.param1
        if _is_global(it.frame):
            xy = [_deg(it.x), _deg(it.y)]
        else:
            xy = [it.x, it.y]
        entry: dict[str, Any] = {}
        if _is_global(it.frame):
            entry.update({"AMSLAltAboveTerrain": None, "Altitude": _num(it.z),
                          "AltitudeMode": 1 if it.frame in _RELATIVE_FRAMES else 2})
        entry.update({"autoContinue": bool(it.autocontinue), "command": it.command,
                      "doJumpId": n + 1, "frame": it.frame,
                      "params": [_num(v) for v in (p1, it.param2, it.param3, it.param4)]
                      + xy + [_num(it.z)], "type": "SimpleItem"})
        items.append(entry)
    polygons, circles = [], []
    k = 0
    fence = lists.fence
    while k < len(fence):
        it = fence[k]
        if it.command in (POLY_IN, POLY_OUT):
            n = max(1, int(it.param1)) if math.isfinite(it.param1) else 1
            polygons.append({"inclusion": it.command == POLY_IN,
                             "polygon": [[_deg(v.x), _deg(v.y)] for v in fence[k:k + n]],
                             "version": 1})
            k += n
        else:
            circles.append({"circle": {"center": [_deg(it.x), _deg(it.y)],
                                       "radius": _num(it.param1)},
                            "inclusion": it.command == CIRCLE_IN, "version": 1})
            k += 1
    home = list(lists.home) if lists.home is not None else [0, 0, 0]
    return {
        "fileType": "Plan",
        "geoFence": {"circles": circles, "polygons": polygons, "version": 2},
        "groundStation": "QGroundControl",
        "mission": {"cruiseSpeed": 15, "firmwareType": mavlink.MAV_AUTOPILOT_PX4,
                    "globalPlanAltitudeMode": 1, "hoverSpeed": 5, "items": items,
                    "plannedHomePosition": home, "vehicleType": mavlink.MAV_TYPE_QUADROTOR,
                    "version": 2},
        "rallyPoints": {"points": [[_deg(it.x), _deg(it.y), _num(it.z)] for it in lists.rally],
                        "version": 2},
        "version": 1,
    }


def write_plan(path: Path, lists: Lists) -> None:
    _write_text(path, json.dumps(plan_document(lists), indent=4) + "\n")
