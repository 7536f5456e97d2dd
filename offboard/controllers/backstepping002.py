"""Seed 002 attitude laws: backstepping, sliding-mode backstepping (+PF), fault-tolerant (torque).

Source: 002_012cba0d8ba4afb8.txt: state-space attitude model (x1' = x2, x2' = f1 + b1 U2 + d_phi,
likewise theta, psi), Table 1 (I 0.03/0.03/0.04 kg m^2, k_phi 0.01 N m s/rad), Table 2
(sliding-mode backstepping per channel), the hybrid filter and robust compensator (after
Table 2), Table 3 (fault tolerance). Per channel (roll shown; eta = Euler angle, ZYX):

    z1 = eta - eta_d,  alpha = -c1 z1 + eta_d_dot,  z2 = eta_dot - alpha            (Table 2)
    alpha_dot = -c1 (eta_dot - eta_d_dot) + eta_d_ddot
    s = z2 + lambda z1                                                               (Table 2)
    backstepping_002:  v = alpha_dot - z1 - c2 z2              (002's first row, classic BS)
    smb_002:           v = alpha_dot - lambda (z2 - c1 z1) - k1 tanh(s / Phi) - k2 s - d_hat/I
    U = I (v - f),  f = (I_y - I_z)/I_x q r - k_phi p / I_x     (b1 = 1/I_x; body rates)
    smb_pf_002:  d_hat from the particle filter (pf_estimator.py) through a low-pass Q-filter
                 (ours, as in disturbance-observer designs) + u_R = F(s)(-a_N z1)
    smb_ft_002:  smb_pf_002 + Table 3: f_hat' = -gamma e,  U_m = U - I f_hat + beta e,
                 e = eta_d - eta

Conventions and reconstruction notes:
- z1 = eta - eta_d as 002 writes it (then alpha = -c1 z1 + eta_d_dot is the stabilising sign:
  z1' = -c1 z1 + z2). With the opposite error, x_d - x, alpha would need +c1 z1.
- 002 prints -lambda z2 in U2; s' = -k1 sign(s) - k2 s exactly needs -lambda z1' = -lambda (z2 -
  c1 z1). We use the exact form, so the reaching law holds as written; 002's printed form leaves
  a -lambda c1 z1 term in s' (still stable: poles of [[-(lambda+c1), 1], [-lambda c1, -k2]]).
- sign(s) is replaced by tanh(s / Phi) (boundary layer Phi, rad/s) against chattering.
- d in 002's model is in x2' (rad/s^2); the estimator works in torque (N m), so d_hat/I here.
- x2 = eta_dot (Euler rates from the body rates, rotation.euler_rates); f_i use the body rates
  (002's small-angle model, in which they coincide). Rotor gyroscopic terms are left to d_hat.
- Robust compensator: 002 writes u_R = F(s)(-a_N eta) with eta "the attitude angle". Feeding back
  the angle itself would bias every non-zero reference, so we read eta as the attitude error z1;
  F(s) = w_f / (s + w_f) (002 gives no F). u_R is a torque (N m), a_N in N m/rad.
- Table 3 as printed has e_phi = phi - phi_d and U + beta e, f_hat' = -gamma e: with that error
  both are positive feedback. They are consistent (and Lyapunov-stable) with e = phi_d - phi,
  which we use. f_hat is an additive channel fault in x2' units (rad/s^2), compensated as d_hat.
- Sensor faults (002's test: 0.2 rad roll *sensor* bias at t = 10 s) are not observable from the
  angle error that Table 3 uses: any law then tracks the biased angle and the true attitude is
  off by the bias. smb_ft_002 adds (ours, not 002) a gyro-consistency estimate b_hat of the
  angle-sensor bias: eta_g' = eta_dot(gyro) + kappa (eta_m - b_hat - eta_g), b_hat' = gamma_s
  (eta_m - eta_g - b_hat); the law uses eta_m - b_hat. gamma_sensor_1_s = 0 switches it off.

Position references: ``update(est, ref, dt)`` runs the baseline_pid position/velocity loops
(pid.py, PX4 MPC_* defaults) -> acceleration -> (phi_d, theta_d) (smc.desired_tilt) and thrust,
then the attitude law. ``update_attitude(est, att_ref, dt)`` is the attitude-level entry point.
Gains: 002 gives none ("tuned via trial and error"); ours are chosen for ~1 s settling within
seed002's torque authority and listed in docs/controllers/backstepping002.md.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from mavcore.model.trajectories.attitude import AttitudeReference
from .base import (G_M_S2, AttitudeController, Gains, Law, ModelParams, ReferenceSample,
                   TorqueCommand, VehicleEstimate, clamp, clean_estimate, clean_reference, dt_or,
                   finite)
from mavcore.model.rotation import euler_rates, q_to_euler
from .pf_estimator import ParticleDisturbanceEstimator, PfConfig
from .pid import BaselinePid, PidGains
from .smc import desired_tilt, wrap_pi

Vec3 = tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class Bs002Gains(Gains):
    c1_1_s: float = 4.0                 # virtual control gain c_1 (Table 2); chosen
    c2_1_s: float = 10.0                # classic backstepping z2 gain (backstepping_002); chosen
    lambda_1_s: float = 3.0             # sliding surface lambda (Table 2); chosen
    k1_rad_s2: float = 1.0              # switching gain k_1 (Table 2 k_1, k_3, k_5); chosen
    k2_1_s: float = 7.0                 # exponential reaching gain k_2 (k_4, k_6); chosen
    phi_rad_s: float = 0.2              # boundary layer of tanh(s / Phi); chosen
    k_drag_nm_s_rad: float = 0.01       # 002 Table 1 k_phi = k_theta = k_psi
    a_n_nm_rad: float = 0.0             # robust compensator a_N (0 off; hybrid sets it)
    comp_lp_hz: float = 2.0             # F(s) = w_f/(s + w_f) of the compensator; chosen
    beta_nm_rad: float = 0.0            # Table 3 beta (0 off; smb_ft_002 sets it)
    gamma_rad_s3: float = 0.0           # Table 3 gamma, f_hat' = -gamma e (0 off)
    f_hat_max_rad_s2: float = 40.0      # bound of f_hat (a projection 002 does not have)
    gamma_sensor_1_s: float = 0.0       # sensor-bias estimate rate (ours; 0 off)
    kappa_sensor_1_s: float = 0.05      # re-anchoring of the gyro-propagated angle (ours)
    sensor_bias_max_rad: float = 0.5    # bound of b_hat
    use_pf: float = 0.0                 # 1: d_hat from the particle filter (smb_pf_002)
    pf_particles: int = 100             # 002 simulation section
    pf_rao_blackwellized: float = 1.0   # 1: RBPF (002), 0: plain bootstrap PF
    pf_actuator_tau_s: float = 0.03     # torque lag the PF assumes (seed002 motor_tau_s; 0 ideal)
    d_hat_lp_hz: float = 10.0           # Q-filter on d_hat before feed-forward (0 off); chosen
    torque_max_frd_nm: tuple = ()       # command clamp; () = the model's max_torque_frd_nm
    tilt_max_rad: float = math.radians(35.0)   # outer loop tilt limit; chosen


HYBRID = {"use_pf": 1.0, "a_n_nm_rad": 0.3}
FAULT_TOLERANT = {**HYBRID, "beta_nm_rad": 0.3, "gamma_rad_s3": 4.0, "gamma_sensor_1_s": 5.0}
PAPER_TORQUE_MAX_NM = (5.0, 5.0, 5.0)   # 002 Table 1, for the ideal-actuator mode only


class Backstepping002:
    """002's comparison laws on one per-channel backstepping core (see the module docstring)."""

    name = "backstepping_002"
    mode = "torque"
    sliding = False

    def __init__(self, model: ModelParams, gains: Bs002Gains) -> None:
        self.model, self.gains = model, gains
        tm = tuple(gains.torque_max_frd_nm) or tuple(model.max_torque_frd_nm)
        self._tau_max: Vec3 = (float(tm[0]), float(tm[1]), float(tm[2]))
        self._pos = BaselinePid(model, PidGains(tilt_max_rad=gains.tilt_max_rad))
        self._pf = (ParticleDisturbanceEstimator(
            model.inertia_kg_m2, (gains.k_drag_nm_s_rad,) * 3,
            PfConfig(particles=int(gains.pf_particles),
                     rao_blackwellized=gains.pf_rao_blackwellized >= 0.5,
                     actuator_tau_s=gains.pf_actuator_tau_s))
            if gains.use_pf >= 0.5 else None)
        self.reset()

    def reset(self) -> None:
        self._pos.reset()
        if self._pf is not None:
            self._pf.reset()
        self._last_tau: Vec3 = (0.0, 0.0, 0.0)
        self._comp = [0.0, 0.0, 0.0]
        self._f_hat = [0.0, 0.0, 0.0]
        self._b_hat = [0.0, 0.0, 0.0]
        self._eta_g: list[float] | None = None
        self.d_hat_frd_nm: Vec3 = (0.0, 0.0, 0.0)

    # -- position entry point ------------------------------------------------------------------
    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> TorqueCommand:
        est, ref, dt = clean_estimate(est), clean_reference(ref), dt_or(dt_s)
        a = self._pos.accel_setpoint(est, ref, dt)
        phi_d, theta_d = desired_tilt(a, ref.yaw_rad, self.gains.tilt_max_rad)
        m = self.model.mass_kg
        thrust = math.sqrt((m * a[0]) ** 2 + (m * a[1]) ** 2 + (m * (a[2] - G_M_S2)) ** 2)
        att = AttitudeReference(ref.t_s, (phi_d, theta_d, ref.yaw_rad),
                                (0.0, 0.0, ref.yaw_rate_rad_s), (0.0, 0.0, ref.yaw_acc_rad_s2),
                                thrust)
        return self.update_attitude(est, att, dt)

    # -- attitude entry point ------------------------------------------------------------------
    def update_attitude(self, est: VehicleEstimate, att_ref: AttitudeReference,
                        dt_s: float) -> TorqueCommand:
        """Torque (FRD, N m) and thrust (N) tracking att_ref; est.q_wxyz as measured."""
        est, dt = clean_estimate(est), dt_or(dt_s)
        g, J = self.gains, self.model.inertia_kg_m2
        w = est.omega_frd_rad_s
        if self._pf is not None:
            raw = self._pf.update(w, self._last_tau, dt).d_hat_frd_nm
            # DOB-style Q-filter: the PF's gain is ~1 per step in a noise-free loop, so any
            # unmodelled actuator dynamics would otherwise circulate through the feed-forward.
            a = (1.0 - math.exp(-2.0 * math.pi * g.d_hat_lp_hz * dt)) if g.d_hat_lp_hz > 0 else 1.0
            d = self.d_hat_frd_nm
            self.d_hat_frd_nm = (d[0] + a * (raw[0] - d[0]), d[1] + a * (raw[1] - d[1]),
                                 d[2] + a * (raw[2] - d[2]))
        eta = self._corrected_angles(q_to_euler(est.q_wxyz), w, dt)
        eta_dot = euler_rates(eta[0], eta[1], w)
        f = ((J[1] - J[2]) / J[0] * w[1] * w[2] - g.k_drag_nm_s_rad * w[0] / J[0],
             (J[2] - J[0]) / J[1] * w[0] * w[2] - g.k_drag_nm_s_rad * w[1] / J[1],
             (J[0] - J[1]) / J[2] * w[0] * w[1] - g.k_drag_nm_s_rad * w[2] / J[2])
        tau = []
        for i in range(3):
            ref_i, rd_i, ra_i = (finite(att_ref.euler_rad[i]), finite(att_ref.rates_rad_s[i]),
                                 finite(att_ref.acc_rad_s2[i]))
            z1 = wrap_pi(eta[i] - ref_i)
            alpha = -g.c1_1_s * z1 + rd_i
            z2 = eta_dot[i] - alpha
            alpha_dot = -g.c1_1_s * (eta_dot[i] - rd_i) + ra_i
            v = self._channel(i, z1, z2, alpha_dot, dt)
            tau.append(J[i] * (v - f[i]) + self._extra_torque(i, z1, dt))
        out = tuple(clamp(finite(tau[i]), -self._tau_max[i], self._tau_max[i]) for i in range(3))
        self._last_tau = out                                        # type: ignore[assignment]
        thrust = clamp(finite(att_ref.thrust_n), 0.0, self.model.max_total_thrust_n)
        return TorqueCommand(thrust, out)                           # type: ignore[arg-type]

    def _channel(self, i: int, z1: float, z2: float, alpha_dot: float, dt: float) -> float:
        """Desired Euler acceleration (rad/s^2) of channel i."""
        g = self.gains
        if not self.sliding:
            return alpha_dot - z1 - g.c2_1_s * z2
        s = z2 + g.lambda_1_s * z1
        d_acc = self.d_hat_frd_nm[i] / self.model.inertia_kg_m2[i]
        return (alpha_dot - g.lambda_1_s * (z2 - g.c1_1_s * z1)
                - g.k1_rad_s2 * math.tanh(s / g.phi_rad_s) - g.k2_1_s * s - d_acc)

    def _extra_torque(self, i: int, z1: float, dt: float) -> float:
        """Robust compensator u_R and Table 3's fault terms (N m); all zero unless enabled."""
        g, J = self.gains, self.model.inertia_kg_m2
        a = 1.0 - math.exp(-2.0 * math.pi * g.comp_lp_hz * dt)
        self._comp[i] += a * (-g.a_n_nm_rad * z1 - self._comp[i])
        e = -z1                                    # Table 3's e = eta_d - eta (module docstring)
        self._f_hat[i] = clamp(self._f_hat[i] - g.gamma_rad_s3 * e * dt,
                               -g.f_hat_max_rad_s2, g.f_hat_max_rad_s2)
        return self._comp[i] - J[i] * self._f_hat[i] + g.beta_nm_rad * e

    def _corrected_angles(self, eta_m: Vec3, w: Vec3, dt: float) -> Vec3:
        """Measured angles minus the sensor-bias estimate b_hat (ours; identity when off)."""
        g = self.gains
        if g.gamma_sensor_1_s <= 0.0:
            return eta_m
        if self._eta_g is None:
            self._eta_g = list(eta_m)
        corr = tuple(eta_m[i] - self._b_hat[i] for i in range(3))
        rates = euler_rates(corr[0], corr[1], w)
        for i in range(3):
            innov = wrap_pi(eta_m[i] - self._eta_g[i] - self._b_hat[i])
            self._b_hat[i] = clamp(self._b_hat[i] + g.gamma_sensor_1_s * innov * dt,
                                   -g.sensor_bias_max_rad, g.sensor_bias_max_rad)
            self._eta_g[i] = wrap_pi(self._eta_g[i] + rates[i] * dt + g.kappa_sensor_1_s
                                     * wrap_pi(eta_m[i] - self._b_hat[i] - self._eta_g[i]) * dt)
        return (eta_m[0] - self._b_hat[0], eta_m[1] - self._b_hat[1],
                wrap_pi(eta_m[2] - self._b_hat[2]))

    def estimate_named_values(self) -> dict[str, float]:
        """The disturbance estimate the law feeds forward, for the wire (the node publishes it
        during RUN, docs/protocol.md): d_hat (N m, FRD roll / pitch / yaw, after the Q-filter)
        as DHAT_X / DHAT_Y / DHAT_Z; nothing without the particle filter."""
        if self._pf is None:
            return {}
        return {f"DHAT_{a}": float(v) for a, v in zip("XYZ", self.d_hat_frd_nm)}

    @property
    def sensor_bias_rad(self) -> Vec3:
        return (self._b_hat[0], self._b_hat[1], self._b_hat[2])


class SlidingModeBackstepping002(Backstepping002):
    name = "smb_002"
    sliding = True


class HybridSmb002(SlidingModeBackstepping002):
    name = "smb_pf_002"


class FaultTolerantSmb002(SlidingModeBackstepping002):
    name = "smb_ft_002"


def _factory(cls: type, preset: dict):
    def make(model_airframe: Any, **gains: Any) -> Backstepping002:
        return cls(ModelParams.of(model_airframe), Bs002Gains.build(**{**preset, **gains}))
    make.__name__ = cls.name
    return make


_ATT = (AttitudeController,)
LAWS = (Law("backstepping_002", 2, _factory(Backstepping002, {}), _ATT),
        Law("smb_002", 10, _factory(SlidingModeBackstepping002, {}), _ATT),
        Law("smb_pf_002", 12, _factory(HybridSmb002, HYBRID), _ATT),
        Law("smb_ft_002", 11, _factory(FaultTolerantSmb002, FAULT_TOLERANT), _ATT))
__all__ = ["Bs002Gains", "Backstepping002", "SlidingModeBackstepping002", "HybridSmb002",
           "FaultTolerantSmb002", "HYBRID", "FAULT_TOLERANT", "PAPER_TORQUE_MAX_NM", "LAWS"]
