"""The plant's mission storage (PX4's dataman for missions, fence points and rally points) and
the item checks PX4's mission manager applies on upload.

Pure: no I/O except the optional persistence file (``MissionStore(path=...)``, PX4 SITL's
dataman file; without it the items live in memory and are lost on restart, as PX4 SITL without
a dataman file). Items are kept as MISSION_ITEM_INT carries them (latitude and longitude in
degE7 for global frames), so a download returns exactly what was uploaded in the int protocol.

Sources: PX4 src/modules/mavlink/mavlink_mission.cpp (``parse_mavlink_mission_item``, the
limits ``MAX_COUNT``, the fence vertex check, the opaque CRC-32 ids), src/modules/dataman/
dataman.h and Kconfig (500 mission items, 64 fence points, 32 rally points).
"""
from __future__ import annotations

import json
import math
import struct
import zlib
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

MISSION, FENCE, RALLY = (mavlink.MAV_MISSION_TYPE_MISSION, mavlink.MAV_MISSION_TYPE_FENCE,
                         mavlink.MAV_MISSION_TYPE_RALLY)
TYPE_NAMES = {MISSION: "mission", FENCE: "fence", RALLY: "rally"}
# dataman.h: DM_KEY_WAYPOINTS_OFFBOARD_0_MAX (CONFIG_NUM_MISSION_ITMES_SUPPORTED, default 500),
# DM_KEY_FENCE_POINTS_MAX, DM_KEY_SAFE_POINTS_MAX
MAX_COUNT = {MISSION: 500, FENCE: 64, RALLY: 32}

