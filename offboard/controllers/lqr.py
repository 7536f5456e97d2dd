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
``scipy.linalg.solve_continuous_are(A, B, Q, R)``, Q = 10^q_exp I (12 x 12, ``q_exp``: 001's
6, 7, 8) and R (4 x 4, not given in 001) by Bryson's rule: R = 10^r_exp diag(1 / T_max^2,
1 / tau_x,max^2, 1 / tau_y,max^2, 1 / tau_z,max^2), each input weighed by the inverse square of
its actuator limit (``bryson`` 1, ``r_exp`` 8 by default), so that one number weighs the four
inputs at the same share of their authority; ``bryson`` 0 gives R = 10^r_exp I in SI (N, N m).

Why not R = r I in SI: with Q = q I the gains grow as (q / r)^(1/2) and faster on the inner
states, and the rate gain K_p J^-1 T of the torque channels (J ~ 6e-3 kg m^2 on seed001) passes
2 at the 100 Hz control period T long before the thrust gain is useful: the continuous design is
then unstable once sampled. With R = 5e5 I (SI, the first choice here) the zero-order-hold
loop's spectral radius (``sampled_radius``) is 1.34, 6.4 and 22 for Q = 1e6, 1e7, 1e8 I: the
roll and pitch torques chatter between their limits, the mixer (roll and pitch first, as PX4's)
takes the collective below the weight, and the vehicle never leaves the ground. No single R in
SI makes all three of 001's Q both stable at 100 Hz and useful (R = 1e8 I: stable, but
0.1 N per metre of altitude error at Q = 1e6 I). Bryson's R with r_exp = 8 gives radii of
0.991, 0.990 and 0.990, and thrust gains of 1.0, 3.1 and 9.7 N/m on seed001.

Applied as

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
    r_exp: float = 8.0            # R = 10^r_exp x (Bryson's weights, or I): not given in 001
    bryson: bool = True           # R weighs each input by 1 / its limit^2 (else R = 10^r_exp I)


def _model(model: ModelParams):
    """A, B of the linearised hover model (numpy arrays, 12 x 12 and 12 x 4)."""
    import numpy as np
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
    return A, B


def input_weight(model: ModelParams, r: float, bryson: bool = True):
    """R (4 x 4): r diag(1 / limit^2) of (T, tau_x, tau_y, tau_z) by Bryson's rule, or r I."""
    import numpy as np
    if not bryson:
        return r * np.eye(4)
    limits = np.array([model.max_total_thrust_n, *model.max_torque_frd_nm])
    return r * np.diag(1.0 / limits ** 2)


def lqr_gain(model: ModelParams, q: float, r: float, bryson: bool = True):
    """The 4 x 12 LQR gain of the linearised hover model (numpy array), Q = q I."""
    import numpy as np
    from scipy.linalg import solve_continuous_are
    A, B = _model(model)
    R = input_weight(model, r, bryson)
    P = solve_continuous_are(A, B, q * np.eye(12), R)
    return np.linalg.solve(R, B.T @ P)


def sampled_radius(model: ModelParams, K, period_s: float) -> float:
    """The spectral radius of the linearised loop with u = -K x held over each control period
    (zero-order hold, as the offboard's setpoint is between two of its ticks): below 1 the
    sampled loop is stable, above 1 the continuous design diverges once flown at that rate."""
    import numpy as np
    from scipy.linalg import expm
    A, B = _model(model)
    n, m = B.shape
    M = expm(np.block([[A, B], [np.zeros((m, n + m))]]) * period_s)
    Ad, Bd = M[:n, :n], M[:n, n:]
    return float(max(abs(np.linalg.eigvals(Ad - Bd @ np.asarray(K)))))


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Lqr:
    name = "lqr"
    mode = "torque"

    def __init__(self, model: ModelParams, gains: LqrGains) -> None:
        self.model, self.gains = model, gains
        self.K = [list(map(float, row)) for row in
                  lqr_gain(model, 10.0 ** gains.q_exp, 10.0 ** gains.r_exp, gains.bryson)]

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
