"""Acceptance: the vehicle's flight logs and files as PX4's (docs/logs.md).

pyulog's command-line tools read the .ulg the plant writes and agree with the tlog of the same
flight; MAVSDK's LogFiles and Ftp plugins (native 4.x) and MAVProxy (`log list`, `log download`,
its FTP parameter download at connect) get the logs byte for byte, as from PX4
(src/modules/mavlink/mavlink_log_handler.cpp, mavlink_ftp.cpp); with the plant's --param-pck,
MAVProxy's FTP parameter download succeeds (mavlink_ftp_param.cpp, PX4 main). Every client is its
own process.
"""
from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import struct
import sys
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from helpers.flight_log import armed_flight
from helpers.link import MAV, command, result, set_param, take_off
from mavcore.model.airframe import load_airframe
from mavcore.model.rotation import q_to_euler
from sitl_plant.closed_loop import plant_params
from helpers.mavproxy import MavProxySession

BIN = Path(sys.executable).parent


def _tool(name: str) -> str:
    path = shutil.which(name, path=str(BIN) + os.pathsep + os.environ.get("PATH", ""))
    assert path is not None, f"{name} not found: pip install -e '.[test]' (pyulog)"
    return path


def _run(*args, timeout_s: float = 60.0) -> str:
    proc = subprocess.run([str(a) for a in args], capture_output=True, text=True,
                          timeout=timeout_s)
    assert proc.returncode == 0, f"{args[0]} exit {proc.returncode}:\n{proc.stderr[-2000:]}"
    return proc.stdout


def test_pyulog_reads_the_flight_log_and_it_matches_the_tlog(sitl_plant_factory, mavlink_peer,
                                                            tmp_path):
    plant = sitl_plant_factory(speed_factor=4.0)
    peer = mavlink_peer(plant.gcs_url)
    take_off(peer)
    for msg_id in (MAV.MAVLINK_MSG_ID_ATTITUDE, MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED):
        # every control tick of sim time, so each logged sample has its telemetry twin
        assert result(command(peer, MAV.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 4000)) == 0
    tlog = tmp_path / "flight.tlog"     # the GCS's record of the hover, as `gcs` writes tlogs
    with open(tlog, "wb") as f:
        for m in peer.collect(1.0):
            f.write(struct.pack(">Q", int(time.time() * 1e6)) + m.get_msgbuf())
    assert result(command(peer, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)) == 0   # kill
    peer.collect(0.5)      # the plant closes the file at its next advance
    ulgs = sorted(Path(plant.root).glob("log/*/*.ulg"))
    assert len(ulgs) == 1, ulgs
    ulg = ulgs[0]
    assert ulg.parent.parent.name == "log" and len(ulg.stem) == 8     # log/YYYY-MM-DD/HH_MM_SS

    info = _run(_tool("ulog_info"), "-v", ulg)
    for topic in ("vehicle_attitude", "vehicle_local_position", "vehicle_global_position",
                  "vehicle_angular_velocity", "sensor_combined", "actuator_outputs",
                  "actuator_motors", "vehicle_attitude_setpoint", "vehicle_rates_setpoint",
                  "trajectory_setpoint", "vehicle_status", "battery_status", "sim_truth",
                  "sim_disturbance"):
        assert f" {topic} (0," in info, topic
    assert "sys_name: PX4" in info and "airframe: x500" in info and "SW Version: v1.16" in info
    params = dict(line.split(",", 1) for line in _run(_tool("ulog_params"), ulg).splitlines())
    assert float(params["MIS_TAKEOFF_ALT"]) == pytest.approx(2.5)
    assert params["MAV_SYS_ID"] == "1"

    out = tmp_path / "csv"
    out.mkdir()
    _run(_tool("ulog2csv"), "-o", out, "-m", "vehicle_attitude,vehicle_local_position", ulg)
    att = {int(r["timestamp"]) // 1000: r for r in
           csv.DictReader(open(next(out.glob("*_vehicle_attitude_0.csv"))))}
    pos = {int(r["timestamp"]) // 1000: r for r in
           csv.DictReader(open(next(out.glob("*_vehicle_local_position_0.csv"))))}
    matched = 0
    for m in _tlog(tlog):
        if m.get_type() == "ATTITUDE" and m.time_boot_ms in att:
            r = att[m.time_boot_ms]
            q = tuple(float(r[f"q[{i}]"]) for i in range(4))
            assert q_to_euler(q) == pytest.approx((m.roll, m.pitch, m.yaw), abs=1e-5)
            matched += 1
        elif m.get_type() == "LOCAL_POSITION_NED" and m.time_boot_ms in pos:
            r = pos[m.time_boot_ms]
            assert (float(r["x"]), float(r["y"]), float(r["z"])) == pytest.approx(
                (m.x, m.y, m.z), abs=1e-4)
            matched += 1
    assert matched >= 20, matched
    assert max(-float(r["z"]) for r in pos.values()) > 2.0      # the takeoff is in it


