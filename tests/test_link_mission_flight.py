"""Mission mode on the wire, the parts docs/missions.md promises beyond the transfer:
MAV_CMD_DO_SET_MISSION_CURRENT, `--dataman FILE` across a plant restart (and the lists lost
without it), a mission in real time (speed factor 1), at a speed factor, and in lockstep, where
acceptance and hold times are sim time and two runs of one mission reach every item at the same
sim time (sitl_plant/firmware/mission.py, sitl_plant/mission_system.py)."""
from __future__ import annotations

import math
import socket

import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs_cli.mission_transfer import WireItem, download, upload
from mavcore.px4_mode import Mode
from mavcore.spawn import FULL_SPEED, stop_plant
from sitl_plant.testing.lockstep_peer import LockstepPeer
from helpers.mission_flight import GEO, _command, _reached, _start, land, takeoff, wp

def test_do_set_mission_current_skips_to_that_item(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=4)
    peer = mavlink_peer(plant.api_url)
    upload(peer.conn, 1, 0, [takeoff(), wp(15, 0), wp(15, 15), wp(0, 3), land(0, 3)])
    _start(peer)
    assert _reached(peer, 0) == [0]
    assert _command(peer, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 7) == mavlink.MAV_RESULT_DENIED
    assert _command(peer, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 3) == \
        mavlink.MAV_RESULT_ACCEPTED
    cur = peer.wait("MISSION_CURRENT", 2.0, lambda m: m.seq == 3)
    assert cur is not None and cur.mission_state == mavlink.MISSION_STATE_ACTIVE
    assert _reached(peer, 4, before=(0,)) == [3, 4]      # 1 and 2 never flown
    pos = peer.wait("EXTENDED_SYS_STATE", 10.0, lambda m: m.landed_state ==
                    mavlink.MAV_LANDED_STATE_ON_GROUND)
    assert pos is not None


def test_dataman_keeps_the_lists_across_a_restart_and_without_it_they_are_lost(
        sitl_plant_factory, mavlink_peer, tmp_path):
    store = tmp_path / "dataman.json"
    items = [takeoff(3.0), wp(5, 5, hold=1.5), land(5, 5)]
    fence = [WireItem(mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                      1, 40.0, 0.0, 0.0, 0.0, GEO.lat_e7, GEO.lon_e7, 0.0)]
    first = sitl_plant_factory(extra_args=["--dataman", str(store)])
    peer = mavlink_peer(first.api_url)
    upload(peer.conn, 1, 0, items)
    upload(peer.conn, 1, 1, fence)
    plain = sitl_plant_factory()
    upload(mavlink_peer(plain.api_url).conn, 1, 0, items)
    assert stop_plant(first) is None and stop_plant(plain) is None
    again = sitl_plant_factory(extra_args=["--dataman", str(store)])
    peer = mavlink_peer(again.api_url)
    assert [i.key() for i in download(peer.conn, 1, 0)] == [i.key() for i in items]
    assert [i.key() for i in download(peer.conn, 1, 1)] == [i.key() for i in fence]
    fresh = sitl_plant_factory()                  # the same plant without --dataman: SITL's RAM
    assert download(mavlink_peer(fresh.api_url).conn, 1, 0) == []


