"""ab_position: adaptive backstepping position control (seed 003 sec. 3.1) -> AttitudeCommand.

Source: 003_9f1fad7e7b3396e8.txt, sec. 3.1, eqs. (15)-(26), (32)-(33); model eq. (13) (a9..a11);
gains Table 3. The text is a garbled PDF extraction; each equation below is our reconstruction,
checked by re-deriving it from its neighbours (the Lyapunov steps 17-31):

    e_x1 = x - x_d                                              (15)  [x7 - x7d]
    x8d  = -c_x1 e_x1 + x_dot_d                                 (19)  virtual velocity
    e_x2 = x_dot - x8d                                          (21)  [x8 - x8d]
    v_x  = -e_x1 - c_hat_x2 e_x2 - c_x1 (e_x2 - c_x1 e_x1) - a9 x_dot + x_dd_d      (25)
    c_hat_x2_dot = gamma_7 e_x2^2                               (26)
    (y with c_y1, c_hat_y2, gamma_9, a10; z with c_z1, c_hat_z2, gamma_11, a11 likewise)
    v_x = (C phi S theta C psi + S phi S psi) F / m,  v_y = (C phi S theta S psi - S phi C psi) F / m,
    v_z = -g + C phi C theta F / m                              (32)
    F_f     = m sqrt(v_x^2 + v_y^2 + (v_z + g)^2)
    phi_d   = arctan(C theta_d (S psi_d v_x - C psi_d v_y) / (v_z + g))
    theta_d = arctan((C psi_d v_x + S psi_d v_y) / (v_z + g))   (33)

Reconstruction notes:
- (19): printed "x12d = - z z1 e z1 + x11d_dot"; read as -c_z1 e_z1 like the x and y rows.
- (25): printed without the 1/m and with "1 2 3 ..." line numbers interleaved; the form above
  is the one for which (23)-(24) give V_dot = -c1 e1^2 - c_hat e2^2 (checked).
- (32): the third row "- g + (1/m) C x1 C x3 F" means v_z = z_dd without drag (so (33) has
  v_z + g); (33) checked by solving (32) for F, phi, theta (exact, not small-angle).
- a9 = -k_dx/m, a10 = -k_dy/m, a11 = -k_dz/m (eq. 13: translational drag), from the model
  airframe's drag_lin_n_s_m.
- Table 3 is printed as one column of eight values for eight rows; read in order: c_phi..psi
  0.0527, beta 0.2146, alpha 9.3414, p 2.4429, q 4.3864, gamma_phi 17.4513, gamma_7,9,11 2.0,
  c_x1,y1,z1 3.2270 (``TABLE3``). c_hat_x2(0) is not given. (26) only grows; ``c_hat_max``
  bounds it, a projection 003 does not have. Defaults are chosen for seed000 (see AbGains).
- Frame: 003 is z up; we use frames.py (NWU / FLU): errors and v are formed in z-up, the angles
  of (33) converted with euler_zup_to_ned, and the thrust direction is the exact one of (32).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .base import (G_M_S2, AttitudeCommand, Gains, Law, ModelParams, ReferenceSample,
                   VehicleEstimate, clamp, clean_estimate, clean_reference, dt_or)
from .frames import euler_zup_to_ned, ned_to_zup
from mavcore.model.rotation import q_from_euler


@dataclasses.dataclass(frozen=True)
class AbGains(Gains):
    # Defaults chosen for seed000 (its attitude loop is ~10x slower than seed003's): with
    # Table 3's c1 = 3.227 and an unbounded c_hat the 1 m step diverges on seed000.
    c1_1_s: tuple[float, float, float] = (1.5, 1.5, 1.5)           # c_x1, c_y1, c_z1
    gamma: tuple[float, float, float] = (2.0, 2.0, 2.0)            # gamma_7, 9, 11: Table 3
    c_hat0_1_s: tuple[float, float, float] = (1.5, 1.5, 1.5)       # c_hat_x2(0): not in 003
    c_hat_max_1_s: float = 3.0                                      # bound, not in 003
    tilt_max_rad: float = math.radians(45.0)


TABLE3 = {"c1_1_s": (3.227,) * 3, "gamma": (2.0,) * 3}   # 003 Table 3 (position rows)


class AbPosition:
    name = "ab_position"
    mode = "attitude"

    def __init__(self, model: ModelParams, gains: AbGains) -> None:
        self.model, self.gains = model, gains
        self.a = tuple(-k / model.mass_kg for k in model.drag_lin_n_s_m)   # a9, a10, a11
        self.reset()

    def reset(self) -> None:
        self.c_hat = list(self.gains.c_hat0_1_s)

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> AttitudeCommand:
        est, ref, dt = clean_estimate(est), clean_reference(ref), dt_or(dt_s)
        g = self.gains
        x, xd = ned_to_zup(est.pos_ned_m), ned_to_zup(est.vel_ned_m_s)
        r, rd, rdd = (ned_to_zup(ref.pos_ned_m), ned_to_zup(ref.vel_ned_m_s),
                      ned_to_zup(ref.acc_ned_m_s2))
        v = [0.0, 0.0, 0.0]
        for i in range(3):
            c1 = g.c1_1_s[i]
            e1 = x[i] - r[i]                                   # (15)
            e2 = xd[i] - (-c1 * e1 + rd[i])                    # (19), (21)
            v[i] = (-e1 - self.c_hat[i] * e2 - c1 * (e2 - c1 * e1) - self.a[i] * xd[i]
                    + rdd[i])                                  # (25)
            self.c_hat[i] = clamp(self.c_hat[i] + g.gamma[i] * e2 * e2 * dt, 0.0,
                                  g.c_hat_max_1_s)             # (26), bounded
        psi_d = -ref.yaw_rad                                   # NED heading -> z-up
        vz_g = max(v[2] + G_M_S2, 0.1 * G_M_S2)                # keep thrust upward
        m = self.model.mass_kg
        F = m * math.sqrt(v[0] ** 2 + v[1] ** 2 + vz_g ** 2)   # (33)
        theta_d = math.atan((math.cos(psi_d) * v[0] + math.sin(psi_d) * v[1]) / vz_g)
        phi_d = math.atan(math.cos(theta_d) * (math.sin(psi_d) * v[0] - math.cos(psi_d) * v[1])
                          / vz_g)
        lim = g.tilt_max_rad
        phi_d, theta_d = clamp(phi_d, -lim, lim), clamp(theta_d, -lim, lim)
        phi, theta, psi = euler_zup_to_ned(phi_d, theta_d, psi_d)
        return AttitudeCommand(clamp(F, 0.0, self.model.max_total_thrust_n),
                               q_from_euler(phi, theta, psi), ref.yaw_rate_rad_s)


def from_gains(model_airframe: Any, **gains: Any) -> AbPosition:
    return AbPosition(ModelParams.of(model_airframe), AbGains.build(**gains))


LAWS = (Law("ab_position", 1, from_gains),)
