"""`gcs mission upload|download|clear|start|pause|resume|status|plot`: the ground station as a
mission tool for a running vehicle (PX4 or the plant), for the mission, fence and rally lists.

upload reads a QGroundControl `.plan` (mission + geoFence + rallyPoints: all three lists are
written, an empty one clears the vehicle's, as QGroundControl's Upload does), a QGC WPL 110
`.waypoints` file (MAVProxy's `wp save`; the mission) or the project's TOML (its standard steps
as mission items about the vehicle's home); download writes `.plan` (all three and the home) or
`.waypoints` (the mission). The transfer is gcs_cli/mission_transfer.py (MAVSDK's retries);
the files gcs_cli/mission_formats.py. start (MAV_CMD_MISSION_START, then ARM when disarmed)
and resume (MAV_CMD_DO_PAUSE_CONTINUE 1) follow the mission to its end with progress lines (the
current item, the items reached, the distance to the current item) and one result line; exit 1
when it does not finish (the vehicle leaves Mission mode, e.g. a geofence action, disarms, or
the sim-time bound passes). pause is DO_PAUSE_CONTINUE 0 (Hold). plot draws the file's
waypoints, fence and rally points in local north/east, with the track of a tlog over them.
"""
from __future__ import annotations

import math
from pathlib import Path

from gcs_cli.args import UsageError
from gcs_cli.connection import PLANT_COMPID, GcsError, Vehicle, connect, mavlink, result_name
from gcs_cli.mission_formats import (CIRCLE_IN, CIRCLE_OUT, POLY_IN, POLY_OUT, Lists,
                                     MissionFormatError, kind_of)
from gcs_cli.mission_transfer import TYPE_BY_NAME, TransferError, WireItem
from mavcore.px4_mode import Mode

VERBS = ("fly", "upload", "download", "clear", "start", "pause", "resume", "status", "plot")
TYPES = ("mission", "fence", "rally")
DEFAULT_WAIT_S = 600.0          # sim seconds a started mission may take (--wait-timeout)

_STATE_NAMES = {v: e.name.removeprefix("MISSION_STATE_")
                for v, e in mavlink.enums["MISSION_STATE"].items()
                if not e.name.endswith("ENUM_END")}
_CMD_NAMES = {v: e.name.removeprefix("MAV_CMD_")
              for v, e in mavlink.enums["MAV_CMD"].items()}


def argv_with_fly(argv: list[str]) -> list[str]:
    """`gcs mission FILE ...` means `gcs mission fly FILE ...` (the TOML missions as before)."""
    if len(argv) >= 2 and argv[0] == "mission" and argv[1] not in VERBS and \
            argv[1] not in ("-h", "--help"):
        return [argv[0], "fly", *argv[1:]]
    return argv


def _types(text: str | None, allowed=TYPES) -> tuple[str, ...]:
    if text is None:
        return tuple(allowed)
    names = tuple(t.strip() for t in text.split(",") if t.strip())
    if text.strip() == "all":
        return tuple(allowed)
    bad = [t for t in names if t not in allowed]
    if bad or not names:
        raise UsageError(f"--type {text}: {bad[0] if bad else '(empty)'} is not a list type "
                         f"here; fix: one or more of {', '.join(allowed)} (comma-separated)")
    return names


def _connect(args) -> Vehicle:
    """The vehicle on --connect; closed when the command ends (_closing)."""
    args.vehicle = connect(args.connect, timeout_s=args.timeout)
    return args.vehicle


def _closing(fn):
    """A command whose connection is closed at its end (the next command binds the same port)."""
    def run(args) -> int:
        try:
            return fn(args)
        finally:
            if getattr(args, "vehicle", None) is not None:
                args.vehicle.close()
    return run


def _home(vehicle: Vehicle):
    """The vehicle's HOME_POSITION (asked for with REQUEST_MESSAGE)."""
    for _ in range(3):
        vehicle.send_command(mavlink.MAV_CMD_REQUEST_MESSAGE,
                             mavlink.MAVLINK_MSG_ID_HOME_POSITION)
        home = vehicle.recv("HOME_POSITION", 1.5, lambda m: m.get_srcSystem() == vehicle.sysid)
        if home is not None:
            return home
    raise GcsError("the vehicle sent no HOME_POSITION: is its position valid yet?")


