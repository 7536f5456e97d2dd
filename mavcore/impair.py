"""A UDP relay that impairs what it carries: seeded loss, duplication, reordering, delay and a
rate limit, per direction. It sits in any link of the system (plant <-> GCS, plant <-> offboard)
or between the plant and a user's own client, to test what a lossy radio, a loaded host or a
container network does to a MAVLink session (docs/reliability.md).

    sitl-impair --listen 127.0.0.1:14560 --forward 127.0.0.1:14550 --drop 0.1 --seed 1

Side A (the one that sends first, e.g. the plant, whose --gcs-remote is the --listen address)
sends to --listen; the relay forwards each datagram to --forward (side B, e.g. a GCS listening on
14550) from a socket of its own, and forwards what B sends back to that socket to the address A
last sent from. Each direction has its own seeded random stream, so a run is reproducible for
the same sequence of datagrams.

Impairments, per datagram and direction (``--a-to-b`` / ``--b-to-a`` options set one direction,
the plain ones both): drop with probability p; duplicate with probability p (the copy follows at
once); reorder with probability p (held back and sent after the next datagram of that direction,
or after reorder_hold_s if none comes); delay by a fixed time plus a uniform jitter; a rate limit
in datagrams per second (beyond it, datagrams are dropped, as a full radio queue drops them).
Whole datagrams are the unit: MAVLink over UDP loses whole datagrams, never parts of one.
"""
from __future__ import annotations

import argparse
import heapq
import itertools
import random
import select
import socket
import sys
import time
from dataclasses import dataclass, field, replace


@dataclass(frozen=True)
class Impairment:
    """What one direction does to its datagrams (probabilities in 0..1, times in s)."""

    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    delay_s: float = 0.0
    jitter_s: float = 0.0
    rate_limit_hz: float = 0.0     # 0: no limit
    reorder_hold_s: float = 0.05

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} = {v}: a probability, 0..1")
        for name in ("delay_s", "jitter_s", "rate_limit_hz", "reorder_hold_s"):
            v = getattr(self, name)
            if not v >= 0.0:   # also refuses NaN
                raise ValueError(f"{name} = {v}: must be >= 0")


@dataclass
class DirectionStats:
    received: int = 0
    sent: int = 0
    dropped: int = 0
    duplicated: int = 0
    reordered: int = 0
    rate_limited: int = 0


@dataclass
class _Direction:
    imp: Impairment
    rng: random.Random
    stats: DirectionStats = field(default_factory=DirectionStats)
    held: tuple | None = None          # (release-by time, data) of a datagram held for reordering
    window_start: float = 0.0
    window_count: int = 0

    def admit(self, now: float) -> bool:
        """The rate limit: at most rate_limit_hz datagrams in any one-second window."""
        if self.imp.rate_limit_hz <= 0:
            return True
        if now - self.window_start >= 1.0:
            self.window_start, self.window_count = now, 0
        if self.window_count >= self.imp.rate_limit_hz:
            return False
        self.window_count += 1
        return True


class ImpairProxy:
    """The relay (module docstring). ``run()`` serves until ``stop()``; ``poll(timeout_s)``
    serves once, for tests that drive it from their own loop or thread."""

    def __init__(self, listen: tuple[str, int], forward: tuple[str, int],
                 a_to_b: Impairment = Impairment(), b_to_a: Impairment = Impairment(),
                 seed: int = 0):
        self.sock_a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock_b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for s in (self.sock_a, self.sock_b):   # a burst must not be lost before we read it
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock_a.bind(listen)
        self.sock_b.bind((listen[0], 0))
        self.listen = self.sock_a.getsockname()
        self.forward = forward
        self.addr_a: tuple[str, int] | None = None
        # two independent streams from one seed: what one direction carries does not change
        # what happens to the other
        self.dirs = {"a_to_b": _Direction(a_to_b, random.Random(f"{seed}/a_to_b")),
                     "b_to_a": _Direction(b_to_a, random.Random(f"{seed}/b_to_a"))}
        self._queue: list = []                # (due, order, socket, data, addr)
        self._order = itertools.count()
        self.running = True

    @property
    def stats(self) -> dict[str, DirectionStats]:
        return {name: d.stats for name, d in self.dirs.items()}

    def stop(self) -> None:
        self.running = False

    def close(self) -> None:
        self.sock_a.close()
        self.sock_b.close()

    def run(self) -> None:
        while self.running:
            self.poll(0.05)

    def poll(self, timeout_s: float) -> None:
        now = time.monotonic()
        wait = timeout_s
        if self._queue:
            wait = max(0.0, min(wait, self._queue[0][0] - now))
        for d in self.dirs.values():
            if d.held is not None:
                wait = max(0.0, min(wait, d.held[0] - now))
        ready, _, _ = select.select([self.sock_a, self.sock_b], [], [], wait)
        for sock in ready:
            try:
                data, addr = sock.recvfrom(65535)
            except OSError:
                continue
            if sock is self.sock_a:
                self.addr_a = addr
                self._carry("a_to_b", data, self.sock_b, self.forward)
            elif self.addr_a is not None:
                self._carry("b_to_a", data, self.sock_a, self.addr_a)
        self._release(time.monotonic())

    def _carry(self, name: str, data: bytes, out: socket.socket, addr) -> None:
        d = self.dirs[name]
        imp, rng, st = d.imp, d.rng, d.stats
        st.received += 1
        now = time.monotonic()
        # every draw is made for every datagram, whatever the outcome, so the stream of random
        # numbers (and thus the run) depends only on the datagram count
        r_drop, r_dup, r_reorder, r_jitter = rng.random(), rng.random(), rng.random(), rng.random()
        if r_drop < imp.drop:
            st.dropped += 1
            return
        if not d.admit(now):
            st.rate_limited += 1
            return
        due = now + imp.delay_s + imp.jitter_s * r_jitter
        copies = 2 if r_dup < imp.duplicate else 1
        st.duplicated += copies - 1
        if d.held is None and r_reorder < imp.reorder:
            st.reordered += 1
            d.held = (now + imp.reorder_hold_s, data, out, addr, copies, due)
            return
        self._schedule(due, out, data, addr, copies)
        if d.held is not None:   # the held one goes after this one
            _, hdata, hout, haddr, hcopies, hdue = d.held
            d.held = None
            self._schedule(max(due, hdue), hout, hdata, haddr, hcopies)

    def _schedule(self, due: float, out, data: bytes, addr, copies: int) -> None:
        for _ in range(copies):
            heapq.heappush(self._queue, (due, next(self._order), out, data, addr))

    def _release(self, now: float) -> None:
        for name, d in self.dirs.items():
            if d.held is not None and now >= d.held[0]:   # nothing came after it: let it go
                _, hdata, hout, haddr, hcopies, hdue = d.held
                d.held = None
                self._schedule(hdue, hout, hdata, haddr, hcopies)
        while self._queue and self._queue[0][0] <= now:
            _, _, out, data, addr = heapq.heappop(self._queue)
            try:
                out.sendto(data, addr)
            except OSError:
                continue
            name = "a_to_b" if out is self.sock_b else "b_to_a"
            self.dirs[name].stats.sent += 1


