"""Acceptance: offboard control, failsafes, RTL, termination and MAVSDK offboard over the link.

Checked against PX4 (offboard proof of life: commander HealthAndArmingChecks/checks/
offboardCheck.cpp; loss -> Hold -> NAV_RCL_ACT: failsafe/failsafe.cpp; DO_FLIGHTTERMINATION:
Commander.cpp), MAVSDK's masks (src/mavsdk/plugins/offboard/offboard_impl.cpp) and
docs/architecture.md
(torque mode of SET_ACTUATOR_CONTROL_TARGET, RX_REJECT). Plants run at a speed factor (sim time
faster than wall time) where only sim-time behaviour is checked; waits are bounded.
"""
from __future__ import annotations

import json
import math
import time

import pytest

from helpers.link import HOLD, MAV, command, heartbeat, position, reposition_north, result, \
    set_param, take_off
from mavcore.model.airframe import load_airframe

OFFBOARD, AUTO_LAND, AUTO_RTL = 0x00060000, 0x06040000, 0x05040000
HOVER_THRUST = load_airframe("x500").hover_throttle
POS_ONLY = 0x9F8          # MAVSDK set_position_ned mask (plugins/offboard/offboard_impl.cpp)


def stream(peer, send, until, timeout_s: float, period_s: float = 0.05):
    """Call send() every period_s of wall time until a message satisfies until(msg);
    return (that message or None, every message seen)."""
    seen, next_send = [], 0.0
    deadline = time.monotonic() + timeout_s
    while (now := time.monotonic()) < deadline:
        if send is not None and now >= next_send:
            send()
            next_send = now + period_s
        msg = peer.conn.recv_match(blocking=True, timeout=min(period_s, deadline - now))
        if msg is None or msg.get_type() == "BAD_DATA" or msg.get_srcComponent() != 1:
            continue
        seen.append(msg)
        if until(msg):
            return msg, seen
    return None, seen


def is_type(msg_type, predicate=lambda m: True):
    return lambda m: m.get_type() == msg_type and predicate(m)


def hold_here(peer, pos) -> None:
    peer.mav.set_position_target_local_ned_send(0, 1, 1, MAV.MAV_FRAME_LOCAL_NED, POS_ONLY,
                                                pos.x, pos.y, pos.z, 0, 0, 0, 0, 0, 0, 0, 0)


def offboard_mode(peer) -> int | None:
    return result(command(peer, MAV.MAV_CMD_DO_SET_MODE, 1, 6, 0))


def texts(msgs) -> str:
    return " | ".join(m.text for m in msgs if m.get_type() == "STATUSTEXT")


def test_offboard_refused_without_stream_and_loss_failsafe_lands(sitl_plant_factory,
                                                                 mavlink_peer):
    plant = sitl_plant_factory(speed_factor=2.0)
    api = mavlink_peer(plant.api_url)
    set_param(api, "COM_OF_LOSS_T", 0.5)
    # 2.5 s sim = 1.25 s wall at speed 2: long enough for a 1 Hz HEARTBEAT to show the Hold
    set_param(api, "COM_FAIL_ACT_T", 2.5)
    set_param(api, "NAV_RCL_ACT", 3, int32=True)
    take_off(api)
    assert offboard_mode(api) == MAV.MAV_RESULT_TEMPORARILY_REJECTED, \
        "OFFBOARD while armed without a setpoint stream"

    here = position(api)
    stream(api, lambda: hold_here(api, here), lambda m: False, 0.6)   # proof of life first
    hb, _ = stream(api, lambda: hold_here(api, here),
                   lambda m: (m.get_type() == "COMMAND_ACK" and m.command == 176) or False, 1.0)
    assert hb is None or hb.result == 0
    if hb is None:
        assert offboard_mode(api) == 0
    hb, _ = stream(api, lambda: hold_here(api, here),
                   is_type("HEARTBEAT", lambda m: m.custom_mode == OFFBOARD), 3.0)
    assert hb is not None, "not in OFFBOARD while streaming"

    hold, seen = stream(api, None, is_type("HEARTBEAT", lambda m: m.custom_mode == HOLD), 4.0)
    assert hold is not None, "no Hold after the setpoints stopped"
    assert hold.system_status == MAV.MAV_STATE_CRITICAL
    land, more = stream(api, None, is_type("HEARTBEAT", lambda m: m.custom_mode == AUTO_LAND),
                        5.0)
    assert "offboard" in texts(seen + more).lower(), texts(seen + more)
    assert land is not None, "NAV_RCL_ACT=3 did not switch to Land after COM_FAIL_ACT_T"
    down, _ = stream(api, None, is_type("HEARTBEAT", lambda m: not m.base_mode & 128), 10.0)
    assert down is not None, "not disarmed after the failsafe landing"
    assert position(api).z > -0.1


