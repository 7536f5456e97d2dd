"""Start and stop `sitl-plant` processes on free loopback UDP ports (no pytest needed).

Used by the pytest plugin (sitl_plant.pytest_plugin), the demo and the benchmarks, so every
caller starts the plant the same way: the CLI of docs/architecture.md, its ready line, and a
first HEARTBEAT on both links before returning.
"""
from __future__ import annotations

import os
import re
import select
import shlex
import signal
import socket
import subprocess
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence, TypeVar


PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In the child, before exec: get SIGTERM when the parent dies (Linux prctl), so a killed
    test runner or GCS does not leave a plant and its lockstep peer driving each other. Linux
    sends it when the parent *thread* ends: a child started from a worker thread must be
    stopped before that thread ends (or be started from the thread that stops it)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):   # not Linux: the children stop by their own timeouts
        pass


# speed_factor of a plant whose lockstep runs as fast as its peer answers: the plant paces
# lockstep at real time times its speed factor otherwise (docs/architecture.md "Time"), so every
# caller that relies on fast lockstep (campaigns, benchmarks, tests) passes this.
FULL_SPEED = "max"

READY_TIMEOUT_S = 30.0       # interpreter start-up on a loaded 2-core CI machine
HEARTBEAT_TIMEOUT_S = 5.0    # HEARTBEAT is 1 Hz on every link (PX4 mavlink_main.cpp)
STOP_TIMEOUT_S = 10.0
READY_POLL_S = 0.01          # start-up is ~0.3 s: polling the ready line must not add to it
_READY_RE = re.compile(r"sitl-plant ready instance=(\d+) gcs_bind=(\d+) gcs_remote=\S+:(\d+) "
                       r"api_bind=(\d+) api_remote=\S+:(\d+)")


LAST_LINES = 10    # the lines of a dead process's output a report shows (exit_report)


def last_lines(path: Path, n: int = LAST_LINES) -> list[str]:
    """The last n non-blank lines of a text file, read through a bounded ring (a deque of n
    lines: a long log is streamed, never held whole); [] if it does not exist."""
    ring: deque[str] = deque(maxlen=n)
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            ring.extend(ln.rstrip() for ln in fh if ln.strip())
    except FileNotFoundError:
        pass
    return list(ring)


def exit_status(returncode: int) -> str:
    """A Popen returncode for a person: "exit code 3", or "killed by SIGKILL" (negative: the
    signal's number, as subprocess reports a process ended by a signal)."""
    if returncode < 0:
        try:
            return f"killed by {signal.Signals(-returncode).name}"
        except ValueError:
            return f"killed by signal {-returncode}"
    return f"exit code {returncode}"


class _Output:
    """The files a spawned process writes (its --log-file, stdout, stderr) and what they say
    when it has died: exit_report()."""

    process: subprocess.Popen
    log_file: Path
    stdout_file: Path
    stderr_file: Path

    def last_lines(self, n: int = LAST_LINES) -> list[str]:
        """Its last n lines: the log file's, then stdout's and stderr's (a traceback, an
        argparse error), each through last_lines' bounded ring."""
        out: list[str] = []
        for path in (self.log_file, self.stdout_file, self.stderr_file):
            out += last_lines(path, n)
        return out[-n:] if len(out) > n else out

    def exit_report(self) -> str | None:
        """None while it runs; else its exit status (exit_status)."""
        code = self.process.poll()
        return None if code is None else exit_status(code)


