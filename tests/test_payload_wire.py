"""The payload on the wire, unit level: the swing convention, component 169's ODOMETRY and
commands, the offboard's join of the two estimates, seed 004's indices and table.

Link level (real plant and offboard processes): tests/test_link_payload.py.
"""
from __future__ import annotations

import math
import os
from types import SimpleNamespace

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from gcs_cli import compare_payload as CP  # noqa: E402
from mavcore.fastcodec import OdometryFrame  # noqa: E402
from mavcore.model import payload as P  # noqa: E402
from mavcore.model.rotation import q_from_euler, rotate_frd_to_ned  # noqa: E402
from mavcore.model.state import VehicleState  # noqa: E402
from mavcore.wire import PAYLOAD_COMPID  # noqa: E402
from offboard.controllers import VehicleEstimate  # noqa: E402
from offboard.metrics import FUNNEL_004, PayloadAccumulator, funnel_bound_m  # noqa: E402
from offboard.payload_link import PayloadFeed, tracked, vehicle_reference  # noqa: E402
from sitl_plant.firmware.payload_component import PayloadComponent, payload_odometry  # noqa: E402


# ---- the swing convention ------------------------------------------------------------------
@pytest.mark.parametrize("phi, theta", [(0.0, 0.0), (0.3, -0.5), (-0.7, 1.1), (0.01, 2.0)])
def test_swing_angles_invert_and_match_the_cable_frame(phi, theta):
    r = P.cable_from_angles(phi, theta)
    assert math.isclose(math.sqrt(sum(c * c for c in r)), 1.0, rel_tol=1e-12)
    assert P.swing_angles(r) == pytest.approx((phi, theta), abs=1e-12)
    # the cable frame's down axis is the cable; it is the vehicle's Euler convention, yaw 0
    assert rotate_frd_to_ned(P.cable_quaternion(phi, theta), (0, 0, 1)) == pytest.approx(r)
    assert P.cable_quaternion(phi, theta) == q_from_euler(phi, theta, 0.0)


def test_swing_signs_north_and_west():
    assert P.swing_angles((0.0, 0.0, 1.0)) == (0.0, 0.0)
    phi, theta = P.swing_angles(P.cable_vector((0, 0, -2), (0.1, 0.0, -1.2))[0])
    assert theta > 0 and phi == pytest.approx(0.0)          # payload north: theta_L > 0
    phi, theta = P.swing_angles(P.cable_vector((0, 0, -2), (0.0, -0.1, -1.2))[0])
    assert phi > 0 and theta == pytest.approx(0.0)          # payload west: phi_L > 0


def test_swing_rates_are_the_angles_derivatives():
    phi, theta, dphi, dtheta, h = 0.2, -0.4, 0.7, -1.3, 1e-7
    r0 = P.cable_from_angles(phi, theta)
    r1 = P.cable_from_angles(phi + dphi * h, theta + dtheta * h)
    r_dot = tuple((b - a) / h for a, b in zip(r0, r1))
    assert P.swing_rates(r0, r_dot) == pytest.approx((dphi, dtheta), rel=1e-5)


def test_vehicle_above_a_hanging_payload():
    params = P.PayloadParams(cable_length_m=0.8, attach_frd_m=(0.0, 0.0, 0.1))
    assert P.vehicle_above((1.0, 2.0, -1.0), params) == pytest.approx((1.0, 2.0, -1.9))
    vehicle = P.vehicle_above((1.0, 2.0, -1.0), params)
    attach = tuple(v + a for v, a in zip(vehicle, P.attach_offset_ned(params)))
    assert P.hanging_below(attach, params).pos_ned_m == pytest.approx((1.0, 2.0, -1.0))


# ---- component 169 ---------------------------------------------------------------------------
class FakeLink:
    """A link that keeps what it was asked to send (unit test only)."""

    def __init__(self, name: str):
        self.name = name
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.sent: list[tuple[int, object]] = []

    def send_as(self, compid: int, msg) -> None:
        enc = mavlink.MAVLink(None, srcSystem=1, srcComponent=compid)
        frame = msg.pack(enc)
        self.sent.append((compid, enc.decode(bytearray(frame))))


def _plant(**kw):
    params = P.PayloadParams(attach_frd_m=(0.0, 0.0, 0.05))
    q = q_from_euler(0.0, 0.0, 0.4)
    state = VehicleState((1.0, -2.0, -3.0), (0.5, 0.0, -0.1), q, (0.0, 0.0, 0.2), (0.0,) * 4)
    attach = tuple(a + b for a, b in zip(state.pos_ned_m, rotate_frd_to_ned(q, (0, 0, 0.05))))
    r = P.cable_from_angles(0.1, -0.2)
    payload = P.PayloadState(tuple(a + 0.8 * c for a, c in zip(attach, r)), (0.6, 0.1, -0.1))
    return SimpleNamespace(state=state, payload=payload, payload_params=params, sim_us=1_230_000,
                           links=[], rejected=[], reject=lambda why: None, **kw)


