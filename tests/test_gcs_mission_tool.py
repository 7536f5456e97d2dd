"""`gcs mission upload|download|clear|start|pause|resume|status|plot` against a running plant:
file -> vehicle -> file round trips (.plan with mission, fence and rally; .waypoints; a TOML's
standard steps), a mission started, paused in Hold, resumed from its current item and followed
to its end with progress, and a geofence action that ends it with exit 1. A pymavlink peer on
the API link checks what the vehicle did. The commands run through gcs_cli.cli.main, as the
`gcs` command does."""
from __future__ import annotations

import json
import math
import re

from pymavlink.dialects.v20 import common as mavlink

from gcs_cli import cli
from gcs_cli import mission_formats as fmt, mission_plan as plan
from gcs_cli.args import EXIT_OK, EXIT_REFUSED
from gcs_cli.tlog import read_tlog
from mavcore.geo import DEFAULT_HOME, Geo
from mavcore.px4_mode import Mode
from gcs_cli.mission_transfer import download
from helpers.plans import full_plan, ll, qgc_shaped_plan

GEO = Geo(*DEFAULT_HOME)


def gcs(capsys, plant, *argv) -> tuple[int, str, str]:
    code = cli.main(["mission", *map(str, argv), "--connect", plant.gcs_url, "--timeout", "5"])
    out = capsys.readouterr()
    return code, out.out, out.err


def ok(capsys, plant, *argv) -> str:
    """The command's stdout; a failure shows what it said."""
    code, out, err = gcs(capsys, plant, *argv)
    assert code == EXIT_OK, (argv, out, err)
    return out


def test_plan_round_trip_through_the_vehicle_is_exact(sitl_plant, capsys, tmp_path):
    src = tmp_path / "full.plan"
    src.write_text(json.dumps(full_plan()))
    code, out, err = gcs(capsys, sitl_plant, "upload", src)
    assert code == EXIT_OK and "uploaded mission 7, fence 5, rally 2 items" in out, out + err
    got = tmp_path / "got.plan"
    code, out, err = gcs(capsys, sitl_plant, "download", got)
    assert code == EXIT_OK, err
    a, b = plan.read_plan(src), plan.read_plan(got)
    for name in ("mission", "fence", "rally"):
        assert [i.key() for i in getattr(b, name)] == [i.key() for i in getattr(a, name)], name
    assert b.home is not None and math.dist(b.home[:2], DEFAULT_HOME[:2]) < 1e-6
    # what this tool wrote comes back byte for byte
    ok(capsys, sitl_plant, "upload", got)
    again = tmp_path / "again.plan"
    ok(capsys, sitl_plant, "download", again)
    assert again.read_bytes() == got.read_bytes()
    code, out, _ = gcs(capsys, sitl_plant, "status")
    assert code == EXIT_OK and "mission: 7 items, current item 0 (NAV_TAKEOFF), NOT_STARTED" \
        in out and "fence: 5 items (1 polygon, 1 circle)" in out and "rally: 2 points" in out, out
    code, out, _ = gcs(capsys, sitl_plant, "clear", "--type", "fence,rally")
    assert code == EXIT_OK
    code, out, _ = gcs(capsys, sitl_plant, "status")
    assert "mission: 7 items" in out and "fence: 0 items" in out and "rally: 0 points" in out


