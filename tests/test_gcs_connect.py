"""`gcs trial run --connect` on processes a person started: the store records what the vehicle
says it flies (wire.CMD_SIM_INFO), an --airframe/--scenario/--seed it does not fly is refused
with one line before anything moves, and on a paced lockstep pair the campaign runs at full
speed and puts SIM_SPEED_FAC back afterwards, also after Ctrl-C (gcs_cli/campaign.py)."""
from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest

from helpers.link import MAV
from helpers.process import GCS, gcs, sigint_restored
from gcs_cli.store import Store
from mavcore.spawn import start_offboard, stop_process, tail
from mavcore.statustext import Joiner
from mavcore.wire import CMD_SIM_INFO, parse_sim_info

AIRFRAME, SCENARIO = "seed000", "seed000_lemniscate_feasible"


def _speed(url: str) -> str:
    out = gcs("param", "get", "SIM_SPEED_FAC", "--connect", url)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_the_plant_says_what_it_flies_and_connect_refuses_what_it_does_not(
        sitl_plant, mavlink_peer, tmp_path):
    """The guide's old fly-back example against a plant running x500 in calm air: its flags
    cannot be applied to a running plant, so they are refused, for trial run and compare."""
    peer, joiner = mavlink_peer(sitl_plant.gcs_url), Joiner()
    peer.mav.command_long_send(1, 1, CMD_SIM_INFO, 0, 0, 0, 0, 0, 0, 0, 0)
    text = ack = None
    while ack is None and (m := peer.wait(None, 2.0, lambda m: m.get_type() in (
            "STATUSTEXT", "COMMAND_ACK"))) is not None:     # the text comes before the ack
        if m.get_type() == "COMMAND_ACK":
            ack = m.result if m.command == CMD_SIM_INFO else None
        elif (joined := joiner.add_message(m))[1]:
            text = joined[0]
    peer.close()                                            # the port is the gcs's now
    assert ack == MAV.MAV_RESULT_ACCEPTED
    assert parse_sim_info(text) == {"airframe": "x500", "scenario": "calm", "seed": "0",
                                    "lockstep": "0"}, text

    store = tmp_path / "store"
    out = gcs("trial", "run", "--traj", "square", "--controller", "ab_abftsmc", "--iterations",
              "1", "--reset", "fly-back", "--connect", sitl_plant.gcs_url, "--store", store,
              "--no-plots", "--airframe", "seed003", "--scenario", "seed003_case2", "--seed", "7")
    assert out.returncode == 2          # usage: nothing flew (docs/user-guide.md, exit codes)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "flies airframe x500, scenario calm, seed 0" in lines[0], lines
    assert "restart sitl-plant with --airframe seed003 --scenario seed003_case2 --seed 7" in \
        lines[0]
    assert Store.open(store).campaigns() == []
    out = gcs("compare", "--test", "square", "--controllers", "smc_003", "--airframe",
              "seed003", "--connect", sitl_plant.gcs_url, "--store", store)
    assert out.returncode == 2 and "the running plant flies airframe x500" in out.stderr, \
        out.stdout + out.stderr
    assert "restart sitl-plant with --airframe seed003" in out.stderr


@pytest.fixture
def hand_started(sitl_plant_factory, tmp_path):
    """The guide's pair, started by hand: plant and offboard in lockstep at their defaults."""
    plant = sitl_plant_factory(airframe=AIRFRAME, scenario=SCENARIO, extra_args=["--lockstep"])
    off = start_offboard(tmp_path / "ofb", plant, ["--lockstep", "--airframe", AIRFRAME])
    yield plant
    stop_process(off.process)


def test_connect_records_the_plants_own_and_restores_its_speed(hand_started, tmp_path):
    url, store = hand_started.gcs_url, tmp_path / "store"
    # without --airframe the planner's check waits for the vehicle to say which it flies
    out = gcs("trial", "run", "--traj", "circle", "--set", "radius_m=2", "--set", "period_s=3",
              "--controller", "sm_ailc", "--iterations", "1", "--connect", url, "--store",
              store, "--no-plots")
    assert out.returncode == 1 and "refusing to fly: infeasible on seed000" in out.stderr, \
        out.stdout + out.stderr

    out = gcs("trial", "run", "--traj", "lemniscate", "--set", "duration_s=3", "--controller",
              "sm_ailc", "--iterations", "1", "--connect", url, "--store", store, "--no-plots",
              "--scenario", SCENARIO, timeout_s=90.0)     # a flag that matches passes the check
    assert out.returncode == 0, out.stdout + out.stderr + tail(hand_started.log_file)
    assert "SIM_SPEED_FAC 1 -> 0" in out.stdout, out.stdout
    with Store.open(store) as st:
        (c,) = st.campaigns()
        (it,) = st.iterations(c.id)
    assert (c.airframe, c.scenario, c.seed) == (AIRFRAME, SCENARIO, 0)
    # the vehicle stays armed: its flight log is named on the vehicle (found over FTP), not copied
    prefix = "mftp://[;comp=1]/log/"
    assert isinstance(it.ulog_path, str) and it.ulog_path.startswith(prefix), it.ulog_path
    assert (hand_started.root / "log" / it.ulog_path[len(prefix):]).is_file()
    assert _speed(url) == "SIM_SPEED_FAC = 1.0"

    # Ctrl-C in the middle of a long campaign: the person's speed comes back too
    proc = subprocess.Popen([*GCS, "trial", "run", "--traj", "lemniscate", "--controller",
                             "sm_ailc", "--iterations", "50", "--connect", url, "--store",
                             str(store), "--no-plots"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"),
                            preexec_fn=sigint_restored)
    try:
        seen, deadline = [], time.monotonic() + 60.0
        while time.monotonic() < deadline and not any("full speed" in s for s in seen):
            seen.append(proc.stdout.readline())
        time.sleep(0.5)                                        # into the first iteration
        proc.send_signal(signal.SIGINT)
        rest = proc.communicate(timeout=30)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, "".join(seen) + rest
    assert _speed(url) == "SIM_SPEED_FAC = 1.0"


# ---- campaign.flown on its own: what is recorded, what is refused -------------------------
INFO = {"airframe": "seed003", "scenario": "my_scenarios/seed003_case2.toml", "seed": 0,
        "lockstep": True}


def test_flown_records_the_vehicles_values_and_matches_names_to_files():
    from gcs_cli.campaign import CampaignSpec, flown
    spec = flown(CampaignSpec(scenario="seed003_case2", seed=0), INFO, spawn=False)
    assert (spec.airframe, spec.scenario, spec.seed) == ("seed003", INFO["scenario"], 0)


def test_flown_refuses_a_check_a_silent_vehicle_cannot_answer():
    from gcs_cli.campaign import UNKNOWN, CampaignSpec, flown
    from gcs_cli.args import UsageError
    with pytest.raises(UsageError, match="does not say what it simulates"):
        flown(CampaignSpec(airframe="x500"), None, spawn=False)
    spec = flown(CampaignSpec(), None, spawn=False)
    assert (spec.airframe, spec.scenario, spec.seed) == (UNKNOWN, UNKNOWN, None)