def _count(n: int, what: str) -> str:
    return f"{n} {what}{'' if n == 1 else 's'}"


def read_file(path: Path, vehicle: Vehicle | None = None) -> Lists:
    """A mission file's lists; a TOML needs the vehicle (its home, MIS_TAKEOFF_ALT)."""
    from gcs_cli import mission_formats as fmt, mission_plan as plan
    kind = kind_of(path)
    if kind == ".plan":
        return plan.read_plan(path)
    if kind == ".waypoints":
        return Lists(mission=fmt.read_waypoints(path))
    return toml_lists(path, vehicle)


def toml_lists(path: Path, vehicle: Vehicle | None, home=None) -> Lists:
    """The standard steps of a TOML mission as a mission about home (the vehicle's, else the
    given (lat, lon, alt)); a research step is refused, naming it."""
    from gcs_cli.mission_file import STANDARD, action_of, load_mission
    from gcs_cli.mission_formats import steps_to_items
    from mavcore.geo import Geo
    from offboard.params import LAW_NAMES
    mission = load_mission(path, LAW_NAMES)
    for n, step in enumerate(mission.steps, 1):
        if not isinstance(step, STANDARD):
            raise MissionFormatError(
                f"{path}: step {n} ({action_of(step)}): a research step is not a MAVLink "
                f"mission item; fix: fly the file with `gcs mission {path}`, or keep only "
                "takeoff, goto, hold, land and rtl steps to upload it")
    takeoff_alt = 2.5
    if vehicle is not None:
        from gcs_cli import param
        h = _home(vehicle)
        home = (h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3)
        takeoff_alt = float(param.get(vehicle, "MIS_TAKEOFF_ALT"))
    geo = Geo(*home)
    mapped = steps_to_items(list(enumerate(mission.steps, 1)), (0.0, 0.0, 0.0), geo,
                            takeoff_alt)
    return Lists(mission=[m.item for m in mapped], home=home)


# ---- the commands ---------------------------------------------------------------------------
def cmd_upload(args) -> int:
    from gcs_cli.mission_transfer import upload
    path = Path(args.file)
    kind = kind_of(path)
    types = _types(args.type, TYPES if kind == ".plan" else ("mission",))
    if kind == ".toml":
        vehicle = _connect(args)
        lists = read_file(path, vehicle)
    else:
        lists = read_file(path)     # the whole file is checked before anything connects
        vehicle = _connect(args)
    done = []
    for name in types:
        items = lists.by_type()[name]
        try:
            upload(vehicle.conn, vehicle.sysid, TYPE_BY_NAME[name], items)
        except TransferError as exc:
            raise GcsError(f"{path}: the {name} upload failed: {exc}"
                           + (f" ({vehicle.recv_text(0.3)})" if exc.result is not None else "")
                           + ("; the vehicle keeps its previous list" if exc.result is not None
                              else "")) from None
        done.append(f"{name} {len(items)}")
    print(f"uploaded {', '.join(done)} items from {path} to vehicle sysid {vehicle.sysid}")
    return 0


def download_lists(vehicle: Vehicle, types) -> Lists:
    from gcs_cli.mission_transfer import download
    lists = Lists()
    for name in types:
        try:
            setattr(lists, name, download(vehicle.conn, vehicle.sysid, TYPE_BY_NAME[name]))
        except TransferError as exc:
            raise GcsError(f"the {name} download failed: {exc}") from None
    return lists


def cmd_download(args) -> int:
    from gcs_cli import mission_formats as fmt, mission_plan as plan
    path = Path(args.file)
    kind = kind_of(path, (".plan", ".waypoints"))
    types = _types(args.type, TYPES if kind == ".plan" else ("mission",))
    vehicle = _connect(args)
    lists = download_lists(vehicle, types)
    if kind == ".plan":
        h = _home(vehicle)
        lists.home = (h.latitude * 1e-7, h.longitude * 1e-7, round(h.altitude * 1e-3, 3))
        plan.write_plan(path, lists)
    else:
        fmt.write_waypoints(path, lists.mission)
    print(f"downloaded {', '.join(f'{t} {len(lists.by_type()[t])}' for t in types)} items "
          f"from vehicle sysid {vehicle.sysid} to {path}")
    return 0