def test_qgc_plan_do_jump_uploads_as_the_target_seq_and_downloads_as_its_do_jump_id(
        sitl_plant, mavlink_peer, capsys, tmp_path):
    """QGroundControl's .plan names a DO_JUMP's target by doJumpId; on the vehicle it is the
    target's seq (QGC MissionController.cc, PlanManager.cc), and a download saves it back as
    the doJumpId QGC would write (its sequence number, home 0)."""
    src = tmp_path / "qgc.plan"
    src.write_text(json.dumps(qgc_shaped_plan(), indent=4))
    ok(capsys, sitl_plant, "upload", src)
    peer = mavlink_peer(sitl_plant.api_url)
    onboard = download(peer.conn, 1, mavlink.MAV_MISSION_TYPE_MISSION)
    assert [it.command for it in onboard] == [22, 16, 16, 177, 21]
    assert (onboard[3].param1, onboard[3].param2) == (1.0, 1.0), "jump to seq 1, once"
    got = tmp_path / "got.plan"
    ok(capsys, sitl_plant, "download", got)
    doc = json.loads(got.read_text())
    items = doc["mission"]["items"]
    assert [it["doJumpId"] for it in items] == [1, 2, 3, 4, 5]
    assert items[3]["command"] == 177 and items[3]["params"][:2] == [2, 1]
    assert plan.read_plan(got).mission == plan.read_plan(src).mission


def test_waypoints_and_toml_round_trips(sitl_plant, capsys, tmp_path):
    lat, lon = ll(6, 6)
    src = tmp_path / "m.waypoints"
    src.write_text("QGC WPL 110\n"
                   "0\t1\t3\t22\t0.000000\t0.000000\t0.000000\tnan\t0.000000\t0.000000\t"
                   "4.000000\t1\n"
                   f"1\t0\t3\t16\t1.500000\t0.300000\t0.000000\t0.000000\t{lat:f}\t{lon:f}\t"
                   "4.100000\t1\n"
                   "2\t0\t3\t21\t0.000000\t0.000000\t0.000000\tnan\t0.000000\t0.000000\t"
                   "0.000000\t1\n")
    ok(capsys, sitl_plant, "upload", src)
    got = tmp_path / "got.waypoints"
    ok(capsys, sitl_plant, "download", got)
    assert [i.key() for i in fmt.read_waypoints(got)] == [i.key() for i in
                                                          fmt.read_waypoints(src)]
    toml = tmp_path / "std.toml"
    toml.write_text('[[step]]\naction = "takeoff"\naltitude_m = 3\n[[step]]\naction = "goto"\n'
                    'north_m = 5\neast_m = -2\nalt_m = 4\ntolerance_m = 0.5\n[[step]]\n'
                    'action = "hold"\nseconds = 2\n[[step]]\naction = "rtl"\n')
    code, out, err = gcs(capsys, sitl_plant, "upload", toml)
    assert code == EXIT_OK and "uploaded mission 4 items" in out, err
    ok(capsys, sitl_plant, "download", got)
    items = fmt.read_waypoints(got)
    assert [i.command for i in items] == [22, 16, 19, 20]
    n, e, d = GEO.to_local(items[1].x * 1e-7, items[1].y * 1e-7, DEFAULT_HOME[2] + items[1].z)
    assert math.hypot(n - 5, e + 2) < 0.05 and abs(d + 4) < 1e-3
    assert (items[1].param2, items[2].param1) == (0.5, 2.0)   # tolerance, hold seconds


def _reached_until(api, seq: int, timeout_s: float = 30.0) -> list[int]:
    seen = []
    while seq not in seen:
        msg = api.wait("MISSION_ITEM_REACHED", timeout_s, lambda m: m.seq not in seen)
        assert msg is not None, f"reached so far {seen}"
        seen.append(msg.seq)
    return seen


