"""A lockstep campaign through lossy links completes and gives the lossless run's numbers
(docs/reliability.md): the plant <-> offboard link and the plant <-> GCS link each pass through
the project's impairment relay (mavcore/impair.py: seeded loss, duplication, reordering); no
iteration fails, every result arrives, and every metric of every iteration is the lossless
run's, bit for bit. The metrics are the offboard's own (NAMED_VALUE_FLOAT, asked for again until
all have come), computed from the lockstep exchange, not from the telemetry the GCS records."""
from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import pytest

from gcs_cli.store import Store
from helpers.process import gcs
from mavcore.impair import Impairment, ImpairProxy
from mavcore.spawn import free_udp_ports, start_offboard, stop_process

TRIAL = ["trial", "run", "--traj", "lemniscate", "--controller", "sm_ailc",
         "--airframe", "seed000", "--scenario", "seed000_lemniscate_feasible",
         "--iterations", 2, "--set", "duration_s=4", "--reset", "sim", "--no-plots"]
LOSSY_API = Impairment(drop=0.1, duplicate=0.05, reorder=0.05)
LOSSY_GCS = Impairment(drop=0.1, duplicate=0.05, reorder=0.05)
STALL_S = 5.0


def _plant(sitl_plant_factory):
    # Wall-time watchdogs well above a busy machine's stalls (the suite runs 4 workers on 2
    # cores): a plant that left lockstep after its 1 s default would fly on in real time, and
    # what this test is about is loss, not a starved CPU
    return sitl_plant_factory(airframe="seed000", scenario="seed000_lemniscate_feasible",
                              extra_args=["--lockstep-timeout", str(STALL_S)])


def _fly(plant, tmp_path, name: str, api: Impairment, gcs_imp: Impairment):
    """An offboard on the plant, whose links run through two relays; a campaign over them.
    Returns ([(k, metrics)], the API relay's counters)."""
    offboard_port, gcs_port = free_udp_ports(2)
    relays = [ImpairProxy(("127.0.0.1", plant.api_remote_port), ("127.0.0.1", offboard_port),
                          api, api, seed=1),
              ImpairProxy(("127.0.0.1", plant.gcs_remote_port), ("127.0.0.1", gcs_port),
                          gcs_imp, gcs_imp, seed=2)]
    threads = [threading.Thread(target=r.run, daemon=True) for r in relays]
    for t in threads:
        t.start()
    relay_b = relays[0].sock_b.getsockname()[1]
    off = start_offboard(tmp_path / name, plant, ["--lockstep", "--telemetry-timeout",
                                                 str(STALL_S), "--bind", str(offboard_port),
                                                 "--plant", f"127.0.0.1:{relay_b}"])
    try:
        store = tmp_path / name / "store"
        out = gcs(*TRIAL, "--connect", f"udpin:127.0.0.1:{gcs_port}", "--store", store,
                  timeout_s=150.0)
        assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
        with Store.open(store, create=False) as st:   # what `gcs trial export` reads
            (campaign,) = st.campaigns()
            runs = [(it.k, it.metrics) for it in st.iterations(campaign.id)]
    finally:
        stop_process(off.process)
        for r in relays:
            r.stop()
        for t in threads:
            t.join(2.0)
        for r in relays:
            r.close()
    return runs, relays[0].stats


def test_a_lossy_lockstep_campaign_equals_the_lossless_one(sitl_plant_factory, tmp_path):
    # the two campaigns fly side by side (separate plants, offboards, relays and stores); the
    # plants start here, in the thread that stops them (mavcore.spawn: a child started by a
    # thread gets SIGTERM when that thread ends)
    clean_plant, lossy_plant = _plant(sitl_plant_factory), _plant(sitl_plant_factory)
    with ThreadPoolExecutor(2) as pool:
        clean_job = pool.submit(_fly, clean_plant, tmp_path, "clean", Impairment(), Impairment())
        lossy_job = pool.submit(_fly, lossy_plant, tmp_path, "lossy", LOSSY_API, LOSSY_GCS)
        (clean, _), (lossy, stats) = clean_job.result(), lossy_job.result()
    assert len(clean) == 2 and all(m for _, m in clean)
    # the relay did lose, duplicate and reorder datagrams of the lockstep exchange ...
    assert stats["a_to_b"].dropped > 20 and stats["b_to_a"].dropped > 20
    assert stats["a_to_b"].duplicated > 5 and stats["b_to_a"].reordered > 5
    # ... and every number of every iteration is the lossless run's, exactly (NaN where the
    # lossless run's is NaN: T_SETTLE of a run that never settles)
    assert [(k, _exact(m)) for k, m in lossy] == [(k, _exact(m)) for k, m in clean]


def _exact(metrics: dict) -> dict:
    """The metrics with each value as its exact bits (repr), so NaN equals NaN."""
    return {name: repr(value) for name, value in metrics.items()}