def test_payload_odometry_fields():
    p = _plant()
    link = FakeLink("api")
    PayloadComponent(p).send(link)
    compid, m = link.sent[0]
    assert compid == PAYLOAD_COMPID and m.get_type() == "ODOMETRY"
    assert (m.frame_id, m.child_frame_id) == (mavlink.MAV_FRAME_LOCAL_NED,) * 2
    assert m.time_usec == 1_230_000
    assert (m.x, m.y, m.z) == pytest.approx(p.payload.pos_ned_m, abs=1e-6)
    assert (m.vx, m.vy, m.vz) == pytest.approx(p.payload.vel_ned_m_s, abs=1e-6)
    r = rotate_frd_to_ned(tuple(m.q), (0, 0, 1))
    assert P.swing_angles(r) == pytest.approx((0.1, -0.2), abs=1e-6)
    assert math.isnan(m.pose_covariance[0]) and m.yawspeed == 0.0


def test_payload_odometry_swing_rates_follow_the_motion():
    """The rates in the message are the derivative of the angles as the payload moves."""
    p, h = _plant(), 1e-4
    m0 = payload_odometry(p).fields
    later = p.payload._replace(pos_ned_m=tuple(x + v * h for x, v in zip(
        p.payload.pos_ned_m, p.payload.vel_ned_m_s)))
    st = p.state
    omega_ned = rotate_frd_to_ned(st.q_wxyz, st.omega_frd_rad_s)
    q1 = q_from_euler(0.0, 0.0, 0.4 + omega_ned[2] * h)
    p1 = SimpleNamespace(**{**vars(p), "payload": later, "state": st._replace(
        pos_ned_m=tuple(x + v * h for x, v in zip(st.pos_ned_m, st.vel_ned_m_s)), q_wxyz=q1)})
    m1 = payload_odometry(p1).fields
    ang = [P.swing_angles(rotate_frd_to_ned(f[4:8], (0, 0, 1))) for f in (m0, m1)]
    fd = tuple((b - a) / h for a, b in zip(ang[0], ang[1]))
    assert (m0[11], m0[12]) == pytest.approx(fd, rel=1e-3, abs=1e-4)


def test_component_169_streams_only_when_asked_and_acks_every_command():
    p = _plant()
    link = FakeLink("gcs")
    p.links = [link]
    comp = PayloadComponent(p)
    comp.send_due(p.sim_us)
    assert link.sent == []                       # no default stream
    cmd = SimpleNamespace(get_srcSystem=lambda: 255, get_srcComponent=lambda: 190)
    odom = mavlink.MAVLINK_MSG_ID_ODOMETRY
    comp.command(cmd, link, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, (odom, 20000, 0, 0, 0, 0, 0))
    comp.command(cmd, link, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                 (mavlink.MAVLINK_MSG_ID_ATTITUDE, 20000, 0, 0, 0, 0, 0))
    comp.command(cmd, link, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, (odom, math.nan, 0, 0, 0, 0, 0))
    comp.command(cmd, link, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0, 0, 0, 0, 0, 0))
    acks = [m for _, m in link.sent if m.get_type() == "COMMAND_ACK"]
    assert [a.result for a in acks] == [mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_DENIED,
                                       mavlink.MAV_RESULT_DENIED, mavlink.MAV_RESULT_UNSUPPORTED]
    assert all(c == PAYLOAD_COMPID for c, _ in link.sent)
    assert all((a.target_system, a.target_component) == (255, 190) for a in acks)
    link.sent.clear()
    for k in range(10):                          # 20 ms interval over 100 ms of sim time
        comp.send_due(p.sim_us + k * 10_000)
    assert len(link.sent) == 5
    comp.command(cmd, link, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, (odom, -1, 0, 0, 0, 0, 0))
    link.sent.clear()
    comp.send_due(p.sim_us + 500_000)
    assert link.sent == []                       # stopped
    comp.command(cmd, link, mavlink.MAV_CMD_REQUEST_MESSAGE, (odom, 0, 0, 0, 0, 0, 0))
    assert [m.get_type() for _, m in link.sent] == ["ODOMETRY", "COMMAND_ACK"]


