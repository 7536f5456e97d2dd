"""ClosedLoop with seed 004's cable-suspended payload (scenario [payload] table): boot on the
ground, takeoff-hold-land through the onboard cascade, trial resets (31010 / 31013), sensors."""
from __future__ import annotations

import math

import pytest

from mavcore.model.airframe import GRAVITY_M_S2, load_airframe
from mavcore.model.payload import PayloadState, cable_vector
from mavcore.model.rotation import dcm_z
from mavcore.px4_mode import Mode
from sitl_plant.closed_loop import ClosedLoop, accelerating, start_state
from sitl_plant.environment import load_scenario
from sitl_plant.physics import payload as P

AF = load_airframe("seed004")


def _loop(scenario: str = "seed004_helix") -> ClosedLoop:
    return ClosedLoop(AF, load_scenario(scenario, 0), seed=0)


def _mode(loop: ClosedLoop, mode: Mode, takeoff_down_m=None) -> None:
    """What the receiver does for NAV_TAKEOFF / NAV_LAND (VehicleActions.request_mode)."""
    assert loop.commander.request_mode(mode, loop.view()) == 0
    loop.navigator.enter(loop.commander.mode, loop.est, takeoff_down_m)
    loop.commander.mode_changed = False


def _fly(loop: ClosedLoop, seconds: float) -> list[tuple]:
    out = []
    for _ in range(round(seconds * 100)):
        loop.advance_to(loop.sim_us + 10_000)
        out.append((loop.state, loop.payload))
    return out


def test_without_a_payload_there_is_none():
    loop = _loop("seed003_case1")
    assert loop.payload is None and loop.payload_params is None
    _fly(loop, 0.1)
    assert loop.payload is None