def _endpoint(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    try:
        value = int(port)
    except ValueError:
        value = -1
    if not 0 < value < 65536:
        raise argparse.ArgumentTypeError(f"{text!r}: HOST:PORT (or PORT) with PORT 1..65535")
    return (host or "127.0.0.1", value)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="sitl-impair", description=__doc__.split("\n\n")[0],
                                 epilog="Example: sitl-plant --gcs-remote 127.0.0.1:14560 & "
                                        "sitl-impair --listen 14560 --forward 14550 --drop 0.1")
    ap.add_argument("--listen", type=_endpoint, required=True, metavar="HOST:PORT",
                    help="where side A sends (e.g. the plant's --gcs-remote)")
    ap.add_argument("--forward", type=_endpoint, required=True, metavar="HOST:PORT",
                    help="where side B listens (e.g. a GCS on 14550)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random streams (default 0)")
    for key, kind, text in (("drop", float, "drop probability 0..1"),
                            ("duplicate", float, "duplication probability 0..1"),
                            ("reorder", float, "reordering probability 0..1"),
                            ("delay_s", float, "fixed delay (s)"),
                            ("jitter_s", float, "uniform extra delay 0..JITTER (s)"),
                            ("rate_limit_hz", float, "at most this many datagrams per second "
                                                     "(0: no limit)")):
        flag = "--" + key.replace("_", "-")
        ap.add_argument(flag, type=kind, default=None, help=f"{text}, both directions")
        for side in ("a-to-b", "b-to-a"):
            ap.add_argument(f"--{side}-{key.replace('_', '-')}", type=kind, default=None,
                            help=f"{text}, {side.replace('-', ' ')} only")
    ap.add_argument("--stats-every", type=float, default=0.0, metavar="S",
                    help="print the counters every S seconds (default: only at exit)")
    args = ap.parse_args(argv)
    imps = {}
    try:
        for side in ("a_to_b", "b_to_a"):
            values = {}
            for key in ("drop", "duplicate", "reorder", "delay_s", "jitter_s", "rate_limit_hz"):
                one = getattr(args, f"{side}_{key}")
                both = getattr(args, key)
                if one is not None or both is not None:
                    values[key] = one if one is not None else both
            imps[side] = replace(Impairment(), **values)
    except ValueError as exc:
        ap.error(str(exc))
    try:
        proxy = ImpairProxy(args.listen, args.forward, imps["a_to_b"], imps["b_to_a"],
                            args.seed)
    except OSError as exc:
        print(f"sitl-impair: cannot listen on {args.listen[0]}:{args.listen[1]}: {exc.strerror}"
              " (another process uses it? choose another --listen port)", file=sys.stderr)
        return 3
    print(f"sitl-impair: {proxy.listen[0]}:{proxy.listen[1]} -> {args.forward[0]}:"
          f"{args.forward[1]}, seed {args.seed}", flush=True)
    next_stats = time.monotonic() + args.stats_every if args.stats_every > 0 else float("inf")
    try:
        while True:
            proxy.poll(0.05)
            if time.monotonic() >= next_stats:
                print(_stats_line(proxy), flush=True)
                next_stats += args.stats_every
    except KeyboardInterrupt:
        pass
    finally:
        print(_stats_line(proxy), flush=True)
        proxy.close()
    return 0


def _stats_line(proxy: ImpairProxy) -> str:
    parts = []
    for name, s in proxy.stats.items():
        parts.append(f"{name}: {s.received} in, {s.sent} out, {s.dropped} dropped, "
                     f"{s.duplicated} duplicated, {s.reordered} reordered, "
                     f"{s.rate_limited} over the rate")
    return "; ".join(parts)


if __name__ == "__main__":
    sys.exit(main())
