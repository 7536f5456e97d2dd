"""The impairment relay (mavcore/impair.py) on loopback: what it drops, duplicates, reorders and
delays, and that the same seed gives the same run."""
from __future__ import annotations

import socket
import struct
import threading
import time

import pytest

from mavcore.impair import Impairment, ImpairProxy, main


class Relay:
    """A proxy served by a thread between socket a (side A) and socket b (side B)."""

    def __init__(self, a_to_b=Impairment(), b_to_a=Impairment(), seed=0):
        self.b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        # the test reads only after sending: room for every datagram of a run
        self.b.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 21)
        self.b.bind(("127.0.0.1", 0))
        self.b.settimeout(0.5)
        self.proxy = ImpairProxy(("127.0.0.1", 0), self.b.getsockname(), a_to_b, b_to_a, seed)
        self.a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.a.bind(("127.0.0.1", 0))
        self.a.settimeout(0.5)
        self.thread = threading.Thread(target=self.proxy.run, daemon=True)
        self.thread.start()

    def send_numbered(self, n: int, gap_s: float = 0.0005) -> None:
        for i in range(n):
            self.a.sendto(struct.pack("<I", i), self.proxy.listen)
            time.sleep(gap_s)

    def received_at_b(self) -> list[int]:
        out = []
        try:
            while True:
                out.append(struct.unpack("<I", self.b.recv(64))[0])
        except socket.timeout:
            return out

    def close(self):
        self.proxy.stop()
        self.thread.join(2.0)
        self.proxy.close()
        self.a.close()
        self.b.close()


@pytest.fixture
def relay():
    made = []

    def make(**kw):
        made.append(Relay(**kw))
        return made[-1]
    yield make
    for r in made:
        r.close()


def test_a_clean_relay_carries_both_ways(relay):
    r = relay()
    r.send_numbered(50)
    assert r.received_at_b() == list(range(50))
    addr = r.proxy.sock_b.getsockname()
    r.b.sendto(b"reply", addr)            # B answers the relay's socket ...
    assert r.a.recv(64) == b"reply"       # ... and A, who sent last, gets it


def test_drop_is_seeded_and_about_its_probability(relay):
    runs = []
    for _ in range(2):
        r = relay(a_to_b=Impairment(drop=0.3), seed=7)
        r.send_numbered(400)
        runs.append(r.received_at_b())
    got = runs[0]
    assert got == runs[1]                               # the same seed, the same datagrams lost
    assert got == sorted(got) and len(set(got)) == len(got)
    assert 400 * 0.3 - 3 * 9.2 < 400 - len(got) < 400 * 0.3 + 3 * 9.2   # binomial sd 9.2
    other = relay(a_to_b=Impairment(drop=0.3), seed=8)
    other.send_numbered(400)
    assert other.received_at_b() != got


def test_duplicates_and_reordering_lose_nothing(relay):
    r = relay(a_to_b=Impairment(duplicate=0.2, reorder=0.2), seed=3)
    r.send_numbered(300)
    got = r.received_at_b()
    st = r.proxy.stats["a_to_b"]
    assert sorted(set(got)) == list(range(300))         # nothing lost
    assert len(got) == 300 + st.duplicated and st.duplicated > 20
    inversions = sum(1 for x, y in zip(got, got[1:]) if y < x)
    assert inversions > 20 and st.reordered > 20


def test_delay_holds_each_datagram_back(relay):
    r = relay(b_to_a=Impairment(delay_s=0.15))
    r.send_numbered(1)
    assert r.received_at_b() == [0]                      # A -> B undelayed
    t0 = time.monotonic()
    r.b.sendto(b"late", r.proxy.sock_b.getsockname())
    assert r.a.recv(64) == b"late"
    assert time.monotonic() - t0 >= 0.15


def test_rate_limit_drops_beyond_the_rate(relay):
    r = relay(a_to_b=Impairment(rate_limit_hz=20))
    r.send_numbered(100, gap_s=0.0)                       # a burst well inside one second
    got = r.received_at_b()
    assert got == list(range(20)) and r.proxy.stats["a_to_b"].rate_limited == 80


@pytest.mark.parametrize("argv", [["--listen", "14560"], ["--listen", "x:y", "--forward", "1"],
                                  ["--listen", "1", "--forward", "2", "--drop", "1.5"],
                                  ["--listen", "1", "--forward", "2", "--delay-s", "-1"]])
def test_bad_arguments_are_usage_errors(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and "sitl-impair" in capsys.readouterr().err


def test_invalid_impairment_is_refused():
    with pytest.raises(ValueError, match="probability"):
        Impairment(drop=float("nan"))
