"""The mission files of `gcs mission upload|download|plot` (gcs_cli/mission_formats.py), without a
vehicle: QGroundControl .plan and QGC WPL 110 .waypoints read into the wire items and written
back exactly; every malformed file refused in one line naming the file, the item and the field,
with the exit code of gcs_cli/args.py's table (in the style of tests/test_gcs_exit_codes.py)."""
from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from gcs_cli import cli
from gcs_cli import mission_formats as fmt, mission_plan as plan
from gcs_cli.args import EXIT_FILES, EXIT_USAGE
from helpers.plans import full_plan, ll, qgc_shaped_plan
from mavcore.geo import DEFAULT_HOME, Geo

DATA = Path(__file__).parent / "clients" / "data"
GEO = Geo(*DEFAULT_HOME)


def test_plan_reads_every_list_and_writes_it_back_exactly(tmp_path):
    src = tmp_path / "full.plan"
    src.write_text(json.dumps(full_plan()))
    lists = plan.read_plan(src)
    assert [it.command for it in lists.mission] == [22, 16, 178, 16, 177, 19, 20]
    jump = lists.mission[4]
    assert (jump.param1, jump.param2) == (1.0, 1.0)   # doJumpId 2 is seq 1 on PX4
    assert lists.mission[5].autocontinue == 0 and lists.mission[1].param4 == 90.0
    assert math.isnan(lists.mission[0].param4)
    assert [it.command for it in lists.fence] == [fmt.POLY_IN] * 4 + [fmt.CIRCLE_OUT]
    assert {it.param1 for it in lists.fence[:4]} == {4.0} and lists.fence[4].param1 == 3.5
    assert [it.z for it in lists.rally] == [5.0, 7.5]
    out = tmp_path / "out.plan"
    plan.write_plan(out, lists)
    again = plan.read_plan(out)
    for name in ("mission", "fence", "rally"):
        assert [i.key() for i in getattr(again, name)] == \
            [i.key() for i in getattr(lists, name)], name
    doc = json.loads(out.read_text())
    assert doc["mission"]["items"][4]["params"][0] == 2    # back to the doJumpId
    assert doc["mission"]["items"][1]["params"][:4] == [1.5, 0.3, 0, 90]   # float32, shortest
    out2 = tmp_path / "out2.plan"
    plan.write_plan(out2, again)
    assert out2.read_bytes() == out.read_bytes()


def test_waypoints_read_what_mavproxy_writes_and_round_trip(tmp_path):
    lat, lon = ll(6, 6)
    src = tmp_path / "m.waypoints"   # pymavlink mavwp.py save(): %f columns, tab-separated
    src.write_text("QGC WPL 110\n"
                   "0\t1\t3\t22\t0.000000\t0.000000\t0.000000\tnan\t0.000000\t0.000000\t"
                   "4.000000\t1\n"
                   f"1\t0\t3\t16\t1.500000\t0.300000\t0.000000\t0.000000\t{lat:f}\t{lon:f}\t"
                   "4.100000\t1\n"
                   "2\t0\t2\t177\t1.000000\t2.000000\t0.000000\t0.000000\t0.000000\t0.000000\t"
                   "0.000000\t1\n")
    items = fmt.read_waypoints(src)
    assert [(i.command, i.frame) for i in items] == [(22, 3), (16, 3), (177, 2)]
    assert items[1].x == round(float(f"{lat:f}") * 1e7) and items[1].param2 == fmt.f32(0.3)
    out = tmp_path / "o.waypoints"
    fmt.write_waypoints(out, items)
    assert [i.key() for i in fmt.read_waypoints(out)] == [i.key() for i in items]
    text = out.read_text().splitlines()
    assert text[0] == "QGC WPL 110" and text[2].split("\t")[4:6] == ["1.500000", "0.300000"]
    out2 = tmp_path / "o2.waypoints"
    fmt.write_waypoints(out2, fmt.read_waypoints(out))
    assert out2.read_bytes() == out.read_bytes()


def _bad_plan(tmp_path, edit) -> Path:
    doc = full_plan()
    edit(doc)
    path = tmp_path / "bad.plan"
    path.write_text(json.dumps(doc))
    return path


