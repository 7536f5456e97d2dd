"""lqr: infinite-horizon LQR on the quadrotor's linearised hover model, torque mode (seed 001's
Table 3 baseline).

Source: 001_2e913792265e8f5d.txt sec. 5.1, Table 3 ("maximum tracking errors in the Z direction
for take-off under LQR control": Q = 10^6 I, 10^7 I, 10^8 I; "an approach for the design of LQR
controller discussed in [4]"). 001 gives neither the model it linearised, nor R, nor the state
order: ours are stated here.

Model (NED / FRD, hover, yaw psi_0 = the reference heading; the plant's frames): state
x = (p_n, p_e, p_d, v_n, v_e, v_d, phi, theta, psi, p, q, r) as errors from the reference, input
u = (dT, tau_x, tau_y, tau_z) in N and N m about hover (T = m g):

    p_dot = v,    v_n_dot = -g theta,   v_e_dot = g phi,   v_d_dot = -dT / m       (heading frame)
    (phi, theta, psi)_dot = (p, q, r),   (p, q, r)_dot = tau / J

(small angles about level: body z in NED = (theta, -phi, 1)). K = R^-1 B^T P with P from
``scipy.linalg.solve_continuous_are(A, B, Q, R)``, Q = 10^q_exp I (12 x 12, ``q_exp``), R = r I (4 x 4,
``r``, 1 by default: 001's is not given). Applied as

    T = m (g - a_ref_d) + dT,    tau = J (...) from u = -K (x - x_ref),

with x_ref the reference's position and velocity, the reference's small-angle attitude
(phi_ref = a_ref_e / g, theta_ref = -a_ref_n / g, psi_ref) and zero rates; position and velocity
errors are rotated into the reference heading. T is clamped to [0, T_max] and tau to the model's
per-axis maximum, as any law's command. K is computed once per construction (the model and the
gains do not change during a trial).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .base import (G_M_S2, Gains, Law, ModelParams, ReferenceSample, TorqueCommand,
                   VehicleEstimate, clamp, clean_estimate, clean_reference)
from mavcore.model.rotation import q_to_euler


@dataclasses.dataclass(frozen=True)
class LqrGains(Gains):
    q_exp: float = 6.0            # Q = 10^q_exp I (001 Table 3: 6, 7, 8); an exponent, as a
    #                               MAVLink REAL32 parameter's range stops at 1e6
    r: float = 5e5                # R = r I (not given in 001; chosen, see the docstring)


def lqr_gain(model: ModelParams, q: float, r: float):
    """The 4 x 12 LQR gain of the linearised hover model (numpy array)."""
    import numpy as np
    from scipy.linalg import solve_continuous_are
    m, J = model.mass_kg, model.inertia_kg_m2
    A = np.zeros((12, 12))
    A[0:3, 3:6] = np.eye(3)
    A[3, 7] = -G_M_S2
    A[4, 6] = G_M_S2
    A[6:9, 9:12] = np.eye(3)
    B = np.zeros((12, 4))
    B[5, 0] = -1.0 / m
    for i in range(3):
        B[9 + i, 1 + i] = 1.0 / J[i]
    P = solve_continuous_are(A, B, q * np.eye(12), r * np.eye(4))
    return (B.T @ P) / r


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Lqr:
    name = "lqr"
    mode = "torque"

    def __init__(self, model: ModelParams, gains: LqrGains) -> None:
        self.model, self.gains = model, gains
        self.K = [list(map(float, row)) for row in lqr_gain(model, 10.0 ** gains.q_exp, gains.r)]

    def reset(self) -> None:
        pass

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> TorqueCommand:
        est, ref = clean_estimate(est), clean_reference(ref)
        m = self.model
        c, s = math.cos(ref.yaw_rad), math.sin(ref.yaw_rad)

        def heading(v):   # NED -> the reference heading's frame (about down)
            return (c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2])
        ep = heading([est.pos_ned_m[i] - ref.pos_ned_m[i] for i in range(3)])
        ev = heading([est.vel_ned_m_s[i] - ref.vel_ned_m_s[i] for i in range(3)])
        a = heading(ref.acc_ned_m_s2)
        phi, theta, psi = q_to_euler(est.q_wxyz)
        ea = (phi - a[1] / G_M_S2, theta + a[0] / G_M_S2, _wrap(psi - ref.yaw_rad))
        w = est.omega_frd_rad_s
        x = (*ep, *ev, *ea, w[0], w[1], w[2] - ref.yaw_rate_rad_s)
        u = [-sum(k * xi for k, xi in zip(row, x)) for row in self.K]
        thrust = clamp(m.mass_kg * (G_M_S2 - ref.acc_ned_m_s2[2]) + u[0], 0.0,
                       m.max_total_thrust_n)
        tau = tuple(clamp(u[1 + i], -m.max_torque_frd_nm[i], m.max_torque_frd_nm[i])
                    for i in range(3))
        return TorqueCommand(thrust, tau)                             # type: ignore[arg-type]


def lqr(model_airframe: Any, **gains: Any) -> Lqr:
    return Lqr(ModelParams.of(model_airframe), LqrGains.build(**gains))


# OFB_CTRL 23: the lead assigned 18..22 to the payload laws; new laws from 23 upward
LAWS = (Law("lqr", 23, lqr),)