def test_sdlog_mode_off_writes_no_log_and_on_again_writes_one(sitl_plant, mavlink_peer):
    # PX4's SDLOG_MODE (logger_params.c): -1 disables the logger, read at arming here; 0 (the
    # default) logs from arming to disarming again.
    peer = mavlink_peer(sitl_plant.gcs_url)
    set_param(peer, "SDLOG_MODE", -1, int32=True)
    for arm in (1, 0):
        assert result(command(peer, MAV.MAV_CMD_COMPONENT_ARM_DISARM, arm)) == 0
        peer.collect(0.3)
    assert list(Path(sitl_plant.root).glob("log/*/*.ulg")) == []
    set_param(peer, "SDLOG_MODE", 0, int32=True)
    ulg = armed_flight(sitl_plant, seconds=0.3)
    assert ulg.stat().st_size > 0
    params = dict(line.split(",", 1) for line in _run(_tool("ulog_params"), ulg).splitlines())
    assert params["SDLOG_MODE"] == "0"


def _tlog(path):
    conn = mavutil.mavlink_connection(str(path))
    while (m := conn.recv_match()) is not None:
        yield m


def test_mavsdk_log_files_and_ftp_get_the_log(sitl_plant, python_client, tmp_path):
    ulg = armed_flight(sitl_plant)
    proc = python_client("mavsdk_logs.py", sitl_plant.mavsdk_url, str(tmp_path),
                         timeout_s=90.0)
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    size = ulg.stat().st_size
    assert got["entries"] == [{"id": 0, "size": size, "date": got["entries"][0]["date"]}]
    assert Path(got["downloaded"]).read_bytes() == ulg.read_bytes()       # byte-exact
    assert got["log_dirs"] == [ulg.parent.name]
    assert got["day_files"] == {ulg.name: size}


def test_grpc_mavsdk_log_files_and_ftp_get_the_log(sitl_plant, grpc_client, tmp_path):
    """MAVSDK's C++ (the gRPC wrapper's mavsdk_server) as against PX4: LogFiles lists and
    downloads the log, Ftp lists the log directory and downloads the file (burst read)."""
    from pyulog import ULog
    ulg = armed_flight(sitl_plant)
    proc = grpc_client("log_files_ftp.py", sitl_plant.mavsdk_url, str(tmp_path),
                       timeout_s=120.0)
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr[-3000:]}"
    lines = proc.stdout.strip().splitlines()
    assert lines[-1] == "PASS"
    got = json.loads(lines[-2])
    size = ulg.stat().st_size
    assert [(e["id"], e["size"]) for e in got["entries"]] == [(0, size)]
    assert got["log_dirs"] == [ulg.parent.name]
    assert got["day_files"] == [ulg.name]
    for downloaded in (got["downloaded"], got["ftp_downloaded"]):
        assert Path(downloaded).read_bytes() == ulg.read_bytes()          # byte-exact
    log = ULog(got["downloaded"])
    assert "vehicle_attitude" in {d.name for d in log.data_list}
    assert log.msg_info_dict["sys_name"] == "PX4"


@pytest.fixture
def mavproxy_on(tmp_path):
    sessions = []

    def start(plant):
        assert shutil.which("mavproxy.py", path=str(BIN)), "mavproxy.py: pip install -e '.[test]'"
        session = MavProxySession(plant.gcs_url, tmp_path)
        sessions.append(session)
        return session

    yield start
    for s in sessions:
        s.close()


def test_mavproxy_params_at_connect_log_list_and_download(sitl_plant, mavproxy_on, tmp_path):
    ulg = armed_flight(sitl_plant)
    mavproxy = mavproxy_on(sitl_plant)
    # MAVProxy asks for @PARAM/param.pck over FTP first; as on PX4 there is none, and it
    # falls back to PARAM_REQUEST_LIST (MAVProxy modules/mavproxy_param.py ftp_callback).
    count = int(mavproxy.expect(r"Received (\d+) parameters", 30.0).group(1))
    assert count > 50
    assert not [line for line in mavproxy.seen if "parameters (ftp)" in line]
    mavproxy.send("log list")
    m = mavproxy.expect(r"Log 0\s+numLogs (\d+) lastLog (\d+) size (\d+)", 10.0)
    assert m.groups() == ("1", "0", str(ulg.stat().st_size))
    target = tmp_path / "mavproxy.ulg"
    mavproxy.send(f"log download 0 {target}")
    mavproxy.expect(r"Finished downloading", 30.0)
    assert target.read_bytes() == ulg.read_bytes()
    assert not [line for line in mavproxy.seen if "FTP: request timed out" in line]


def test_mavproxy_ftp_param_download_with_param_pck(sitl_plant_factory, mavlink_peer,
                                                    mavproxy_on):
    # --param-pck: @PARAM/param.pck as PX4 main serves it (mavlink_ftp_param.cpp); MAVProxy's
    # FTP download at connect succeeds and gives the plant's values (docs/logs.md)
    plant = sitl_plant_factory(extra_args=("--param-pck",))
    set_param(mavlink_peer(plant.api_url), "COM_RC_LOSS_T", 3.25)    # not its default (0.5)
    mavproxy = mavproxy_on(plant)
    count = int(mavproxy.expect(r"Received (\d+) parameters \(ftp\)", 30.0).group(1))
    assert count == len(plant_params(load_airframe("x500")))
    mavproxy.send("param show COM_RC_LOSS_T")
    assert float(mavproxy.expect(r"(?:^|> )COM_RC_LOSS_T\s+(\S+)$", 10.0).group(1)) == 3.25
    assert not [line for line in mavproxy.seen if "FTP: request timed out" in line]
