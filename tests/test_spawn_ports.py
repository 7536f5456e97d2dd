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
