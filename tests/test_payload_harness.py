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


# ---- FTC on the payload physics (issue 13) -------------------------------------------------
@pytest.mark.parametrize("name", ["ftc_004", "ftc_004_att"])
def test_ftc_flies_004s_helix_on_the_payload_physics(name):
    """As BSMC above: finite, the offset integrated away, settled within 4 cm over the last
    second (measured here, 8 s: ISE x 0.051 / 0.037 m^2 s)."""
    run = fly(make_controller(name, AF), 8.0, 100.0)
    assert run.finite and not run.diverged
    m = run.metrics
    assert m.ise_m2_s[0] < 0.1 and m.ise_m2_s[1] < 0.01 and m.ise_m2_s[2] < 0.01, m
    final = max(max(abs(c) for c in e) for e in run.error_m[-100:])
    assert final < 0.04, final


def test_ftc_att_beats_bsmc_att_on_every_axis_in_the_harness():
    """004's comparison in attitude mode, 12 s of the helix (measured here: ISE x 1e-3 FTC
    37.1 / 0.13 / 0.81, BSMC 44.3 / 0.61 / 0.94; the largest excursion beyond the funnel
    10 mm against 15 mm, both on x in the first half second: docs/controllers/ftc004.md)."""
    f = fly(make_controller("ftc_004_att", AF), 12.0, 100.0).metrics
    b = fly(make_controller("bsmc_004_att", AF), 12.0, 100.0).metrics
    assert all(x < y for x, y in zip(f.ise_m2_s, b.ise_m2_s)), (f.ise_m2_s, b.ise_m2_s)
    assert f.max_violation_m < b.max_violation_m, (f.max_violation_m, b.max_violation_m)


def test_ftc_beats_bsmc_in_torque_mode_on_every_axis_in_the_harness():
    """004's comparison in torque mode (the whole cascade offboard), 004's whole 25 s helix.
    FTC's z sagged while its attitude loop's torques saturated and the mixer cut the
    collective; with the torques kept within the collective's headroom and the thrust keeping
    u_Q's vertical part (``tau_headroom``, ``f_vertical``: docs/controllers/ftc004.md) it does
    not, and FTC is below BSMC on every axis (measured here, ISE x 1e-3: FTC 50.5 / 0.05 / 0.11,
    BSMC 51.8 / 0.09 / 1.9; FTC without the two 52.2 / 0.05 / 2.6)."""
    f = fly(make_controller("ftc_004", AF), 25.0, 100.0).metrics
    b = fly(make_controller("bsmc_004", AF), 25.0, 100.0).metrics
    print("ISE x 1e-3 FTC", [round(v * 1e3, 3) for v in f.ise_m2_s], "BSMC",
          [round(v * 1e3, 3) for v in b.ise_m2_s])
    assert all(x < y for x, y in zip(f.ise_m2_s, b.ise_m2_s)), (f.ise_m2_s, b.ise_m2_s)


def test_004s_funnel_is_kept_only_at_the_edge_of_the_payload_physics():
    """The funnel from e_px(0) = 0.25 m against the plant's physics, not a law
    (studies/payload_funnel_limit.py, docs/controllers/ftc004.md "Status"): at maximum effort,
    open loop, an attitude step of 40 degrees leaves it (measured -3.2 mm) and one of 70 stays
    inside (+0.7 mm); in torque mode a braked time-optimal tilt leaves it (best -2.0 mm) and a
    maximum-torque kick that leaves the body turning keeps it (+1.5 mm); nothing keeps it by
    more than 3 mm, and nothing started one period late (as over the link) keeps it."""
    from studies.payload_funnel_limit import run
    rows = {}
    for line in run():
        cells = line.split("|")
        if len(cells) > 3 and ("deg step" in cells[1] or "torque mode" in cells[1]):
            rows[cells[1].strip()] = float(cells[2])
    braked = next(v for k, v in rows.items() if "kick braked" in k)
    free = next(v for k, v in rows.items() if "not braked" in k)
    assert rows["attitude mode, 40 deg step"] < 0.0 < rows["attitude mode, 70 deg step"], rows
    assert braked < 0.0 < free, rows
    assert max(rows.values()) < 3.0, rows
    late = [v for k, v in rows.items() if "as over the link" in k]
    assert len(late) == 5 and max(late) < 0.0, rows


class _Recorded:
    """A payload law whose observer estimate (d_hat_v) and error are kept every update."""

    def __init__(self, law):
        self.law, self.name, self.mode, self.funnel = law, law.name, law.mode, law.funnel
        self.t, self.d, self.e = [], [], []

    def update(self, est, ref, dt):
        out = self.law.update(est, ref, dt)
        self.t.append(ref.t_s), self.d.append(self.law.d_hat_v)
        self.e.append(self.law.last_error_m)
        return out

    def violation_report(self):
        return self.law.violation_report()


def test_the_total_momentum_channel_reads_the_vertical_force_the_velocity_channel_misses():
    """004's Delta_v,z is 0.15 N up on the payload: -0.25 m/s^2 NED per kg of payload. The
    payload-velocity channel reads a fraction of it (the tension takes m_Q / (m_Q + m_L) of a
    force along the cable, and the tension model's error hides the rest): measured -0.05
    m/s^2 and a steady z error of 4 mm. The total-momentum channel (ftc_004_att's) reads the
    whole vertical force error, the disturbance plus the drag of the climb (0.025 N at
    0.1 m/s, 0.04 m/s^2): -0.20 m/s^2 measured, and the z error's mean over the last 4 s is
    below a millimetre."""
    def steady(p_z_channel):
        rec = _Recorded(make_controller("ftc_004_att", AF, p_z_channel=p_z_channel))
        fly(rec, 12.0, 100.0)
        last = [k for k, t in enumerate(rec.t) if t >= 8.0]
        return (sum(rec.d[k][2] for k in last) / len(last),
                sum(rec.e[k][2] for k in last) / len(last))
    d_mom, e_mom = steady(1.0)
    d_vel, e_vel = steady(0.0)
    print("z estimate, mean z error: momentum", d_mom, e_mom, "velocity", d_vel, e_vel)
    assert -0.25 - 0.01 < d_mom < -0.25 + 0.06, d_mom
    assert d_vel > -0.12, d_vel
    assert abs(e_mom) < 0.001 < abs(e_vel), (e_mom, e_vel)