@pytest.mark.parametrize("speed", [1, 3])
def test_a_short_mission_flies_in_real_time_and_at_a_speed_factor(sitl_plant_factory,
                                                                  mavlink_peer, speed):
    plant = sitl_plant_factory(speed_factor=speed)
    peer = mavlink_peer(plant.api_url)
    upload(peer.conn, 1, 0, [takeoff(1.5), wp(1.5, 0, 1.5, hold=0.5), land(1.5, 0)])
    _start(peer)
    assert _reached(peer, 2) == [0, 1, 2]
    done = peer.wait("EXTENDED_SYS_STATE", 10.0, lambda m: m.landed_state ==
                     mavlink.MAV_LANDED_STATE_ON_GROUND)
    assert done is not None
    hb = peer.wait("HEARTBEAT", 5.0, lambda m: m.get_srcComponent() == 1 and
                   not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    assert hb is not None and Mode.from_custom_mode(hb.custom_mode) is Mode.AUTO_MISSION


def _lockstep_run(factory, mavlink_peer, tmp_path, tag: str) -> list[tuple[int, int, int]]:
    """One lockstep run from boot: the mission uploaded, Mission mode and ARM at sim time 0
    (the plant holds time there until the peer enables lockstep), then a peer answering every
    ODOMETRY; returns [(event, seq, sim time µs of the ODOMETRY before it)] of the
    MISSION_CURRENT changes and MISSION_ITEM_REACHED on the API link."""
    plant = factory(speed_factor=FULL_SPEED, extra_args=["--lockstep", "--lockstep-timeout", "3"])
    gcs = mavlink_peer(plant.gcs_url)
    upload(gcs.conn, 1, 0, [takeoff(1.5), wp(2.0, 1.0, 1.5, hold=0.7), wp(0.0, 2.0, 2.0),
                            land(0.0, 2.0)])
    _start(gcs)
    events = []
    with LockstepPeer(plant.api_remote_port, ("127.0.0.1", plant.api_bind_port)) as peer:
        assert peer.enable(10_000) == 0
        sp = mavlink.MAVLink_set_attitude_target_message(0, 1, 1, 7, [1, 0, 0, 0], 0, 0, 0, 0.0)
        last_t, cur = -1, None
        peer.sock.settimeout(3.0)
        while not events or events[-1][:2] != ("reached", 3):
            try:
                data = peer.sock.recv(4096)
            except socket.timeout:
                raise AssertionError(f"lockstep stalled; events so far {events}") from None
            for msg in peer.mav.parse_buffer(data) or ():
                kind = msg.get_type()
                if kind == "ODOMETRY" and msg.get_srcComponent() == 1 and \
                        msg.time_usec > last_t:
                    last_t = msg.time_usec
                    if cur == 1 and not any(e[0] == "arrived" for e in events) and \
                            math.hypot(msg.x - 2.0, msg.y - 1.0) <= 2.0 and \
                            abs(msg.z + 1.5) <= 0.8:   # NAV_ACC_RAD, NAV_MC_ALT_RAD
                        events.append(("arrived", 1, last_t))
                    sp.time_boot_ms = last_t // 1000
                    peer.sock.sendto(sp.pack(peer.mav), peer.plant_addr)
                    assert last_t < 60_000_000, f"not done in 60 s of sim time: {events}"
                elif kind == "MISSION_ITEM_REACHED" and ("reached", msg.seq) not in \
                        [e[:2] for e in events]:
                    events.append(("reached", msg.seq, last_t))
                elif kind == "MISSION_CURRENT" and msg.seq != cur:
                    cur = msg.seq
                    events.append(("current", msg.seq, last_t))
    return events


def test_lockstep_missions_are_sim_time_and_deterministic(sitl_plant_factory, mavlink_peer,
                                                          tmp_path):
    a = _lockstep_run(sitl_plant_factory, mavlink_peer, tmp_path, "a")
    b = _lockstep_run(sitl_plant_factory, mavlink_peer, tmp_path, "b")
    reached = [e for e in a if e[0] == "reached"]
    assert [e[1] for e in reached] == [0, 1, 2, 3]
    assert reached == [e for e in b if e[0] == "reached"], (a, b)   # the same sim times
    t = {e[1]: e[2] for e in reached}
    arrived = next(e[2] for e in a if e[0] == "arrived")
    # item 1 accepted within its radius, then held 0.7 s of sim time (and the heading turned
    # along the leg) before it counts as reached; both instants are known to a few lockstep
    # periods (the ODOMETRY before the event), hence the slack of 3 periods below
    assert 700_000 - 30_000 <= t[1] - arrived <= 700_000 + 1_500_000, (arrived, t)
