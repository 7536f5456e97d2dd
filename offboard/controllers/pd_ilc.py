"""pd_ilc and spd_ilc: PD online ILC and switching-gain PD online ILC (seed 001), torque mode.

Source: 001_2e913792265e8f5d.txt, sec. 3.2 eq. (18) (online ILC), sec. 4 eqs. (22)-(26), sec. 2
eqs. (2)-(7) (model), Table 2 (gain sets, K_d,on = 1.5 K_p,on per eq. 31).

    u_{i,k+1}(t) = u_{i,k}(t) + (K_p)_{i+2} e_{i+2,k+1}(t) + (K_d)_{i+2} e_dot_{i+2,k+1}(t),  i = 1..4   (22)
    u_{x,k+1} = u_{x,k} + (K_p)_1 (x_d - x)_{k+1} + (K_d)_1 (x_dot_d - x_dot)_{k+1}, u_y likewise        (23)
    phi_d = asin(u_y),  phi_d_dot = u_y_dot / sqrt(1 - u_y^2)
    theta_d = -asin(u_x / cos x4),
    theta_d_dot = -(u_x_dot + tan(x4) x10 u_x) / (cos(x4) sqrt(1 - (u_x / cos x4)^2))                     (24)
    psi_d = psi_d_dot = 0                                                                                 (25)
    K(k) = s(k) K(0), s(k) = k (k >= 1, paper numbering)                                                  (26)

"Online": the PD acts on the *current* trial's error; the learner stores the input applied in
trial k as the feed-forward of trial k+1 (learning.OnlineUpdate).

Reconstruction and mapping notes:
- Units. 001 mixes units (u_1..u_4 are sums of squared rotor speeds, eq. 8, but eq. 11 drops b
  from a_11, a_22), so its gains cannot be used as printed in SI. Here every channel is in
  acceleration units: u_x, u_y dimensionless (a_xy m / T, eqs. 2-3), z in m/s^2, angles in
  rad/s^2; then u1 = m (g - v_z) / (cos phi cos theta) (N, NED: v_z positive down; the m g
  term is the model's, so trial 1 can fly, which 001's sec. 6 implies with "a PD feedback
  control is applied in the first iteration"), tau_i = I_ii v_i (N m). Table 2's x, y gains
  (0.1, 0.15) keep their meaning (sin of tilt per m); its z / angle gains are gains on
  rad^2/s^2 and are kept as named presets (TABLE2) for the record only.
- eq. 24 as written (``euler="eq24"``, the default) is exact for phi, theta of
  R = Rz(psi) Ry(theta) Rx(phi) in NED/FRD, the plant's ZYX, because 001's eqs. (2)-(3)
  (X_dd = -sin theta cos phi T/m, Y_dd = sin phi T/m) have that form. The rotation 001 names
  R_ZXY, Rz(psi) Rx(phi) Ry(theta), gives X_dd = -sin theta T/m, Y_dd = sin phi cos theta T/m
  and hence theta_d = -asin(u_x), phi_d = asin(u_y / cos x5) (``euler="zxy"``, offered for
  comparison; its angles are then read as ZYX by the plant, an O(phi theta) approximation).
- u_x_dot, u_y_dot: backward differences over dt, low-passed at ``u_dot_lp_hz``.
- psi_d = 0 (eq. 25) generalised to the reference heading; u_x, u_y are rotated into it.
- s(k) = k grows without bound in 001; here s(k) = min(k, s_max), s_max = 1.25 (not in 001).
  Measured on seed000 (one trial, gains x s): x 2 flies (0.85 m), x 3 and above lose attitude
  (the outer loop's velocity bandwidth meets the 60 1/s^2 attitude loop in a 100 Hz loop with
  20 ms motors). In the campaign s_max 1.5 already makes trials 1-3 worse than trial 0 (the
  learned input of trial k, formed at gain s(k), meets a stiffer loop in trial k+1); 1.25
  converges faster than pd_ilc. 001's "unbounded gains" (eq. 19-20) hold for the static
  condition rho = |(I + K CB)^-1| < 1, not for the sampled cascade's dynamics.
- Zero-phase Q filter (``q_cutoff_hz`` 0.4, not in 001): the stored input is the forward-
  backward 2nd-order Butterworth low-pass of the applied input. Online ILC maps
  u_{k+1} = Q S u_k + Q C S (r - d) (S the feedback loop's sensitivity), so it converges where
  |Q S| < 1; without Q every frequency with |S| > 1 (there always are some: Bode's integral)
  grows from trial to trial; that is why 001's law as printed breaks up on seed000 after 3-5
  trials. The x-y loop at Table 2's 0.1 rad/m has ~1 rad/s bandwidth, hence the low cut-off
  (0.5 Hz: slower; 1 Hz: diverges at k = 6, docs/controllers/pd_ilc.md).
- ``learn_attitude`` False (not in 001, whose eq. 22 stores u_1..u_4): only u_1 (z) and the
  dummy inputs u_x, u_y (eq. 23) are stored; u_2..u_4 stay online PD on the angle error. Stored
  angle inputs learn the inner loop's answer to the outer loop's phi_d, theta_d, which change
  from trial to trial; from a tilted start (000's x~(0) = 0) the campaign then breaks up at
  k = 3 even with the Q filter (10 m RMSE), while the position-level memory converges from
  either start (results-seed000.md).
- Fixed point (Q = 1 below the cut-off): U = (r - d) / P there, the feedback's share -> 0.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .base import (G_M_S2, Gains, Law, LearningController, ModelParams, ReferenceSample,
                   TorqueCommand, VehicleEstimate, clamp, clean_estimate, clean_reference, dt_or)
from mavcore.model.rotation import euler_rates, q_to_euler
from .learning import IterativeLearner, LearnerReport, OnlineUpdate
from .smc import wrap_pi

CHANNELS = ("x", "y", "z", "phi", "theta", "psi")
# 001 Table 2 gain sets K_p,on for (x, y, z, phi, theta, psi), K_d,on = 1.5 K_p,on (eq. 31).
# Row 3 is printed with five numbers ([0.1 0.15 5 5 500]); we read the dropped value as 50.
TABLE2 = {
    "row1": (0.1, 0.1, 50.0, 5.0, 5.0, 500.0),
    "row2": (0.01, 0.01, 50.0, 5.0, 5.0, 500.0),
    "row3": (0.1, 0.15, 50.0, 5.0, 5.0, 500.0),
    "row4": (0.1, 0.1, 50.0, 0.5, 0.5, 500.0),
    "row5": (0.1, 0.1, 50.0, 5.0, 5.0, 50.0),
}


@dataclasses.dataclass(frozen=True)
class PdIlcGains(Gains):
    # x, y: Table 2 (1/m, s/m); z and angles: chosen for seed000 (see module docstring).
    kp: tuple[float, float, float, float, float, float] = (0.1, 0.1, 4.0, 60.0, 60.0, 10.0)
    kd: tuple[float, float, float, float, float, float] = (0.15, 0.15, 4.0, 16.0, 16.0, 5.0)
    k_on: float = 1.0                   # eq. 31: scales the whole set
    euler: str = "eq24"                 # "eq24" (as written) or "zxy"
    s_max: float = 1.25                 # cap of s(k) (spd_ilc only); not in 001, see above
    u_dot_lp_hz: float = 10.0
    tilt_max_rad: float = math.radians(45.0)
    sample_dt_s: float = 0.01
    q_window: int = 1                   # moving average of the stored input (not in 001)
    q_cutoff_hz: float = 0.4            # zero-phase Q filter of the stored input (not in 001)
    learn_attitude: bool = False        # False: u_2..u_4 pure online PD, nothing stored (not 001)

    def __post_init__(self) -> None:
        super().__post_init__()
        if len(self.kp) != 6 or len(self.kd) != 6:
            raise ValueError("kp and kd need 6 values (x, y, z, phi, theta, psi)")
        if self.euler not in ("eq24", "zxy"):
            raise ValueError(f"euler must be 'eq24' or 'zxy', got {self.euler!r}")


def desired_angles(u_x: float, u_y: float, phi: float, theta: float, euler: str,
                   tilt_max: float) -> tuple[float, float]:
    """(phi_d, theta_d) from the dummy inputs (001 eq. 24, or its Rz Rx Ry counterpart)."""
    lim = math.sin(tilt_max)
    if euler == "eq24":
        phi_d = math.asin(clamp(u_y, -lim, lim))
        theta_d = -math.asin(clamp(u_x / max(math.cos(phi), 1e-3), -lim, lim))
    else:
        theta_d = -math.asin(clamp(u_x, -lim, lim))
        phi_d = math.asin(clamp(u_y / max(math.cos(theta), 1e-3), -lim, lim))
    return phi_d, theta_d


def desired_rates(u_x: float, u_y: float, ux_dot: float, uy_dot: float, phi: float,
                  phi_rate: float) -> tuple[float, float]:
    """(phi_d_dot, theta_d_dot) of 001 eq. 24 (argument of sqrt kept positive)."""
    c = max(math.cos(phi), 1e-3)
    phi_d_dot = uy_dot / math.sqrt(max(1.0 - u_y * u_y, 1e-3))
    r = u_x / c
    theta_d_dot = -(ux_dot + math.tan(phi) * phi_rate * u_x) / (c * math.sqrt(max(1.0 - r * r,
                                                                                 1e-3)))
    return phi_d_dot, theta_d_dot


class PdIlc:
    """001 PD online ILC (switching=False) or SPD ILC (switching=True)."""

    mode = "torque"

    def __init__(self, model: ModelParams, gains: PdIlcGains, switching: bool) -> None:
        self.model, self.gains, self.switching = model, gains, switching
        self.name = "spd_ilc" if switching else "pd_ilc"
        self.learner = IterativeLearner(CHANNELS, gains.sample_dt_s, OnlineUpdate(gains.q_window,
                                                                       gains.q_cutoff_hz))
        self.reset()

    def reset(self) -> None:
        self._prev_u: tuple[float, float] | None = None
        self._u_dot = [0.0, 0.0]

    def gain_scale(self) -> float:
        """s(k) of eq. 26 for the current trial (paper numbering k = iteration + 1)."""
        if not self.switching:
            return 1.0
        return min(float(self.learner.iteration + 1), self.gains.s_max)

    def begin_iteration(self, k: int) -> None:
        self.learner.begin_iteration(k)

    def end_iteration(self) -> LearnerReport:
        return self.learner.end_iteration()

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> TorqueCommand:
        est, ref, dt = clean_estimate(est), clean_reference(ref), dt_or(dt_s)
        g, J, m = self.gains, self.model.inertia_kg_m2, self.model.mass_kg
        k = g.k_on * self.gain_scale()
        ff = self.learner.feedforward(est.t_s)
        e_pos = tuple(ref.pos_ned_m[i] - est.pos_ned_m[i] for i in range(3))
        ed_pos = tuple(ref.vel_ned_m_s[i] - est.vel_ned_m_s[i] for i in range(3))
        u_pos = tuple(ff[i] + k * (g.kp[i] * e_pos[i] + g.kd[i] * ed_pos[i]) for i in range(3))
        cy, sy = math.cos(ref.yaw_rad), math.sin(ref.yaw_rad)
        ux = cy * u_pos[0] + sy * u_pos[1]      # into the heading frame (psi_d of eq. 25)
        uy = -sy * u_pos[0] + cy * u_pos[1]
        if self._prev_u is not None:
            a = 1.0 - math.exp(-2.0 * math.pi * g.u_dot_lp_hz * dt)
            for i, (now, before) in enumerate(((ux, self._prev_u[0]), (uy, self._prev_u[1]))):
                self._u_dot[i] += a * ((now - before) / dt - self._u_dot[i])
        self._prev_u = (ux, uy)
        ang = q_to_euler(est.q_wxyz)
        rates = euler_rates(ang[0], ang[1], est.omega_frd_rad_s)
        phi_d, theta_d = desired_angles(ux, uy, ang[0], ang[1], g.euler, g.tilt_max_rad)
        phi_d_dot, theta_d_dot = desired_rates(ux, uy, self._u_dot[0], self._u_dot[1], ang[0],
                                               rates[0])
        e_ang = (phi_d - ang[0], theta_d - ang[1], wrap_pi(ref.yaw_rad - ang[2]))
        ed_ang = (phi_d_dot - rates[0], theta_d_dot - rates[1], ref.yaw_rate_rad_s - rates[2])
        v = tuple(ff[3 + i] + k * (g.kp[3 + i] * e_ang[i] + g.kd[3 + i] * ed_ang[i])
                  for i in range(3))
        applied = u_pos + (v if g.learn_attitude else (0.0, 0.0, 0.0))
        self.learner.record(est.t_s, e_pos + e_ang, ed_pos + ed_ang, applied)
        c = max(math.cos(ang[0]) * math.cos(ang[1]), math.cos(g.tilt_max_rad))
        thrust = clamp(m * (G_M_S2 - u_pos[2]) / c, 0.0, self.model.max_total_thrust_n)
        return TorqueCommand(thrust, (J[0] * v[0], J[1] * v[1], J[2] * v[2]))


def pd_ilc(model_airframe: Any, **gains: Any) -> PdIlc:
    return PdIlc(ModelParams.of(model_airframe), PdIlcGains.build(**gains), switching=False)


def spd_ilc(model_airframe: Any, **gains: Any) -> PdIlc:
    return PdIlc(ModelParams.of(model_airframe), PdIlcGains.build(**gains), switching=True)


LAWS = (Law("pd_ilc", 6, pd_ilc, (LearningController,)),
        Law("spd_ilc", 16, spd_ilc, (LearningController,)))
