"""`gcs log list|download|show` and `gcs param save|load` on a running plant, as processes:
downloads byte-exact (and resumed from a partial file), summaries and plots of a .ulg, parameter
files in QGroundControl's and MAVProxy's formats, refusals naming each bad entry (exit codes of
gcs_cli/args.py).

Kept short: the plants run at SIM_SPEED_FAC 4 (heartbeats, which every `gcs` waits for at
connect, come four times a second of wall time), the flight lasts a quarter of a wall second
(one sim second), and the checks that need no vehicle run beside the ones that do."""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from gcs_cli.args import EXIT_FILES, EXIT_USAGE
from helpers.flight_log import armed_flight
from helpers.process import gcs

SPEED = 4.0


def offline(*commands):
    """Start `gcs` commands that need no vehicle in threads; their results, in order, from
    `.result()` of what this returns."""
    pool = ThreadPoolExecutor(len(commands))
    futures = [pool.submit(gcs, *c) for c in commands]
    pool.shutdown(wait=False)
    return futures


def test_gcs_log_list_download_resume_show(sitl_plant_factory, tmp_path):
    plant = sitl_plant_factory(speed_factor=SPEED)
    ulg = armed_flight(plant, seconds=1.0 / SPEED)
    url = ["--connect", plant.gcs_url]
    (tmp_path / "junk.ulg").write_bytes(b"not a ulog")
    # the vehicle's own file (closed at disarming) is what the download must give byte for byte
    shown, missing, junk = offline(("log", "show", ulg, "--plot", tmp_path / "p.png"),
                                   ("log", "show", tmp_path / "none.ulg"),
                                   ("log", "show", tmp_path / "junk.ulg"))
    listed = gcs("log", "list", *url)
    assert listed.returncode == 0, listed.stderr
    assert f"  0  " in listed.stdout and str(ulg.stat().st_size) in listed.stdout
    out = tmp_path / "got.ulg"
    part = tmp_path / "got.ulg.part"
    part.write_bytes(ulg.read_bytes()[:1000] + b"garbage")     # an interrupted download
    got = gcs("log", "download", "latest", "--out", out, *url)
    assert got.returncode == 0, got.stderr
    assert out.read_bytes() == ulg.read_bytes() and not part.exists()
    bad = gcs("log", "download", "7", *url)
    assert bad.returncode == EXIT_USAGE and "no log '7'" in bad.stderr
    shown = shown.result()
    assert shown.returncode == 0, shown.stderr
    assert "vehicle_attitude " in shown.stdout and "Disarmed by external command" in shown.stdout
    assert (tmp_path / "p.png").stat().st_size > 10_000
    missing, junk = missing.result(), junk.result()
    assert missing.returncode == EXIT_FILES and "no such file" in missing.stderr
    assert junk.returncode == EXIT_USAGE and "not a ULog" in junk.stderr


def test_gcs_param_save_and_load_qgc_and_mavproxy_files(sitl_plant_factory, tmp_path):
    plant = sitl_plant_factory(speed_factor=SPEED)
    url = ["--connect", plant.gcs_url]
    (absent,) = offline(("param", "load", tmp_path / "none.params", *url))
    qgc, parm = tmp_path / "vehicle.params", tmp_path / "vehicle.parm"
    for path in (qgc, parm):
        saved = gcs("param", "save", path, *url)
        assert saved.returncode == 0, saved.stderr
    assert "1\t1\tMIS_TAKEOFF_ALT\t2.5\t9" in qgc.read_text()
    assert "1\t1\tMAV_SYS_ID\t1\t6" in qgc.read_text()
    assert any(line.split() == ["MIS_TAKEOFF_ALT", "2.5"] for line in parm.read_text().splitlines())

    bad = tmp_path / "bad.parm"
    bad.write_text("MIS_TAKEOFF_ALT 3.5\nMIS_TAKOFF_ALT 3\nMAV_SYS_ID 1.5\nBAT_LOW_THR 7\n")
    refused = gcs("param", "load", bad, *url)
    assert refused.returncode == EXIT_USAGE
    assert "3 bad entries, nothing loaded" in refused.stderr
    assert "line 2: MIS_TAKOFF_ALT: no such parameter" in refused.stderr
    assert "line 3: MAV_SYS_ID = '1.5': not an integer" in refused.stderr
    assert "line 4: BAT_LOW_THR = 7: out of range" in refused.stderr
    # nothing was loaded: the next load's diff starts from the saved 2.5, not the file's 3.5

    text = qgc.read_text().replace("MIS_TAKEOFF_ALT\t2.5\t", "MIS_TAKEOFF_ALT\t3.5\t")
    qgc.write_text(text)
    loaded = gcs("param", "load", qgc, *url)
    assert loaded.returncode == 0, loaded.stderr
    assert "MIS_TAKEOFF_ALT  2.5 -> 3.5" in loaded.stdout and "set 1 parameters" in loaded.stdout
    assert "MIS_TAKEOFF_ALT = 3.5" in gcs("param", "get", "MIS_TAKEOFF_ALT", *url).stdout
    absent = absent.result()
    assert absent.returncode == EXIT_FILES and "cannot read" in absent.stderr