PLAN_CASES = [
    (lambda d: d["mission"]["items"][1]["params"].__setitem__(4, "north"),
     "mission item 1: params[4] (latitude) = 'north': must be a finite number"),
    (lambda d: d["mission"]["items"][2].pop("command"), "mission item 2: missing field "
     "'command'"),
    (lambda d: d["mission"]["items"][3].__setitem__("params", [0, 0, 0]),
     "mission item 3: params must be a list of 7 values"),
    (lambda d: d["mission"]["items"][0].__setitem__("type", "ComplexItem"),
     "mission item 0: type = 'ComplexItem': only SimpleItem"),
    (lambda d: d["mission"]["items"][5].__setitem__("autoContinue", 1),
     "mission item 5: autoContinue = 1 must be true or false"),
    (lambda d: d["geoFence"]["polygons"][0].__setitem__("polygon", [ll(0, 0), ll(1, 1)]),
     "geoFence polygon 0: polygon must list at least 3"),
    (lambda d: d["geoFence"]["circles"][0]["circle"].__setitem__("radius", -2),
     "geoFence circle 0: radius = -2 must be a number > 0"),
    (lambda d: d["rallyPoints"]["points"].__setitem__(1, [1.0, 2.0]),
     "rally point 1: must be [lat, lon, alt]"),
    (lambda d: d.__setitem__("fileType", "Mission"), "fileType must be \"Plan\""),
]


