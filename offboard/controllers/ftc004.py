"""ftc_004, ftc_004_att, ftc_ilc_004: seed 004's fixed-time controller for a quadrotor carrying
a cable-suspended payload (FTDO + BLF funnel + fixed-time non-singular terminal sliding mode).

Source: 004_cf4a66b9fcae3b79.txt: the payload error dynamics e_p_dot = e_v,
e_v_dot = f(x) + g(x) u_p + Delta_v ("dynamics"); the FTDO (ftdo.py); the funnel and BLF
(funnel.py); the sliding surface s_p = xi_dot + H(xi), h(xi) = lambda1 phi(xi) +
lambda2 sig^(q/p)(xi), 1 < q/p < 2; the control law
u_p = g^-1 [-f - Delta_hat_v - H_dot(xi) - k1 sig^1/2(s_p) - k2 sig^3/2(s_p) - k3 s_p]
("FTNTSMC" paragraph); the swing and attitude subsystems "similar"; the mapping of u_p to
thrust and torques. The cascade (payload -> cable direction -> thrust vector -> attitude) is
payload_cascade.py's, with every reconstruction of the model noted there.

Per loop, with the transformed error xi (payload: funnel.transform of e_p; swing: e_q = r - r_d;
attitude: e_R), written per component:

    h(xi)   = lambda1 phi(xi) + lambda2 sig^(q/p)(xi)
    s       = xi_dot + h(xi)
    s_dot   = -k1 sig^1/2(s) - k2 sig^3/2(s) - k3 s                    (fixed-time reaching)
    payload:  e_ddot_cmd = (-M - h'(xi) xi_dot - reach(s)) / A,  a_cmd = a_d + e_ddot_cmd - d_hat_v
              (xi_ddot = A e_ddot + M, funnel.py: 004's -f - H_dot solved for e_ddot)
    swing:    r_ddot_cmd = r_ddot_d - h'(e_q) e_q_dot - reach(s_q) - d_hat_q
    attitude: W_dot_cmd  = ff - h'(e_R) e_W - reach(s_R) - d_hat_W      (e_R_dot ~ e_W)

with one FTDO per loop (ftdo.py) on the channel x_dot = G + Delta: payload x = v_L,
G = g e3 - (T / m_L) r (the model's tension for the thrust applied in the last period);
swing x = r_dot, G = -(1/(m_Q l)) (I - r r^T) u_Q - |r_dot|^2 r; attitude x = W,
G = J^-1 (tau - W x J W - K_rot W). The payload observer's estimate is 004's Delta_hat_v, in
m/s^2 (times m_L: N, 004's unit for Delta_v).

Reconstructions (004 gives the structure, not these):
- phi, "a saturation-like function to bound the term when xi_i is large": phi(xi) =
  sig^r(xi) with r = ``phi_exp`` (1/2): sublinear, so bounded relative to the linear growth,
  and the finite-time term near zero; inside |xi| <= ``*_mu`` it is the straight line
  mu^(r-1) xi through the same end point (continuous, slope bounded: the non-singular part;
  as abftsmc.gamma_fts). q/p = 7/5 (within 004's 1 < q/p < 2).
- The swing and attitude loops: payload_cascade.py (004 says only "similar").
- The reference is the payload's (position, velocity, acceleration; yaw for the heading).
- Command limits (not in 004): |a_cmd| <= ``a_max_m_s2``, tilt <= ``tilt_max_rad``, thrust
  and torques within the model's authority.

- The reaching law's k1 sig^1/2(s) (infinite slope at s = 0: on the plant's physics it drives
  the pendulum mode, sqrt(g / l) = 3.5 rad/s, instead of damping it) is linear inside
  |s| < ``*_k1_bl`` (k1 s / sqrt(bl), as gamma_fts does for phi): practical fixed time, s
  converges to the layer in fixed time, not to 0; bl = 0 is 004's term.
- Observer channels. Payload: x = v_L, G = g e3 - (T / m_L) r with T the model's tension for
  the thrust commanded over the last period (``thrust_lag_s`` > 0 lags it as the rotors do).
  The estimate is compensated as a force on the payload (payload_cascade.py: m_Q d_hat in u_Q)
  and enters the swing channel's G as (I - r r^T) d_hat / l. In z this channel reads only
  m_L / (m_L + m_Q) of a force along the cable (the rest goes into the tension) plus the error
  of the tension model (the thrust the plant actually produces, which the law does not know);
  measured: -0.04 m/s^2 where the truth is -0.25. ``p_obs_along`` 1 undoes the share
  (d + m_Q / m_L (r . d) r: 4.3x the channel's noise along the cable). ``p_z_channel`` 1 (ftc_004_att's
  choice) estimates z on the total-momentum channel instead, x = (m_Q v_Q,z + m_L v_L,z) / m_L,
  G = (-f b3,z + (m_Q + m_L) g) / m_L: the tension is internal to it, so it reads the whole
  vertical force error (disturbance, drag, thrust error) as a force on the payload, which
  is what the m_Q d_hat compensation expects; with fast gains it oscillates against the
  thrust's lag (+-1.3 m/s^2, ~10 s period), so it has its own, slower gains
  (``p_z_beta1``, ``p_z_beta2``, ``p_z_gamma``: gamma 0.09 against x, y's 1.4).
  Swing and attitude observers: gamma 0 (off) in the tuned sets; the payload observer's
  estimate already enters the swing channel, and in torque mode the attitude observer's
  estimate of the rotors' 30 ms lag is a delayed echo that destabilises the attitude loop.
- The tension and thrust commands keep their vertical parts at any tilt (``t_vertical``,
  ``f_vertical``: payload_cascade.py), in both modes.
- Torque mode's z (issue 13): the payload sagged up to 7 cm in the first second, not from the
  observer (its z estimate has the right sign) but from the attitude loop: its pitch torque
  saturated, and the plant's mixer (airmode off) then cuts the collective, so the thrust the
  law commanded (31 N) was not produced. ``tau_headroom`` 0.2 keeps the torques within the
  rotors' headroom above the collective (payload_cascade.py). The two go together: either
  alone is worse (f_vertical alone z ISE 5.4, tau_headroom alone diverges: the tilt then lags
  and the projected thrust sags); together z ISE 2.6 -> 0.11 x 1e-3 in the harness, the same
  for tau_headroom 0.15 to 0.25, and on two other helices: 2.6 -> 0.11 (radius 1 m, 0.4 rad/s)
  and 19.2 -> 0.10 (0.8 rad/s, climbing 0.2 m/s) (docs/controllers/ftc004.md).

Gains: 004 gives none ("tuned to achieve satisfactory performance"). Tuned on the plant's
payload physics (studies/payload_harness.py: elastic cable, rotors with 30 ms lag, 004's helix
from e_px(0) = 0.25 m with its Delta_v, 100 Hz): hand-set from BSMC's linear slopes inside wide
linear zones (phi linear for |xi| < ``p_mu_m``, slope lambda1 / sqrt(mu)), then a random search
for the least max over axes of ISE / BSMC's ISE with the funnel's excess penalised; attitude
mode its own set (ATT_DEFAULTS). The payload transform is the log type (``p_blf_log`` 1; 0 is
the rational one), continued by its tangent beyond ``p_blf_inside`` kappa; ``torque_frac``
bounds the torques (payload_cascade.py). Results and what is not reached:
docs/controllers/ftc004.md and results-seed004.md.

Modes: ``ftc_004`` torque mode (the whole cascade offboard: TorqueCommand); ``ftc_004_att``
attitude mode (payload and swing loops here, (f, R_d) to the plant's PX4-like cascade: its
attitude loop replaces ours). ``ftc_ilc_004`` (not in 004, ftc_ilc004.py): ftc_004_att with a
learner.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from mavcore.model.payload import PayloadParams

from .abftsmc import gamma_fts
from .base import G_M_S2, Gains, Law, PayloadController
from .ftdo import Ftdo, sig
from .funnel import transform, transform_log
from .payload_cascade import PayloadCascade, _dot, _perp, model_params_of

V3 = tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class FtcGains(Gains):
    """All chosen (004 gives none); the defaults are ftc_004's (torque mode), ftc_004_att and
    ftc_ilc_004 overlay ATT_DEFAULTS; docs/controllers/ftc004.md. Tuned on the plant's payload
    physics (studies/payload_harness.py, 004's helix from e_px(0) = 0.25 m, 100 Hz): a random
    search for the least max over axes of ISE / BSMC's ISE, with the funnel violation
    penalised, from BSMC's linear slopes inside wide linear zones (issue 13)."""

    # payload loop (xi in m): h = lambda1 phi + lambda2 sig^(q/p); reaching k1, k2, k3
    p_lambda1: float = 2.05
    p_lambda2: float = 0.004
    p_qp: float = 1.4
    p_mu_m: float = 0.375         # phi linear for |xi| < mu: slope lambda1 / sqrt(mu) 3.3
    p_k1: float = 0.9
    p_k2: float = 0.0
    p_k3: float = 2.39
    p_k1_bl: float = 0.076          # boundary layer of the reaching law's sig^1/2 term (m/s)
    # swing loop (e_q = r - r_d, dimensionless)
    q_lambda1: float = 5.0
    q_lambda2: float = 0.0
    q_qp: float = 1.4
    q_mu: float = 0.3
    q_k1: float = 0.47
    q_k2: float = 0.0
    q_k3: float = 3.8
    q_k1_bl: float = 1.1
    # attitude loop (e_R, rad), torque mode only
    r_lambda1: float = 6.58
    r_lambda2: float = 0.0
    r_qp: float = 1.4
    r_mu_rad: float = 0.3
    r_k1: float = 0.135
    r_k2: float = 0.0
    r_k3: float = 12.0
    r_k1_bl: float = 0.5
    phi_exp: float = 0.5
    # the BLF transform: 1 = log type xi = kappa atanh(e / kappa), 0 = rational (funnel.py)
    p_blf_log: float = 1.0
    p_blf_inside: float = 0.68     # |e| / kappa beyond which the log transform is linear
    # funnel (004's table)
    kappa0_m: float = 0.3
    kappa_inf_m: float = 0.02
    kappa_decay_1_s: float = 0.8
    # FTDOs (mu = 1: alpha1 1/2, alpha2 3/2); gamma 0 switches an observer off (estimate 0)
    obs_mu: float = 1.0
    p_beta1: float = 0.66
    p_beta2: float = 2.0
    p_gamma: float = 0.5
    q_beta1: float = 1.0
    q_beta2: float = 1.0
    q_gamma: float = 0.0          # off: the payload observer's estimate enters the swing G
    r_beta1: float = 1.0
    r_beta2: float = 1.0
    r_gamma: float = 0.0          # off: the rotors' lag makes its estimate a delayed echo
    obs_substeps: int = 10
    # the payload observer's z (module doc, "Observer channels")
    p_obs_along: float = 0.0      # 1: undo the tension's share of the along-cable disturbance
    p_z_channel: float = 0.0      # 0: payload velocity; 1: total momentum per m_L
    p_z_beta1: float = 0.21       # 0: z uses the x, y gains
    p_z_beta2: float = 0.0
    p_z_gamma: float = 0.23
    thrust_lag_s: float = 0.0     # first-order lag of the applied thrust in the observers' G
    # cascade
    t_vertical: float = 1.0       # 1: the tension command keeps F_d's vertical part
    f_vertical: float = 1.0       # 1: the thrust keeps u_Q's vertical part at any tilt
    rd_filter_rad_s: float = 9.8
    wd_lp_hz: float = 10.0
    tilt_max_rad: float = math.radians(40.0)
    a_max_m_s2: float = 12.0
    torque_frac: float = 1.0      # torque mode: |tau_i| <= torque_frac * the model's maximum
    tau_headroom: float = 0.2     # torque mode: torques within the collective's headroom, the
                                  # collective capped at 1 - this (payload_cascade.py); 0 off


# ftc_004_att's (and ftc_ilc_004's) own tuning: the plant's PX4-like attitude loop below the
# swing loop; the z observer on the total-momentum channel with its own slower integral gain.
# Searched for the worst of two runs, the nominal one and one with the payload's sample a
# period late (as a loaded link can deliver it): the nominal optimum oscillated over the link.
ATT_DEFAULTS = {"p_lambda1": 1.135, "p_lambda2": 0.126, "p_mu_m": 0.37, "p_k1": 0.53,
                "p_k1_bl": 0.023, "p_k2": 3.54, "p_k3": 1.76, "p_blf_inside": 0.3,
                "q_lambda1": 1.09, "q_mu": 0.6, "q_k1": 0.13, "q_k1_bl": 0.06, "q_k3": 11.5,
                "p_beta1": 5.0, "p_beta2": 3.13, "p_gamma": 0.92, "p_z_channel": 1.0,
                "p_z_beta1": 0.78, "p_z_beta2": 2.2, "p_z_gamma": 0.088,
                "rd_filter_rad_s": 7.0, "tilt_max_rad": 1.1, "f_vertical": 1.0}


def ftntsm(e: float, ed: float, lam1: float, lam2: float, qp: float, r: float, mu: float,
           k1: float, k2: float, k3: float, bl: float = 0.0) -> tuple[float, float]:
    """(s, -h'(e) e_dot - reach(s)) of one component: h = lam1 phi + lam2 sig^qp, reach(s) =
    k1 sig^1/2(s) + k2 sig^3/2(s) + k3 s with the sig^1/2 term linear inside |s| < bl (the
    boundary layer: bl 0 is 004's law, > 0 practical fixed time, module doc)."""
    phi, dphi = gamma_fts(e, r, mu)
    h = lam1 * phi + lam2 * sig(e, qp)
    dh = lam1 * dphi + lam2 * qp * abs(e) ** (qp - 1.0)
    s = ed + h
    root = gamma_fts(s, 0.5, bl)[0] if bl > 0.0 else sig(s, 0.5)
    return s, -dh * ed - (k1 * root + k2 * sig(s, 1.5) + k3 * s)


class Ftc004(PayloadCascade):
    """004's FTC in torque mode; ``payload_obs.estimate`` is Delta_hat_v (m/s^2)."""

    name = "ftc_004"
    mode = "torque"

    def __init__(self, model, gains: FtcGains, payload_model: PayloadParams,
                 k_rot: V3 = (0.0, 0.0, 0.0)) -> None:
        n = gains.obs_substeps
        self.payload_obs = Ftdo(3, gains.p_beta1, gains.p_beta2, gains.p_gamma, gains.obs_mu, n,
                                limit=2.0 * G_M_S2)
        zb1 = gains.p_z_beta1 or gains.p_beta1
        zb2 = gains.p_z_beta2 or gains.p_beta2
        zg = gains.p_z_gamma if gains.p_z_beta1 else gains.p_gamma
        self.payload_obs_z = Ftdo(1, zb1, zb2, zg, gains.obs_mu, n, limit=2.0 * G_M_S2)
        self.swing_obs = Ftdo(3, gains.q_beta1, gains.q_beta2, gains.q_gamma, gains.obs_mu, n,
                              limit=50.0)
        self.att_obs = Ftdo(3, gains.r_beta1, gains.r_beta2, gains.r_gamma, gains.obs_mu, n,
                            limit=200.0)
        super().__init__(model, gains, payload_model, k_rot)

    def reset_loops(self) -> None:
        self.payload_obs.reset()
        self.payload_obs_z.reset()
        self.d_hat_v: V3 = (0.0, 0.0, 0.0)
        self._d_prev: V3 = (0.0, 0.0, 0.0)
        self._f_applied: float | None = None
        self.swing_obs.reset()
        self.att_obs.reset()
        self.last_surface: tuple[float, ...] = (0.0,) * 9

    def feedforward(self, t_s: float) -> V3:
        return (0.0, 0.0, 0.0)

    def observe(self, t_s: float, e: V3, ev: V3) -> None:
        pass

    def payload_disturbance(self) -> V3:
        return self.d_hat_v

    def applied_thrust(self, dt: float) -> float:
        """The thrust (N) the rotors gave over the last period: the command, lagged."""
        f = self.last_thrust_n
        lag = self.gains.thrust_lag_s
        if self._f_applied is None or not lag > 0.0:
            self._f_applied = f
        else:
            self._f_applied += (1.0 - math.exp(-dt / lag)) * (f - self._f_applied)
        return self._f_applied

    def payload_accel(self, t, e, ev, ref, geo, dt):
        g, pm = self.gains, self.payload_model
        mq, ml = self.model.mass_kg, pm.mass_kg
        r, rdot, b3 = geo["r"], geo["rdot"], geo["b3"]
        # FTDO on v_L: G = g e3 - (T / m_L) r with the thrust applied over the last period
        f = self.applied_thrust(dt)
        tension = self._tension(r, rdot, (-f * b3[0], -f * b3[1], -f * b3[2]))
        gk = (-tension / ml * r[0], -tension / ml * r[1], G_M_S2 - tension / ml * r[2])
        vl = geo["payload"].vel_ned_m_s
        d3 = self.payload_obs.update(vl, gk, dt)
        if g.p_obs_along:
            c = mq / ml * _dot(r, d3)
            d3 = tuple(d3[i] + c * r[i] for i in range(3))
        if g.p_z_channel:
            vq = geo["est"].vel_ned_m_s
            zeta = (mq * vq[2] + ml * vl[2]) / ml
            gz = (-f * b3[2] + (mq + ml) * G_M_S2) / ml
            dz = self.payload_obs_z.update((zeta,), (gz,), dt)[0]
        else:
            dz = d3[2]
        d_hat = (d3[0], d3[1], dz)
        self._d_prev, self.d_hat_v = self.d_hat_v, d_hat
        ff = self.feedforward(t)
        self.observe(t, e, ev)
        return self.payload_law(t, e, ev, ref.acc_ned_m_s2, d_hat, ff)

    def payload_law(self, t: float, e: V3, ev: V3, acc_ref: V3, d_hat: V3,
                    ff: V3 = (0.0, 0.0, 0.0)) -> V3:
        """004's payload-translation law alone: the payload acceleration a_cmd (m/s^2, NED,
        without the disturbance) for the error e, e_dot (payload - reference) at t, the
        reference's acceleration, the estimated disturbance d_hat and a learned feedforward ff
        (m/s^2). 004's own model
        takes a_cmd as its input (e_v' = f + g u_p + Delta_v); tests/test_funnel_004_model.py
        flies it there. Records the sliding variables in last_surface[0:3]."""
        g = self.gains
        kappa, kd, kdd = self.funnel.at(t)
        out, s_all = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        tf = transform_log if g.p_blf_log else transform
        for i in range(3):
            tr = tf(e[i], ev[i], kappa, kd, kdd, g.p_blf_inside) if g.p_blf_log else \
                tf(e[i], ev[i], kappa, kd, kdd)
            s, fb = ftntsm(tr.xi, tr.xi_dot, g.p_lambda1, g.p_lambda2, g.p_qp, g.phi_exp,
                           g.p_mu_m, g.p_k1, g.p_k2, g.p_k3, g.p_k1_bl)
            out[i] = acc_ref[i] + (fb - tr.m) / tr.a - d_hat[i] + ff[i]
            s_all[i] = s
        self.last_surface = tuple(s_all) + self.last_surface[3:]
        return (out[0], out[1], out[2])

    def swing_accel(self, eq, eqd, rdd_d, geo, dt):
        g = self.gains
        mq, l = self.model.mass_kg, self.payload_model.cable_length_m
        r, rdot = geo["r"], geo["rdot"]
        f, b3 = self.last_thrust_n, geo["b3"]
        up = _perp(r, (-f * b3[0], -f * b3[1], -f * b3[2]))   # the force applied last period
        dp = _perp(r, self._d_prev)   # the payload's estimated disturbance swings the cable too
        w2 = _dot(rdot, rdot)
        gk = tuple(-up[i] / (mq * l) + dp[i] / l - w2 * r[i] for i in range(3))
        d_hat = _perp(r, self.swing_obs.update(rdot, gk, dt))
        out, s_all = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for i in range(3):
            s, fb = ftntsm(eq[i], eqd[i], g.q_lambda1, g.q_lambda2, g.q_qp, g.phi_exp, g.q_mu,
                           g.q_k1, g.q_k2, g.q_k3, g.q_k1_bl)
            out[i] = rdd_d[i] + fb - d_hat[i]
            s_all[i] = s
        self.last_surface = self.last_surface[:3] + tuple(s_all) + self.last_surface[6:]
        return tuple(out)

    def attitude_accel(self, e_r, e_w, ff, geo, dt):
        g, J, w = self.gains, self.model.inertia_kg_m2, geo["w"]
        tau = self.last_torque_nm
        Jw = (J[0] * w[0], J[1] * w[1], J[2] * w[2])
        gyro = (w[1] * Jw[2] - w[2] * Jw[1], w[2] * Jw[0] - w[0] * Jw[2],
                w[0] * Jw[1] - w[1] * Jw[0])
        gk = tuple((tau[i] - gyro[i] - self.k_rot[i] * w[i]) / J[i] for i in range(3))
        d_hat = self.att_obs.update(w, gk, dt)
        out, s_all = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for i in range(3):
            s, fb = ftntsm(e_r[i], e_w[i], g.r_lambda1, g.r_lambda2, g.r_qp, g.phi_exp,
                           g.r_mu_rad, g.r_k1, g.r_k2, g.r_k3, g.r_k1_bl)
            out[i] = ff[i] + fb - d_hat[i]
            s_all[i] = s
        self.last_surface = self.last_surface[:6] + tuple(s_all)
        return tuple(out)


class Ftc004Att(Ftc004):
    """ftc_004 with the plant's attitude cascade below the swing loop (attitude mode)."""

    name = "ftc_004_att"
    mode = "attitude"


def payload_model_of(gains: dict[str, Any]) -> tuple[PayloadParams, dict[str, Any]]:
    """payload_model= (a PayloadParams) out of the factory's keyword arguments."""
    gains = dict(gains)
    pm = gains.pop("payload_model", None) or PayloadParams()
    if not isinstance(pm, PayloadParams):
        raise TypeError(f"payload_model must be a PayloadParams, got {type(pm).__name__}")
    return pm, gains


def _factory(cls, defaults=None):
    def make(model_airframe: Any, **gains: Any):
        pm, gains = payload_model_of(gains)
        model, k_rot = model_params_of(model_airframe)
        return cls(model, FtcGains.build(**{**(defaults or {}), **gains}), pm, k_rot)
    make.__name__ = cls.name
    return make


ftc_004 = _factory(Ftc004)
ftc_004_att = _factory(Ftc004Att, ATT_DEFAULTS)

LAWS = (Law("ftc_004", 18, ftc_004, (PayloadController,)),
        Law("ftc_004_att", 19, ftc_004_att, (PayloadController,)))
__all__ = ["Ftc004", "Ftc004Att", "FtcGains", "ftntsm", "ATT_DEFAULTS", "payload_model_of"]