def test_at_boot_the_payload_rests_on_the_ground_below_the_attach_point():
    loop = _loop()
    assert loop.payload_params == load_scenario("seed004_helix").payload
    assert loop.payload == PayloadState((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    _fly(loop, 1.0)                              # disarmed: nothing moves
    assert loop.payload == PayloadState((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert loop.state.pos_ned_m == (0.0, 0.0, 0.0)


def test_takeoff_hold_and_land_with_the_payload_through_the_onboard_cascade():
    loop = _loop()
    params = loop.payload_params
    assert loop.commander.arm_disarm(True, False, loop.sim_us, loop.view()) == 0
    _mode(loop, Mode.AUTO_TAKEOFF, -2.5)
    climb = _fly(loop, 4.0)
    lift = next(i for i, (_, pl) in enumerate(climb) if pl.pos_ned_m[2] < -0.01)
    s, _ = climb[lift]
    assert -s.pos_ned_m[2] > params.cable_length_m          # lifted by the taut cable
    assert loop.commander.mode is Mode.AUTO_LOITER          # takeoff done, holding
    hold = _fly(loop, 8.0)
    swing = [math.hypot(pl.pos_ned_m[0] - s.pos_ned_m[0], pl.pos_ned_m[1] - s.pos_ned_m[1])
             for s, pl in hold]
    assert 0.01 < max(swing) < 0.3                          # it swings (Delta_v), bounded
    assert max(swing[-100:]) < 0.15                         # and settles
    s, pl = hold[-1]
    assert s.pos_ned_m[2] == pytest.approx(-2.5, abs=0.1)    # the cascade carries it
    _, dist = cable_vector(s.pos_ned_m, pl.pos_ned_m)
    assert dist == pytest.approx(params.cable_length_m, abs=0.01)   # hanging, taut
    assert loop.specific_force_frd[2] == pytest.approx(-GRAVITY_M_S2, abs=0.3)
    _mode(loop, Mode.AUTO_LAND)
    land = _fly(loop, 12.0)
    assert all(pl.pos_ned_m[2] <= 0.0 for _, pl in climb + hold + land)
    assert loop.payload.pos_ned_m[2] == 0.0 and loop.payload.vel_ned_m_s == (0.0, 0.0, 0.0)
    assert loop.state.pos_ned_m[2] == 0.0 and not loop.commander.armed   # landed, disarmed
    assert all(math.isfinite(v) for v in P.flatten_joint(loop.state, loop.payload))


def _accelerations(loop: ClosedLoop):
    """(vehicle, payload) accelerations NED of the loop's state with motor commands that hold
    its rotor speeds, drag aside (velocity zeroed)."""
    s = loop.state._replace(vel_ned_m_s=(0.0, 0.0, 0.0))
    pl = loop.payload._replace(vel_ned_m_s=(0.0, 0.0, 0.0))
    u = tuple((w / loop.model.rotor_max_rad_s) ** 2 for w in s.rotor_rad_s)
    d = P.joint_derivative(P.flatten_joint(s, pl), u, loop.model, loop.payload_params)
    return d[3:6], d[20:23]


def test_a_reset_in_the_air_hangs_the_payload_at_the_reset_position_in_equilibrium():
    loop = _loop()
    params = loop.payload_params
    loop.restart(start_state(loop.model, (1.0, 2.0, -3.0), 0.3, (0.5, 0.0, 0.0)))
    pl, s = loop.payload, loop.state
    assert pl.pos_ned_m == pytest.approx((1.25, 2.0, -3.0), abs=1e-12)   # + the 0.25 m offset
    assert pl.vel_ned_m_s == s.vel_ned_m_s == (0.5, 0.0, 0.0)
    r, dist = cable_vector(s.pos_ned_m, pl.pos_ned_m)
    assert r == pytest.approx((0.0, 0.0, 1.0), abs=1e-12)
    assert dist == pytest.approx(params.cable_length_m + params.mass_kg * GRAVITY_M_S2
                                 / params.cable_stiffness_n_m, abs=1e-12)
    a_vehicle, a_payload = _accelerations(loop)
    assert max(map(abs, a_vehicle + a_payload)) < 1e-9      # the pair hovers
    # 31013: tilted into 3 m/s^2 east, the payload where it was, the cable along the thrust axis
    acc = (0.0, 3.0, 0.0)
    state, loop.payload = loop.hang_payload(accelerating(loop.model, loop.state, acc),
                                            loop.payload.pos_ned_m)
    loop.state = state
    assert loop.payload.pos_ned_m == pl.pos_ned_m
    r, _ = cable_vector(state.pos_ned_m, loop.payload.pos_ned_m)
    assert r == pytest.approx(dcm_z(state.q_wxyz), abs=1e-12)
    a_vehicle, a_payload = _accelerations(loop)
    assert a_vehicle == pytest.approx(acc, abs=1e-9) and a_payload == pytest.approx(acc, abs=1e-9)


def test_a_reset_on_the_ground_rests_both_there_cable_slack():
    loop = _loop()
    loop.restart(start_state(loop.model, (1.0, 2.0, 0.0), 0.0))
    assert loop.state.pos_ned_m == (1.25, 2.0, 0.0)
    assert loop.payload == PayloadState((1.25, 2.0, 0.0), (0.0, 0.0, 0.0))
    _fly(loop, 0.5)
    assert loop.payload == PayloadState((1.25, 2.0, 0.0), (0.0, 0.0, 0.0))


def test_the_payload_flight_is_deterministic_and_restart_independent():
    runs = []
    for warmup in (0.0, 0.37):
        loop = _loop()
        _fly(loop, warmup)
        loop.fly_offboard(_hold_sp())
        loop.restart(start_state(loop.model, (0.0, 0.0, -3.0), 0.0))
        trace = []
        for _ in range(150):
            loop.fly_period(_hold_sp(), loop.sim_us + 10_000, first=False)
            trace.append((loop.state, loop.payload))
        runs.append(trace)
    assert runs[0] == runs[1]


def _hold_sp():
    from sitl_plant.firmware.setpoints import TrajectorySetpoint
    return TrajectorySetpoint((0.0, 0.0, -3.8), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0)