def cmd_clear(args) -> int:
    from gcs_cli.mission_transfer import clear
    types = _types(args.type)
    vehicle = _connect(args)
    for name in types:
        try:
            clear(vehicle.conn, vehicle.sysid, TYPE_BY_NAME[name])
        except TransferError as exc:
            raise GcsError(f"clearing the {name} failed: {exc}") from None
    print(f"cleared {', '.join(types)} on vehicle sysid {vehicle.sysid}")
    return 0


def _mission_current(vehicle: Vehicle, timeout_s: float = 3.0):
    msg = vehicle.recv("MISSION_CURRENT", timeout_s, lambda m: m.get_srcSystem() ==
                       vehicle.sysid)
    if msg is None:
        raise GcsError(f"no MISSION_CURRENT from the vehicle within {timeout_s:g} s: does it "
                       "support missions?")
    return msg


def cmd_status(args) -> int:
    vehicle = _connect(args)
    cur = _mission_current(vehicle)
    lists = download_lists(vehicle, TYPES)
    n = len(lists.mission)
    state = _STATE_NAMES.get(cur.mission_state, str(cur.mission_state))
    print(f"mission: {_count(n, 'item')}" + (
        f", current item {cur.seq} ({_CMD_NAMES.get(lists.mission[cur.seq].command, '?')}), "
        f"{state}{', in Mission mode' if cur.mission_mode else ''}" if 0 <= cur.seq < n else
        f", {state}"))
    polys = sum(1 for k, it in enumerate(lists.fence)
                if it.command in (POLY_IN, POLY_OUT) and _vertex_index(lists.fence, k) == 0)
    circles = sum(it.command in (CIRCLE_IN, CIRCLE_OUT) for it in lists.fence)
    print(f"fence: {_count(len(lists.fence), 'item')} ({_count(polys, 'polygon')}, "
          f"{_count(circles, 'circle')})")
    print(f"rally: {_count(len(lists.rally), 'point')}")
    return 0


def _vertex_index(fence: list[WireItem], k: int) -> int:
    """The index of fence item k within its polygon (vertices come param1 at a time)."""
    i = 0
    while i < len(fence):
        n = int(fence[i].param1) if fence[i].command in (POLY_IN, POLY_OUT) and \
            math.isfinite(fence[i].param1) and fence[i].param1 >= 1 else 1
        if i <= k < i + n:
            return k - i
        i += n
    return 0


def cmd_start(args) -> int:
    from gcs_cli import action
    vehicle = _connect(args)
    items = download_lists(vehicle, ("mission",)).mission
    if not items:
        raise GcsError("the vehicle has no mission; fix: `gcs mission upload FILE` first")
    first = args.from_item
    if first is not None and not 0 <= first < len(items):
        raise UsageError(f"--from {first}: the mission has items 0..{len(items) - 1}")
    result = vehicle.command(mavlink.MAV_CMD_MISSION_START, float(first or 0))
    if result != mavlink.MAV_RESULT_ACCEPTED:
        raise GcsError(f"mission start refused ({result_name(result)})"
                       + (f": {vehicle.last_statustext}" if vehicle.last_statustext else ""))
    hb = vehicle.recv("HEARTBEAT", 2.0, lambda m: m.get_srcComponent() == PLANT_COMPID)
    if hb is not None and not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
        print("arming")
        action.arm(vehicle)
    print(f"mission started ({len(items)} items"
          + (f", from item {first})" if first else ")"), flush=True)
    return 0 if args.no_wait else follow(vehicle, items, args, first or 0)


def cmd_pause(args) -> int:
    vehicle = _connect(args)
    _pause_continue(vehicle, 0, "pause")
    cur = _mission_current(vehicle)
    print(f"mission paused at item {cur.seq} (Hold); `gcs mission resume` continues it")
    return 0


def cmd_resume(args) -> int:
    vehicle = _connect(args)
    items = download_lists(vehicle, ("mission",)).mission
    _pause_continue(vehicle, 1, "resume")
    cur = _mission_current(vehicle)
    print(f"mission resumed at item {cur.seq}", flush=True)
    return 0 if args.no_wait else follow(vehicle, items, args, cur.seq)


