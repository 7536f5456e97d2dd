"""smc and smc_torque: sliding-mode control with a power-rate reaching law (seed 000 sec. 3.1).

Source: 000_5314f29cf5a23bf2.txt, sec. 3.1 (sliding surface, reaching law, sat, u_z), sec. 2
(translational and rotational dynamics), sec. 5 (phi_d, theta_d from the desired accelerations).
Per channel, with e = y_d - y:

    s = e_dot + lambda e                                   (sec. 3.1, sliding surface)
    s_dot = -eta |s|^alpha sat(s / Phi)                    (sec. 3.1, power-rate reaching law)
    y_dd_cmd = y_dd_d + lambda e_dot + eta |s|^alpha sat(s / Phi)   (solving s_dot for y_dd)
    u_z = m (g + z_dd_cmd) / (cos phi cos theta)           (sec. 3.1, z up; d_z unknown -> 0)
    u_phi = I_x phi_dd_cmd - (I_y - I_z) theta_dot psi_dot (sec. 2, rotational dynamics; same
    u_theta, u_psi likewise                                  form in FRD, frames.py)

Reconstruction notes:
- Sign: 000 prints u_z = m/(c c)[z_dd_d + lambda e_dot + g + d_z/m - eta |s|^alpha sat(s/Phi)].
  With e = y_d - y, s_dot = y_dd_d - y_dd + lambda e_dot, so the reaching law needs
  +eta |s|^alpha sat(s/Phi) in y_dd_cmd; the printed minus sign would make V_dot > 0. We use +.
- The disturbance terms d/m, d/I are unknown ("unknown but bounded") and set to 0: the reaching
  term (and in sm_ailc the learned feed-forward) has to absorb them.
- z up -> NED (frames.py): z_dd_up = -a_down, so u_z = m (g - a_cmd_down) / (cos phi cos theta).
- x and y (sec. 5): the translational channels give a desired acceleration; phi_d, theta_d are
  the exact ZYX angles of the thrust direction m (a_cmd - g e3) at heading psi_d (000's formula
  phi_d = (x_dd sin psi - y_dd cos psi) / g, theta_d = (x_dd cos psi + y_dd sin psi) / g is its
  first-order approximation, z up). phi_d_dot, phi_d_dd, theta_d_dot, theta_d_dd use that
  approximation applied to the reference jerk and snap (feedback parts not differentiated).
- Euler-angle errors and rates (ZYX); yaw error wrapped to [-pi, pi).

Integral surface and constant-rate reaching term (ours, not in 000 sec. 3.1; both 0 gives
000's law exactly, e.g. with ``PAPER_GAINS``):

    s = e_dot + lambda e + lambda_I int e dt               (integral sliding surface)
    s_dot = -(eps + eta |s|^alpha) sat(s / Phi)            (constant + power-rate reaching law)
    y_dd_cmd = y_dd_d + lambda e_dot + lambda_I e + (eps + eta |s|^alpha) sat(s / Phi)

On s = 0 the error obeys e_dd + lambda e_dot + lambda_I e = 0; a constant disturbance is taken
up by the integral (s settles at the s* whose reaching term cancels it, with e = 0) instead of
by a steady error: 000's law leaves e = s / lambda with (eta |s|^alpha / Phi) s = d, 0.4 m of
altitude offset under 000's mean d_z = 1 N on seed000. eps (Gao and Hung 1993's constant-rate
term, inside sat so it is bounded by eps) gives the boundary layer a stiffness eps / Phi where
eta |s|^alpha vanishes. Anti-windup: conditional integration (only while |e_dot + lambda e| <=
Phi and the thrust is not clamped) and |lambda_I int e| <= int_max_m_s. Per axis (NED x, y,
z): the integral only on z by default, since 000's force disturbance is vertical and the x, y
loops are limited by the attitude loop (an x, y integral adds step overshoot: 1.07 m on a 1 m
step with lambda_I 1).

Modes: ``smc`` (attitude mode): a_cmd -> thrust u_z + q_sp (the plant's cascade tracks the
attitude). ``smc_torque`` (torque mode): the whole cascade as 000 writes it -> (u_z, u_phi,
u_theta, u_psi). Gains: 000 sec. 5 lists lambda 2, eta 5, alpha 0.5, Phi 0.1 for all channels
(``PAPER_GAINS``). Inside the boundary layer the reaching term acts as a gain
eta |s|^alpha / Phi on s, ~16 1/s at |s| = Phi = 0.1: too fast for seed000's attitude loop
(a 1 m step then oscillates and the saturated mixer sheds thrust, 1.3 m altitude loss).
Defaults, chosen on seed000_lemniscate_feasible (docs/controllers/smc.md): position lambda 3,
eta 2, Phi 0.5 m/s, lambda_I (0, 0, 4) 1/s^2, eps (1, 1, 0) m/s^2; attitude lambda 5, eta 15,
Phi 1 rad/s, no integral (000 gives no separate attitude values). ``SMC_V1_GAINS``: the
previous defaults (lambda 2, eta 3, Phi 1, no integral).

Torque mode (ours; both 1 is 000's form, as in ``PAPER_GAINS``): ``ff_rate_att`` weights the
desired tilt rates phi_d_dot, theta_d_dot in e_dot (and so in s), ``k_yaw_att`` the yaw
channel's feedback (lambda e_dot + lambda_I e + reaching; the feed-forwards stay whole).
``TORQUE_GAINS`` (smc_torque's defaults, chosen at 250 Hz): lambda_att 8, eta_att 20, half the
rate feed-forward, yaw weight 0.2 ~ seed000's yaw / roll angular authority (2.0 / 11.6
rad/s^2: at weight 1 the yaw demand saturates the mixer, which then sheds collective thrust).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .base import (G_M_S2, AttitudeCommand, Gains, Law, ModelParams, ReferenceSample, Vec3,
                   TorqueCommand, VehicleEstimate, clamp, clean_estimate, clean_reference,
                   dt_or, sat)
from mavcore.model.control_math import thrust_vector_attitude
from mavcore.model.rotation import euler_rates, q_from_euler, q_to_euler

POS_CHANNELS = ("x", "y", "z")
ATT_CHANNELS = ("phi", "theta", "psi")


@dataclasses.dataclass(frozen=True)
class SmcGains(Gains):
    lambda_pos_1_s: float = 3.0        # chosen (000 sec. 5: 2)
    eta_pos: float = 2.0               # m/s^2 per (m/s)^alpha; chosen (000: 5)
    phi_pos_m_s: float = 0.5           # boundary layer of s (m/s); chosen (000: 0.1)
    lambda_att_1_s: float = 5.0        # chosen (see module docstring)
    eta_att: float = 15.0              # rad/s^2 per (rad/s)^alpha; chosen
    phi_att_rad_s: float = 1.0         # rad/s; chosen (000: 0.1)
    alpha: float = 0.5                 # 000 sec. 5, 0 < alpha < 1
    tilt_max_rad: float = math.radians(45.0)
    # Ours, not in 000 sec. 3.1 (0 = 000's law; see the module docstring, "Integral surface"):
    lambda_i_pos_1_s2: Vec3 = (0.0, 0.0, 4.0)  # integral weight of the position surface,
    eps_pos_m_s2: Vec3 = (1.0, 1.0, 0.0)       # constant-rate reaching term; NED x, y, z
    lambda_i_att_1_s2: float = 0.0     # the same for the attitude surface (1/s^2) ...
    eps_att_rad_s2: float = 0.0        # ... and reaching law (rad/s^2), torque mode
    int_max_m_s: float = 1.0           # anti-windup: |lambda_i * integral| (m/s, rad/s) at most
    # Torque mode only (1 = 000's form; smc_torque's defaults differ, see TORQUE_GAINS):
    ff_rate_att: float = 1.0           # weight of phi_d_dot, theta_d_dot from the jerk in e_dot
    k_yaw_att: float = 1.0             # weight of the yaw channel's feedback (lambda e_dot + ...)


PAPER_GAINS = {"lambda_pos_1_s": 2.0, "eta_pos": 5.0, "phi_pos_m_s": 0.1, "lambda_att_1_s": 2.0,
               "eta_att": 5.0, "phi_att_rad_s": 0.1, "alpha": 0.5,     # 000 sec. 5
               "lambda_i_pos_1_s2": (0.0,) * 3, "eps_pos_m_s2": (0.0,) * 3,  # 000's surface and
               "lambda_i_att_1_s2": 0.0, "eps_att_rad_s2": 0.0,         # reaching law exactly
               "ff_rate_att": 1.0, "k_yaw_att": 1.0}                   # 000's attitude loop
# The defaults before the integral surface (000's surface and reaching law, our lambda, eta, Phi).
SMC_V1_GAINS = {"lambda_pos_1_s": 2.0, "eta_pos": 3.0, "phi_pos_m_s": 1.0,
                "lambda_i_pos_1_s2": (0.0,) * 3, "eps_pos_m_s2": (0.0,) * 3}
# Torque-mode defaults (smc_torque, sm_ailc_torque; docs/controllers/smc.md, "Torque mode"):
# the attitude-mode position set (integral surface) and a stiffer attitude SMC with half of
# 000's tilt-rate feed-forward and the yaw feedback weighted by ~the yaw/roll authority ratio
# (2.0 / 11.6 rad/s^2 on seed000: at full weight yaw saturates 30 % of the time and the mixer
# sheds collective thrust for it). Chosen on seed000_lemniscate_feasible (000's x~(0) = 0,
# offboard at 250 Hz) under the constraint that calm air and the 1 m step still fly well.
TORQUE_GAINS = {"lambda_att_1_s": 8.0, "eta_att": 20.0, "phi_att_rad_s": 1.0,
                "ff_rate_att": 0.5, "k_yaw_att": 0.2}
# Lower k = 0 error in the disturbed feasible scenario (no tilt-rate feed-forward, stiffer),
# but it lags in calm air from a level start (0.56 m at 250 Hz against 0.13 m): not a default.
DISTURBED_TORQUE_GAINS = {**TORQUE_GAINS, "lambda_att_1_s": 10.0, "eta_att": 40.0,
                          "ff_rate_att": 0.0}


def reaching(s: float, eta: float, alpha: float, phi: float, eps: float = 0.0) -> float:
    """(eps + eta |s|^alpha) sat(s / Phi): 000 sec. 3.1's power-rate term (eps = 0) plus a
    constant-rate term eps (ours; Gao and Hung 1993), a stiffness eps / Phi inside the boundary
    layer where |s|^alpha vanishes, bounded by eps outside it."""
    return (eps + eta * abs(s) ** alpha) * sat(s / phi)


def wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Smc:
    """000 sec. 3.1 sliding-mode law; ``feedforward``/``observe`` are the learning hooks."""

    name = "smc"
    mode = "attitude"

    def __init__(self, model: ModelParams, gains: SmcGains) -> None:
        self.model, self.gains = model, gains
        self.reset()

    def reset(self) -> None:
        self.last_surface = (0.0,) * 6
        self.integral = [0.0] * 6        # int e dt per channel (m s, rad s), anti-windup bounded
        self._thrust_clamped = False     # the last thrust command was at a limit

    def _integrate(self, c: int, e: float, s_pd: float, phi: float, lam_i: float,
                   dt_s: float) -> float:
        """lambda_i * int e dt of channel c after this step (m/s or rad/s). Anti-windup
        (conditional integration): integrates only near the surface (|e_dot + lambda e| <= Phi)
        and while the thrust is not clamped; bounded by int_max_m_s."""
        if lam_i == 0.0:
            return 0.0
        if not self._thrust_clamped and abs(s_pd) <= phi:
            lim = self.gains.int_max_m_s / lam_i
            self.integral[c] = clamp(self.integral[c] + e * dt_s, -lim, lim)
        return lam_i * self.integral[c]

    # hooks (sm_ailc adds the learned u_ILC here, per channel, in acceleration units)
    def feedforward(self, t_s: float) -> tuple[float, ...]:
        return (0.0,) * 6

    def observe(self, t_s: float, e: tuple[float, ...], e_dot: tuple[float, ...]) -> None:
        pass

    def _accel(self, est: VehicleEstimate, ref: ReferenceSample, ff: tuple[float, ...],
               dt_s: float):
        g = self.gains
        lam, phi, eta, alpha = g.lambda_pos_1_s, g.phi_pos_m_s, g.eta_pos, g.alpha
        lam_i, eps = g.lambda_i_pos_1_s2, g.eps_pos_m_s2
        rp, rv, ra = ref.pos_ned_m, ref.vel_ned_m_s, ref.acc_ned_m_s2
        p, v = est.pos_ned_m, est.vel_ned_m_s
        e, ed, s, a = [], [], [], []   # one pass per axis (this runs every tick: no genexprs)
        for i in range(3):
            ei, edi = rp[i] - p[i], rv[i] - v[i]
            s_pd = edi + lam * ei
            si = s_pd + self._integrate(i, ei, s_pd, phi, lam_i[i], dt_s)
            e.append(ei)
            ed.append(edi)
            s.append(si)
            a.append(ra[i] + lam * edi + lam_i[i] * ei + reaching(si, eta, alpha, phi, eps[i])
                     + ff[i])
        return tuple(e), tuple(ed), tuple(s), tuple(a)

    def _thrust(self, a_down: float, phi: float, theta: float) -> float:
        """u_z = m (g - a_down) / (cos phi cos theta), cos kept above cos(tilt_max)."""
        c = max(math.cos(phi) * math.cos(theta), math.cos(self.gains.tilt_max_rad))
        raw = self.model.mass_kg * (G_M_S2 - a_down) / c
        out = clamp(raw, 0.0, self.model.max_total_thrust_n)
        self._thrust_clamped = out != raw
        return out

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> AttitudeCommand:
        est, ref = clean_estimate(est), clean_reference(ref)
        ff = self.feedforward(est.t_s)
        e, ed, s, a = self._accel(est, ref, ff, dt_or(dt_s))
        self.last_surface = s + (0.0, 0.0, 0.0)
        self.observe(est.t_s, e + (0.0, 0.0, 0.0), ed + (0.0, 0.0, 0.0))
        phi, theta, _ = q_to_euler(est.q_wxyz)
        m = self.model.mass_kg
        q_sp = thrust_vector_attitude((m * a[0], m * a[1], m * (a[2] - G_M_S2)), ref.yaw_rad,
                                      self.gains.tilt_max_rad)
        return AttitudeCommand(self._thrust(a[2], phi, theta), q_sp, ref.yaw_rate_rad_s)


def desired_tilt(a_ned: tuple[float, ...], yaw: float, tilt_max: float) -> tuple[float, float]:
    """Exact ZYX (phi_d, theta_d) of the thrust direction for acceleration a_ned at heading yaw."""
    q = thrust_vector_attitude((a_ned[0], a_ned[1], a_ned[2] - G_M_S2), yaw, tilt_max)
    phi, theta, _ = q_to_euler(q)
    return phi, theta


class SmcTorque(Smc):
    """000's full cascade: translational SMC -> (phi_d, theta_d), attitude SMC -> torques."""

    name = "smc_torque"
    mode = "torque"

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> TorqueCommand:
        est, ref = clean_estimate(est), clean_reference(ref)
        g, m, J = self.gains, self.model, self.model.inertia_kg_m2
        ff = self.feedforward(est.t_s)
        e, ed, s, a = self._accel(est, ref, ff, dt_or(dt_s))
        phi_d, theta_d = desired_tilt(a, ref.yaw_rad, g.tilt_max_rad)
        # First-order (000 sec. 5) derivatives of the desired tilt from the reference's jerk and
        # snap, in the heading frame: phi_d ~ a_right / g, theta_d ~ -a_forward / g (NED).
        cy, sy = math.cos(ref.yaw_rad), math.sin(ref.yaw_rad)
        jr = -sy * ref.jerk_ned_m_s3[0] + cy * ref.jerk_ned_m_s3[1]
        jf = cy * ref.jerk_ned_m_s3[0] + sy * ref.jerk_ned_m_s3[1]
        sr = -sy * ref.snap_ned_m_s4[0] + cy * ref.snap_ned_m_s4[1]
        sf = cy * ref.snap_ned_m_s4[0] + sy * ref.snap_ned_m_s4[1]
        ang_d = (phi_d, theta_d, ref.yaw_rad)
        k_ff = g.ff_rate_att   # 0: damp towards zero tilt rate (see TORQUE_GAINS)
        rate_d = (k_ff * jr / G_M_S2, -k_ff * jf / G_M_S2, ref.yaw_rate_rad_s)
        acc_d = (sr / G_M_S2, -sf / G_M_S2, ref.yaw_acc_rad_s2)
        ang = q_to_euler(est.q_wxyz)
        rates = euler_rates(ang[0], ang[1], est.omega_frd_rad_s)
        ea = (ang_d[0] - ang[0], ang_d[1] - ang[1], wrap_pi(ang_d[2] - ang[2]))
        eda = tuple(rate_d[i] - rates[i] for i in range(3))
        sa_pd = tuple(eda[i] + g.lambda_att_1_s * ea[i] for i in range(3))
        sa = tuple(sa_pd[i] + self._integrate(3 + i, ea[i], sa_pd[i], g.phi_att_rad_s,
                                              g.lambda_i_att_1_s2, dt_or(dt_s))
                   for i in range(3))
        self.last_surface = s + sa
        self.observe(est.t_s, e + ea, ed + eda)
        w = (1.0, 1.0, g.k_yaw_att)
        dd = tuple(acc_d[i] + w[i] * (g.lambda_att_1_s * eda[i] + g.lambda_i_att_1_s2 * ea[i]
                   + reaching(sa[i], g.eta_att, g.alpha, g.phi_att_rad_s, g.eps_att_rad_s2))
                   + ff[3 + i] for i in range(3))
        p, q, r = rates
        tau = (J[0] * dd[0] - (J[1] - J[2]) * q * r,
               J[1] * dd[1] - (J[2] - J[0]) * p * r,
               J[2] * dd[2] - (J[0] - J[1]) * p * q)
        return TorqueCommand(self._thrust(a[2], ang[0], ang[1]), tau)


def smc(model_airframe: Any, **gains: Any) -> Smc:
    return Smc(ModelParams.of(model_airframe), SmcGains.build(**gains))


def smc_torque(model_airframe: Any, **gains: Any) -> SmcTorque:
    """Torque-mode defaults: TORQUE_GAINS over SmcGains (docs/controllers/smc.md); 000's own
    form with PAPER_GAINS."""
    return SmcTorque(ModelParams.of(model_airframe), SmcGains.build(**{**TORQUE_GAINS, **gains}))


LAWS = (Law("smc", 13, smc), Law("smc_torque", 15, smc_torque))
__all__ = ["Smc", "SmcTorque", "SmcGains", "TORQUE_GAINS", "DISTURBED_TORQUE_GAINS", "PAPER_GAINS", "reaching", "desired_tilt", "wrap_pi",
           "POS_CHANNELS", "ATT_CHANNELS", "q_from_euler"]
