"""Lockstep round trip: the real `sitl-plant` process and the minimal peer, both on loopback.

The plant is started with mavcore.spawn.start_plant (free ports, ready line, first
HEARTBEATs; lockstep unpaced, FULL_SPEED), the peer (sitl_plant.testing.lockstep_peer) binds the plant's API remote port, enables
lockstep with the given period, arms and switches to OFFBOARD after 0.2 simulated seconds and holds
1 m altitude.  Result: simulated seconds per wall second over the whole run (rtf), and where a
period's wall time goes: the peer's own code (decode, law, encode + send) versus the time it sits
in recv waiting for the plant (plant processing + kernel + scheduling), and the CPU time each
process used per period (plant from /proc/<pid>/stat, so 10 ms tick resolution over the run).

``--signed`` runs both ends with MAVLink 2 signing (a fresh key; the plant's `--signing-key`):
every frame signed and verified, the cost of a secured link.
``--pin-cpu N`` runs both processes on one CPU: on this kind of machine that is about twice as
fast, since a wake-up then needs no inter-processor interrupt and both stay cache-warm.
``--profile DIR`` also samples the plant with py-spy (if on PATH or given by $PY_SPY) and writes
DIR/plant-<rate>hz.txt (py-spy's collapsed stacks), and profiles the peer with cProfile into
DIR/peer-<rate>hz.pstats.  Prints one JSON line.
"""
from __future__ import annotations

import argparse
import cProfile
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

from benchmarks.common import cpu_s, emit

TARGET_RTF = {100: 100.0, 250: 50.0}


def _hover_throttle(airframe: str) -> float:
    from mavcore.model.airframe import load_airframe

    return load_airframe(airframe).hover_throttle