@dataclass(frozen=True)
class SitlPlant(_Output):
    """One running plant process and how to reach it. All ports are UDP on 127.0.0.1."""

    instance: int
    gcs_bind_port: int      # plant's GCS socket (PX4: 18570+N)
    gcs_remote_port: int    # where the plant sends GCS traffic (PX4: 14550); a GCS listens here
    api_bind_port: int      # plant's API / offboard socket (PX4: 14580+N)
    api_remote_port: int    # where the plant sends API traffic (PX4: 14540+N); MAVSDK listens here
    process: subprocess.Popen
    log_file: Path          # the plant's --log-file
    stdout_file: Path
    stderr_file: Path

    @property
    def root(self) -> Path:
        """The vehicle's root directory (--root): its flight logs under log/ (docs/logs.md)."""
        return self.log_file.with_suffix(".root")

    @property
    def mavsdk_url(self) -> str:
        """MAVSDK connection URL on the API link, as for PX4 SITL's udpin://0.0.0.0:14540."""
        return f"udpin://127.0.0.1:{self.api_remote_port}"

    @property
    def api_url(self) -> str:
        """pymavlink URL for a companion / offboard peer on the API link."""
        return f"udpin:127.0.0.1:{self.api_remote_port}"

    @property
    def gcs_url(self) -> str:
        """pymavlink / MAVProxy ``--master`` URL for a ground station on the GCS link."""
        return f"udpin:127.0.0.1:{self.gcs_remote_port}"


class PlantStartError(RuntimeError):
    """The plant did not print its ready line or send a HEARTBEAT in time. The first line of
    the message says why, with the process's own one-line reason when it exited (the last line
    of its stderr); returncode is its exit code (None: it did not exit by itself)."""

    def __init__(self, message: str, returncode: int | None = None):
        super().__init__(message)
        self.returncode = returncode


# Where free_udp_ports chooses: "LO-HI" (inclusive) instead of the OS's ephemeral range, for
# many spawned pairs on one host at once (the test suite gives each pytest-xdist worker its own
# block, tests/conftest.py). A port chosen and released is free for anyone until its owner binds
# it; the OS hands the same ephemeral ports to every client socket of the machine, and
# pymavlink's udpin binds with SO_REUSEADDR, so two owners of one port would share it silently.
# In a private range below the ephemeral one, only this block's choosers pick.
PORT_RANGE_ENV = "SITL_PORT_RANGE"
_next_port: int | None = None    # this process walks its range, so it reuses a port last
_PORT_LOCK = threading.Lock()


def _port_range() -> tuple[int, int] | None:
    text = os.environ.get(PORT_RANGE_ENV, "").strip()
    if not text:
        return None
    try:
        lo, hi = (int(x) for x in text.split("-"))
    except ValueError:
        raise ValueError(f"{PORT_RANGE_ENV}={text!r}: give LO-HI, e.g. 20000-22999") from None
    if not 1024 <= lo <= hi <= 65535:
        raise ValueError(f"{PORT_RANGE_ENV}={text!r}: ports from 1024 to 65535, LO <= HI")
    return lo, hi


def free_udp_ports(count: int) -> list[int]:
    """Distinct free UDP ports on 127.0.0.1 (all held open while choosing): chosen by the OS, or
    in the range ``$SITL_PORT_RANGE`` when it is set, walked from a random start (each
    candidate bound without SO_REUSEADDR, so a port anyone holds is skipped)."""
    with _PORT_LOCK:          # threads of one process walk the range one at a time
        return _free_udp_ports(count)


def _free_udp_ports(count: int) -> list[int]:
    global _next_port
    socks = []
    try:
        rng = _port_range()
        if rng is None:
            for _ in range(count):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                s.bind(("127.0.0.1", 0))
                socks.append(s)
        else:
            import random
            lo, hi = rng
            span = hi - lo + 1
            if _next_port is None or not lo <= _next_port <= hi:
                _next_port = lo + random.SystemRandom().randrange(span)
            for _ in range(span):
                if len(socks) == count:
                    break
                port, _next_port = _next_port, lo + (_next_port + 1 - lo) % span
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                try:
                    s.bind(("127.0.0.1", port))
                except OSError:
                    s.close()
                    continue
                socks.append(s)
            if len(socks) < count:
                raise OSError(f"no {count} free UDP ports in {PORT_RANGE_ENV}={lo}-{hi}")
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def tail(path: Path, max_chars: int = 4000) -> str:
    """Last max_chars characters of a text file ('' if it does not exist)."""
    try:
        return path.read_text(errors="replace")[-max_chars:]
    except FileNotFoundError:
        return ""