def _square(tmp_path):
    lines = ["QGC WPL 110", "0\t1\t3\t22\t0\t0\t0\tnan\t0\t0\t3\t1"]
    # item 2 is a long leg: the pause (a new connection, up to a heartbeat's second) lands on it
    for k, (n, e) in enumerate([(8, 0), (8, 30), (0, 30)], 1):
        lat, lon = ll(n, e)
        lines.append(f"{k}\t0\t3\t16\t0\t0\t0\tnan\t{lat:.7f}\t{lon:.7f}\t3\t1")
    lat, lon = ll(0, 30)
    lines.append(f"4\t0\t3\t21\t0\t0\t0\tnan\t{lat:.7f}\t{lon:.7f}\t0\t1")
    path = tmp_path / "square.waypoints"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_start_pause_resume_follows_the_mission_from_its_current_item(
        sitl_plant_factory, mavlink_peer, capsys, tmp_path):
    plant = sitl_plant_factory(speed_factor=3)
    api = mavlink_peer(plant.api_url)
    path = _square(tmp_path)
    ok(capsys, plant, "upload", path)
    code, out, err = gcs(capsys, plant, "start", "--no-wait")
    assert code == EXIT_OK and "arming" in out and "mission started (5 items)" in out, out + err
    assert _reached_until(api, 1) == [0, 1]
    code, out, err = gcs(capsys, plant, "pause")
    assert code == EXIT_OK and "mission paused at item 2 (Hold)" in out, out + err
    hb = api.wait("HEARTBEAT", 3.0, lambda m: Mode.from_custom_mode(m.custom_mode) is
                  Mode.AUTO_LOITER)
    assert hb is not None
    cur = api.wait("MISSION_CURRENT", 3.0, lambda m: m.mission_state ==
                   mavlink.MISSION_STATE_PAUSED)
    assert cur is not None and cur.seq == 2
    code, out, _ = gcs(capsys, plant, "status")
    assert "current item 2 (NAV_WAYPOINT), PAUSED" in out, out
    tlog = tmp_path / "flight.tlog"
    code, out, err = gcs(capsys, plant, "resume", "--tlog", tlog)
    assert code == EXIT_OK, out + err
    assert "mission resumed at item 2" in out
    reached = [int(s) for s in re.findall(r"reached item (\d+) ", out)]
    assert reached == [2, 3, 4], out            # from the current item on, not again from 0
    assert re.search(r"current item \d \(NAV_\w+\) of 5, reached", out) or \
        "mission complete" in out
    last = out.strip().splitlines()[-1]
    assert last.startswith("mission complete: 3 items reached (2,3,4)") and "landed" in last
    track = read_tlog(tlog, "LOCAL_POSITION_NED")
    pos = track[-1].msg                          # landed at the land item, (0, 30)
    assert math.hypot(pos.x - 0.0, pos.y - 30.0) < 1.5 and pos.z > -0.3, (pos.x, pos.y, pos.z)
    assert max(m.msg.y for m in track) > 29.0    # it flew the (8, 30) corner after the pause
    png = tmp_path / "square.png"
    code = cli.main(["mission", "plot", str(path), "--tlog", str(tlog), "--out", str(png)])
    assert code == EXIT_OK and png.stat().st_size > 10_000


def test_a_geofence_hold_ends_the_mission_with_exit_1(sitl_plant_factory, capsys, tmp_path):
    plant = sitl_plant_factory(speed_factor=4)
    doc = full_plan()
    doc["mission"]["items"] = [
        {"autoContinue": True, "command": 22, "doJumpId": 1, "frame": 3,
         "params": [0, 0, 0, None, 0, 0, 3], "type": "SimpleItem"},
        {"autoContinue": True, "command": 16, "doJumpId": 2, "frame": 3,
         "params": [0, 0, 0, None, *ll(20, 0), 3], "type": "SimpleItem"}]
    doc["geoFence"]["polygons"] = []
    doc["geoFence"]["circles"] = [{"circle": {"center": ll(0, 0), "radius": 8},
                                   "inclusion": True, "version": 1}]
    path = tmp_path / "fenced.plan"
    path.write_text(json.dumps(doc))
    ok(capsys, plant, "upload", path)
    code, out, err = gcs(capsys, plant, "start", "--wait-timeout", "60")
    assert code == EXIT_REFUSED, out + err
    err = err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gcs mission: mission not completed: the vehicle "
                                               "left Mission mode for AUTO.LOITER at item 1"), err
    assert "Geofence breached" in err[0] and "(reached 0)" in err[0], err
