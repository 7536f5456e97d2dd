"""Lockstep with the real plant process: determinism of the state log, fallback, bad period.

docs/architecture.md "Time" and "State log": same scenario + seed + lockstep peer =>
byte-identical state log; no setpoint within --lockstep-timeout => the plant leaves lockstep and
runs on in real time; a period that is not a multiple of the physics step is DENIED.
"""
from __future__ import annotations

import math
import struct
import time
from pathlib import Path

import pytest

from mavcore.spawn import FULL_SPEED
from sitl_plant.testing.lockstep_peer import LOCKSTEP_CMD, LockstepPeer

RECORD = struct.Struct("<q17d")       # sim time µs, pos(3), vel(3), q(4), omega(3), rotors(4)
PERIOD_US = 10_000                    # 100 Hz
PERIODS = 300                         # 3 simulated seconds
SCENARIO = "dryden_light"             # turbulence from a seeded random generator


def _hover_throttle() -> float:
    from mavcore.model.airframe import load_airframe

    return load_airframe("x500").hover_throttle


def _peer(plant) -> LockstepPeer:
    return LockstepPeer(plant.api_remote_port, ("127.0.0.1", plant.api_bind_port))


def _fly(factory, tmp_path: Path, seed: int, tag: str, reset: bool = False,
         paused: bool = False) -> tuple[bytes, int]:
    """One plant, one lockstep run: arm + OFFBOARD at 0.2 s, climb to 1 m, step 0.5 m north.

    Returns the state log and t_0, the sim time (µs) at which lockstep started."""
    from sitl_plant.pytest_plugin import stop_plant

    log = tmp_path / f"state-{tag}.bin"
    plant = factory(scenario=SCENARIO, seed=seed, speed_factor=FULL_SPEED,
                    extra_args=["--state-log", str(log), "--lockstep-timeout", "3"]
                    + (["--lockstep"] if paused else []))
    with _peer(plant) as peer:
        assert peer.enable(PERIOD_US) == 0
        rep = peer.run(PERIODS, PERIOD_US, _hover_throttle(), arm_at_s=0.2, step_at_s=1.5,
                       reset_at_start=reset)
        # Stop once the plant has advanced the last period and waits for the next setpoint,
        # so that the log ends at the same step in every run.
        assert peer.confirm().time_usec == rep.first_time_usec + PERIODS * PERIOD_US
        assert stop_plant(plant) is None
    assert (400, 0) in rep.acks and (176, 0) in rep.acks, rep.acks
    return log.read_bytes(), rep.first_time_usec


def _records(blob: bytes) -> list[tuple]:
    assert blob and len(blob) % RECORD.size == 0
    return list(RECORD.iter_unpack(blob))


def _check_non_trivial(recs: list[tuple]) -> None:
    times = [r[0] for r in recs]
    assert times == sorted(times) and times[-1] - times[0] >= (PERIODS - 1) * PERIOD_US
    # The vehicle climbed and moved north, every value finite.
    assert all(math.isfinite(v) for r in recs for v in r[1:])
    assert min(r[3] for r in recs) < -0.5, "never climbed above 0.5 m"
    assert max(r[1] for r in recs) > 0.1, "never moved north"


def test_same_seed_gives_byte_identical_state_log(sitl_plant_factory, tmp_path):
    """--lockstep holds sim time at 0 until the peer enables lockstep: identical from boot."""
    first, _ = _fly(sitl_plant_factory, tmp_path, seed=7, tag="a", paused=True)
    second, _ = _fly(sitl_plant_factory, tmp_path, seed=7, tag="b", paused=True)
    other, _ = _fly(sitl_plant_factory, tmp_path, seed=8, tag="c", paused=True)
    assert _records(first)[0][0] == 1000, "the log must start at the first physics step"
    _check_non_trivial(_records(first))
    assert first == second
    assert len(other) == len(first) and other != first


def _since(blob: bytes, t0_us: int) -> bytes:
    """Records after t0_us, with sim time re-based to t0_us, packed again."""
    return b"".join(RECORD.pack(r[0] - t0_us, *r[1:]) for r in _records(blob) if r[0] > t0_us)


def test_lockstep_after_reset_is_deterministic(sitl_plant_factory, tmp_path):
    """What holds whatever happened before lockstep: reset at t_0, then the same bytes."""
    runs = [_fly(sitl_plant_factory, tmp_path, seed=s, tag=t, reset=True)
            for s, t in ((7, "a"), (7, "b"), (8, "c"))]
    first, second, other = (_since(blob, t0) for blob, t0 in runs)
    _check_non_trivial(_records(first))
    assert first == second
    assert len(other) == len(first) and other != first


def test_plant_leaves_lockstep_after_timeout_says_so_and_runs_on(sitl_plant_factory):
    plant = sitl_plant_factory(speed_factor=FULL_SPEED, extra_args=["--lockstep-timeout", "0.3"])
    with _peer(plant) as peer:
        assert peer.enable(PERIOD_US) == 0
        rep = peer.run(20, PERIOD_US, _hover_throttle())
        # The peer stops answering: the plant must say that it leaves lockstep (10 s is only a
        # failure bound for a loaded machine), then keep streaming without being answered.
        seen, deadline = [], time.monotonic() + 10.0
        while not any("lockstep off" in t.lower() for t in peer.statustexts) and \
                time.monotonic() < deadline:
            seen += peer.collect(0.5)
        left = [t for t in peer.statustexts if "lockstep off" in t.lower()]
        assert left and left[0].endswith("; real time"), peer.statustexts
        after = peer.collect(2.0)
    heartbeats = [m for _, m in after if m.get_type() == "HEARTBEAT"]
    assert len(heartbeats) >= 1
    boot_ms = [m.time_boot_ms for _, m in after if m.get_type() == "ATTITUDE"]
    assert len(boot_ms) >= 10, [m.get_type() for _, m in seen + after][:20]
    # Sim time runs on past the last lockstep period, by itself (the peer sends nothing more).
    last_lockstep_ms = (rep.first_time_usec + 20 * PERIOD_US) // 1000
    assert boot_ms == sorted(boot_ms) and boot_ms[0] < boot_ms[-1], boot_ms
    assert boot_ms[0] >= last_lockstep_ms, (boot_ms[0], last_lockstep_ms)


@pytest.mark.parametrize("period_us", [12_345, 1_500])
def test_lockstep_enable_with_bad_period_is_denied(sitl_plant_factory, period_us):
    plant = sitl_plant_factory()
    with _peer(plant) as peer:
        assert peer.enable(period_us) == 2          # MAV_RESULT_DENIED
        # Still in real time: telemetry keeps coming although we answer nothing.
        att = [m for _, m in peer.collect(0.5) if m.get_type() == "ATTITUDE"]
        assert len(att) >= 5
        # And a good period is still accepted afterwards.
        assert peer.enable(PERIOD_US) == 0
        assert peer.acks.count((LOCKSTEP_CMD, 2)) == 1
