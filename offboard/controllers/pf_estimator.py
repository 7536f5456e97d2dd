"""Hybrid disturbance estimation of seed 002: adaptive (Rao-Blackwellized) particle filter.

Source: 002_012cba0d8ba4afb8.txt, "hybrid filtering algorithm" (after Table 2): disturbance
modelled as a random walk d_dot = w_d, a particle filter approximating the posterior of the
disturbances, Rao-Blackwellized "to reduce computational load", an adaptive noise covariance
"updated every time step", 100 particles (simulation section).

Model (002's rotational dynamics, body FRD, per axis i, torques in N m):

    I omega_dot = tau - omega x (I omega) - k_drag omega + d        (002 eqs. of motion, Table 1)
    d_{k+1} = d_k + w_k,   w_k ~ N(0, q dt)                          (random walk)

The body rates are measured, so each update turns two successive rate samples into a
pseudo-measurement of the disturbance (N m):

    y_k = I (omega_k - omega_{k-1}) / dt - (tau_applied - omega_bar x I omega_bar - k omega_bar)
        = d + v,  v ~ N(0, R)

002 does not say which part is sampled and which is marginalised. Our reading: given the
random-walk intensity q the model in d is linear-Gaussian, so each particle carries a sample of
q (log-uniform prior, itself a slow random walk in log q, a few particles redrawn from the prior
every step: the adaptive part of the process noise)
and a scalar Kalman filter for d (the Rao-Blackwellised part); weights are the Kalman predictive
likelihoods N(y; m_i, P_i + R). R is adapted every step from the innovation of the mixture
(Sage-Husa residual form, forgetting factor ``r_forget``). The three axes are independent given the measured
rates, so every array is (particles, 3). ``rao_blackwellized=False`` gives the plain bootstrap
filter (particles of d itself, fixed q) for comparison.

tau_applied: the mean over the interval of the law's last torque command passed through a
first-order lag of the rotor time constant (the plant's motor_tau_s; torque ~ rotor speed^2
follows the command with about that lag); 0 for the harness's ideal-actuator mode.

Pure: numpy only, the random generator seeded from ``seed`` at reset (same inputs -> same output).
"""
from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

Vec3 = tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class PfConfig:
    """Particle-filter settings (units in names; 002 gives only the particle count)."""

    particles: int = 100                # 002 simulation section
    rao_blackwellized: bool = True      # 002: RBPF
    log_q_min: float = math.log(1e-4)   # prior of q, (N m)^2 / s; chosen
    log_q_max: float = math.log(1e1)
    log_q_jitter: float = 0.05          # random walk of log q per update; chosen
    prior_mix_frac: float = 0.05        # particles whose q is redrawn from the prior per update
    q_plain_nm2_s: float = 0.5          # q of the plain (non-RB) filter; chosen
    r_init_nm2: float = 1e-3            # initial R; chosen
    r_min_nm2: float = 1e-6             # floor of the adaptive R (noise-free sim); chosen
    r_forget: float = 0.02              # Sage-Husa forgetting factor per update; chosen
    d_max_nm: float = 5.0               # |d_hat| bound: 002's torque range (Table 1)
    actuator_tau_s: float = 0.03        # lag of the applied torque (seed002 motor_tau_s)
    resample_ess_frac: float = 0.5      # resample an axis when ESS < frac * N
    seed: int = 2


class DisturbanceEstimate(NamedTuple):
    """Disturbance torque estimate (body FRD, N m), its standard deviation (N m), the adapted
    measurement variance R ((N m)^2), the posterior mean of q ((N m)^2/s) and the effective
    sample size per axis."""

    d_hat_frd_nm: Vec3
    std_frd_nm: Vec3
    r_nm2: Vec3
    q_nm2_s: Vec3
    ess: Vec3


ZERO_ESTIMATE = DisturbanceEstimate((0.0,) * 3, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3)


