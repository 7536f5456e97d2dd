"""Shared fixtures for the link-level tests: pymavlink peers and bounded client processes.

The plant itself comes from the package's pytest plugin (sitl_plant.pytest_plugin: fixtures
``sitl_plant`` and ``sitl_plant_factory``), which is registered by entry point, not here.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Iterator

import pytest

from helpers.process import run_client

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink picks its dialect: PX4 speaks v2 only


def _outside_ephemeral(lo: int = 10000, hi: int = 32767) -> tuple[int, int]:
    """The widest stretch of lo..hi (or, if the OS's ephemeral range covers it, above that
    range) where the OS numbers no client socket: this machine's ip_local_port_range, not the
    Linux default 32768-60999 (the CI machine may differ). Falls back to lo..hi."""
    try:
        eph_lo, eph_hi = (int(x) for x in
                          Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split())
    except (OSError, ValueError):
        return lo, hi
    stretches = [(lo, min(hi, eph_lo - 1)), (max(lo, eph_hi + 1), hi), (eph_hi + 1, 65535)]
    best = max(stretches, key=lambda r: r[1] - r[0])
    return best if best[1] - best[0] >= 999 else (lo, hi)


def _worker_port_range() -> str:
    """This pytest-xdist worker's own block of UDP ports, outside the OS's ephemeral range
    (mavcore.spawn.PORT_RANGE_ENV; inherited by every process a test starts): no two workers,
    and no client socket the OS numbers, pick the same port between its choice and its bind.
    (Should one still be taken meanwhile, mavcore.spawn tries the start again on others.)"""
    lo, hi = _outside_ephemeral()
    workers = max(1, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
    name = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    index = int(name[2:]) if name[2:].isdigit() else 0
    size = (hi - lo + 1) // workers
    return f"{lo + index * size}-{lo + (index + 1) * size - 1}"


os.environ.setdefault("SITL_PORT_RANGE", _worker_port_range())
from pymavlink import mavutil  # noqa: E402

CLIENTS_DIR = Path(__file__).parent / "clients"
GRPC_CLIENTS_DIR = CLIENTS_DIR / "grpc"
# The gRPC wrapper's venv (`make test` creates it; the Makefile's GRPC_VENV)
GRPC_PYTHON = Path(os.environ.get("SITL_MAVSDK_GRPC_PYTHON",
                                  Path(__file__).parent.parent / ".venv-grpc" / "bin" / "python"))
PLANT_ID = (1, 1)  # sysid instance+1 (PX4 init.d-posix/rcS), compid 1


class MavPeer:
    """A pymavlink endpoint on one plant link, with bounded waits.

    Sends go to the address the last frame came from (pymavlink ``udpin``), so the peer must have
    heard the plant first: the fixture waits for the plant's HEARTBEAT before handing it out.
    """

    def __init__(self, url: str, source_system: int, source_component: int):
        self.conn = mavutil.mavlink_connection(url, source_system=source_system,
                                               source_component=source_component)
        self.mav = self.conn.mav

    def wait(self, msg_type: str | None, timeout_s: float,
             predicate: Callable[[object], bool] = lambda m: True, src=PLANT_ID):
        """First message of msg_type (any if None) from src (any if None) satisfying predicate,
        or None after timeout_s seconds of wall time."""
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(blocking=True, timeout=min(remaining, 0.2))
            if msg is None or msg.get_type() == "BAD_DATA":
                continue
            if msg_type is not None and msg.get_type() != msg_type:
                continue
            if src is not None and (msg.get_srcSystem(), msg.get_srcComponent()) != src:
                continue
            if predicate(msg):
                return msg
        return None

    def collect(self, duration_s: float) -> list:
        """All valid messages received during duration_s seconds."""
        out, deadline = [], time.monotonic() + duration_s
        while (remaining := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(blocking=True, timeout=min(remaining, 0.2))
            if msg is not None and msg.get_type() != "BAD_DATA":
                out.append(msg)
        return out

    def send_raw(self, data: bytes) -> None:
        """Send bytes as one datagram to the plant, bypassing the encoder."""
        self.conn.write(data)

    def close(self) -> None:
        self.conn.close()


@pytest.fixture
def mavlink_peer() -> Iterator[Callable[..., MavPeer]]:
    """Factory ``(url, source_system=255, source_component=190, plant_id=(1, 1)) -> MavPeer``,
    connected: it has received a HEARTBEAT from plant_id. All peers are closed at teardown."""
    peers: list[MavPeer] = []

    def connect(url: str, source_system: int = 255, source_component: int = 190,
                plant_id: tuple[int, int] = PLANT_ID) -> MavPeer:
        peer = MavPeer(url, source_system, source_component)
        peers.append(peer)
        if peer.wait("HEARTBEAT", 5.0, src=plant_id) is None:
            pytest.fail(f"no HEARTBEAT from {plant_id} on {url} within 5 s")
        return peer

    yield connect
    for peer in peers:
        peer.close()


@pytest.fixture
def python_client() -> Callable[..., subprocess.CompletedProcess]:
    """``(script_name, *args, timeout_s) -> CompletedProcess`` for a script in tests/clients/."""
    def run(script: str, *args: str, timeout_s: float) -> subprocess.CompletedProcess:
        return run_client([sys.executable, str(CLIENTS_DIR / script), *args], timeout_s)
    return run


@pytest.fixture
def grpc_client() -> Callable[..., subprocess.CompletedProcess]:
    """``(script_name, *args, timeout_s) -> CompletedProcess`` for a script in tests/clients/grpc/,
    run by the python of the venv with MAVSDK-Python's gRPC wrapper (PyPI ``mavsdk<4``, which
    starts its bundled C++ mavsdk_server). Its last argument is a free TCP port for that
    server (MAVSDK's default 50051 would collide between parallel tests)."""
    if not GRPC_PYTHON.is_file():
        pytest.fail(f"no python for MAVSDK's gRPC wrapper at {GRPC_PYTHON}: run `make test`, or "
                    "`python3 -m venv .venv-grpc && .venv-grpc/bin/pip install 'mavsdk<4'`",
                    pytrace=False)

    def run(script: str, *args: str, timeout_s: float) -> subprocess.CompletedProcess:
        import socket
        with socket.socket() as s:   # a free TCP port for the mavsdk_server's gRPC
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        return run_client([str(GRPC_PYTHON), str(GRPC_CLIENTS_DIR / script), *args, str(port)],
                          timeout_s)
    return run
