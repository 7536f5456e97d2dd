"""The pytest plugin's own contract: ports, URLs, start-up failures and crash reporting."""
from __future__ import annotations

import shlex
import sys

import pytest

from mavcore import spawn
from sitl_plant.pytest_plugin import PlantStartError, start_plant, stop_plant


def test_plant_record_matches_ready_line(sitl_plant):
    ports = (sitl_plant.gcs_bind_port, sitl_plant.gcs_remote_port,
             sitl_plant.api_bind_port, sitl_plant.api_remote_port)
    assert len(set(ports)) == 4
    assert sitl_plant.mavsdk_url == f"udpin://127.0.0.1:{sitl_plant.api_remote_port}"
    assert sitl_plant.gcs_url == f"udpin:127.0.0.1:{sitl_plant.gcs_remote_port}"
    assert sitl_plant.process.poll() is None


def test_two_plants_run_side_by_side(sitl_plant_factory, mavlink_peer):
    first, second = sitl_plant_factory(), sitl_plant_factory(instance=1)
    assert mavlink_peer(first.gcs_url).wait("HEARTBEAT", 3.0) is not None
    # sysid = instance + 1 (docs/architecture.md)
    assert mavlink_peer(second.gcs_url, plant_id=(2, 1)).wait("HEARTBEAT", 3.0, src=(2, 1))


def _fake_plant(monkeypatch, code: str) -> None:
    monkeypatch.setenv("SITL_PLANT_CMD", shlex.join([sys.executable, "-c", code]))


def test_start_failure_reports_exit_code_and_stderr(monkeypatch, tmp_path):
    _fake_plant(monkeypatch, "import sys; sys.stderr.write('noise\\nsitl-plant: boom: no "
                "airframe\\n\\n'); sys.exit(3)")
    with pytest.raises(PlantStartError,
                       match=r"(?s)code 3 before ready.*boom: no airframe") as err:
        start_plant(tmp_path)
    # the first line, which a ground station shows, carries the plant's own one-line reason
    assert str(err.value).splitlines()[0] == \
        "sitl-plant exited with code 3 before ready: boom: no airframe"
    assert err.value.returncode == 3


def test_silent_plant_fails_on_missing_heartbeat(monkeypatch, tmp_path):
    # Prints a ready line with the ports it was given, then never sends anything.
    _fake_plant(monkeypatch, (
        "import sys, time; a = dict(zip(sys.argv[1::2], sys.argv[2::2])); "
        "print('sitl-plant ready instance=0 gcs_bind=%s gcs_remote=%s api_bind=%s api_remote=%s'"
        " % (a['--gcs-bind'], a['--gcs-remote'], a['--api-bind'], a['--api-remote']),"
        " flush=True); time.sleep(60)"))
    monkeypatch.setattr(spawn, "HEARTBEAT_TIMEOUT_S", 0.5)   # the value start_plant reads
    with pytest.raises(PlantStartError, match=r"no HEARTBEAT within 0\.5 s"):
        start_plant(tmp_path)


def test_crash_during_test_is_reported(tmp_path):
    plant = start_plant(tmp_path)
    plant.process.kill()
    plant.process.wait()
    assert "exited by itself" in stop_plant(plant)


def test_clean_stop_on_sigint(tmp_path):
    plant = start_plant(tmp_path)
    assert stop_plant(plant) is None
    assert plant.process.returncode == 0