def _pause_continue(vehicle: Vehicle, value: int, what: str) -> None:
    result = vehicle.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, float(value))
    if result != mavlink.MAV_RESULT_ACCEPTED:
        raise GcsError(f"mission {what} refused ({result_name(result)})"
                       + (f": {vehicle.last_statustext}" if vehicle.last_statustext else ""))


def follow(vehicle: Vehicle, items: list[WireItem], args, first: int = 0) -> int:
    """Follow the started mission (at item first) to its end: a progress line every 2 s of sim
    time and at each item reached, one result line; GcsError (exit 1) when it does not finish.
    The vehicle repeats its last MISSION_ITEM_REACHED at 1 Hz: one of an item before first
    counts only once that item has been current again (a DO_JUMP back)."""
    from gcs_cli.mission_flight import Monitor, StepFailed
    from mavcore.geo import Geo
    say = lambda line: print(line, flush=True)   # noqa: E731
    tlog = _tlog(vehicle, args)
    mon = Monitor(vehicle, say)
    vehicle.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e5)
    h = _home(vehicle)
    geo = Geo(h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3)
    targets = [_local(it, geo) for it in items]
    valid: list[int] = []     # the items reached in this run, in order
    try:
        mon.wait(lambda: mon.mode is Mode.AUTO_MISSION, 5.0, "Mission mode")
        mon.reached.clear()
        t0, shown, been_current = mon.sim_s, [0], {first}

        def done() -> bool:
            if mon.mission_current is not None:
                been_current.add(mon.mission_current.seq)
            new = [q for q in mon.reached[shown[0]:] if q >= first or q in been_current]
            shown[0] = len(mon.reached)
            valid.extend(new)
            for seq in new:
                say(f"  reached item {seq} ({_CMD_NAMES.get(items[seq].command, '?')}) at "
                    f"t+{mon.sim_s - t0:.1f} s")
            cur = mon.mission_current
            if cur is not None and cur.mission_state == mavlink.MISSION_STATE_COMPLETE or \
                    valid and valid[-1] == len(items) - 1:
                return True
            rtl = cur is not None and 0 <= cur.seq < len(items) and \
                items[cur.seq].command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
            if mon.mode is not Mode.AUTO_MISSION and not rtl:
                reason = f": {mon.vehicle_text}" if mon.vehicle_text else ""
                raise StepFailed(f"the vehicle left Mission mode for "
                                 f"{mon.mode.label if mon.mode else '?'} at item "
                                 f"{cur.seq if cur else '?'}{reason}")
            if not mon.armed and mon.sim_s - t0 > 2.0:
                raise StepFailed(f"the vehicle disarmed at item {cur.seq if cur else '?'}")
            return False

        def line() -> str:
            cur = mon.mission_current
            seq = cur.seq if cur is not None else 0
            t = targets[seq] if 0 <= seq < len(items) else None
            dist = f"{math.dist(mon.pos_ned_m, t):.1f} m to it" if t is not None and \
                mon.pos_ned_m is not None else "no position"
            return (f"current item {seq} "
                    f"({_CMD_NAMES.get(items[seq].command, '?') if seq < len(items) else '-'})"
                    f" of {len(items)}, reached {','.join(map(str, valid)) or '-'}, "
                    f"{dist}")
        mon.wait(done, args.wait_timeout, "the end of the mission", line)
        if items[-1].command == mavlink.MAV_CMD_NAV_LAND and valid[-1:] == \
                [len(items) - 1]:   # landed: the vehicle disarms after COM_DISARM_LAND
            mon.wait(lambda: not mon.armed, 15.0, "the disarm after landing")
        print(f"mission complete: {len(valid)} items reached "
              f"({','.join(map(str, valid)) or '-'}) in {mon.sim_s - t0:.1f} s (sim)"
              + (", landed and disarmed" if not mon.armed else ""))
        return 0
    except StepFailed as exc:
        raise GcsError(f"mission not completed: {exc} (reached "
                       f"{','.join(map(str, valid)) or 'none'})") from None
    finally:
        if tlog is not None:
            tlog.close()


