"""`gcs mission`: file validation (before anything connects), and missions flown end to end as a
real process against a spawned plant + offboard in lockstep (`--spawn`).
"""
from __future__ import annotations

import math
import re

import pytest

from gcs_cli.mission import MISSIONS_DIR, cmd_mission
from gcs_cli.mission_file import MissionError, load_mission
from helpers.process import gcs
from offboard.params import LAW_NAMES

GOOD_HEAD = '[mission]\nname = "t"\n'
MISSION_TIMEOUT_S = 120.0   # a failure bound for a spawned plant + offboard on a loaded machine


@pytest.mark.parametrize("body, expected", [
    ('[[step]]\naction = "takeof"\naltitude_m = 2\n',
     "step 1: unknown action 'takeof' (did you mean 'takeoff'?)"),
    ('[[step]]\naction = "takeoff"\naltitude_m = 2\n[[step]]\naction = "goto"\nnorth_m = 1\n'
     'east_m = 0\nalt_m = 2\ntolerence_m = 0.5\n',
     "step 2 (goto): unknown key 'tolerence_m' (did you mean 'tolerance_m'?)"),
    ('[[step]]\naction = "goto"\nnorth_m = 1\nalt_m = 2\n', "step 1 (goto): missing east_m"),
    ('[[step]]\naction = "goto"\nnorth_m = 1\neast_m = 0\n',
     "step 1 (goto): give exactly one of down_m or alt_m"),
    ('[[step]]\naction = "hold"\nseconds = "3"\n', "step 1 (hold): seconds = '3' must be a number"),
    ('[[step]]\naction = "land"\n[[step]]\naction = "trajectory"\nkind = "circle"\n'
     'set = { radus_m = 2 }\n', "step 2 (trajectory): circle: unknown parameter 'radus_m' "
     "(did you mean 'radius_m'?)"),
    ('[[step]]\naction = "trajectory"\nkind = "square"\ncontroller = "smcc"\n',
     "step 1 (trajectory): unknown controller 'smcc' (did you mean 'smc'?)"),
    ('[[step]]\naction = "trajectory"\nkind = "hover"\nstart = "later"\n',
     "step 1 (trajectory): start = 'later' must be one of fly-back, now"),
    ('[[step]]\naction = "param"\nname = "MPC_XY_CRUISE"\nvalue = 3\ncomponent = "gcs"\n',
     "step 1 (param): component = 'gcs' must be one of plant, offboard"),
    ('[[steps]]\naction = "land"\n', "unknown table 'steps' (did you mean 'step'?)"),
    ('', "no steps"),
    ('[[step]]\naction = "land"\n[mission.x]\n', "[mission]: unknown key 'x'"),
    ('[[step]]\naction = "land"\ntimeout_s = 0\n', "step 1 (land): timeout_s = 0 must be > 0"),
    ('[[step]\naction = "land"\n', "invalid TOML"),
])
def test_malformed_files_name_file_step_and_key(tmp_path, body, expected):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD_HEAD + body if not body.startswith("[mission") else body)
    with pytest.raises(MissionError) as info:
        load_mission(path, LAW_NAMES)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert expected in message, message
    assert "\n" not in message


def test_infeasible_trajectory_is_refused_before_connecting(tmp_path, capsys):
    path = tmp_path / "fast.toml"
    path.write_text(GOOD_HEAD + '[[step]]\naction = "trajectory"\nkind = "circle"\n'
                    'set = { period_s = 0.5 }\n')

    class Args:   # no --spawn: a connect attempt would print "no vehicle answered"
        file, spawn, airframe, scenario, seed = str(path), False, None, None, None
        connect, timeout = "udpout:127.0.0.1:9", 0.1
    with pytest.raises(MissionError, match=r"step 1 \(trajectory\): infeasible on x500"):
        cmd_mission(Args)
    assert "no vehicle answered" not in capsys.readouterr().out


def test_shipped_missions_validate():
    names = sorted(p.stem for p in MISSIONS_DIR.glob("*.toml"))
    assert {"demo", "seed003_square"} <= set(names)
    for name in names:
        mission = load_mission(MISSIONS_DIR / f"{name}.toml", LAW_NAMES)
        assert mission.info.name == name and mission.steps


