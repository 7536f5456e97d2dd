"""The vehicle's HEARTBEAT cannot be silenced: whatever a client sends, every link carries a
HEARTBEAT at least once per second (of wall time in real time, of sim time in lockstep).

PX4's MavlinkReceiver::set_message_interval (src/modules/mavlink/mavlink_receiver.cpp) refuses
HEARTBEAT before it looks at the interval, so MAV_CMD_SET_MESSAGE_INTERVAL(0, -1) is acked
MAV_RESULT_FAILED and the heartbeat keeps its rate; REQUEST_DATA_STREAM is ignored
(handle_message_request_data_stream is empty: "deprecated, please use SET_MESSAGE_INTERVAL").
A rate set on one link applies to that link only (each MAVLink instance has its own streams).
"""
from __future__ import annotations

import json
import math
import random
import time

from pymavlink import mavutil

from mavcore.fastcodec import decode_odometry
from mavcore.spawn import FULL_SPEED
from sitl_plant.firmware.telemetry import BUILDERS, StreamSet
from sitl_plant.testing.lockstep_peer import LockstepPeer

MAV = mavutil.mavlink
HB = MAV.MAVLINK_MSG_ID_HEARTBEAT
ATT = MAV.MAVLINK_MSG_ID_ATTITUDE
# Intervals (µs) a client may send: off, default, tiny, huge, float extremes.
INTERVALS = (-1.0, -1e-6, 0.0, 1e-6, 1.0, 999.0, 1e3, 2e4, 1e6, 1e9, 1e12, 3.4e38, -3.4e38,
             math.inf, -math.inf, math.nan)
MAX_GAP_S = 1.5     # 1 Hz heartbeat plus scheduling slack on a loaded machine


# ---- unit: the stream schedule ------------------------------------------------------------
def _heartbeat_times_s(streams: StreamSet, sim_s: float, cap: bool) -> list[float]:
    """Sim times (s) at which HEARTBEAT is due over sim_s, with wall time frozen (as in a fast
    lockstep run: the wall-time cap never opens)."""
    out = []
    for k in range(int(sim_s * 100) + 1):       # 10 ms periods
        if HB in streams.due(k * 10_000, 0.0, cap):
            out.append(k * 0.01)
    return out


def test_set_message_interval_refuses_heartbeat_as_px4():
    for api in (True, False):
        s = StreamSet(api_link=api)
        for interval in INTERVALS:
            assert s.set_interval(HB, interval) is False, interval
        assert s.interval_us[HB] == 1_000_000


def test_set_message_interval_follows_px4_thresholds():
    s = StreamSet(api_link=True)
    default = s.interval_us[ATT]
    assert s.set_interval(ATT, -1e-6) and s.interval_us[ATT] == default   # |i| <= 1e-5: default
    assert s.set_interval(ATT, 1e-6) and s.interval_us[ATT] == default
    assert s.set_interval(ATT, -0.5) and ATT not in s.interval_us       # < -1e-5: off
    assert s.set_interval(ATT, 0.0) and s.interval_us[ATT] == default    # back to default
    assert s.set_interval(ATT, 1e12) and s.interval_us[ATT] == 10 ** 12  # huge: rare, not off
    unknown = max(BUILDERS) + 1
    for interval in (-1.0, 0.0, 1e6):   # no stream for that id: refused for every interval
        assert s.set_interval(unknown, interval) is False
    assert s.set_interval(0, 1e6) is False


def test_heartbeat_is_due_every_sim_second_after_any_interval_requests():
    rng = random.Random(17)
    ids = sorted(BUILDERS) + [0, 1, 255, 9999]
    for cap in (False, True):
        s = StreamSet(api_link=cap)
        for _ in range(2000):
            interval = rng.choice(INTERVALS)
            if math.isfinite(interval):     # the handler refuses non-finite params before this
                s.set_interval(rng.choice(ids), interval)
        times = _heartbeat_times_s(s, 20.0, cap)
        gaps = [b - a for a, b in zip([0.0] + times, times + [20.0])]
        assert max(gaps) <= 1.0 + 1e-9, (cap, max(gaps))


def test_streams_of_one_link_do_not_leak_to_the_other():
    api, gcs = StreamSet(api_link=True), StreamSet(api_link=False)
    gcs_before = dict(gcs.interval_us)
    assert api.set_interval(ATT, -1) and api.set_interval(MAV.MAVLINK_MSG_ID_VFR_HUD, 1000)
    assert gcs.interval_us == gcs_before


# ---- link: a real plant -------------------------------------------------------------------
def _drain(peer) -> None:
    """Read what is queued: a peer that was not read for a second holds a full UDP receive
    buffer (the API link streams hundreds of datagrams a second), which would drop the reply."""
    while peer.conn.recv_match(blocking=False) is not None:
        pass


def _command(peer, cmd: int, *params: float, timeout_s: float = 2.0):
    _drain(peer)
    p = (list(params) + [0.0] * 7)[:7]
    peer.mav.command_long_send(1, 1, cmd, 0, *p)
    return peer.wait("COMMAND_ACK", timeout_s, lambda m: m.command == cmd)


