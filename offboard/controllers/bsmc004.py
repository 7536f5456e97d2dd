"""bsmc_004, bsmc_004_att: the comparison law of seed 004, conventional backstepping sliding-mode
control (BSMC) of the same quadrotor-payload system.

Source: 004_cf4a66b9fcae3b79.txt, comparison paragraph and table ("a conventional Backstepping
Sliding Mode Control (BSMC) designed for the same quadrotor drone system"). 004 gives no
equations for it; we reconstruct the textbook design on the same cascade as ftc004.py
(payload_cascade.py: payload -> cable direction -> thrust vector -> attitude): each loop's
virtual control is the next loop's reference (backstepping), each loop has a linear sliding
surface and a boundary-layer switching term, and there is no observer, no funnel transform and
no terminal (fractional-power) term, so convergence is asymptotic:

    payload:  s = e_v + c e,            a_cmd = a_d - c e_v - k sat(s / Phi) - k_s s
    swing:    s_q = e_q_dot + c_q e_q,  r_ddot_cmd = r_ddot_d - c_q e_q_dot - k_q sat(s_q / Phi_q)
                                                   - k_sq s_q
    attitude: s_R = e_W + c_R e_R,      W_dot_cmd = ff - c_R e_W - k_R sat(s_R / Phi_R) - k_sR s_R

(e = p_L - p_d, the errors of payload_cascade.py; sat of smc.py, the boundary layer that
replaces sign to avoid chattering, 000 sec. 3.1). The model terms (gravity, the tension, the
cable's centripetal term, W x J W) are compensated exactly as in ftc004.py: the two laws differ
only in surfaces, reaching laws, the observer and the funnel.

A fair baseline (not a straw man): its gains are tuned on the plant's payload physics for the
least summed ISE on 004's helix from e_px(0) = 0.25 m (studies/payload_harness.py; torque mode
and attitude mode each their own set, ATT_DEFAULTS), not copied from ftc_004; the switching gain
k is larger than 004's Delta_v / m_L on x (0.2 N on 0.6 kg). What it lacks is what 004 adds:
disturbance estimation (its constant-disturbance error is ~ Phi d / (k c) instead of 0), the
funnel and fixed-time convergence from far away. The funnel is still monitored
(violation_report), as 004's table reports BSMC's violation.

Modes: ``bsmc_004`` torque mode, ``bsmc_004_att`` attitude mode (the plant's attitude cascade
below the swing loop), as ftc_004 / ftc_004_att. Gains: docs/controllers/bsmc004.md.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .base import Gains, Law, PayloadController, sat
from .ftc004 import payload_model_of
from .payload_cascade import PayloadCascade, model_params_of

V3 = tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class BsmcGains(Gains):
    """Chosen (004 gives none): tuned for the least summed ISE on 004's helix on the plant's
    payload physics (studies/payload_harness.py, torque mode at 100 Hz; a random search from
    hand-set gains, docs/controllers/bsmc004.md). bsmc_004_att overlays ATT_DEFAULTS."""

    p_c_1_s: float = 2.9
    p_k_m_s2: float = 0.8         # switching gain (> 004's Delta_v / m_L ~ 0.6 m/s^2 on x)
    p_phi_m_s: float = 0.1        # boundary layer of s (m/s)
    p_ks_1_s: float = 1.5
    q_c_1_s: float = 4.4
    q_k_1_s2: float = 0.2
    q_phi_1_s: float = 1.76
    q_ks_1_s: float = 3.6
    r_c_1_s: float = 8.8          # torque mode only; bounded by the rotors' 30 ms lag at 100 Hz
    r_k_rad_s2: float = 0.3
    r_phi_rad_s: float = 0.5
    r_ks_1_s: float = 9.2
    # funnel (monitored only) and cascade, as ftc_004
    kappa0_m: float = 0.3
    kappa_inf_m: float = 0.02
    kappa_decay_1_s: float = 0.8
    rd_filter_rad_s: float = 10.0
    wd_lp_hz: float = 10.0
    tilt_max_rad: float = math.radians(40.0)
    a_max_m_s2: float = 12.0
    torque_frac: float = 1.0      # torque mode: |tau_i| <= torque_frac * the model's maximum


# bsmc_004_att's own tuning (the same search with the plant's PX4-like attitude loop below the
# swing loop, which wants a stiffer, less switching swing loop and a slower cable command)
ATT_DEFAULTS = {"p_c_1_s": 1.7, "p_ks_1_s": 2.8, "p_k_m_s2": 0.38, "q_c_1_s": 3.1,
                "q_ks_1_s": 9.4, "q_k_1_s2": 0.13, "q_phi_1_s": 0.06, "rd_filter_rad_s": 6.8,
                "tilt_max_rad": 1.1}


def bsmc_term(e: float, ed: float, c: float, k: float, phi: float, ks: float) -> tuple[float,
                                                                                         float]:
    """(s, -c e_dot - k sat(s / Phi) - k_s s) of one component."""
    s = ed + c * e
    return s, -c * ed - k * sat(s / phi) - ks * s


class Bsmc004(PayloadCascade):
    name = "bsmc_004"
    mode = "torque"

    def reset_loops(self) -> None:
        self.last_surface: tuple[float, ...] = (0.0,) * 9

    def payload_accel(self, t, e, ev, ref, geo, dt):
        g = self.gains
        out, s_all = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for i in range(3):
            s_all[i], fb = bsmc_term(e[i], ev[i], g.p_c_1_s, g.p_k_m_s2, g.p_phi_m_s, g.p_ks_1_s)
            out[i] = ref.acc_ned_m_s2[i] + fb
        self.last_surface = tuple(s_all) + self.last_surface[3:]
        return tuple(out)

    def swing_accel(self, eq, eqd, rdd_d, geo, dt):
        g = self.gains
        out, s_all = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for i in range(3):
            s_all[i], fb = bsmc_term(eq[i], eqd[i], g.q_c_1_s, g.q_k_1_s2, g.q_phi_1_s,
                                     g.q_ks_1_s)
            out[i] = rdd_d[i] + fb
        self.last_surface = self.last_surface[:3] + tuple(s_all) + self.last_surface[6:]
        return tuple(out)

    def attitude_accel(self, e_r, e_w, ff, geo, dt):
        g = self.gains
        out, s_all = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for i in range(3):
            s_all[i], fb = bsmc_term(e_r[i], e_w[i], g.r_c_1_s, g.r_k_rad_s2, g.r_phi_rad_s,
                                     g.r_ks_1_s)
            out[i] = ff[i] + fb
        self.last_surface = self.last_surface[:6] + tuple(s_all)
        return tuple(out)


class Bsmc004Att(Bsmc004):
    name = "bsmc_004_att"
    mode = "attitude"


def _factory(cls, defaults=None):
    def make(model_airframe: Any, **gains: Any):
        pm, gains = payload_model_of(gains)
        model, k_rot = model_params_of(model_airframe)
        return cls(model, BsmcGains.build(**{**(defaults or {}), **gains}), pm, k_rot)
    make.__name__ = cls.name
    return make


bsmc_004 = _factory(Bsmc004)
bsmc_004_att = _factory(Bsmc004Att, ATT_DEFAULTS)

LAWS = (Law("bsmc_004", 20, bsmc_004, (PayloadController,)),
        Law("bsmc_004_att", 21, bsmc_004_att, (PayloadController,)))
__all__ = ["Bsmc004", "Bsmc004Att", "BsmcGains", "bsmc_term", "ATT_DEFAULTS"]