GLOBAL_FRAMES_FLOAT = (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT)
GLOBAL_FRAMES_INT = (mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
RELATIVE_FRAMES = (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                   mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)

# Commands with a position, accepted in a global frame (parse_mavlink_mission_item).
POSITION_COMMANDS = frozenset((
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM,
    mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_TAKEOFF,
    mavlink.MAV_CMD_NAV_LOITER_TO_ALT, mavlink.MAV_CMD_NAV_ROI, mavlink.MAV_CMD_DO_SET_ROI,
    mavlink.MAV_CMD_DO_SET_ROI_LOCATION, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF,
    mavlink.MAV_CMD_NAV_VTOL_LAND, mavlink.MAV_CMD_CONDITION_GATE,
    mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT, mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    mavlink.MAV_CMD_NAV_RALLY_POINT))

# Commands without a position, accepted in MAV_FRAME_MISSION. The camera, gimbal, video,
# gripper, winch, actuator and VTOL ones are accepted and skipped when flown: this vehicle has
# none of that hardware (PX4 without it does the same).
MISSION_FRAME_COMMANDS = frozenset((
    mavlink.MAV_CMD_DO_JUMP, mavlink.MAV_CMD_NAV_ROI, mavlink.MAV_CMD_DO_SET_ROI,
    mavlink.MAV_CMD_DO_WINCH, mavlink.MAV_CMD_DO_GRIPPER, mavlink.MAV_CMD_DO_CHANGE_SPEED,
    mavlink.MAV_CMD_DO_SET_HOME, mavlink.MAV_CMD_DO_LAND_START,
    mavlink.MAV_CMD_DO_TRIGGER_CONTROL, mavlink.MAV_CMD_DO_DIGICAM_CONTROL,
    mavlink.MAV_CMD_DO_MOUNT_CONFIGURE, mavlink.MAV_CMD_DO_MOUNT_CONTROL,
    mavlink.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, mavlink.MAV_CMD_SET_CAMERA_FOCUS,
    mavlink.MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE, mavlink.MAV_CMD_IMAGE_START_CAPTURE,
    mavlink.MAV_CMD_IMAGE_STOP_CAPTURE, mavlink.MAV_CMD_VIDEO_START_CAPTURE,
    mavlink.MAV_CMD_VIDEO_STOP_CAPTURE, mavlink.MAV_CMD_DO_CONTROL_VIDEO,
    mavlink.MAV_CMD_DO_SET_CAM_TRIGG_DIST, mavlink.MAV_CMD_OBLIQUE_SURVEY,
    mavlink.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL, mavlink.MAV_CMD_SET_CAMERA_MODE,
    mavlink.MAV_CMD_DO_VTOL_TRANSITION, mavlink.MAV_CMD_NAV_DELAY,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_DO_SET_ROI_WPNEXT_OFFSET,
    mavlink.MAV_CMD_DO_SET_ROI_NONE, mavlink.MAV_CMD_CONDITION_DELAY,
    mavlink.MAV_CMD_CONDITION_DISTANCE, mavlink.MAV_CMD_DO_SET_ACTUATOR))

FENCE_COMMANDS = frozenset((
    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT))
POLYGON_COMMANDS = (mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)


class ItemRejected(Exception):
    """An item refused on upload: args = (MAV_MISSION_RESULT, reason)."""


@dataclass(frozen=True)
class Item:
    """One stored item, as MISSION_ITEM_INT carries it (x, y in degE7 for global frames; in
    MAV_FRAME_MISSION the raw param5/param6 values)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = MISSION

    @property
    def is_global(self) -> bool:
        return self.frame != mavlink.MAV_FRAME_MISSION

    @property
    def lat_deg(self) -> float:
        return self.x * 1e-7

    @property
    def lon_deg(self) -> float:
        return self.y * 1e-7

    @property
    def relative_alt(self) -> bool:
        return self.frame in RELATIVE_FRAMES


def item_from_message(msg, int_mode: bool) -> Item:
    """MISSION_ITEM_INT (int_mode) or MISSION_ITEM (float; latitude and longitude in degrees,
    stored as degE7 as PX4 stores a double) as an Item, with PX4's frame and command checks;
    ItemRejected(result, reason) otherwise."""
    frame, cmd = msg.frame, msg.command
    global_frames = GLOBAL_FRAMES_FLOAT + (GLOBAL_FRAMES_INT if int_mode else ())
    if frame in global_frames:
        if cmd not in POSITION_COMMANDS:
            raise ItemRejected(mavlink.MAV_MISSION_UNSUPPORTED,
                               f"command {cmd} is not supported in a global frame")
        if not int_mode:
            for name, v, result in (("x", msg.x, mavlink.MAV_MISSION_INVALID_PARAM5_X),
                                    ("y", msg.y, mavlink.MAV_MISSION_INVALID_PARAM6_Y)):
                if not math.isfinite(v):
                    raise ItemRejected(result, f"{name} (latitude/longitude) is {v}")
            x, y = int(round(msg.x * 1e7)), int(round(msg.y * 1e7))
        else:
            x, y = msg.x, msg.y
        if not math.isfinite(msg.z):
            raise ItemRejected(mavlink.MAV_MISSION_INVALID_PARAM7, f"z (altitude) is {msg.z}")
        if not (-900_000_000 <= x <= 900_000_000 and -1_800_000_000 <= y <= 1_800_000_000):
            raise ItemRejected(mavlink.MAV_MISSION_INVALID_PARAM5_X,
                               f"latitude/longitude {x * 1e-7:g}, {y * 1e-7:g} out of range")
    elif frame == mavlink.MAV_FRAME_MISSION:
        if cmd not in MISSION_FRAME_COMMANDS:
            raise ItemRejected(mavlink.MAV_MISSION_UNSUPPORTED,
                               f"command {cmd} is not supported in MAV_FRAME_MISSION")
        if int_mode:
            x, y = msg.x, msg.y
        else:   # PX4 keeps the float; we keep the nearest integer (ints are what we store)
            x = int(round(msg.x)) if math.isfinite(msg.x) else 0
            y = int(round(msg.y)) if math.isfinite(msg.y) else 0
    else:
        raise ItemRejected(mavlink.MAV_MISSION_UNSUPPORTED_FRAME, f"frame {frame} is not "
                           "supported (global, global relative-altitude or mission frames)")
    if cmd in (mavlink.MAV_CMD_NAV_ROI, mavlink.MAV_CMD_DO_SET_ROI):
        allowed = ((mavlink.MAV_ROI_LOCATION, mavlink.MAV_ROI_NONE) if frame != 2 else
                   (mavlink.MAV_ROI_NONE, mavlink.MAV_ROI_WPNEXT, mavlink.MAV_ROI_WPINDEX))
        if int(msg.param1) not in allowed:
            raise ItemRejected(mavlink.MAV_MISSION_INVALID_PARAM1,
                               f"ROI mode {msg.param1:g} is not supported")
    return Item(msg.seq, frame, cmd, msg.current, msg.autocontinue, msg.param1, msg.param2,
                msg.param3, msg.param4, x, y, msg.z, msg.mission_type)


def check_item(item: Item, mission_type: int, count: int) -> None:
    """What PX4 checks per item for its type (ItemRejected), plus the parameters that would
    make the item impossible to fly (named INVALID_PARAMn)."""
    cmd = item.command
    if mission_type == MISSION:
        if cmd in FENCE_COMMANDS or cmd == mavlink.MAV_CMD_NAV_RALLY_POINT:
            raise ItemRejected(mavlink.MAV_MISSION_ERROR,
                               f"command {cmd} is a fence or rally item, not a mission item")
        if cmd == mavlink.MAV_CMD_NAV_WAYPOINT and item.param1 < 0:
            raise ItemRejected(mavlink.MAV_MISSION_INVALID_PARAM1,
                               f"waypoint hold time {item.param1:g} s is negative")
        if cmd == mavlink.MAV_CMD_NAV_WAYPOINT and item.param2 < 0:
            raise ItemRejected(mavlink.MAV_MISSION_INVALID_PARAM2,
                               f"acceptance radius {item.param2:g} m is negative")
        if cmd == mavlink.MAV_CMD_NAV_LOITER_TIME and not item.param1 >= 0:
            raise ItemRejected(mavlink.MAV_MISSION_INVALID_PARAM1,
                               f"loiter time {item.param1:g} s is not >= 0")
        if cmd == mavlink.MAV_CMD_DO_JUMP:
            if not (math.isfinite(item.param1) and 0 <= item.param1 < count):
                raise ItemRejected(mavlink.MAV_MISSION_INVALID_PARAM1,
                                   f"jump target {item.param1:g} is not an item of 0..{count - 1}")
            if not (math.isfinite(item.param2) and item.param2 >= -1):
                raise ItemRejected(mavlink.MAV_MISSION_INVALID_PARAM2,
                                   f"jump repeat count {item.param2:g} is not >= -1")
    elif mission_type == FENCE:
        if cmd not in FENCE_COMMANDS:
            raise ItemRejected(mavlink.MAV_MISSION_ERROR, f"command {cmd} is not a fence item")
        if cmd in POLYGON_COMMANDS and int(item.param1 + 0.5) < 3:
            raise ItemRejected(mavlink.MAV_MISSION_ERROR, "Fence: too few vertices "
                               f"({item.param1:g}; a polygon needs at least 3)")
        if cmd not in POLYGON_COMMANDS and cmd != mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT \
                and not item.param1 > 0:
            raise ItemRejected(mavlink.MAV_MISSION_INVALID_PARAM1,
                               f"circle radius {item.param1:g} m is not > 0")
    elif mission_type == RALLY:
        if cmd != mavlink.MAV_CMD_NAV_RALLY_POINT:
            raise ItemRejected(mavlink.MAV_MISSION_ERROR, f"command {cmd} is not a rally point")


def check_list(items: list[Item], mission_type: int) -> None:
    """Whole-list checks once every item arrived: fence polygons complete (their vertex
    counts agree and each polygon has that many consecutive vertices)."""
    if mission_type != FENCE:
        return
    i = 0
    while i < len(items):
        it = items[i]
        if it.command in POLYGON_COMMANDS:
            n = int(it.param1 + 0.5)
            group = items[i:i + n]
            if len(group) < n or any(g.command != it.command or int(g.param1 + 0.5) != n
                                     for g in group):
                raise ItemRejected(mavlink.MAV_MISSION_ERROR,
                                   f"Fence: polygon at item {i} has fewer than {n} vertices")
            i += n
        else:
            i += 1


def opaque_id(items: list[Item]) -> int:
    """The list's id (PX4: a CRC-32 over every item's fields), 0 for an empty list."""
    crc = 0
    for it in items:
        crc = zlib.crc32(struct.pack("<BHB7f", it.frame, it.command, it.autocontinue,
                                     it.param1, it.param2, it.param3, it.param4,
                                     float(it.x), float(it.y), it.z), crc)
    return crc


class MissionStore:
    """The three lists (mission, fence, rally), their ids and the mission's current item.

    A list is replaced only as a whole, once its upload completed (``commit``), so a transfer
    interrupted at any point leaves the previous one intact (PX4 writes to the inactive
    dataman copy and swaps). path: a JSON file the lists are written to and read back from at
    start (PX4 SITL's dataman file); None keeps them in memory only."""

    def __init__(self, path: str | None = None):
        self.path = Path(path) if path else None
        self.items: dict[int, list[Item]] = {MISSION: [], FENCE: [], RALLY: []}
        self.ids: dict[int, int] = {MISSION: 0, FENCE: 0, RALLY: 0}
        self.current_seq = 0
        self.version = 0          # +1 on every change; the navigator and geofence reload
        if self.path is not None and self.path.exists():
            self._load()

    def count(self, mission_type: int) -> int:
        return len(self.items.get(mission_type, ()))

    def commit(self, mission_type: int, items: list[Item], current_seq: int | None = None,
               start: int | None = None) -> None:
        """Store a complete list (start: a partial update of items start.. in place)."""
        if start is not None:
            merged = list(self.items[mission_type])
            for it in items:
                merged[it.seq] = it
            items = merged
        items = [replace(it, seq=i, mission_type=mission_type, current=0)
                 for i, it in enumerate(items)]
        self.items[mission_type] = items
        self.ids[mission_type] = opaque_id(items)
        if mission_type == MISSION:
            self.current_seq = current_seq if current_seq is not None and \
                0 <= current_seq < len(items) else 0
        self.version += 1
        self._save()

    def clear(self, mission_type: int) -> None:
        for t in ((MISSION, FENCE, RALLY) if mission_type == mavlink.MAV_MISSION_TYPE_ALL
                  else (mission_type,)):
            self.commit(t, [])

    def set_current(self, seq: int) -> bool:
        if not 0 <= seq < self.count(MISSION):
            return False
        self.current_seq = seq
        return True

    def _save(self) -> None:
        if self.path is None:
            return
        data = {TYPE_NAMES[t]: [asdict(it) for it in items] for t, items in self.items.items()}
        tmp = self.path.with_suffix(self.path.suffix + ".tmp")
        tmp.write_text(json.dumps(data))
        tmp.replace(self.path)

    def _load(self) -> None:
        try:
            data = json.loads(self.path.read_text())
            for t, name in TYPE_NAMES.items():
                self.items[t] = [Item(**d) for d in data.get(name, [])]
                self.ids[t] = opaque_id(self.items[t])
        except (OSError, ValueError, TypeError) as exc:
            raise ValueError(f"{self.path}: not a mission store written by sitl-plant ({exc}); "
                             "fix: remove the file or give another --dataman path") from None