def _start_py_spy(pid: int, out: Path) -> subprocess.Popen | None:
    exe = os.environ.get("PY_SPY") or shutil.which("py-spy")
    if not exe:
        return None
    return subprocess.Popen([exe, "record", "--pid", str(pid), "--rate", "500", "--format", "raw",
                             "--nonblocking", "-o", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _pin(pid: int, cpu: int | None) -> None:
    """Pin a process to one CPU (Linux); lockstep is serial, so nothing runs in parallel anyway."""
    if cpu is not None and hasattr(os, "sched_setaffinity"):
        allowed = os.sched_getaffinity(0)
        os.sched_setaffinity(pid, {cpu if cpu in allowed else min(allowed)})


def _set_flight_log(plant, on: bool, key: bytes | None = None) -> None:
    """SDLOG_MODE 0 (the default: a ULog from arming to disarming) or -1 (PX4's "disabled";
    docs/logs.md) on the plant, over its GCS link as a ground station sets it, before the peer
    arms. Done in both cases, so that a run with and one without the log start alike."""
    import struct

    os.environ.setdefault("MAVLINK20", "1")   # before mavutil picks its dialect: signing is v2
    from pymavlink import mavutil
    from pymavlink.dialects.v20 import common as mavlink2

    gcs = mavutil.mavlink_connection(plant.gcs_url, source_system=255, source_component=190)
    if key is not None:   # a signed plant refuses an unsigned PARAM_SET
        gcs.setup_signing(key, sign_outgoing=True)
    try:
        if gcs.wait_heartbeat(timeout=10) is None:
            raise RuntimeError("no HEARTBEAT on the plant's GCS link")
        value = 0 if on else -1
        wire = struct.unpack("<f", struct.pack("<i", value))[0]    # INT32 bytewise, as PX4
        for _ in range(5):
            gcs.mav.param_set_send(gcs.target_system, 1, b"SDLOG_MODE", wire,
                                   mavlink2.MAV_PARAM_TYPE_INT32)
            echo = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
            while echo is not None and echo.param_id != "SDLOG_MODE":
                echo = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
            if echo is not None and struct.pack("<f", echo.param_value) == struct.pack("<i",
                                                                                      value):
                return
        raise RuntimeError(f"SDLOG_MODE {value} not acknowledged by the plant")
    finally:
        gcs.close()


def run(rate_hz: int, periods: int, scenario: str = "constant_wind", seed: int = 1,
        airframe: str = "x500", profile_dir: Path | None = None,
        pin_cpu: int | None = None, signed: bool = False, flight_log: bool = True) -> dict:
    from pymavlink.dialects.v20 import common as mavlink2

    from mavcore.spawn import FULL_SPEED, start_plant, stop_plant
    from sitl_plant.testing.lockstep_peer import LockstepError, LockstepPeer

    period_us = 1_000_000 // rate_hz
    hover = _hover_throttle(airframe)
    with tempfile.TemporaryDirectory(prefix="bench-lockstep-") as tmp:
        key = os.urandom(32) if signed else None
        extra = ["--lockstep-timeout", "5"]
        if key is not None:
            (Path(tmp) / "signing.key").write_bytes(key)
            extra += ["--signing-key", str(Path(tmp) / "signing.key")]
        plant = start_plant(Path(tmp), airframe=airframe, scenario=scenario, seed=seed,
                            speed_factor=FULL_SPEED, extra_args=extra)
        spy = prof = None
        _set_flight_log(plant, flight_log, key)
        _pin(0, pin_cpu)
        _pin(plant.process.pid, pin_cpu)
        try:
            with LockstepPeer(plant.api_remote_port, ("127.0.0.1", plant.api_bind_port),
                              signing_key=key) as peer:
                result = peer.enable(period_us)
                if result != mavlink2.MAV_RESULT_ACCEPTED:
                    raise LockstepError(f"lockstep enable at {period_us} us: ack {result}")
                if profile_dir is not None:
                    profile_dir.mkdir(parents=True, exist_ok=True)
                    spy = _start_py_spy(plant.process.pid, profile_dir / f"plant-{rate_hz}hz.txt")
                    time.sleep(0.5 if spy else 0.0)  # py-spy attaches; lockstep waits for us
                    prof = cProfile.Profile()
                    prof.enable()
                plant_cpu0, peer_cpu0 = cpu_s(plant.process.pid), time.process_time()
                rep = peer.run(periods, period_us, hover, arm_at_s=0.2)
                plant_cpu1, peer_cpu1 = cpu_s(plant.process.pid), time.process_time()
                if prof is not None:
                    prof.disable()
                    prof.dump_stats(str(profile_dir / f"peer-{rate_hz}hz.pstats"))
                peer.disable()
        finally:
            if spy is not None:
                spy.send_signal(signal.SIGINT)   # py-spy writes its output on SIGINT
                spy.wait(20)
            failure = stop_plant(plant)
        ulog_bytes = sum(f.stat().st_size for f in plant.root.rglob("*.ulg"))
    out = rep._asdict()
    out.pop("acks")
    if plant_cpu0 is not None and plant_cpu1 is not None:
        out["plant_cpu_us_per_period"] = (plant_cpu1 - plant_cpu0) / periods * 1e6
    out["peer_cpu_us_per_period"] = (peer_cpu1 - peer_cpu0) / periods * 1e6
    out["wall_us_per_period"] = rep.wall_s / periods * 1e6
    out.update(rate_hz=rate_hz, scenario=scenario, pin_cpu=pin_cpu, signed=signed,
               target_rtf=TARGET_RTF.get(rate_hz),
               plant_stop=failure, profiled=profile_dir is not None, flight_log=flight_log,
               ulog_bytes=ulog_bytes)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rate-hz", type=int, default=100)
    ap.add_argument("--periods", type=int, default=2000)
    ap.add_argument("--scenario", default="constant_wind")
    ap.add_argument("--profile", type=Path, default=None, metavar="DIR")
    ap.add_argument("--pin-cpu", type=int, default=None, metavar="N",
                    help="run plant and peer on CPU N (default: wherever the OS puts them)")
    ap.add_argument("--signed", action="store_true", help="MAVLink 2 signing on both ends")
    ap.add_argument("--no-flight-log", dest="flight_log", action="store_false",
                    help="SDLOG_MODE -1 on the plant: no ULog (to measure what logging costs)")
    args = ap.parse_args()
    emit(run(args.rate_hz, args.periods, args.scenario, profile_dir=args.profile,
             pin_cpu=args.pin_cpu, signed=args.signed, flight_log=args.flight_log))


if __name__ == "__main__":
    main()