def _table(stdout: str) -> dict[int, tuple[str, str, str]]:
    """{step number: (action, status, measured)} from the summary table."""
    rows = {}
    for m in re.finditer(r"^\s+(\d+)\s+(\w+)\s+(ok|failed|skipped)\s+[\d.]+\s+[\d.]+\s*(.*)$",
                         stdout, re.M):
        rows[int(m.group(1))] = (m.group(2), m.group(3), m.group(4))
    return rows


def test_demo_mission_flies_end_to_end():
    proc = gcs("mission", "demo", "--spawn", timeout_s=MISSION_TIMEOUT_S)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    out = proc.stdout
    assert "spawning sitl-plant + offboard in lockstep" in out
    assert "mission demo: 5/5 steps ok" in out
    rows = _table(out)
    assert [rows[n][:2] for n in sorted(rows)] == [
        ("takeoff", "ok"), ("goto", "ok"), ("trajectory", "ok"), ("hold", "ok"), ("land", "ok")]
    arrival = float(re.search(r"arrival error ([\d.]+) m", rows[2][2]).group(1))
    assert arrival <= 0.3   # the goto's tolerance_m in demo.toml
    rmse = float(re.search(r"rmse ([\d.]+) m", rows[3][2]).group(1))
    assert math.isfinite(rmse) and "circle with baseline_pid" in rows[3][2]
    assert "landed and disarmed" in rows[5][2]
    assert "Traceback" not in proc.stderr


def test_unreachable_goto_fails_and_lands(tmp_path):
    path = tmp_path / "far.toml"
    path.write_text(GOOD_HEAD + '[[step]]\naction = "takeoff"\naltitude_m = 2\n'
                    '[[step]]\naction = "goto"\nnorth_m = 500\neast_m = 0\nalt_m = 2\n'
                    'timeout_s = 3\n[[step]]\naction = "hold"\nseconds = 1\n')
    proc = gcs("mission", str(path), "--spawn", timeout_s=MISSION_TIMEOUT_S)
    assert proc.returncode == 1
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gcs mission: step 2 (goto) failed: ")
    assert "not within 3 s (sim)" in err[0]
    rows = _table(proc.stdout)
    assert [rows[n][1] for n in sorted(rows)] == ["ok", "failed", "skipped"]
    assert "safety: landing in place" in proc.stdout
    assert "safety: landed and disarmed" in proc.stdout


def test_param_step_names_are_checked_against_the_vehicle_before_arming(
        tmp_path, sitl_plant, mavlink_peer):
    """A param step's name fails before anything arms (the issue: after take-off): the GCS asks
    the vehicle (PARAM_REQUEST_READ, its list for a did-you-mean); exit 2, nothing flown."""
    from pymavlink.dialects.v20 import common as mavlink
    path = tmp_path / "typo.toml"
    path.write_text(GOOD_HEAD + '[[step]]\naction = "takeoff"\naltitude_m = 2\n'
                    '[[step]]\naction = "param"\nname = "MPC_XY_CRUIS"\nvalue = 3\n'
                    '[[step]]\naction = "land"\n')
    proc = gcs("mission", str(path), "--connect", sitl_plant.gcs_url, timeout_s=60.0)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and err[0] == (
        f"gcs mission: {path}: step 2 (param): MPC_XY_CRUIS: no such parameter on the plant "
        "(compid 1) (did you mean 'MPC_XY_CRUISE'?); fix the name (nothing has flown)"), err
    assert "[1/3] takeoff" not in proc.stdout
    path.write_text(GOOD_HEAD + '[[step]]\naction = "takeoff"\naltitude_m = 2\n'
                    '[[step]]\naction = "param"\nname = "NAV_RCL_ACT"\nvalue = 2.5\n')
    proc = gcs("mission", str(path), "--connect", sitl_plant.gcs_url, timeout_s=60.0)
    assert proc.returncode == 2 and "NAV_RCL_ACT is an integer parameter, value = 2.5 is " \
        "not" in proc.stderr, proc.stdout + proc.stderr
    hb = mavlink_peer(sitl_plant.gcs_url).wait("HEARTBEAT", 3.0)
    assert hb is not None and not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
