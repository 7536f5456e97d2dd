"""mavcore.spawn.free_udp_ports in a port range of its own (SITL_PORT_RANGE), as the suite's
workers use it: distinct ports inside the range, a port someone holds is skipped, a range with
no room and a malformed range are errors that say what to give."""
from __future__ import annotations

import socket

import pytest

from mavcore import spawn


@pytest.fixture
def port_range(monkeypatch):
    def use(text: str) -> None:
        monkeypatch.setenv(spawn.PORT_RANGE_ENV, text)
        monkeypatch.setattr(spawn, "_next_port", None)
    return use


def _held(port: int) -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)   # as pymavlink's udpin binds
    s.bind(("127.0.0.1", port))
    return s


def test_ports_are_distinct_and_inside_the_range(port_range):
    base = spawn.free_udp_ports(1)[0]            # the OS's choice (no range set)
    lo = 10000 + base % 20000
    port_range(f"{lo}-{lo + 19}")
    seen = spawn.free_udp_ports(4) + spawn.free_udp_ports(4)
    assert len(set(seen)) == 8 and all(lo <= p <= lo + 19 for p in seen)


def test_a_held_port_is_skipped(port_range):
    lo = 10000 + spawn.free_udp_ports(1)[0] % 20000
    holders = [_held(p) for p in range(lo, lo + 3)]
    try:
        port_range(f"{lo}-{lo + 3}")
        for _ in range(3):
            assert spawn.free_udp_ports(1) == [lo + 3]
        with pytest.raises(OSError, match="no 2 free UDP ports"):
            spawn.free_udp_ports(2)
    finally:
        for h in holders:
            h.close()


@pytest.mark.parametrize("text", ["20000", "a-b", "30000-20000", "80-90"])
def test_a_malformed_range_says_what_to_give(port_range, text):
    port_range(text)
    with pytest.raises(ValueError, match="SITL_PORT_RANGE"):
        spawn.free_udp_ports(1)


# A stand-in for the plant's command that, for its first `steal` starts, holds the --gcs-bind
# port itself (an inherited socket, as another program that took it meanwhile) and then runs the
# real plant, which fails on it with its own "[Errno 98] Address already in use".
_THIEF = """
import os, socket, sys
count_file, steal = sys.argv[1], int(sys.argv[2])
argv = sys.argv[3:]
n = int(open(count_file).read()) + 1 if os.path.exists(count_file) else 1
open(count_file, "w").write(str(n))
with open(count_file + ".ports", "a") as f:
    f.write(argv[argv.index("--gcs-bind") + 1] + "\\n")
if n <= steal:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", int(argv[argv.index("--gcs-bind") + 1])))
    s.set_inheritable(True)
os.execv(sys.executable, [sys.executable, "-m", "sitl_plant.cli", *argv])
"""


def _thief_plant(tmp_path, monkeypatch, steal: int) -> tuple:
    import shlex
    import sys
    script = tmp_path / "thief.py"
    script.write_text(_THIEF)
    count = tmp_path / "starts"
    monkeypatch.setenv("SITL_PLANT_CMD", shlex.join([sys.executable, str(script), str(count),
                                                     str(steal)]))
    return count, count.with_name("starts.ports")


def test_a_port_taken_meanwhile_is_tried_again_on_others(tmp_path, monkeypatch):
    count, ports = _thief_plant(tmp_path, monkeypatch, steal=1)
    plant = spawn.start_plant(tmp_path / "logs")
    try:
        tried = ports.read_text().split()
        assert count.read_text() == "2" and len(set(tried)) == 2
        assert str(plant.gcs_bind_port) == tried[1]
    finally:
        assert spawn.stop_plant(plant) is None


def test_a_port_taken_every_time_fails_with_the_plants_reason(tmp_path, monkeypatch):
    count, _ = _thief_plant(tmp_path, monkeypatch, steal=spawn.PORT_ATTEMPTS)
    with pytest.raises(spawn.PlantStartError, match=r"Address already in use"):
        spawn.start_plant(tmp_path / "logs")
    assert count.read_text() == str(spawn.PORT_ATTEMPTS)
