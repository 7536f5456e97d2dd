"""Lockstep paced like PX4's (docs/architecture.md "Time"): PX4's lockstep is paced by its
simulator at PX4_SIM_SPEED_FACTOR (1 by default), so the plant does not send the next lockstep
ODOMETRY before the wall clock reaches its sim time / SIM_SPEED_FAC; 0 (`--speed-factor max`,
what campaigns, benchmarks and the other lockstep tests ask for) is as fast as the peer answers.

Wall-time assertions here are lower bounds only (a loaded machine only makes a run slower),
except the unpaced run's sim/wall > 2, which is 30x below what it runs at here.
"""
from __future__ import annotations

import time

import pytest

from helpers.link import MAV, armed, set_param
from helpers.process import gcs
from mavcore.model.airframe import load_airframe
from mavcore.spawn import FULL_SPEED, start_offboard, stop_process, tail
from sitl_plant.cli import build_parser
from sitl_plant.testing.lockstep_peer import LockstepPeer

PERIOD_US = 10_000
HOVER = load_airframe("x500").hover_throttle


def _peer(plant) -> LockstepPeer:
    return LockstepPeer(plant.api_remote_port, ("127.0.0.1", plant.api_bind_port))


def _speed(gcs_peer) -> float:
    gcs_peer.mav.param_request_read_send(1, 1, b"SIM_SPEED_FAC", -1)
    msg = gcs_peer.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == "SIM_SPEED_FAC")
    assert msg is not None, "no SIM_SPEED_FAC"
    return msg.param_value


def test_speed_factor_flag_takes_max_and_refuses_nonsense():
    assert build_parser().parse_args(["--speed-factor", "max"]).speed_factor == 0.0
    assert build_parser().parse_args(["--speed-factor", "0"]).speed_factor == 0.0
    assert build_parser().parse_args([]).speed_factor == 1.0
    for bad in ("-1", "fast", "nan", "2000"):
        with pytest.raises(SystemExit) as exc:
            build_parser().parse_args(["--speed-factor", bad])
        assert exc.value.code == 2


def test_lockstep_is_real_time_by_default_and_full_speed_when_asked_at_run_time(
        sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(extra_args=["--lockstep-timeout", "5"])
    gcs_peer = mavlink_peer(plant.gcs_url)
    assert _speed(gcs_peer) == 1.0
    with _peer(plant) as peer:
        assert peer.enable(PERIOD_US) == MAV.MAV_RESULT_ACCEPTED
        paced = peer.run(100, PERIOD_US, HOVER)                 # 1 s of sim time
        assert paced.wall_s >= 0.75, paced                     # an idle peer: about 1 s
        set_param(gcs_peer, "SIM_SPEED_FAC", 0.0)              # what a campaign asks for
        fast = peer.run(500, PERIOD_US, HOVER)                  # 5 s of sim time
        assert fast.rtf > 2.0, fast                            # ~60x here
        set_param(gcs_peer, "SIM_SPEED_FAC", 1.0)              # and back: a new schedule
        again = peer.run(50, PERIOD_US, HOVER)
        assert again.wall_s >= 0.35, again


def test_a_stalled_peer_does_not_make_the_plant_burst(sitl_plant_factory):
    """After a stall longer than the resync threshold the schedule starts again from now: the
    periods after it are paced, not flushed out at once to catch up."""
    plant = sitl_plant_factory(extra_args=["--lockstep-timeout", "5"])
    with _peer(plant) as peer:
        assert peer.enable(PERIOD_US) == MAV.MAV_RESULT_ACCEPTED
        peer.run(20, PERIOD_US, HOVER)
        time.sleep(0.6)                   # the plant waits for this period's setpoint
        after = peer.run(51, PERIOD_US, HOVER)                  # 0.5 s of sim time
        assert after.wall_s >= 0.35, after                     # a burst takes ~10 ms


def test_gcs_arm_on_a_hand_started_lockstep_pair_stays_armed(sitl_plant_factory, mavlink_peer,
                                                             tmp_path):
    """The guide's pair (plant --lockstep + offboard --lockstep, both at their defaults): after
    `gcs arm` the vehicle is still armed a second later, so `gcs takeoff` can follow. Unpaced,
    COM_DISARM_PRFLT's 10 sim seconds passed in about 0.1 s wall and PX4's preflight auto-disarm
    came before a person could type the next command."""
    plant = sitl_plant_factory(extra_args=["--lockstep"])
    off = start_offboard(tmp_path, plant, ["--lockstep"])
    try:
        out = gcs("arm", "--connect", plant.gcs_url, timeout_s=30.0)
        armed_at = time.monotonic()
        assert out.returncode == 0, out.stdout + out.stderr
        peer = mavlink_peer(plant.gcs_url)
        beats = []
        while time.monotonic() - armed_at < 1.3:
            hb = peer.wait("HEARTBEAT", 1.5)
            assert hb is not None, tail(plant.log_file)
            beats.append((time.monotonic() - armed_at, armed(hb)))
        assert all(a for _, a in beats), (beats, tail(plant.log_file))
        assert beats[-1][0] >= 1.0
    finally:
        stop_process(off.process)


def test_full_speed_plant_says_so(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=FULL_SPEED)
    assert _speed(mavlink_peer(plant.gcs_url)) == 0.0