def torque(peer, roll: float, pitch: float, yaw: float, thrust: float) -> None:
    peer.mav.set_actuator_control_target_send(int(time.monotonic() * 1e6), 0, 1, 1,
                                              [roll, pitch, yaw, thrust, 0, 0, 0, 0])


def test_torque_mode_climbs_rolls_and_rejects_out_of_range(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=2.0)
    api = mavlink_peer(plant.api_url)
    take_off(api)
    climb = lambda: torque(api, 0.0, 0.0, 0.0, HOVER_THRUST + 0.05)  # noqa: E731
    stream(api, climb, lambda m: False, 0.5)
    assert offboard_mode(api) == 0
    start = position(api)
    up, _ = stream(api, climb, is_type("LOCAL_POSITION_NED",
                                       lambda m: m.z < start.z - 0.5 and m.vz < -0.1), 4.0)
    assert up is not None, f"no climb with thrust {HOVER_THRUST + 0.05:.3f} from z {start.z:.2f}"

    rx_reject = is_type("NAMED_VALUE_INT", lambda m: m.name == "RX_REJECT")
    before, _ = stream(api, climb, rx_reject, 2.0)   # keep streaming: COM_OF_LOSS_T is 1 s

    def bad_and_good():
        torque(api, 5.0, 0.0, 0.0, HOVER_THRUST)     # torque outside -1..1
        torque(api, 0.0, 0.0, 0.0, 1.5)              # thrust outside 0..1
        climb()
    after, seen = stream(api, bad_and_good, is_type("NAMED_VALUE_INT", lambda m: m.name ==
                                                    "RX_REJECT" and m.value >= before.value
                                                    + 10), 3.0)
    assert after is not None, f"RX_REJECT did not count the out-of-range controls " \
        f"({before.value})"
    rates = [m.rollspeed for m in seen if m.get_type() == "ATTITUDE"]
    assert rates and max(abs(r) for r in rates) < 0.3, "an out-of-range torque was applied"

    rolled, _ = stream(api, lambda: torque(api, 0.02, 0.0, 0.0, HOVER_THRUST),
                       is_type("ATTITUDE", lambda m: m.rollspeed > 0.05), 2.0)
    assert rolled is not None, "positive roll torque did not give a positive roll rate"
    assert result(command(api, MAV.MAV_CMD_NAV_LAND)) == 0


def test_rates_only_offboard_clears_the_stabilize_flag(sitl_plant, mavlink_peer):
    api = mavlink_peer(sitl_plant.api_url)
    rates = lambda: api.mav.set_attitude_target_send(0, 1, 1, 0x80, [1, 0, 0, 0],  # noqa: E731
                                                     0.0, 0.0, 0.0, 0.0)
    stream(api, rates, lambda m: False, 0.5)
    assert offboard_mode(api) == 0
    assert result(command(api, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)) == 0
    hb, _ = stream(api, rates, is_type("HEARTBEAT", lambda m: m.custom_mode == OFFBOARD
                                       and m.base_mode & 128), 3.0)
    assert hb is not None
    assert hb.base_mode == 1 | 128, f"base_mode {hb.base_mode}"