def last_line(path: Path, prefix: str = "") -> str:
    """The last non-blank line of a text file without a leading prefix ('' if none): a process's
    one-line reason for exiting (argparse's error, a CLI's message, a traceback's last line)."""
    lines = [ln.strip() for ln in tail(path).splitlines() if ln.strip()]
    return lines[-1].removeprefix(prefix) if lines else ""


def _exited(what: str, code: int, stderr_file: Path) -> str:
    reason = last_line(stderr_file, f"{what}: ")
    return f"{what} exited with code {code} before ready" + (f": {reason}" if reason else "")


def _plant_command() -> list[str]:
    override = os.environ.get("SITL_PLANT_CMD")
    return shlex.split(override) if override else [sys.executable, "-m", "sitl_plant.cli"]


def _wait_ready(proc: subprocess.Popen, stdout_file: Path, stderr_file: Path,
                deadline: float) -> re.Match:
    while time.monotonic() < deadline:
        match = _READY_RE.search(tail(stdout_file))
        if match:
            return match
        if proc.poll() is not None:
            raise PlantStartError(_exited("sitl-plant", proc.returncode, stderr_file),
                                  proc.returncode)
        time.sleep(READY_POLL_S)
    raise PlantStartError(f"no ready line within {READY_TIMEOUT_S} s")


def _wait_heartbeats(socks: Sequence[socket.socket], deadline: float) -> None:
    """Wait until a HEARTBEAT from an autopilot component (compid 1) arrived on every socket."""
    from pymavlink.dialects.v20 import common as mavlink2  # v2 parser also reads v1 frames

    parsers = {s: mavlink2.MAVLink(None) for s in socks}
    for parser in parsers.values():
        parser.robust_parsing = True
    waiting = set(socks)
    while waiting:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            ports = sorted(s.getsockname()[1] for s in waiting)
            raise PlantStartError(f"no HEARTBEAT within {HEARTBEAT_TIMEOUT_S} s on ports {ports}")
        readable, _, _ = select.select(list(waiting), [], [], remaining)
        for s in readable:
            for msg in parsers[s].parse_buffer(s.recv(65535)) or []:
                if msg.get_type() == "HEARTBEAT" and \
                        msg.get_srcComponent() == mavlink2.MAV_COMP_ID_AUTOPILOT1:
                    waiting.discard(s)


# A port chosen free and released can be taken by anyone before its owner binds it (any client
# socket the OS numbers, where the machine's ephemeral range overlaps the chosen one): a start
# that fails only for that is tried again on fresh ports, this many times in all.
PORT_ATTEMPTS = 3
_T = TypeVar("_T")


def _port_taken(exc: PlantStartError) -> bool:
    """The start failed because a chosen port was in use at its bind (EADDRINUSE)."""
    first = str(exc).split("\n", 1)[0]
    return "Address already in use" in first or "taken meanwhile" in first


def start_plant(log_dir: Path, *, instance: int = 0, airframe: str | None = None,
                scenario: str | None = None, seed: int | None = None,
                speed_factor: float | str | None = None,
                extra_args: Sequence[str] = (),
                on_launched: "Callable[[SitlPlant], None] | None" = None) -> SitlPlant:
    """Start one plant on fresh ports and wait for its ready line and first HEARTBEATs; a start
    that failed only on a port taken meanwhile is tried again on others (PORT_ATTEMPTS).

    speed_factor: the plant's --speed-factor (None: its default 1, so a lockstep peer runs at
    real time); FULL_SPEED for lockstep as fast as the peer answers.

    on_launched(plant) runs right after the plant process is started, before the wait: a peer
    on the API link (start_with_offboard) then starts in parallel and binds the API port
    itself, so only the GCS link is checked for a HEARTBEAT here."""
    return _on_fresh_ports(lambda: _start_plant_once(
        log_dir, instance=instance, airframe=airframe, scenario=scenario, seed=seed,
        speed_factor=speed_factor, extra_args=extra_args, on_launched=on_launched))


def _on_fresh_ports(start: Callable[[], _T]) -> _T:
    """start(), tried again (PORT_ATTEMPTS in all) while it fails only on a taken port."""
    for _ in range(PORT_ATTEMPTS - 1):
        try:
            return start()
        except PlantStartError as exc:
            if not _port_taken(exc):
                raise
    return start()


