"""Seed 004's payload laws on the plant's payload physics, in-process (studies/payload_harness.py:
ClosedLoop with the elastic one-sided cable, seed004 airframe, scenario seed004_helix: 0.6 kg on
0.8 m, Delta_v on the payload, e_px(0) = 0.25 m), as the offboard node flies them over the link."""
from __future__ import annotations

import math

import pytest

from mavcore.model.airframe import load_airframe
from offboard.controllers import make_controller
from studies.harness import FunctionTrajectory
from studies.payload_harness import fly, main

AF = load_airframe("seed004")


@pytest.mark.parametrize("name", ["bsmc_004", "bsmc_004_att"])
def test_bsmc_flies_004s_helix_on_the_payload_physics(name):
    """From e_px(0) = 0.25 m with 004's Delta_v: finite, the x error (the offset) integrated
    into an ISE far below the offset held (0.25^2 x 8 s = 0.5 m^2 s), y and z small, and
    settled within 4 cm over the last second (measured here, 8 s: ISE x 0.05 / 0.045 m^2 s,
    last-second error 5 mm / 17 mm)."""
    run = fly(make_controller(name, AF), 8.0, 100.0)
    assert run.finite and not run.diverged
    m = run.metrics
    assert m.ise_m2_s[0] < 0.1 and m.ise_m2_s[1] < 0.01 and m.ise_m2_s[2] < 0.01, m
    final = max(max(abs(c) for c in e) for e in run.error_m[-100:])
    assert final < 0.04, final


def test_the_run_starts_where_the_node_resets_the_trial():
    """The payload at the reference's start plus the scenario's 0.25 m north, the vehicle
    above it on the cable."""
    run = fly(make_controller("bsmc_004", AF), 0.05, 100.0)
    e0 = run.error_m[0]
    assert e0 == pytest.approx((0.25, 0.0, 0.0), abs=1e-6)
    p, v = run.payload_ned_m[0], run.vehicle_ned_m[0]
    assert 0.79 < p[2] - v[2] < 0.82 and abs(p[1] - v[1]) < 1e-6


def test_slack_cable_from_the_ground_stays_finite():
    """The loop as it boots (vehicle and payload on the ground, cable slack) with a payload
    law asked to hold the payload 1 m up: lift-off through a slack-then-taut cable, finite
    state all along (the law's commands stay bounded)."""
    hold = FunctionTrajectory(lambda t: (0.0, 0.0, -1.0))
    for name in ("bsmc_004", "ftc_004"):
        run = fly(make_controller(name, AF), 3.0, 100.0, trajectory=hold, start="ground")
        assert run.finite, name
        assert all(math.isfinite(c) for p in run.payload_ned_m for c in p)


def test_a_scenario_without_a_payload_is_refused():
    with pytest.raises(ValueError, match="no \\[payload\\] table"):
        fly(make_controller("bsmc_004", AF), 1.0, 100.0, scenario="calm")


def test_the_report_rejects_a_bad_duration(capsys):
    assert main(["--duration", "0"]) == 2
    assert "--duration must be > 0" in capsys.readouterr().err
