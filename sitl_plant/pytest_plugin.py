"""pytest plugin: run the `sitl-plant` process in link-level tests, on free loopback UDP ports.

Installed with the package (entry point ``pytest11: sitl_plant``), so the fixtures are available in
every pytest run without a conftest entry. The plant's CLI and ready line are those of
docs/architecture.md ("Links and ports"); the links behave as PX4 SITL's (GCS link and API /
offboard link, PX4 ROMFS/px4fmu_common/init.d-posix/px4-rc.mavlink).

Usage::

    from pymavlink import mavutil

    def test_heartbeat(sitl_plant):
        gcs = mavutil.mavlink_connection(sitl_plant.gcs_url, source_system=255)
        assert gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=5) is not None

    def test_windy(sitl_plant_factory):
        plant = sitl_plant_factory(scenario="gusty", seed=3, speed_factor=2.0)
        ...  # MAVSDK: await mavsdk.add_any_connection(plant.mavsdk_url)

Each started plant is stopped at the end of the test with SIGINT (then SIGKILL after
``mavcore.spawn.STOP_TIMEOUT_S``); the test fails if the plant exited on its own with a non-zero
code or did not stop cleanly, and the tail of its stderr and log is attached to the test report.
Option ``--sitl-plant-log-dir DIR`` keeps every plant's stdout, stderr and log under DIR
(default: the test's tmp_path). Environment variable ``SITL_PLANT_CMD`` replaces the command
(default ``<this python> -m sitl_plant.cli``), e.g. to run another build of the plant.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Callable, Iterator

import pytest

# The launcher lives in mavcore.spawn so the demo and benchmarks start plants the same
# way without importing pytest; these names are re-exported for users' tests. Its timeouts are
# not: a copy here would be a value nobody reads (patch mavcore.spawn's own).
from mavcore.spawn import (  # noqa: F401
    PlantStartError, SitlPlant, free_udp_ports, start_plant, stop_plant, tail)


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--sitl-plant-log-dir", default=None,
                     help="directory for sitl-plant stdout/stderr/log files "
                          "(default: each test's tmp_path)")


@pytest.fixture
def sitl_plant_factory(request: pytest.FixtureRequest,
                       tmp_path: Path) -> Iterator[Callable[..., SitlPlant]]:
    """Factory ``(instance=0, airframe=, scenario=, seed=, speed_factor=, extra_args=()) ->
    SitlPlant``; every plant it starts is stopped, and checked, at the end of the test."""
    option = request.config.getoption("--sitl-plant-log-dir")
    log_dir = Path(option) / re.sub(r"[^\w.-]", "_", request.node.name) if option else tmp_path
    plants: list[SitlPlant] = []

    def factory(**options) -> SitlPlant:
        # (a port taken between its choice and the plant's bind: start_plant tries others)
        plant = start_plant(log_dir, **options)
        plants.append(plant)
        return plant

    yield factory
    failures = [f for f in (stop_plant(p) for p in plants) if f]
    for plant in plants:
        request.node.add_report_section(
            "teardown", f"sitl-plant {plant.api_bind_port} stderr+log",
            tail(plant.stderr_file) + "\n--- log ---\n" + tail(plant.log_file))
    if failures:
        pytest.fail("; ".join(failures), pytrace=False)


@pytest.fixture
def sitl_plant(sitl_plant_factory: Callable[..., SitlPlant]) -> SitlPlant:
    """A plant with default options (instance 0, sysid 1) on its own free ports."""
    return sitl_plant_factory()
