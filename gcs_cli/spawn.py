"""Start a plant and an offboard computer for the GCS (`--spawn`), in lockstep, and stop them.

The plant runs lockstep at full speed (--speed-factor max): nobody flies a spawned pair by hand,
and campaigns, `gcs demo`, `gcs compare` and missions are as fast as the two processes allow.

Both processes run on loopback on free ports and are pinned to the same CPU (when there is more
than one): lockstep is a ping-pong between them, and same-CPU wake-ups are about 1.7x faster
here than cross-CPU ones (docs/benchmarks.md).
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

from gcs_cli.args import EXIT_USAGE, UsageError
from gcs_cli.connection import GcsError, signing_key_path
from mavcore.spawn import (FULL_SPEED, OffboardProcess, PlantStartError, SitlPlant,
                           start_with_offboard, stop_all)


@dataclass(frozen=True)
class Spawned:
    plant: SitlPlant
    offboard: OffboardProcess
    log_dir: Path

    @property
    def gcs_url(self) -> str:
        return self.plant.gcs_url


# The CPU the next spawned pair is pinned to (None: the last one of this process's CPUs). A
# sweep worker sets it (gcs_cli/sweep_worker.py) so that each worker's pair has its own core.
pin_cpu: int | None = None


def _cpu_args(cpu: int | None = None) -> list[str]:
    cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    if len(cpus) <= 1:
        return []
    want = cpu if cpu is not None else pin_cpu
    return ["--cpu", str(want if want in cpus else cpus[-1])]


@contextlib.contextmanager
def spawned(airframe: str = "x500", scenario: str = "calm", seed: int | None = None,
            offboard_args: Sequence[str] = (), lockstep: bool = True,
            log_dir: Path | None = None, cpu: int | None = None,
            speed_factor: float | str = FULL_SPEED) -> Iterator[Spawned]:
    """Plant (paused until lockstep) + offboard (asking for lockstep) on fresh ports.

    cpu: the CPU the pair is pinned to (None: pin_cpu, or the last one). speed_factor: the
    lockstep's pacing (FULL_SPEED, or e.g. 1 for real time while idle: `gcs reproduce` keeps a
    shared pair paced between its campaigns, which raise it to full speed while they fly)."""
    log_dir = Path(log_dir or tempfile.mkdtemp(prefix="gcs-spawn-"))
    cpu = _cpu_args(cpu)
    plant_args = [*cpu] + (["--lockstep", "--lockstep-wait", "20"] if lockstep else [])
    key = signing_key_path()   # `--signing-key`: both processes sign with the same key
    signed = ["--signing-key", key] if key else []
    plant_args += signed
    offboard_args = [*offboard_args, *signed]
    try:
        plant, off = start_with_offboard(
            log_dir, [*cpu, "--airframe", airframe, *(["--lockstep"] if lockstep else []),
                      *offboard_args],
            airframe=airframe, scenario=scenario, seed=seed, extra_args=plant_args,
            speed_factor=speed_factor if lockstep else None)
    except PlantStartError as exc:   # exit code 2: the process refused its arguments (a name)
        error = UsageError if exc.returncode == EXIT_USAGE else GcsError
        raise error(f"could not start sitl-plant + offboard: {str(exc).splitlines()[0]} "
                    f"(logs in {log_dir})") from None
    try:
        yield Spawned(plant, off, log_dir)
    finally:
        stop_all([off.process, plant.process])