# ---- the offboard's side ---------------------------------------------------------------------
def _est(stamp_us: int) -> VehicleEstimate:
    return VehicleEstimate(stamp_us * 1e-6, (0.0, 0.0, -2.0), (0.1, 0.0, 0.0),
                           (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def test_payload_feed_joins_the_same_or_a_recent_stamp_only():
    feed = PayloadFeed()
    assert feed.join(_est(10_000), 10_000, 10_000).payload is None
    feed.on_odometry(OdometryFrame(10_000, 0.0, 0.0, -1.2, 1, 0, 0, 0, 0.2, 0.0, 0.0,
                                   0.0, 0.0, 0.0))
    assert feed.join(_est(10_000), 10_000, 10_000).payload == P.PayloadState(
        (0.0, 0.0, -1.2), (0.2, 0.0, 0.0))
    assert feed.join(_est(30_000), 30_000, 10_000).payload is not None    # two periods old
    assert feed.join(_est(40_000), 40_000, 10_000).payload is None        # too old
    feed.on_odometry(OdometryFrame(5_000, 9.0, 9.0, 9.0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0))
    assert feed.state.pos_ned_m == (0.0, 0.0, -1.2)                       # older: ignored
    est = feed.join(_est(10_000), 10_000, 10_000)
    t = tracked(est)
    assert (t.pos_ned_m, t.vel_ned_m_s, t.q_wxyz) == ((0.0, 0.0, -1.2), (0.2, 0.0, 0.0),
                                                      est.q_wxyz)


def test_vehicle_reference_moves_the_payload_reference_up_the_cable():
    from offboard.trial import hold_sample
    ref = hold_sample((1.0, 1.0, -1.0), 0.0)
    assert vehicle_reference(ref, P.PayloadParams(cable_length_m=0.8)).pos_ned_m == \
        pytest.approx((1.0, 1.0, -1.8))


# ---- seed 004's indices ----------------------------------------------------------------------
def test_payload_metrics_integrate_per_axis_and_judge_the_funnel():
    acc = PayloadAccumulator()
    dt = 0.01
    for k in range(1001):                  # 10 s: x error 0.25 decaying, y error 0.01 constant
        t = k * dt
        ex = 0.25 * math.exp(-t)
        acc.add(t, (ex, 0.01, 0.0), (0.0, 0.0, 0.0))
    m = acc.result()
    ise_x = sum((0.25 * math.exp(-k * dt)) ** 2 * dt for k in range(1, 1001))
    assert m.ise_m2_s[0] == pytest.approx(ise_x, rel=1e-9)
    assert m.ise_m2_s[1] == pytest.approx(1e-4 * 10.0, rel=1e-9) and m.ise_m2_s[2] == 0.0
    assert m.iae_m_s[1] == pytest.approx(0.1, rel=1e-9)
    # 0.25 e^-t against 0.28 e^-0.8t + 0.02: inside at t = 0, never outside later
    assert m.max_violation_m == 0.0 and m.violation_ticks == 0
    band = 0.02 + 0.02 * (0.3 - 0.02)
    assert m.settling_time_s == pytest.approx(math.log(0.25 / band), abs=dt)


def test_payload_metrics_count_a_violation_and_an_unsettled_run():
    acc = PayloadAccumulator()
    for k in range(501):
        t = k * 0.01
        acc.add(t, (0.0, 0.0, 0.1), (0.0, 0.0, 0.0))   # 0.1 m: outside kappa from t ~ 1.4 s
    m = acc.result()
    assert m.max_violation_m == pytest.approx(0.1 - funnel_bound_m(5.0, FUNNEL_004), rel=1e-9)
    assert m.violation_ticks == sum(1 for k in range(501) if 0.1 > funnel_bound_m(k * 0.01))
    assert math.isnan(m.settling_time_s)
    names = m.as_named_values()
    assert set(names) == {"PISE_N", "PISE_E", "PISE_D", "PIAE_N", "PIAE_E", "PIAE_D", "PVIOL",
                          "PVIOL_N", "PSETTLE"}
    assert all(len(n) <= 10 for n in names)


def test_compare_table_puts_004_beside_each_law():
    r = SimpleNamespace(controller="ftc_004", failed="", metrics={
        "PISE_N": 0.0125, "PISE_E": 0.0118, "PISE_D": 0.0096, "PIAE_N": 0.052, "PIAE_E": 0.049,
        "PIAE_D": 0.041, "PVIOL": 0.0, "PSETTLE": 3.2})
    bad = SimpleNamespace(controller="bsmc_004", failed="diverged", metrics={})
    text = CP.table([r, bad])
    lines = text.splitlines()
    assert lines[3].split()[:7] == ["ftc_004", "12.5", "11.8", "9.6", "5.2", "4.9", "4.1"]
    assert lines[4].split()[:7] == ["004", "12.5", "11.8", "9.6", "5.2", "4.9", "4.1"]
    assert "FAILED: diverged" in lines[5]
    assert CP.paper_row("bsmc_004_att")[2] == 0.08 and CP.paper_row("smc") is None


def test_clean_estimate_keeps_the_payload():
    from offboard.controllers.base import clean_estimate
    est = _est(10_000)._replace(pos_ned_m=(math.nan, 0.0, 0.0),
                                payload=P.PayloadState((1.0, math.inf, 0.0), (0.0, 0.0, 0.0)))
    clean = clean_estimate(est)
    assert clean.pos_ned_m == (0.0, 0.0, 0.0)
    assert clean.payload == P.PayloadState((1.0, 0.0, 0.0), (0.0, 0.0, 0.0))
