"""smc_003, ibs_003, stsmc_003: the laws 003 compares AB-ABFTSMC with, as torque-mode cascades.

Source: 003_9f1fad7e7b3396e8.txt, sec. 1.3 (contributions), sec. 4 (intro, 4.1 Case 1, 4.2
Case 2), Remark 3. 003 compares with "the nonlinear sliding mode controller, the integral
backstepping method [66], and the second order sliding mode control technique [46]" (case 1:
"conventional sliding mode controller"; case 2: 2-SMC [46] and integral backstepping [66]).
It prints no equation and no gain for any of them; Remark 3 says their gains were tuned with a
MATLAB optimisation toolbox. The reference list is not in the extraction, so the laws below are
the textbook forms of each family (chosen, named here), each a complete cascade of its own
family (003 describes them as complete position + attitude controllers):

- Per channel (e = y - y_d, y_dd_cmd = y_dd_d + u):
  classic SMC      s = e_dot + lam e,  u = -lam e_dot - k sat(s / Phi)      (Phi = 0 -> sign)
  integral backst. (Bouabdallah & Siegwart 2007, the usual "integral backstepping" of
                   quadrotors) e1 = -e, chi_dot = e1, e2 = c1 e1 + lam chi - e_dot,
                   u = (1 - c1^2 + lam) e1 + (c1 + c2) e2 - c1 lam chi
                   (then e1_dot = e2 - c1 e1 - lam chi, e2_dot = -c2 e2 - e1)
  super-twisting   s = e_dot + lam e,  u = -lam e_dot - k1 |s|^(1/2) sign(s) + w,
  (2-SMC)          w_dot = -k2 sign(s)
- Position (x, y, z NED; as 003's outer loop): a_cmd = a_ref + u + (k_d / m) v (drag of eq. 13,
  a9..a11, compensated as ab_position does); F = m |a_cmd - g e_down| and (phi_d, theta_d) the
  exact tilt of that thrust direction at the reference yaw (eq. 33's inversion, smc.desired_tilt).
- Attitude (phi, theta, psi, ZYX NED/FRD): phi_d, theta_d through the same command filter as
  ab_abftsmc (abftsmc.AttitudeReference), psi_d from the reference; tau = I (acc_cmd - f) with
  f the rigid-body terms of eq. 13 (abftsmc.rigid_body_terms), clamped to the authority.
- Gains (``*Gains``): chosen, not 003's (none printed): linear parts of the position loops near
  ab_abftsmc's (about 2 rad/s), attitude near its 9 rad/s. Classic SMC: boundary layers in both
  loops (phi_pos_m_s, phi_att_rad_s). With the literal sign() in the attitude loop
  (phi_att_rad_s = 0) the 100 Hz switching saturates yaw (k I_zz > the yaw authority) and the
  mixer sheds thrust: the vehicle drops to the ground at the first move (t = 10 s) on seed003;
  the report shows that row. Super-twisting: at 100 Hz with 20 ms motors it keeps a roll/pitch
  limit cycle of a few centirad (measured; docs/controllers/compare003.md).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .abftsmc import AttitudeReference, attitude_errors, rigid_body_terms, rot_drag_of, torque_of
from .base import (G_M_S2, Gains, Law, ModelParams, ReferenceSample, TorqueCommand, Vec3,
                   VehicleEstimate, clamp, clean_estimate, clean_reference, dt_or, sat)
from .smc import desired_tilt

V3 = tuple[float, float, float]


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


class SmcChannel:
    """Classic first-order SMC on one double-integrator error channel."""

    def __init__(self, lam: float, k: float, phi: float) -> None:
        self.lam, self.k, self.phi = lam, k, phi

    def reset(self) -> None:
        pass

    def __call__(self, e: float, ed: float, dt: float) -> float:
        s = ed + self.lam * e
        sw = sat(s / self.phi) if self.phi > 0.0 else _sign(s)
        return -self.lam * ed - self.k * sw


class IbChannel:
    """Integral backstepping on one channel (e1 = y_d - y, chi its integral, clamped)."""

    def __init__(self, c1: float, c2: float, lam: float, chi_max: float) -> None:
        self.c1, self.c2, self.lam, self.chi_max = c1, c2, lam, chi_max
        self.reset()

    def reset(self) -> None:
        self.chi = 0.0

    def __call__(self, e: float, ed: float, dt: float) -> float:
        c1, c2, lam = self.c1, self.c2, self.lam
        e1 = -e
        e2 = c1 * e1 + lam * self.chi - ed
        u = (1.0 - c1 * c1 + lam) * e1 + (c1 + c2) * e2 - c1 * lam * self.chi
        self.chi = clamp(self.chi + e1 * dt, -self.chi_max, self.chi_max)
        return u


class StChannel:
    """Super-twisting (second-order) SMC on one channel; w the integral of -k2 sign(s)."""

    def __init__(self, lam: float, k1: float, k2: float, w_max: float) -> None:
        self.lam, self.k1, self.k2, self.w_max = lam, k1, k2, w_max
        self.reset()

    def reset(self) -> None:
        self.w = 0.0

    def __call__(self, e: float, ed: float, dt: float) -> float:
        s = ed + self.lam * e
        u = -self.lam * ed - self.k1 * math.sqrt(abs(s)) * _sign(s) + self.w
        self.w = clamp(self.w - self.k2 * _sign(s) * dt, -self.w_max, self.w_max)
        return u


@dataclasses.dataclass(frozen=True)
class CascadeGains(Gains):
    tilt_max_rad: float = math.radians(45.0)
    cmd_filter_rad_s: float = 30.0            # as ab_abftsmc


@dataclasses.dataclass(frozen=True)
class Smc003Gains(CascadeGains):
    lam_pos_1_s: float = 2.0
    k_pos_m_s2: float = 4.0                   # above the 2.9 m/s^2 of a 30 % mass error
    phi_pos_m_s: float = 0.5
    lam_att_1_s: float = 9.0
    k_att_rad_s2: float = 10.0                # above the 0.5 rad/s^2 of case 2 + model error
    phi_att_rad_s: float = 0.5                # boundary layer; 0 = sign(s): see docstring


@dataclasses.dataclass(frozen=True)
class Ibs003Gains(CascadeGains):
    c1_pos_1_s: float = 2.0
    c2_pos_1_s: float = 2.0
    lam_pos_1_s2: float = 1.0
    chi_pos_max_m_s: float = 2.0              # anti-windup bound on the integral (m s)
    c1_att_1_s: float = 9.0
    c2_att_1_s: float = 9.0
    lam_att_1_s2: float = 5.0
    chi_att_max_rad_s: float = 0.5


@dataclasses.dataclass(frozen=True)
class Stsmc003Gains(CascadeGains):
    lam_pos_1_s: float = 2.0
    k1_pos: float = 3.0                       # m/s^2 per (m/s)^(1/2)
    k2_pos_m_s3: float = 2.0
    w_pos_max_m_s2: float = 6.0
    lam_att_1_s: float = 9.0
    k1_att: float = 3.0                       # rad/s^2 per (rad/s)^(1/2)
    k2_att_rad_s3: float = 5.0
    w_att_max_rad_s2: float = 60.0


class Cascade003:
    """Position channels -> (F, phi_d, theta_d) -> attitude channels -> torques (torque mode)."""

    mode = "torque"

    def __init__(self, name: str, model: ModelParams, gains: CascadeGains, k_rot: Vec3,
                 pos: tuple, att: tuple) -> None:
        self.name, self.model, self.gains, self.k_rot = name, model, gains, k_rot
        self.pos, self.att = pos, att
        self.att_ref = AttitudeReference(gains.cmd_filter_rad_s)
        self.reset()

    def reset(self) -> None:
        for ch in (*self.pos, *self.att):
            ch.reset()
        self.att_ref.reset()

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> TorqueCommand:
        est, ref, dt = clean_estimate(est), clean_reference(ref), dt_or(dt_s)
        m, g = self.model, self.gains
        a = tuple(ref.acc_ned_m_s2[i]
                  + self.pos[i](est.pos_ned_m[i] - ref.pos_ned_m[i],
                                est.vel_ned_m_s[i] - ref.vel_ned_m_s[i], dt)
                  + m.drag_lin_n_s_m[i] / m.mass_kg * est.vel_ned_m_s[i] for i in range(3))
        a_up = max(G_M_S2 - a[2], 0.1 * G_M_S2)           # keep the thrust upward, as ab_position
        thrust = clamp(m.mass_kg * math.sqrt(a[0] ** 2 + a[1] ** 2 + a_up ** 2), 0.0,
                       m.max_total_thrust_n)
        phi_d, theta_d = desired_tilt((a[0], a[1], G_M_S2 - a_up), ref.yaw_rad, g.tilt_max_rad)
        ang_d, rate_d, acc_d = self.att_ref.update(phi_d, theta_d, ref, dt)
        e, ed, rates = attitude_errors(est, ang_d, rate_d)
        acc = tuple(acc_d[i] + self.att[i](e[i], ed[i], dt) for i in range(3))
        f = rigid_body_terms(m.inertia_kg_m2, self.k_rot, rates)
        return TorqueCommand(thrust, torque_of(m.inertia_kg_m2, f, acc,  # type: ignore[arg-type]
                                               m.max_torque_frd_nm))


def smc_003(model_airframe: Any, **gains: Any) -> Cascade003:
    g = Smc003Gains.build(**gains)
    pos = tuple(SmcChannel(g.lam_pos_1_s, g.k_pos_m_s2, g.phi_pos_m_s) for _ in range(3))
    att = tuple(SmcChannel(g.lam_att_1_s, g.k_att_rad_s2, g.phi_att_rad_s) for _ in range(3))
    return Cascade003("smc_003", ModelParams.of(model_airframe), g, rot_drag_of(model_airframe),
                      pos, att)


def ibs_003(model_airframe: Any, **gains: Any) -> Cascade003:
    g = Ibs003Gains.build(**gains)
    pos = tuple(IbChannel(g.c1_pos_1_s, g.c2_pos_1_s, g.lam_pos_1_s2, g.chi_pos_max_m_s)
                for _ in range(3))
    att = tuple(IbChannel(g.c1_att_1_s, g.c2_att_1_s, g.lam_att_1_s2, g.chi_att_max_rad_s)
                for _ in range(3))
    return Cascade003("ibs_003", ModelParams.of(model_airframe), g, rot_drag_of(model_airframe),
                      pos, att)


def stsmc_003(model_airframe: Any, **gains: Any) -> Cascade003:
    g = Stsmc003Gains.build(**gains)
    pos = tuple(StChannel(g.lam_pos_1_s, g.k1_pos, g.k2_pos_m_s3, g.w_pos_max_m_s2)
                for _ in range(3))
    att = tuple(StChannel(g.lam_att_1_s, g.k1_att, g.k2_att_rad_s3, g.w_att_max_rad_s2)
                for _ in range(3))
    return Cascade003("stsmc_003", ModelParams.of(model_airframe), g,
                      rot_drag_of(model_airframe), pos, att)


LAWS = (Law("smc_003", 14, smc_003), Law("ibs_003", 5, ibs_003),
        Law("stsmc_003", 17, stsmc_003))
__all__ = ["Cascade003", "SmcChannel", "IbChannel", "StChannel", "Smc003Gains", "Ibs003Gains",
           "Stsmc003Gains", "smc_003", "ibs_003", "stsmc_003"]