def _tlog(vehicle: Vehicle, args):
    """--tlog FILE: every message received from now on goes to FILE."""
    if getattr(args, "tlog", None) is None:
        return None
    from gcs_cli.args import writing
    from gcs_cli.tlog import TlogWriter
    with writing(args.tlog):
        tlog = TlogWriter(args.tlog)
    vehicle.conn.message_hooks.append(lambda _c, msg: tlog.write(msg)
                                      if msg.get_type() != "BAD_DATA" else None)
    return tlog


def _local(it: WireItem, geo) -> tuple[float, float, float] | None:
    from gcs_cli.mission_formats import _GLOBAL_FRAMES, _RELATIVE_FRAMES
    if it.frame not in _GLOBAL_FRAMES or (it.x == 0 and it.y == 0):
        return None
    n, e, _ = geo.to_local(it.x * 1e-7, it.y * 1e-7, geo.alt_m)
    down = -it.z if it.frame in _RELATIVE_FRAMES else geo.alt_m - it.z
    return (n, e, down)


# ---- plot -----------------------------------------------------------------------------------
def cmd_plot(args) -> int:
    from gcs_cli.mission_plot import plot_mission
    path = Path(args.file)
    out = Path(args.out) if args.out else path.with_suffix(".png")
    plot_mission(path, out, Path(args.tlog) if args.tlog else None)
    print(f"wrote {out}")
    return 0


def add_verbs(msub, common) -> None:
    """The verbs of `gcs mission` (beside `fly`, registered by gcs_cli/mission.py)."""
    def add(name, help_text, fn, file_help=None):
        p = msub.add_parser(name, parents=[common] if name != "plot" else [], help=help_text,
                            description=help_text)
        if file_help:
            p.add_argument("file", metavar="FILE", help=file_help)
        p.set_defaults(fn=_closing(fn))
        return p
    p = add("upload", "upload a .plan (mission, fence, rally), a .waypoints file or a TOML "
            "mission's standard steps to the vehicle", cmd_upload,
            "FILE.plan, FILE.waypoints (QGC WPL 110) or FILE.toml")
    p.add_argument("--type", metavar="LIST", help="only these lists, comma-separated: mission, "
                   "fence, rally (default: every list the format holds; a .plan's empty list "
                   "clears the vehicle's, as QGroundControl's Upload)")
    p = add("download", "download the vehicle's lists to a .plan (all three and home) or a "
            ".waypoints file (the mission)", cmd_download, "FILE.plan or FILE.waypoints")
    p.add_argument("--type", metavar="LIST", help="only these lists (default: all the format "
                   "holds)")
    p = add("clear", "clear the vehicle's mission, fence and rally lists", cmd_clear)
    p.add_argument("--type", metavar="LIST", help="only these lists, comma-separated "
                   "(default: all)")
    for name, text, fn in (("start", "start the stored mission (MISSION_START; arms when "
                            "disarmed) and follow it to its end", cmd_start),
                           ("resume", "continue a paused mission at its current item and "
                            "follow it to its end", cmd_resume)):
        p = add(name, text, fn)
        if name == "start":
            p.add_argument("--from", dest="from_item", type=int, metavar="N",
                           help="start at item N (default: the current item)")
        p.add_argument("--no-wait", action="store_true", help="return once started")
        p.add_argument("--wait-timeout", type=float, default=DEFAULT_WAIT_S, metavar="S",
                       help=f"sim seconds the mission may take (default {DEFAULT_WAIT_S:g})")
        p.add_argument("--tlog", metavar="FILE", help="record every message to FILE (for "
                       "`gcs mission plot --tlog`)")
    add("pause", "pause the mission (Hold at the current item)", cmd_pause)
    add("status", "show the stored lists and the mission's current item and state", cmd_status)
    p = add("plot", "plot a mission file's waypoints, fence and rally points in local "
            "north/east (PNG), with a flown track from a tlog", cmd_plot,
            "FILE.plan, FILE.waypoints or FILE.toml")
    p.add_argument("--tlog", metavar="T", help="a tlog of the flight (`gcs mission start "
                   "--tlog`, MAVProxy, QGroundControl): its LOCAL_POSITION_NED track")
    p.add_argument("--out", metavar="PNG", help="output file (default: FILE with .png)")