def _start_plant_once(log_dir: Path, *, instance: int = 0, airframe: str | None = None,
                      scenario: str | None = None, seed: int | None = None,
                      speed_factor: float | str | None = None, extra_args: Sequence[str] = (),
                      on_launched: "Callable[[SitlPlant], None] | None" = None) -> SitlPlant:
    gcs_bind, gcs_remote, api_bind, api_remote = free_udp_ports(4)
    tag = f"plant{instance}-{api_bind}"
    log_dir.mkdir(parents=True, exist_ok=True)
    stdout_file, stderr_file = log_dir / f"{tag}.stdout", log_dir / f"{tag}.stderr"
    log_file = log_dir / f"{tag}.log"
    args = [*_plant_command(), "--instance", str(instance),
            "--gcs-bind", str(gcs_bind), "--gcs-remote", f"127.0.0.1:{gcs_remote}",
            "--api-bind", str(api_bind), "--api-remote", f"127.0.0.1:{api_remote}",
            "--log-file", str(log_file)]
    if "--root" not in extra_args:   # the vehicle's files beside its log, not in the user's home
        args += ["--root", str(log_dir / f"{tag}.root")]
    for flag, value in (("--airframe", airframe), ("--scenario", scenario), ("--seed", seed),
                        ("--speed-factor", speed_factor)):
        if value is not None:
            args += [flag, str(value)]
    args += list(extra_args)
    # Listen where the plant sends before it starts, so its first HEARTBEATs are not lost.
    listeners = []
    for port in (gcs_remote,) if on_launched else (gcs_remote, api_remote):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        listeners.append(s)
        try:
            s.bind(("127.0.0.1", port))
        except OSError as exc:
            for s in listeners:
                s.close()
            raise PlantStartError(f"port {port} taken meanwhile (in use): {exc}") from None
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    with open(stdout_file, "wb") as out, open(stderr_file, "wb") as err:
        proc = subprocess.Popen(args, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=env,
                                preexec_fn=_die_with_parent)
    plant = SitlPlant(instance, gcs_bind, gcs_remote, api_bind, api_remote, proc, log_file,
                      stdout_file, stderr_file)
    try:
        start = time.monotonic()
        if on_launched is not None:
            on_launched(plant)
        match = _wait_ready(proc, stdout_file, stderr_file, start + READY_TIMEOUT_S)
        announced = tuple(int(g) for g in match.groups())
        expected = (instance, gcs_bind, gcs_remote, api_bind, api_remote)
        if announced != expected:
            raise PlantStartError(f"ready line {match.group(0)!r} does not match {expected}")
        _wait_heartbeats(listeners, time.monotonic() + HEARTBEAT_TIMEOUT_S)
    except PlantStartError as exc:
        _kill(proc)
        raise PlantStartError(f"{exc}\ncommand: {shlex.join(args)}\n"
                              f"--- stderr tail ---\n{tail(stderr_file)}",
                              exc.returncode) from None
    finally:
        for s in listeners:
            s.close()
    return plant


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
        proc.wait()


