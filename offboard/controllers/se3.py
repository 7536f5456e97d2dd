"""baseline_se3 and se3_torque: geometric tracking control on SE(3).

Source: T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on
SE(3)", IEEE CDC 2010, section III (eqs. 15-19 of that paper): with e3 pointing *down*, which is
NED, so no frame conversion is needed here:

    e_x = x - x_d,  e_v = v - v_d                                            (6), (7)
    A   = -k_x e_x - k_v e_v - m g e3 + m xdd_d
    f   = -A . R e3,   b3d = -A / |A|                                        (15), (16)
    b2d = b3d x b1d / |b3d x b1d|,  R_d = [b2d x b3d, b2d, b3d]   (b1d from the heading)
    e_R = 1/2 vee(R_d^T R - R^T R_d),  e_W = W - R^T R_d W_d                 (10), (11)
    M   = -k_R e_R - k_W e_W + W x J W - J (hat(W) R^T R_d W_d - R^T R_d Wdot_d)   (16)

Not a seed law (a reference controller). baseline_se3 sends (f, R_d) in attitude mode and lets the
plant's cascade track R_d; se3_torque sends (f, M) in torque mode. W_d and Wdot_d come from
finite differences of R_d between updates (first-order low-pass ``w_d_lp_hz``) rather than from
the reference's jerk and snap: a deviation that keeps the law independent of the trajectory's
higher derivatives. Gains are per unit mass / inertia (k_x / m in 1/s^2, k_R / J_ii in 1/s^2),
so they carry over between airframes; defaults give ~2 rad/s position and ~10 rad/s attitude
bandwidth.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .base import (G_M_S2, AttitudeCommand, Gains, Law, ModelParams, ReferenceSample,
                   TorqueCommand, VehicleEstimate, clamp, clean_estimate, clean_reference,
                   dt_or)
from mavcore.model.rotation import (Mat3, cross, dcm, matmul, matvec, norm, q_from_dcm, transpose,
                                    vee_skew)


@dataclasses.dataclass(frozen=True)
class Se3Gains(Gains):
    kx_1_s2: float = 4.0          # k_x / m
    kv_1_s: float = 3.0           # k_v / m
    kR_1_s2: float = 100.0        # k_R / J_ii (torque variant)
    kW_1_s: float = 20.0          # k_Omega / J_ii (torque variant)
    w_d_lp_hz: float = 10.0       # low-pass of the finite-difference W_d
    tilt_max_rad: float = math.radians(60.0)   # limit on the angle of b3d from down


def desired_frame(A: tuple[float, float, float], yaw_rad: float, tilt_max_rad: float) -> Mat3:
    """R_d (rows) with b3d = -A/|A| (tilt-limited) and b1d along the heading yaw_rad."""
    n = norm(A)
    b3 = (0.0, 0.0, 1.0) if not n > 1e-9 else (-A[0] / n, -A[1] / n, -A[2] / n)
    tilt = math.acos(clamp(b3[2], -1.0, 1.0))
    if tilt > tilt_max_rad:
        h = math.hypot(b3[0], b3[1])
        s = math.sin(tilt_max_rad) / h
        b3 = (b3[0] * s, b3[1] * s, math.cos(tilt_max_rad))
    b1d = (math.cos(yaw_rad), math.sin(yaw_rad), 0.0)
    b2 = cross(b3, b1d)
    nb2 = norm(b2)
    b2 = (b2[0] / nb2, b2[1] / nb2, b2[2] / nb2) if nb2 > 1e-9 else (0.0, 1.0, 0.0)
    b1 = cross(b2, b3)
    return transpose((b1, b2, b3))


class _Se3Base:
    mode = "attitude"
    name = "baseline_se3"

    def __init__(self, model: ModelParams, gains: Se3Gains) -> None:
        self.model, self.gains = model, gains
        self.reset()

    def reset(self) -> None:
        self._prev_rd: Mat3 | None = None
        self._wd = (0.0, 0.0, 0.0)
        self._wd_dot = (0.0, 0.0, 0.0)

    def _position(self, est: VehicleEstimate, ref: ReferenceSample) -> tuple[float, Mat3, Mat3]:
        g, m = self.gains, self.model.mass_kg
        A = tuple(m * (-g.kx_1_s2 * (est.pos_ned_m[i] - ref.pos_ned_m[i])
                       - g.kv_1_s * (est.vel_ned_m_s[i] - ref.vel_ned_m_s[i])
                       + ref.acc_ned_m_s2[i] - (G_M_S2 if i == 2 else 0.0)) for i in range(3))
        R = dcm(est.q_wxyz)
        Rd = desired_frame(A, ref.yaw_rad, g.tilt_max_rad)   # type: ignore[arg-type]
        f = -(A[0] * R[0][2] + A[1] * R[1][2] + A[2] * R[2][2])
        return clamp(f, 0.0, self.model.max_total_thrust_n), R, Rd


class BaselineSe3(_Se3Base):
    """Lee et al. position law; attitude tracked by the plant's cascade."""

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> AttitudeCommand:
        est, ref = clean_estimate(est), clean_reference(ref)
        f, _, Rd = self._position(est, ref)
        return AttitudeCommand(f, q_from_dcm(Rd), ref.yaw_rate_rad_s)


class Se3Torque(_Se3Base):
    """Lee et al. full law: attitude error on SO(3) -> body torque."""

    name = "se3_torque"
    mode = "torque"

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> TorqueCommand:
        est, ref, dt = clean_estimate(est), clean_reference(ref), dt_or(dt_s)
        g, J = self.gains, self.model.inertia_kg_m2
        f, R, Rd = self._position(est, ref)
        if self._prev_rd is not None:   # W_d from R_prev^T R_d ~ I + hat(W_d) dt
            raw = vee_skew(matmul(transpose(self._prev_rd), Rd))
            a = 1.0 - math.exp(-2.0 * math.pi * g.w_d_lp_hz * dt)
            wd = tuple(self._wd[i] + a * (raw[i] / dt - self._wd[i]) for i in range(3))
            self._wd_dot = tuple((wd[i] - self._wd[i]) / dt for i in range(3))
            self._wd = wd                                            # type: ignore[assignment]
        self._prev_rd = Rd
        RtRd = matmul(transpose(R), Rd)
        e_R = vee_skew(matmul(transpose(Rd), R))
        w = est.omega_frd_rad_s
        w_d_body = matvec(RtRd, self._wd)
        e_W = tuple(w[i] - w_d_body[i] for i in range(3))
        Jw = (J[0] * w[0], J[1] * w[1], J[2] * w[2])
        gyro = cross(w, Jw)
        hat_term = cross(w, w_d_body)
        wdd_body = matvec(RtRd, self._wd_dot)
        M = tuple(J[i] * (-g.kR_1_s2 * e_R[i] - g.kW_1_s * e_W[i]) + gyro[i]
                  - J[i] * (hat_term[i] - wdd_body[i]) for i in range(3))
        return TorqueCommand(f, M)                                   # type: ignore[arg-type]


def baseline_se3(model_airframe: Any, **gains: Any) -> BaselineSe3:
    return BaselineSe3(ModelParams.of(model_airframe), Se3Gains.build(**gains))


def se3_torque(model_airframe: Any, **gains: Any) -> Se3Torque:
    return Se3Torque(ModelParams.of(model_airframe), Se3Gains.build(**gains))


LAWS = (Law("baseline_se3", 4, baseline_se3), Law("se3_torque", 7, se3_torque))
