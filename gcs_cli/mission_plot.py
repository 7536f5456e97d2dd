"""`gcs mission plot FILE [--tlog T]`: a mission file's waypoints, fence and rally points in local
north/east (m) about home, with the track a tlog recorded over them, as PNG.

Home is, in this order: the tlog's HOME_POSITION, the .plan's plannedHomePosition, the plant's
default home (mavcore.geo.DEFAULT_HOME, PX4 SIH's). The track is the tlog's LOCAL_POSITION_NED
(the vehicle's own local frame about its home), so it lies over the items when the home is the
vehicle's.
"""
from __future__ import annotations

import math
from pathlib import Path

from gcs_cli.mission_formats import (CIRCLE_IN, CIRCLE_OUT, POLY_IN, POLY_OUT, Lists,
                                     _GLOBAL_FRAMES, kind_of)
from pymavlink.dialects.v20 import common as mavlink

DPI = 120


def _track(tlog: Path):
    """(north, east) arrays of the tlog's LOCAL_POSITION_NED, and its HOME_POSITION (or None)."""
    from gcs_cli.tlog import read_tlog
    msgs = read_tlog(tlog, ["LOCAL_POSITION_NED", "HOME_POSITION"])
    north = [m.msg.x for m in msgs if m.msg.get_type() == "LOCAL_POSITION_NED"]
    east = [m.msg.y for m in msgs if m.msg.get_type() == "LOCAL_POSITION_NED"]
    home = next((m.msg for m in msgs if m.msg.get_type() == "HOME_POSITION"), None)
    return north, east, home


def plot_mission(path: Path, out: Path, tlog: Path | None = None) -> Path:
    from gcs_cli.args import writing
    from gcs_cli.mission_cli import read_file, toml_lists
    from mavcore.geo import DEFAULT_HOME, Geo
    north, east, tlog_home = _track(tlog) if tlog is not None else ([], [], None)
    home = None
    if tlog_home is not None:
        home = (tlog_home.latitude * 1e-7, tlog_home.longitude * 1e-7,
                tlog_home.altitude * 1e-3)
    if kind_of(path) == ".toml":
        lists = toml_lists(path, None, home or DEFAULT_HOME)
    else:
        lists = read_file(path)
    home = home or lists.home or DEFAULT_HOME
    geo = Geo(*home)

    def ne(it) -> tuple[float, float]:
        n, e, _ = geo.to_local(it.x * 1e-7, it.y * 1e-7, 0.0)
        return e, n      # x east, y north on the plot

    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon
    fig = Figure(figsize=(7, 6.5), dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    _fence(ax, lists, ne, Polygon, Circle)
    pts = [(k, it, ne(it)) for k, it in enumerate(lists.mission)
           if it.frame in _GLOBAL_FRAMES and not (it.x == 0 and it.y == 0)]
    if pts:
        ax.plot([p[2][0] for p in pts], [p[2][1] for p in pts], "-o", color="tab:blue",
                ms=5, lw=1.2, label="mission items")
        for k, it, (x, y) in pts:
            name = {mavlink.MAV_CMD_NAV_TAKEOFF: "takeoff", mavlink.MAV_CMD_NAV_LAND: "land"
                    }.get(it.command, "")
            ax.annotate(f"{k}{' ' + name if name else ''}", (x, y), textcoords="offset points",
                        xytext=(5, 5), fontsize=8)
    if lists.rally:
        ax.plot([ne(it)[0] for it in lists.rally], [ne(it)[1] for it in lists.rally], "^",
                color="tab:green", ms=9, label="rally points")
    ax.plot([0.0], [0.0], "s", color="black", ms=7, label="home")
    if north:
        ax.plot(east, north, color="tab:orange", lw=1.0, label=f"flown ({tlog.name})")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{path.name}: {len(lists.mission)} mission items, {len(lists.fence)} fence "
                 f"items, {len(lists.rally)} rally points\nabout home {home[0]:.7f}, "
                 f"{home[1]:.7f}", fontsize=9)
    with writing(out):
        fig.savefig(out)
    return out


def _fence(ax, lists: Lists, ne, Polygon, Circle) -> None:
    fence, k, labelled = lists.fence, 0, set()
    while k < len(fence):
        it = fence[k]
        inclusion = it.command in (POLY_IN, CIRCLE_IN)
        colour = "tab:green" if inclusion else "tab:red"
        label = None if inclusion in labelled else \
            ("fence (inclusion)" if inclusion else "fence (exclusion)")
        labelled.add(inclusion)
        if it.command in (POLY_IN, POLY_OUT):
            n = int(it.param1) if math.isfinite(it.param1) and it.param1 >= 1 else 1
            ax.add_patch(Polygon([ne(v) for v in fence[k:k + n]], closed=True, fill=False,
                                 ec=colour, lw=1.5, ls="--", label=label))
            k += n
        else:
            if it.command in (CIRCLE_IN, CIRCLE_OUT):
                ax.add_patch(Circle(ne(it), it.param1, fill=False, ec=colour, lw=1.5, ls="--",
                                    label=label))
            k += 1
    if fence:
        ax.autoscale_view()