def _t3(a: np.ndarray) -> Vec3:
    return (float(a[0]), float(a[1]), float(a[2]))


class ParticleDisturbanceEstimator:
    """Adaptive (RB) particle filter of (d_phi, d_theta, d_psi), body FRD torques in N m."""

    def __init__(self, inertia_kg_m2: Vec3, k_drag_nm_s_rad: Vec3,
                 config: PfConfig = PfConfig()) -> None:
        self.inertia = np.asarray(inertia_kg_m2, dtype=float)
        self.k_drag = np.asarray(k_drag_nm_s_rad, dtype=float)
        self.config = config
        self.reset()

    def reset(self) -> None:
        c, n = self.config, self.config.particles
        self._rng = np.random.default_rng(c.seed)
        self._log_q = self._rng.uniform(c.log_q_min, c.log_q_max, (n, 3))
        self._m = np.zeros((n, 3))                 # per-particle mean of d (RB) or d (plain)
        self._p = np.full((n, 3), 1e-2)            # per-particle variance of d (RB only)
        self._logw = np.full((n, 3), -math.log(n))
        self._r = np.full(3, c.r_init_nm2)
        self._prev_omega: np.ndarray | None = None
        self._tau_f = np.zeros(3)
        self.last = ZERO_ESTIMATE

    def _pseudo_measurement(self, omega: np.ndarray, dt: float, tau: np.ndarray) -> np.ndarray:
        w0 = self._prev_omega
        wb = 0.5 * (omega + w0)
        iw = self.inertia * wb
        gyro = np.cross(wb, iw)
        return self.inertia * (omega - w0) / dt - (tau - gyro - self.k_drag * wb)

    def update(self, omega_frd_rad_s: Vec3, torque_cmd_frd_nm: Vec3,
               dt_s: float) -> DisturbanceEstimate:
        """One filter step.

        omega_frd_rad_s: body rates now (FRD, rad/s); torque_cmd_frd_nm: the torque commanded
        over the interval that just ended (FRD, N m); dt_s: that interval (s, > 0).
        """
        omega = np.asarray(omega_frd_rad_s, dtype=float)
        if self._prev_omega is None or not np.all(np.isfinite(omega)):
            self._prev_omega = omega if np.all(np.isfinite(omega)) else None
            return self.last
        # Torque acting over the interval: the command through a first-order lag tau_a, exact
        # interval average cmd + (tau_0 - cmd) (tau_a / dt) (1 - e^(-dt/tau_a)).
        cmd = np.asarray(torque_cmd_frd_nm, dtype=float)
        ta = self.config.actuator_tau_s
        decay = math.exp(-dt_s / ta) if ta > 0.0 else 0.0
        mean_frac = ta / dt_s * (1.0 - decay) if ta > 0.0 else 0.0
        tau_mean = cmd + (self._tau_f - cmd) * mean_frac
        self._tau_f = cmd + (self._tau_f - cmd) * decay
        y = self._pseudo_measurement(omega, dt_s, tau_mean)
        self._prev_omega = omega
        if not np.all(np.isfinite(y)):
            return self.last
        est = self._step_rb(y, dt_s) if self.config.rao_blackwellized else self._step_plain(y, dt_s)
        if not all(math.isfinite(v) for v in est.d_hat_frd_nm):
            self.reset()
            return self.last
        self.last = est
        return est

    def _weights(self, loglik: np.ndarray) -> np.ndarray:
        lw = self._logw + loglik
        lw -= lw.max(axis=0)
        w = np.exp(lw)
        w /= w.sum(axis=0)
        return w

    def _step_rb(self, y: np.ndarray, dt: float) -> DisturbanceEstimate:
        c = self.config
        log_q = np.clip(self._log_q + c.log_q_jitter * self._rng.standard_normal(self._log_q.shape),
                        c.log_q_min, c.log_q_max)
        # Rejuvenation: in calm air q collapses to its floor; a few fresh draws from the prior
        # keep high-q hypotheses alive so that a step in d is picked up within a few updates.
        k_new = int(round(c.prior_mix_frac * c.particles))
        if k_new:
            rows = self._rng.integers(0, c.particles, (k_new, 3))
            log_q[rows, np.arange(3)] = self._rng.uniform(c.log_q_min, c.log_q_max, (k_new, 3))
        q = np.exp(log_q)
        p_pred = self._p + q * dt
        m = self._m
        nu = y - m                                  # (N, 3) innovations
        s = p_pred + self._r
        w = self._weights(-0.5 * (np.log(s) + nu * nu / s))
        k = p_pred / s
        m = np.clip(m + k * nu, -c.d_max_nm, c.d_max_nm)
        p = (1.0 - k) * p_pred
        d_hat = (w * m).sum(axis=0)
        var = (w * (p + (m - d_hat) ** 2)).sum(axis=0)
        # Sage-Husa, residual form: R ~ E[eps^2] + P_post with eps = y - d_hat (after the
        # update). The innovation form E[nu^2] - P_pred goes negative here: the few particles
        # redrawn from the prior carry a large P_pred.
        eps = y - d_hat
        self._r = np.maximum((1.0 - c.r_forget) * self._r + c.r_forget * (eps ** 2 + var),
                             c.r_min_nm2)
        ess = 1.0 / (w * w).sum(axis=0)
        q_mean = (w * q).sum(axis=0)
        self._log_q, self._m, self._p = log_q, m, p
        self._logw = np.log(np.maximum(w, 1e-300))
        self._resample(ess)
        return DisturbanceEstimate(_t3(d_hat), _t3(np.sqrt(var)), _t3(self._r), _t3(q_mean),
                                   _t3(ess))

    def _step_plain(self, y: np.ndarray, dt: float) -> DisturbanceEstimate:
        c = self.config
        m = self._m + math.sqrt(c.q_plain_nm2_s * dt) * self._rng.standard_normal(self._m.shape)
        m = np.clip(m, -c.d_max_nm, c.d_max_nm)
        w_prior = np.exp(self._logw - self._logw.max(axis=0))
        w_prior /= w_prior.sum(axis=0)
        nu_mix = y - (w_prior * m).sum(axis=0)
        nu = y - m
        w = self._weights(-0.5 * nu * nu / self._r)
        d_hat = (w * m).sum(axis=0)
        var = (w * (m - d_hat) ** 2).sum(axis=0)
        self._r = np.maximum((1.0 - c.r_forget) * self._r + c.r_forget * (nu_mix ** 2),
                             c.r_min_nm2)
        ess = 1.0 / (w * w).sum(axis=0)
        self._m = m
        self._logw = np.log(np.maximum(w, 1e-300))
        self._resample(ess)
        return DisturbanceEstimate(_t3(d_hat), _t3(np.sqrt(var)), _t3(self._r),
                                   (c.q_plain_nm2_s,) * 3, _t3(ess))

    def _resample(self, ess: np.ndarray) -> None:
        """Systematic resampling of the axes whose ESS fell below the threshold."""
        n = self.config.particles
        axes = np.nonzero(ess < self.config.resample_ess_frac * n)[0]
        if axes.size == 0:
            return
        u = (self._rng.random() + np.arange(n)) / n
        for j in axes:
            cdf = np.cumsum(np.exp(self._logw[:, j]))
            idx = np.minimum(np.searchsorted(cdf, u * cdf[-1]), n - 1)
            self._m[:, j] = self._m[idx, j]
            self._p[:, j] = self._p[idx, j]
            self._log_q[:, j] = self._log_q[idx, j]
            self._logw[:, j] = -math.log(n)


__all__ = ["PfConfig", "DisturbanceEstimate", "ParticleDisturbanceEstimator", "ZERO_ESTIMATE"]
