"""ab_abftsmc: 003's complete cascade, adaptive backstepping position loop (ab_position, eqs.
15-26, 33) + adaptive backstepping fast terminal sliding-mode attitude loop (eqs. 34-50).

Source: 003_9f1fad7e7b3396e8.txt, sec. 3.2, eqs. (34)-(50); model eq. (13); Remark 1 (eq. 41),
Remark 2 (tanh); gains Table 3. The outer loop is ``ab_position.AbPosition`` itself (imported):
its (F_f, phi_d, theta_d) are read back from its AttitudeCommand (q_sp built from eq. 33's angles
and the reference yaw), psi_d is the reference yaw (003 Table 2). Per attitude axis
(i = phi, theta, psi; x1, x3, x5 the angles, x2, x4, x6 their rates):

    e_i  = x_i - x_id                                            (34)
    s_i  = e_i_dot + alpha_i e_i + beta_i Gamma(e_i)             (39), (41)
    tau_i = (1/b_i) (-f_i + x_id_dd - alpha_i (s_i - c_i e_i)
                     - beta_i Gamma'(e_i) e_i_dot - k_hat_i tanh(s_i / eps))   (47)-(49)
    k_hat_i_dot = gamma_i |s_i|                                  (50), projected onto [0, k_max]
    f_phi = a1 x4 x6 + a2 x4 + a3 x2^2, f_theta = a4 x2 x6 + a5 x2 + a6 x4^2,
    f_psi = a7 x2 x4 + a8 x6^2; b1 = d / Ixx, b2 = d / Iyy, b3 = 1 / Izz          (13)

Reconstruction notes (what the text shows -> what we use, why):
- (34)-(38): legible. The virtual control (38) x2d = s - c e + x1d_dot is what puts
  "s - c e" in place of e_dot into (45)-(49).
- (39): "s = e_dot + alpha e + beta e^(p/q)", 0 < p/q < 1. e^(p/q) of a negative e is read as
  sig(e)^(p/q) = sign(e) |e|^(p/q) (p, q of Table 3 are not odd integers).
- (40), (45), (47), (49), (52): every "(p/q) beta e^(p/q - 1)" term is printed without a factor
  e_dot (the dot glyph of a stacked superscript is lost; dimensionally the term must be a rate
  times a rate): we use the chain rule of (39), beta Gamma'(e) e_dot, with the measured e_dot.
- (47), (49): that term is printed with "+"; the equivalent control cancels the surface's own
  derivative terms, which carry "+" in (40), so it must enter with "-" (with "+" the term is
  positive feedback that grows without bound as e -> 0). We use "-".
- (47), (49): "- alpha (s - c e)" is legible in (47), (49) and (52) and kept literally (not
  alpha e_dot): then s_dot = -alpha((alpha - c) e + beta Gamma(e)) - k_hat tanh(s/eps) + d,
  i.e. e_dd + alpha e_dot + alpha (alpha - c) e ~ 0 near the origin: with Table 3 (alpha 9.34,
  c 0.0527) a 9.3 rad/s, zeta 0.5 loop that the adaptive switching term stiffens.
- (53): the proof keeps "+ s e" on one line and drops it on the next (a slip: no "-e" in (49)
  cancels it). We implement (49) as printed, without an added -e term.
- (41)-(42) (Remark 1, after [72]): Gamma(e) = sig(e)^(p/q) if s_bar = 0 or |e| > mu, and,
  printed, "e_i" if s_bar != 0 and |e| <= mu (s_bar the unmodified surface). Read literally
  Gamma jumps at |e| = mu (mu^(p/q) vs mu); we use mu^(p/q - 1) e inside, the linear branch
  through the same end point (continuous, slope bounded by mu^(p/q - 1)). The s_bar = 0 case
  is of measure zero and dropped. mu is not given: ``mu_rad`` 0.01 (chosen).
- (48), Remark 2: sign(s) replaced by tanh(.): the argument's scale is not given; tanh(s/eps),
  ``tanh_width_rad_s`` eps (chosen; eps = 1 is the literal tanh(s)).
- (50): "k_hat_phi_dot = gamma_phi |s_phi|" legible (the text repeats k_phi for psi: a typo).
  It can only grow; k_hat is projected onto [0, ``k_hat_max_rad_s2``] (not in 003) and
  k_hat(0) is not given (``k_hat0_rad_s2``, chosen 0).
- (13): our input is torque (N m), so b_i = 1/I_i (003's b1 = d/Ixx takes a force difference).
  a1 = (Iyy - Izz)/Ixx, a4 = (Izz - Ixx)/Iyy, a7 = (Ixx - Iyy)/Izz (gyroscopic); a2, a5 =
  -/+ Jr Omega_r / I (rotor gyroscopic): Omega_r needs rotor speeds, which the estimate does not
  carry -> 0; a3, a6, a8 = -k_a/I with x^2 (eq. 10, printed without a sign): the plant models
  this friction as linear in the rate (drag_rot_nm_s_rad), so the law uses -k_a x / I with the
  model airframe's coefficient.
- Desired-angle derivatives x_id_dot, x_id_dd: 003 does not say how phi_d, theta_d (outputs of
  the position loop) are differentiated. A second-order command filter (``CommandFilter``,
  natural frequency ``cmd_filter_rad_s``, chosen) supplies phi_d, its rate and acceleration.
  psi_d and its derivatives come from the reference.
- Frames: the attitude loop runs on ZYX Euler angles NED/FRD (frames.py: the axis equations
  keep their form); eq. 33's z-up angles are converted in ab_position. Torques are clamped to
  the model's authority (max_torque_frd_nm).

Table 3 (read as in ab_position): c 0.0527, beta 0.2146, alpha 9.3414, p 2.4429, q 4.3864,
gamma_att 17.4513, gamma_7,9,11 2.0, c_x1,y1,z1 3.2270.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .ab_position import AbGains, AbPosition
from .base import (Law, ModelParams, ReferenceSample, TorqueCommand, Vec3, VehicleEstimate,
                   clamp, clean_estimate, clean_reference, dt_or)
from mavcore.model.rotation import euler_rates, q_to_euler
from .smc import wrap_pi

V3 = tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class AbftsmcGains(AbGains):
    # position loop (AbGains fields): Table 3's c_x1 on seed003; c_hat(0), its bound: chosen
    c1_1_s: V3 = (3.227, 3.227, 3.227)                  # Table 3
    c_hat0_1_s: V3 = (1.0, 1.0, 1.0)                    # not in 003
    c_hat_max_1_s: float = 10.0                         # not in 003 (projection)
    # attitude loop (phi, theta, psi), Table 3
    c_att_1_s: V3 = (0.0527, 0.0527, 0.0527)
    beta_att: V3 = (0.2146, 0.2146, 0.2146)             # rad^(1 - p/q) / s
    alpha_att_1_s: V3 = (9.3414, 9.3414, 9.3414)
    p_att: V3 = (2.4429, 2.4429, 2.4429)
    q_att: V3 = (4.3864, 4.3864, 4.3864)
    gamma_att: V3 = (17.4513, 17.4513, 17.4513)         # (rad/s^2) per (rad/s) per s
    k_hat0_rad_s2: V3 = (0.0, 0.0, 0.0)                 # not in 003
    k_hat_max_rad_s2: float = 40.0                      # not in 003 (projection)
    mu_rad: float = 0.01                                # eq. 41 threshold, not in 003
    tanh_width_rad_s: float = 1.0                       # Remark 2: tanh(s), literal
    cmd_filter_rad_s: float = 30.0                      # phi_d, theta_d derivatives, chosen


TABLE3_ATT = {"c_att_1_s": (0.0527,) * 3, "beta_att": (0.2146,) * 3,
              "alpha_att_1_s": (9.3414,) * 3, "p_att": (2.4429,) * 3, "q_att": (4.3864,) * 3,
              "gamma_att": (17.4513,) * 3}


def sig(e: float, r: float) -> float:
    """sign(e) |e|^r (the odd power of eq. 39 for real r)."""
    return math.copysign(abs(e) ** r, e)


def gamma_fts(e: float, r: float, mu: float) -> tuple[float, float]:
    """Gamma(e) of eq. 41 and dGamma/de: sig(e)^r for |e| > mu, mu^(r-1) e inside (see notes)."""
    if abs(e) > mu:
        return sig(e, r), r * abs(e) ** (r - 1.0)
    k = mu ** (r - 1.0)
    return k * e, k


class CommandFilter:
    """Critically damped second-order filter x_dd = w^2 (u - x) - 2 w x_dot (per axis), giving a
    smooth command and its first two derivatives; starts at the first input, at rest."""

    def __init__(self, w_rad_s: float, n: int = 2) -> None:
        self.w, self.n = w_rad_s, n
        self.reset()

    def reset(self) -> None:
        self.x: list[float] | None = None
        self.v = [0.0] * self.n

    def update(self, u: tuple[float, ...], dt: float) -> tuple[tuple[float, ...], ...]:
        """(x, x_dot, x_dd) after one step of dt (s); sub-stepped so w dt stays <= 0.2."""
        if self.x is None:
            self.x = list(u)
        w = self.w
        steps = max(1, math.ceil(w * dt / 0.2))
        h = dt / steps
        a = [0.0] * self.n
        for _ in range(steps):
            for i in range(self.n):   # semi-implicit Euler
                a[i] = w * w * (u[i] - self.x[i]) - 2.0 * w * self.v[i]
                self.v[i] += h * a[i]
                self.x[i] += h * self.v[i]
        return tuple(self.x), tuple(self.v), tuple(a)


def rigid_body_terms(J: Vec3, k_rot: Vec3, rates: Vec3) -> V3:
    """f_i of eq. 13 (rad/s^2) from Euler rates (rad/s): gyroscopic coupling and linear
    rotational friction (rotor gyroscopic term 0: rotor speeds unknown)."""
    p, q, r = rates
    return ((J[1] - J[2]) / J[0] * q * r - k_rot[0] / J[0] * p,
            (J[2] - J[0]) / J[1] * p * r - k_rot[1] / J[1] * q,
            (J[0] - J[1]) / J[2] * p * q - k_rot[2] / J[2] * r)


def torque_of(J: Vec3, f: V3, acc_cmd: V3, tau_max: Vec3) -> V3:
    """tau_i = I_i (acc_cmd_i - f_i) clamped to +-tau_max_i (N m, FRD)."""
    return tuple(clamp(J[i] * (acc_cmd[i] - f[i]), -tau_max[i], tau_max[i])
                 for i in range(3))  # type: ignore[return-value]


class AttitudeReference:
    """phi_d, theta_d (from the outer loop's attitude setpoint) through a CommandFilter, psi_d
    from the reference: angles, rates and accelerations (rad, rad/s, rad/s^2; ZYX NED)."""

    def __init__(self, w_rad_s: float) -> None:
        self.filter = CommandFilter(w_rad_s)

    def reset(self) -> None:
        self.filter.reset()

    def update(self, phi_d: float, theta_d: float, ref: ReferenceSample, dt: float):
        x, v, a = self.filter.update((phi_d, theta_d), dt)
        return ((x[0], x[1], ref.yaw_rad), (v[0], v[1], ref.yaw_rate_rad_s),
                (a[0], a[1], ref.yaw_acc_rad_s2))


def attitude_errors(est: VehicleEstimate, ang_d: V3, rate_d: V3):
    """e = x - x_d (eq. 34, yaw wrapped), e_dot (eq. 35), Euler rates (ZYX, NED/FRD)."""
    ang = q_to_euler(est.q_wxyz)
    rates = euler_rates(ang[0], ang[1], est.omega_frd_rad_s)
    e = (ang[0] - ang_d[0], ang[1] - ang_d[1], wrap_pi(ang[2] - ang_d[2]))
    ed = tuple(rates[i] - rate_d[i] for i in range(3))
    return e, ed, rates


class AbAbftsmc:
    """003's AB-ABFTSMC cascade in torque mode; ``k_hat`` (rad/s^2) and ``position.c_hat`` are
    the adaptive estimates, ``last_surface`` the attitude surfaces s_i (rad/s)."""

    name = "ab_abftsmc"
    mode = "torque"

    def __init__(self, model: ModelParams, gains: AbftsmcGains, k_rot: Vec3) -> None:
        self.model, self.gains, self.k_rot = model, gains, k_rot
        pos_fields = {f.name for f in dataclasses.fields(AbGains)}
        self.position = AbPosition(model, AbGains(**{n: getattr(gains, n) for n in pos_fields}))
        self.att_ref = AttitudeReference(gains.cmd_filter_rad_s)
        self.reset()

    def reset(self) -> None:
        self.position.reset()
        self.att_ref.reset()
        self.k_hat = list(self.gains.k_hat0_rad_s2)
        self.last_surface: V3 = (0.0, 0.0, 0.0)

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> TorqueCommand:
        est, ref, dt = clean_estimate(est), clean_reference(ref), dt_or(dt_s)
        g, m = self.gains, self.model
        outer = self.position.update(est, ref, dt)               # eqs. 15-26, 33
        phi_d, theta_d, _ = q_to_euler(outer.q_sp_wxyz)
        ang_d, rate_d, acc_d = self.att_ref.update(phi_d, theta_d, ref, dt)
        e, ed, rates = attitude_errors(est, ang_d, rate_d)       # (34), (35)
        f = rigid_body_terms(m.inertia_kg_m2, self.k_rot, rates)
        acc, s_all = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for i in range(3):
            r = g.p_att[i] / g.q_att[i]
            gam, dgam = gamma_fts(e[i], r, g.mu_rad)
            s = ed[i] + g.alpha_att_1_s[i] * e[i] + g.beta_att[i] * gam          # (39), (41)
            acc[i] = (acc_d[i] - g.alpha_att_1_s[i] * (s - g.c_att_1_s[i] * e[i])
                      - g.beta_att[i] * dgam * ed[i]
                      - self.k_hat[i] * math.tanh(s / g.tanh_width_rad_s))       # (49)
            self.k_hat[i] = clamp(self.k_hat[i] + g.gamma_att[i] * abs(s) * dt, 0.0,
                                  g.k_hat_max_rad_s2)                            # (50)
            s_all[i] = s
        self.last_surface = tuple(s_all)  # type: ignore[assignment]
        tau = torque_of(m.inertia_kg_m2, f, tuple(acc), m.max_torque_frd_nm)  # type: ignore
        return TorqueCommand(outer.thrust_n, tau)


def rot_drag_of(model_airframe: Any) -> Vec3:
    """The model airframe's linear rotational friction (N m s/rad), 0 if it has none."""
    return tuple(getattr(model_airframe, "drag_rot_nm_s_rad", (0.0, 0.0, 0.0)))  # type: ignore


def ab_abftsmc(model_airframe: Any, **gains: Any) -> AbAbftsmc:
    return AbAbftsmc(ModelParams.of(model_airframe), AbftsmcGains.build(**gains),
                     rot_drag_of(model_airframe))


LAWS = (Law("ab_abftsmc", 0, ab_abftsmc),)
__all__ = ["AbAbftsmc", "AbftsmcGains", "TABLE3_ATT", "CommandFilter", "AttitudeReference",
           "attitude_errors", "rigid_body_terms", "torque_of", "gamma_fts", "sig", "rot_drag_of"]
