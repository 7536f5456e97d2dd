"""The reset's acceleration (31013, docs/architecture.md "Reset"): a trial can start on a
reference that is already accelerating, tilted into it with the thrust it needs."""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as MAV

from helpers.link import command, position, result, take_off


def test_reset_with_velocity_and_acceleration_starts_on_the_reference(sitl_plant_factory,
                                                                    mavlink_peer):
    plant = sitl_plant_factory()
    api = mavlink_peer(plant.api_url)
    take_off(api)
    # 000's lemniscate at t = 0: 3.77 m/s north, 4.74 m/s^2 east (26 deg of roll)
    reset = command(api, 31010, 0.0, -4.0, -3.0, 0.0, 3.77, 0.0, 0.0)
    tilt = command(api, 31013, 0.0, 4.74, 0.0)
    assert result(reset) == 0 and result(tilt) == 0
    att = api.wait("ATTITUDE", 1.0)
    # each ack says when (sim ms) it was done: a lockstep peer tells from it which state is the
    # first after the reset (docs/reliability.md)
    assert 0 < reset.result_param2 <= tilt.result_param2 <= att.time_boot_ms, (reset, tilt, att)
    want_roll = math.atan2(4.74, 9.80665)   # thrust axis along g - a: roll right to go east
    assert abs(att.roll - want_roll) < 0.03 and abs(att.pitch) < 0.03, (att.roll, want_roll)
    pos = position(api)
    assert pos.vx > 3.0, "the reset's velocity is kept"
    # beyond the motors' thrust, or on the ground: refused, vehicle untouched
    assert result(command(api, 31013, 0.0, 200.0, 0.0)) == MAV.MAV_RESULT_DENIED
    assert result(command(api, 31013, math.nan, 0.0, 0.0)) == MAV.MAV_RESULT_DENIED
    assert result(command(api, 31010, 0.0, 0.0, 0.0, 0.0)) == 0   # on the ground
    assert result(command(api, 31013, 1.0, 0.0, 0.0)) == MAV.MAV_RESULT_DENIED
