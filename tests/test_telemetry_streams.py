"""StreamSet scheduling: PX4's rates in sim time; with the wall-time cap (lockstep, speed
factor) default streams also keep their nominal rate in wall time, requested ones do not."""
from __future__ import annotations

from collections import Counter

from pymavlink.dialects.v20 import common as mavlink

from sitl_plant.firmware.telemetry import DEFAULT_RATES_HZ, StreamSet

ATT = mavlink.MAVLINK_MSG_ID_ATTITUDE
HEARTBEAT = mavlink.MAVLINK_MSG_ID_HEARTBEAT
LPOS = mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED


def _run(streams: StreamSet, sim_s: float, wall_per_sim: float, cap: bool) -> Counter:
    sent: Counter = Counter()
    for k in range(int(sim_s * 1000) // 10 + 1):    # a 10 ms lockstep period
        sim_us = k * 10_000
        sent.update(streams.due(sim_us, sim_us * 1e-6 * wall_per_sim, cap))
    return sent


def test_real_time_rates_are_px4_defaults_in_sim_time():
    sent = _run(StreamSet(api_link=True), 10.0, 1.0, cap=False)
    for mid, (api_hz, _) in DEFAULT_RATES_HZ.items():
        if api_hz >= 1 and api_hz <= 100:
            assert abs(sent[mid] - api_hz * 10) <= 1, (mid, sent[mid])


def test_wall_cap_holds_default_streams_to_their_wall_rate_but_not_requested_ones():
    s = StreamSet(api_link=False)
    assert s.set_interval(LPOS, 20_000)              # 50 Hz asked for: sim time
    sent = _run(s, 20.0, 1 / 40, cap=True)           # 20 s sim in 0.5 s wall (40x)
    assert abs(sent[LPOS] - 1000) <= 1
    assert 6 <= sent[ATT] <= 9                       # GCS ATTITUDE 15 Hz over 0.5 s wall
    # without the cap the same run sends ATTITUDE at 15 Hz of sim time
    uncapped = _run(StreamSet(api_link=False), 20.0, 1 / 40, cap=False)
    assert abs(uncapped[ATT] - 300) <= 1


def test_heartbeat_follows_sim_time_even_when_capped():
    """At 4x real time (the plant caps its streams whenever speed_factor > 1) HEARTBEAT keeps
    PX4's 1 Hz of the vehicle's own clock, sim time, as PX4 at PX4_SIM_SPEED_FACTOR 4 does: 4 Hz
    of wall time, so a peer's link timeout (1 Hz of wall time at least) is met too; the other
    default streams are held to their wall rate."""
    sent = _run(StreamSet(api_link=False), 40.0, 1 / 4, cap=True)   # 40 s sim in 10 s wall
    assert abs(sent[HEARTBEAT] - 40) <= 1, sent[HEARTBEAT]
    assert sent[ATT] < 0.5 * 600                  # ATTITUDE held below its 15 Hz of sim time
    uncapped = _run(StreamSet(api_link=False), 40.0, 1 / 4, cap=False)
    assert abs(uncapped[HEARTBEAT] - 40) <= 1
    assert abs(uncapped[ATT] - 600) <= 1                            # 15 Hz of sim time


def test_interval_change_takes_effect_at_once():
    s = StreamSet(api_link=False)
    _run(s, 1.0, 1 / 40, cap=True)
    assert s.set_interval(ATT, 10_000)
    assert ATT in s.due(1_010_000, 0.03, True)
    assert s.set_interval(ATT, -1)
    assert ATT not in _run(s, 1.0, 1.0, cap=False)


def test_a_trial_reset_restarts_requested_streams_on_its_own_grid():
    """After the plant's reset (31010) a requested stream samples at reset + n interval,
    whatever its phase before (two histories, the same samples after the reset)."""
    times = []
    for asked_at_us, reset_us in ((30_000, 1_230_000), (10_000, 2_580_000)):
        s = StreamSet(api_link=False)
        after = []
        for k in range(int(reset_us + 1_000_000) // 10_000 + 1):
            sim_us = k * 10_000
            if sim_us == asked_at_us:
                assert s.set_interval(LPOS, 20_000)
            if sim_us == reset_us:
                s.restart_requested(sim_us)
            if LPOS in s.due(sim_us, 0.0, cap_wall=False) and sim_us > reset_us:
                after.append(sim_us - reset_us)
        times.append(after)
    assert times[0] == times[1] == list(range(20_000, 1_000_001, 20_000))
