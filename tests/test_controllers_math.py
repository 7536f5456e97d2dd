"""Frame conversion and the desired-angle extractions (001 eq. 24, 003 eq. 33) against their
forward models."""
from __future__ import annotations

import math

import pytest

from offboard.controllers import make_controller
from offboard.controllers.base import ReferenceSample, VehicleEstimate
from offboard.controllers.pd_ilc import desired_angles
from mavcore.model.airframe import load_airframe
from mavcore.model.rotation import dcm, matvec, q_from_axis_angle, q_from_euler, q_mul


@pytest.mark.parametrize("phi,theta", [(0.3, -0.2), (-0.5, 0.4), (0.05, 0.6)])
def test_eq24_inverts_the_zyx_thrust_direction(phi, theta):
    # thrust along -b3; u = a m / T in NED (psi = 0): u = -R e3 (x, y components)
    b3 = matvec(dcm(q_from_euler(phi, theta, 0.0)), (0.0, 0.0, 1.0))
    ux, uy = -b3[0], -b3[1]
    assert desired_angles(ux, uy, phi, theta, "eq24", 1.5) == pytest.approx((phi, theta))


@pytest.mark.parametrize("phi,theta", [(0.3, -0.2), (-0.5, 0.4)])
def test_zxy_variant_inverts_rz_rx_ry(phi, theta):
    q = q_mul(q_from_axis_angle((1.0, 0.0, 0.0), phi),
                 q_from_axis_angle((0.0, 1.0, 0.0), theta))      # Rx(phi) Ry(theta)
    b3 = matvec(dcm(q), (0.0, 0.0, 1.0))
    assert desired_angles(-b3[0], -b3[1], phi, theta, "zxy", 1.5) == pytest.approx((phi, theta))


def test_ab_position_attitude_points_thrust_along_v_plus_g():
    """003 eq. 33 solved exactly: body -z (NED) is along T (v_x, v_y, v_z + g) of eq. 32, with v
    from eq. 25 at zero velocity: v = -(1 + c_hat c1) e1 + x_dd_d (z up)."""
    af = load_airframe("seed000")
    c = make_controller("ab_position", af)
    z = (0.0, 0.0, 0.0)
    ref = ReferenceSample(0.0, (0.6, -0.4, -2.3), z, (0.5, 0.8, -0.3), z, z, 0.0, 0.0, 0.0)
    pos = (0.0, 0.0, -2.0)
    cmd = c.update(VehicleEstimate(0.0, pos, z, (1.0, 0.0, 0.0, 0.0), z), ref, 0.01)
    k = 1.0 + 1.5 * 1.5                                              # defaults c_hat0 = c1 = 1.5
    tz = lambda v: (v[0], -v[1], -v[2])                              # NED <-> z up
    e1 = [a - b for a, b in zip(tz(pos), tz(ref.pos_ned_m))]
    v = [-k * e1[i] + tz(ref.acc_ned_m_s2)[i] for i in range(3)]
    want = tz((v[0], v[1], v[2] + 9.80665))
    n = math.sqrt(sum(w * w for w in want))
    got = matvec(dcm(cmd.q_sp_wxyz), (0.0, 0.0, -1.0))
    assert got == pytest.approx([w / n for w in want], abs=1e-9)
    assert cmd.thrust_n == pytest.approx(af.mass_kg * n)