def stop_plant(plant: SitlPlant) -> str | None:
    """Stop the plant with SIGINT (SIGKILL after STOP_TIMEOUT_S); return a failure text or None."""
    proc = plant.process
    if proc.poll() is not None:
        return f"sitl-plant exited by itself during the test with code {proc.returncode}" \
            if proc.returncode != 0 else None
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(STOP_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        _kill(proc)
        return f"sitl-plant did not stop within {STOP_TIMEOUT_S} s of SIGINT (killed)"
    # Contract: exit 0 on SIGINT; -SIGINT means the default handler ran (no clean shutdown).
    return None if proc.returncode == 0 else f"sitl-plant exited with {proc.returncode} on SIGINT"


@dataclass(frozen=True)
class OffboardProcess(_Output):
    """A running `offboard` process attached to a plant's API link."""

    process: subprocess.Popen
    log_file: Path
    stdout_file: Path
    stderr_file: Path


_OFFBOARD_READY_RE = re.compile(r"offboard ready law=\S+ bind=(\d+)")


def start_offboard(log_dir: Path, plant: SitlPlant, extra_args: Sequence[str] = (),
                   timeout_s: float = READY_TIMEOUT_S) -> OffboardProcess:
    """Start `offboard` on the plant's API link (it binds the port the plant sends to)."""
    return _wait_offboard(*_launch_offboard(log_dir, plant, extra_args),
                          time.monotonic() + timeout_s)


def _launch_offboard(log_dir: Path, plant: SitlPlant, extra_args: Sequence[str]):
    tag = f"offboard-{plant.api_bind_port}"
    log_dir.mkdir(parents=True, exist_ok=True)
    out, err, log = (log_dir / f"{tag}.{s}" for s in ("stdout", "stderr", "log"))
    args = [sys.executable, "-m", "offboard.cli", "--instance", str(plant.instance),
            "--bind", str(plant.api_remote_port), "--plant", f"127.0.0.1:{plant.api_bind_port}",
            "--log-file", str(log), *extra_args]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    with open(out, "wb") as fo, open(err, "wb") as fe:
        proc = subprocess.Popen(args, stdout=fo, stderr=fe, stdin=subprocess.DEVNULL, env=env,
                                preexec_fn=_die_with_parent)
    return proc, args, log, out, err


def _wait_offboard(proc: subprocess.Popen, args: list[str], log: Path, out: Path, err: Path,
                   deadline: float) -> OffboardProcess:
    while time.monotonic() < deadline:
        if _OFFBOARD_READY_RE.search(tail(out)):
            return OffboardProcess(proc, log, out, err)
        if proc.poll() is not None:
            break
        time.sleep(READY_POLL_S)
    code = proc.returncode
    _kill(proc)
    first = _exited("offboard", code, err) if code is not None else \
        "offboard printed no ready line in time"
    raise PlantStartError(f"{first}\ncommand: {shlex.join(args)}\n--- stderr tail ---\n"
                          f"{tail(err)}", code)


def stop_all(procs: Sequence[subprocess.Popen], timeout_s: float = STOP_TIMEOUT_S) -> None:
    """SIGINT to every process at once, then wait for each (SIGKILL after timeout_s): a plant
    and its lockstep peer stop together instead of one waiting out the other's poll slice."""
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout_s
    for proc in procs:
        try:
            proc.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            _kill(proc)


def stop_process(proc: subprocess.Popen, timeout_s: float = STOP_TIMEOUT_S) -> int | None:
    """SIGINT, then SIGKILL after timeout_s; the exit code (None if it had to be killed)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            _kill(proc)
            return None
    return proc.returncode


def start_with_offboard(log_dir: Path, offboard_args: Sequence[str] = (),
                        **plant_kwargs) -> tuple[SitlPlant, OffboardProcess]:
    """A plant and an `offboard` on its API link, the two started in parallel (their
    interpreter start-ups overlap, about 0.3 s saved); both ready when this returns.
    plant_kwargs are start_plant's. The offboard finds the plant by its lockstep requests and
    heartbeats, so it may start first."""
    return _on_fresh_ports(lambda: _start_with_offboard_once(log_dir, offboard_args,
                                                             plant_kwargs))


def _start_with_offboard_once(log_dir: Path, offboard_args: Sequence[str],
                              plant_kwargs: dict) -> tuple[SitlPlant, OffboardProcess]:
    started: list[subprocess.Popen] = []
    out = {}

    def launch_offboard(plant: SitlPlant) -> None:
        out["pending"] = _launch_offboard(log_dir, plant, offboard_args)
        started.append(out["pending"][0])

    try:   # one attempt: start_with_offboard tries the pair again on fresh ports
        plant = _start_plant_once(log_dir, on_launched=launch_offboard, **plant_kwargs)
    except PlantStartError:
        for proc in started:
            _kill(proc)
        raise
    try:
        off = _wait_offboard(*out["pending"], time.monotonic() + READY_TIMEOUT_S)
    except PlantStartError:
        stop_plant(plant)
        raise
    return plant, off