@pytest.mark.parametrize("edit, expected", PLAN_CASES)
def test_a_malformed_plan_names_the_file_item_and_field(tmp_path, capsys, edit, expected):
    path = _bad_plan(tmp_path, edit)
    code = cli.main(["mission", "upload", str(path), "--connect", "udpout:127.0.0.1:9",
                     "--timeout", "0.1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_USAGE, err
    assert len(err) == 1 and err[0].startswith(f"gcs mission: {path}: ") and expected in err[0], \
        err   # refused before connecting: no "no vehicle heartbeat"


@pytest.mark.parametrize("body, expected", [
    ("QGC WPL 100\n", "line 1 must be 'QGC WPL 110'"),
    ("QGC WPL 110\n0\t1\t3\t16\t0\t0\t0\t0\t47.3\t8.5\t4\n", "line 2 (item 0): 11 columns"),
    ("QGC WPL 110\n0\t1\t3\t16\t0\t0\t0\t0\t47.3\t8.5\tup\t1\n",
     "line 2 (item 0): z (altitude) = 'up' is not a number"),
    ("QGC WPL 110\n0\t1\t3\t16\t0\t0\t0\t0\t47.3\t8.5\t4\t1\n"
     "2\t0\t3\t16\t0\t0\t0\t0\t47.3\t8.5\t4\t1\n", "line 3 (item 1): seq = 2 out of sequence"),
    ("QGC WPL 110\n0\t1\t3.5\t16\t0\t0\t0\t0\t47.3\t8.5\t4\t1\n",
     "line 2 (item 0): frame = '3.5' must be an integer"),
    ("QGC WPL 110\n0\t1\t3\t16\t0\t0\t0\t0\tnan\t8.5\t4\t1\n",
     "line 2 (item 0): x (latitude) = nan: must be a finite number"),
])
def test_a_malformed_waypoints_file_names_the_line_item_and_field(tmp_path, capsys, body,
                                                                  expected):
    path = tmp_path / "bad.waypoints"
    path.write_text(body)
    code = cli.main(["mission", "upload", str(path), "--connect", "udpout:127.0.0.1:9",
                     "--timeout", "0.1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_USAGE and len(err) == 1 and expected in err[0], err
    assert err[0].startswith(f"gcs mission: {path}: ")


def test_file_type_research_steps_and_missing_files(tmp_path, capsys):
    cases = []
    other = tmp_path / "m.kml"
    other.write_text("x")
    cases.append((["upload", str(other)], EXIT_USAGE, "unknown mission file type '.kml'"))
    cases.append((["download", str(tmp_path / "m.toml")], EXIT_USAGE,
                  "fix: use one of .plan, .waypoints"))
    cases.append((["upload", str(tmp_path / "none.plan")], EXIT_FILES, "none.plan: no such file"))
    cases.append((["plot", str(tmp_path / "none.waypoints")], EXIT_FILES, "no such file"))
    traj = tmp_path / "t.toml"
    traj.write_text('[[step]]\naction = "takeoff"\n[[step]]\naction = "trajectory"\n'
                    'kind = "hover"\n')
    cases.append((["plot", str(traj)], EXIT_USAGE, "step 2 (trajectory): a research step is "
                  "not a MAVLink mission item"))
    cases.append((["upload", str(tmp_path / "x.plan"), "--type", "fense"], EXIT_USAGE, None))
    for argv, code, words in cases:
        extra = [] if argv[0] == "plot" else ["--connect", "udpout:127.0.0.1:9", "--timeout",
                                              "0.1"]
        got = cli.main(["mission", *argv, *extra])
        err = capsys.readouterr().err.strip().splitlines()
        assert got == code, (argv, err)
        assert words is None or (len(err) == 1 and words in err[0]), (argv, err)


def test_plot_draws_items_fence_rally_and_a_track(tmp_path):
    src = tmp_path / "full.plan"
    src.write_text(json.dumps(full_plan()))
    out = tmp_path / "full.png"
    assert cli.main(["mission", "plot", str(src), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    shipped = tmp_path / "rally.plan"
    shutil.copy(DATA / "rally_return.plan", shipped)
    assert cli.main(["mission", "plot", str(shipped)]) == 0
    assert shipped.with_suffix(".png").is_file()


def test_a_qgc_shaped_plan_resolves_do_jump_by_do_jump_id(tmp_path):
    src = tmp_path / "qgc.plan"
    src.write_text(json.dumps(qgc_shaped_plan(), indent=4))
    lists = plan.read_plan(src)
    assert [it.command for it in lists.mission] == [22, 16, 16, 177, 21]
    jump = lists.mission[3]
    assert (jump.param1, jump.param2) == (1.0, 1.0), "doJumpId 10 is the item at seq 1"
    assert lists.fence == [] and lists.rally == [], "version 1 sections are ignored, as QGC"
    # QGC saves doJumpId = its sequence number (1.., home is 0), a DO_JUMP's param1 the target's
    doc = plan.plan_document(lists)
    assert [it["doJumpId"] for it in doc["mission"]["items"]] == [1, 2, 3, 4, 5]
    assert doc["mission"]["items"][3]["params"][:2] == [2, 1]
    assert (doc["fileType"], doc["version"], doc["groundStation"]) == ("Plan", 1,
                                                                        "QGroundControl")
    assert (doc["mission"]["version"], doc["geoFence"]["version"],
            doc["rallyPoints"]["version"]) == (2, 2, 2)
    again = tmp_path / "again.plan"
    plan.write_plan(again, lists)
    assert plan.read_plan(again).mission == lists.mission


@pytest.mark.parametrize("edit, expected", [
    (lambda d: d["mission"]["items"][3]["params"].__setitem__(0, 11),
     "mission item 3: params[0] = 11: could not find doJumpId"),
    (lambda d: d.pop("groundStation"), "missing field 'groundStation'"),
    (lambda d: d.__setitem__("version", 2), "version = 2: a .plan file is version 1"),
    (lambda d: d["mission"].__setitem__("version", 1), "mission version = 1: only version 2"),
    (lambda d: d["mission"].pop("firmwareType"), "mission: missing field 'firmwareType'"),
    (lambda d: d["mission"]["items"][1].pop("type"), "mission item 1: missing field 'type'"),
    (lambda d: d.__setitem__("geoFence", {"version": 3, "circles": [], "polygons": []}),
     "geoFence version = 3: GeoFence supports version 2"),
])
def test_a_qgc_shaped_plan_refused_as_qgc_refuses_it(tmp_path, edit, expected):
    doc = qgc_shaped_plan()
    edit(doc)
    path = tmp_path / "bad.plan"
    path.write_text(json.dumps(doc))
    with pytest.raises(fmt.MissionFormatError) as exc:
        plan.read_plan(path)
    assert str(exc.value).startswith(f"{path}: ") and expected in str(exc.value), exc.value
