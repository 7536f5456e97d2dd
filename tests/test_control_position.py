"""Position controller (PX4 PositionControl): every NaN/valid combination of the nine setpoint
components (as PX4's PositionControlTest), priorities, limits and the thrust/attitude output."""
import itertools
import math

import pytest

from sitl_plant.firmware.control.cascade import gains_from_params
from sitl_plant.firmware.control.position import G_M_S2, PositionController
from mavcore.model.rotation import dcm_z, yaw_of

NAN = math.nan
GAINS = gains_from_params({}).position
HOVER = GAINS.thr_hover
STATE = dict(pos_ned_m=(0.1, -0.2, -2.0), vel_ned_m_s=(0.3, 0.1, -0.2),
             acc_ned_m_s2=(0.0, 0.0, 0.0), yaw_rad=0.3)


def _update(pc, pos_sp=(NAN,) * 3, vel_sp=(NAN,) * 3, acc_sp=(NAN,) * 3, yaw_sp=NAN,
            yawspeed=NAN, dt=0.02, **state):
    s = dict(STATE, **state)
    return pc.update(s["pos_ned_m"], s["vel_ned_m_s"], s["acc_ned_m_s2"], s["yaw_rad"],
                     pos_sp, vel_sp, acc_sp, yaw_sp, yawspeed, dt)


def _expected_valid(mask):
    """PX4's rule, written independently: each axis needs one term; x and y pair up."""
    p, v, a = mask[0:3], mask[3:6], mask[6:9]
    return (all(p[i] or v[i] or a[i] for i in range(3))
            and p[0] == p[1] and v[0] == v[1] and a[0] == a[1])


@pytest.mark.parametrize("mask", list(itertools.product((False, True), repeat=9)))
def test_all_512_setpoint_combinations(mask):
    values = (0.5, -0.4, -2.5, 0.2, -0.1, 0.3, 0.4, -0.3, 0.5)
    sp = [v if m else NAN for v, m in zip(values, mask)]
    out = _update(PositionController(GAINS), tuple(sp[0:3]), tuple(sp[3:6]), tuple(sp[6:9]))
    assert out.valid == _expected_valid(mask)
    if out.valid:
        assert all(math.isfinite(v) for v in out.thr_sp_ned + out.q_sp_wxyz)
        assert GAINS.thr_min - 1e-9 <= out.thrust_norm <= GAINS.thr_max + 1e-9
        assert math.isclose(sum(c * c for c in out.q_sp_wxyz), 1.0, rel_tol=1e-9)
        # The attitude's body z axis is opposite the thrust vector.
        bz = dcm_z(out.q_sp_wxyz)
        t = out.thr_sp_ned
        assert all(math.isclose(bz[i], -t[i] / out.thrust_norm, abs_tol=1e-9) for i in range(3))


def test_hover_at_setpoint_gives_hover_thrust_level():
    out = _update(PositionController(GAINS), pos_sp=STATE["pos_ned_m"],
                  vel_ned_m_s=(0.0, 0.0, 0.0), yaw_sp=0.3)
    assert math.isclose(out.thrust_norm, HOVER, rel_tol=1e-9)
    assert math.isclose(dcm_z(out.q_sp_wxyz)[2], 1.0, rel_tol=1e-12)
    assert math.isclose(yaw_of(out.q_sp_wxyz), 0.3, abs_tol=1e-12)


def test_position_priority_and_velocity_feed_forward():
    pc = PositionController(GAINS)
    out = _update(pc, pos_sp=(1.1, -0.2, -2.0), vel_sp=(0.5, 0.0, 0.0))
    # P correction MPC_XY_P * 1 m plus the 0.5 m/s feed-forward.
    assert math.isclose(out.vel_sp_ned_m_s[0], GAINS.pos_p[0] * 1.0 + 0.5, rel_tol=1e-9)
    # A huge position error is limited to MPC_XY_VEL_MAX, along the position error.
    out = _update(pc, pos_sp=(1000.0, -0.2, -2.0), vel_sp=(0.0, 50.0, 0.0))
    vx, vy, _ = out.vel_sp_ned_m_s
    assert math.isclose(math.hypot(vx, vy), GAINS.vel_max_xy_m_s, rel_tol=1e-9)
    assert math.isclose(vx, GAINS.vel_max_xy_m_s, rel_tol=1e-9)


def test_vertical_velocity_limits():
    pc = PositionController(GAINS)
    assert _update(pc, pos_sp=(0.1, -0.2, -100.0)).vel_sp_ned_m_s[2] == -GAINS.vel_max_up_m_s
    assert _update(pc, pos_sp=(0.1, -0.2, 100.0)).vel_sp_ned_m_s[2] == GAINS.vel_max_dn_m_s


def test_tilt_and_thrust_limits():
    pc = PositionController(GAINS)
    out = _update(pc, acc_sp=(100.0, 0.0, 0.0), vel_sp=(NAN, NAN, 0.0))
    tilt = math.acos(dcm_z(out.q_sp_wxyz)[2])
    assert tilt <= GAINS.tilt_max_rad + 1e-9
    assert dcm_z(out.q_sp_wxyz)[0] < 0.0   # accelerate north: body z leans back, thrust north
    out = _update(pc, acc_sp=(0.0, 0.0, -100.0), vel_sp=(0.0, 0.0, NAN))
    assert math.isclose(out.thrust_norm, GAINS.thr_max, rel_tol=1e-9)
    out = _update(pc, acc_sp=(0.0, 0.0, 100.0), vel_sp=(0.0, 0.0, NAN))
    assert math.isclose(out.thrust_norm, GAINS.thr_min, rel_tol=1e-9)


def test_vertical_integrator_frozen_at_thrust_limit_and_bounded():
    pc = PositionController(GAINS)
    for _ in range(200):   # asks to climb while the thrust is already at MPC_THR_MAX
        _update(pc, vel_sp=(0.0, 0.0, -3.0), acc_sp=(0.0, 0.0, -50.0))
    assert pc.velocity_integral[2] == 0.0
    pc.reset()
    for _ in range(2000):
        _update(pc, vel_sp=(0.0, 0.0, -0.5), vel_ned_m_s=(0.0, 0.0, 0.0))
    assert abs(pc.velocity_integral[2]) <= G_M_S2


def test_hover_thrust_change_keeps_the_output():
    pc = PositionController(GAINS)
    args = dict(pos_sp=(0.1, -0.2, -2.5))
    before = _update(pc, dt=1e-9, **args)
    pc.update_hover_thrust(0.6, before.acc_sp_ned_m_s2[2])
    after = _update(pc, dt=1e-9, **args)
    assert math.isclose(before.thrust_norm, after.thrust_norm, rel_tol=1e-6)


def test_non_finite_state_for_a_controlled_term_is_invalid():
    pc = PositionController(GAINS)
    assert not _update(pc, pos_sp=(0.0, 0.0, -2.0), pos_ned_m=(NAN, 0.0, 0.0)).valid
    assert not _update(pc, vel_sp=(0.0, 0.0, 0.0), vel_ned_m_s=(0.0, math.inf, 0.0)).valid
    assert not _update(pc, pos_sp=(math.inf, 0.0, -2.0)).valid
    assert all(math.isfinite(v) for v in pc.velocity_integral)