def test_reposition_then_rtl_returns_lands_and_disarms(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=4.0)
    api = mavlink_peer(plant.api_url)
    set_param(api, "RTL_RETURN_ALT", 5.0)
    take_off(api)
    assert reposition_north(api, 8.0) == 0
    away = position(api, lambda m: m.x > 7.5, timeout_s=8.0)
    assert away is not None, "DO_REPOSITION 8 m north not reached"
    assert result(command(api, MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH)) == 0
    hb = heartbeat(api, predicate=lambda m: m.custom_mode == AUTO_RTL)
    assert hb is not None
    down, seen = stream(api, None, is_type("HEARTBEAT", lambda m: not m.base_mode & 128), 15.0)
    assert down is not None, "RTL did not end disarmed"
    track = [m for m in seen if m.get_type() == "LOCAL_POSITION_NED"]
    assert min(m.z for m in track) < -4.5, "did not climb to RTL_RETURN_ALT 5 m"
    last = position(api)
    assert math.hypot(last.x, last.y) < 0.6 and last.z > -0.1, f"landed at {last}"


def test_reposition_yaw_is_in_radians(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=4.0)
    api = mavlink_peer(plant.api_url)
    take_off(api)
    assert reposition_north(api, 1.0, yaw_rad=math.pi / 2) == 0
    turned = api.wait("ATTITUDE", 6.0, lambda m: abs(m.yaw - math.pi / 2) < 0.1)
    assert turned is not None, "heading did not go to 90 deg"


def test_flight_termination_stops_motors_and_drops(sitl_plant_factory, mavlink_peer):
    plant = sitl_plant_factory(speed_factor=4.0)
    api = mavlink_peer(plant.api_url)
    assert result(command(api, MAV.MAV_CMD_DO_FLIGHTTERMINATION, 1)) == MAV.MAV_RESULT_DENIED
    take_off(api)
    assert result(command(api, MAV.MAV_CMD_DO_FLIGHTTERMINATION, 1)) == 0
    off = api.wait("ACTUATOR_OUTPUT_STATUS", 2.0, lambda m: max(m.actuator[:4]) == 0.0)
    assert off is not None, "motor commands not zero after termination"
    pwm = api.wait("SERVO_OUTPUT_RAW", 2.0)
    assert max(pwm.servo1_raw, pwm.servo2_raw, pwm.servo3_raw, pwm.servo4_raw) <= 1000
    hb = heartbeat(api)
    assert hb.system_status == MAV.MAV_STATE_FLIGHT_TERMINATION
    ground = position(api, lambda m: m.z > -0.05, timeout_s=5.0)
    assert ground is not None, "vehicle did not fall to the ground"
    disarmed = heartbeat(api, 6.0, lambda m: not m.base_mode & 128)
    assert disarmed is not None, "not disarmed after COM_DISARM_LAND on the ground"
    assert disarmed.system_status == MAV.MAV_STATE_FLIGHT_TERMINATION, "termination latches"
    assert result(command(api, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)) == \
        MAV.MAV_RESULT_TEMPORARILY_REJECTED, "re-armed after termination"


MASK_STEPS = ("velocity ned north", "velocity ned east", "position velocity ned",
              "acceleration ned", "velocity body yawspeed", "attitude rate roll",
              "offboard stopped", "goto location", "return to launch", "kill in air")


def test_mavsdk_offboard_masks_goto_rtl_kill(sitl_plant_factory, python_client):
    plant = sitl_plant_factory(speed_factor=2.0)
    done = python_client("mavsdk_offboard_masks.py", plant.mavsdk_url, timeout_s=150.0)
    lines = [json.loads(x) for x in done.stdout.splitlines() if x.startswith("{")]
    steps = {line["step"]: line for line in lines}
    missing = [s for s in MASK_STEPS if s not in steps]
    assert done.returncode == 0 and not missing, (
        f"exit {done.returncode}, missing {missing}\n{done.stdout[-3000:]}\n"
        f"--- stderr ---\n{done.stderr[-3000:]}")