def _random_storm(peer, rng: random.Random, count: int) -> None:
    """count well-formed messages a confused client might send: stream and message requests of
    every kind, random command ids, REQUEST_DATA_STREAM with any stream and rate."""
    ids = sorted(BUILDERS) + [0, 0, 0, 1, 9999]
    for k in range(count):
        kind = rng.random()
        if kind < 0.5:
            peer.mav.command_long_send(1, rng.choice((0, 1)), MAV.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                       rng.choice(ids), rng.choice(INTERVALS), 0, 0, 0, 0,
                                       rng.choice((0.0, 1.0, 2.0)))
        elif kind < 0.65:
            peer.mav.command_long_send(1, 1, MAV.MAV_CMD_REQUEST_MESSAGE, 0, rng.choice(ids),
                                       0, 0, 0, 0, 0, 0)
        elif kind < 0.85:
            peer.mav.request_data_stream_send(1, rng.choice((0, 1)), rng.randrange(0, 13),
                                              rng.choice((0, 1, 50, 65535)), rng.choice((0, 1)))
        else:   # an id from the user range or beyond: acked UNSUPPORTED, must change nothing
            peer.mav.command_long_send(1, 1, rng.choice((42600, 50000, 65000, 31100)), 0,
                                       *[rng.choice(INTERVALS) for _ in range(7)])
        if k % 20 == 19:
            time.sleep(0.01)      # a burst, not a flood the socket buffer would drop


def _heartbeat_gaps(peer, duration_s: float) -> list[float]:
    """Arrival times (monotonic s) of the vehicle's heartbeats over duration_s, as gaps,
    including the gap from the start and to the end of the window."""
    _drain(peer)
    start = time.monotonic()
    end = start + duration_s
    times = [start]
    while (remaining := end - time.monotonic()) > 0:
        msg = peer.wait("HEARTBEAT", remaining)
        if msg is None:
            break
        times.append(time.monotonic())
    times.append(end)
    return [b - a for a, b in zip(times, times[1:])]


def test_the_exact_command_is_refused_and_heartbeats_continue_on_every_link(sitl_plant,
                                                                            mavlink_peer):
    api = mavlink_peer(sitl_plant.api_url)
    gcs = mavlink_peer(sitl_plant.gcs_url)
    for peer in (api, gcs):
        ack = _command(peer, MAV.MAV_CMD_SET_MESSAGE_INTERVAL, 0, -1)
        assert ack is not None and ack.result == MAV.MAV_RESULT_FAILED, ack
    # a stream switched off on the API link stays on the GCS link
    ack = _command(api, MAV.MAV_CMD_SET_MESSAGE_INTERVAL, ATT, -1)
    assert ack is not None and ack.result == MAV.MAV_RESULT_ACCEPTED
    assert gcs.wait("ATTITUDE", 2.0) is not None
    for peer in (api, gcs):
        gaps = _heartbeat_gaps(peer, 3.5)
        assert len(gaps) >= 4 and max(gaps) < MAX_GAP_S, gaps


def test_random_requests_never_silence_the_heartbeat(sitl_plant, mavlink_peer):
    api = mavlink_peer(sitl_plant.api_url)
    gcs = mavlink_peer(sitl_plant.gcs_url)
    rng = random.Random(2026)
    for peer in (api, gcs):
        _random_storm(peer, rng, 300)
    assert sitl_plant.process.poll() is None
    for peer in (api, gcs):
        gaps = _heartbeat_gaps(peer, 3.5)
        assert len(gaps) >= 4 and max(gaps) < MAX_GAP_S, gaps


def test_heartbeat_every_sim_second_in_lockstep(sitl_plant_factory):
    """In lockstep the plant's clock is the sim: one HEARTBEAT per second of it, however fast
    the lockstep runs (a wall-time cap would give one per 50-100 sim seconds here)."""
    plant = sitl_plant_factory(speed_factor=FULL_SPEED, extra_args=["--lockstep"])
    period_us, periods = 10_000, 2000              # 20 s of sim time
    with LockstepPeer(plant.api_remote_port, ("127.0.0.1", plant.api_bind_port)) as peer:
        peer.command_long(MAV.MAV_CMD_SET_MESSAGE_INTERVAL, 0, -1)    # the exact command
        assert peer.enable(period_us) == 0
        assert (MAV.MAV_CMD_SET_MESSAGE_INTERVAL, MAV.MAV_RESULT_FAILED) in peer.acks
        sock, mav = peer.sock, MAV.MAVLink(None, srcSystem=1, srcComponent=191)
        sock.settimeout(2.0)
        sp = MAV.MAVLink_set_attitude_target_message(0, 1, 1, 0, [1, 0, 0, 0], 0, 0, 0, 0.0)
        last_t, hb_sim_us, answered = -1, [], 0
        t_first = None
        while answered < periods:
            data = sock.recv(2048)
            msgid = data[7] | (data[8] << 8) | (data[9] << 16) if len(data) > 10 else -1
            if msgid == MAV.MAVLINK_MSG_ID_ODOMETRY:
                odom = decode_odometry(data)
                if odom is not None and odom.time_usec > last_t:
                    last_t = odom.time_usec
                    t_first = last_t if t_first is None else t_first
                    sp.time_boot_ms = last_t // 1000
                    sock.sendto(sp.pack(mav), peer.plant_addr)
                    answered += 1
            elif msgid == HB and data[5:7] == b"\x01\x01" and last_t >= 0:
                hb_sim_us.append(last_t)
    stamps = [t_first] + hb_sim_us + [last_t]
    gaps_s = [(b - a) * 1e-6 for a, b in zip(stamps, stamps[1:])]
    assert (last_t - t_first) * 1e-6 >= 19.9
    assert max(gaps_s) <= 1.0 + 2 * period_us * 1e-6, gaps_s


def test_mavsdk_asks_to_stop_the_heartbeat_and_stays_connected(sitl_plant, python_client):
    out = python_client("mavsdk_heartbeat_interval.py", sitl_plant.mavsdk_url, timeout_s=60.0)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["ack_result"] == MAV.MAV_RESULT_FAILED, result
    assert result["heartbeats"] >= result["watch_s"] - 1, result
    assert result["connected"] is True, result

