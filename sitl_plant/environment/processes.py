"""Coloured-noise processes: first-order Gauss-Markov and Dryden turbulence filters.

Every process here is a linear filter driven by continuous white noise,

    dx/dt = A x + B w,   y = C x,   E[w(t) w(s)] = q delta(t - s),

discretised *exactly* at the step dt (Van Loan's method: x_{k+1} = Ad x_k + Lq n_k with
Ad = exp(A dt), Lq Lq^T = integral_0^dt e^{A s} B q B^T e^{A^T s} ds, n_k standard normal), so the
sampled sequence has the continuous process' statistics at any dt.  The coefficients are computed
once per distinct dt (the plant's dt is fixed, so once).  The initial state is drawn from the
stationary distribution (continuous Lyapunov equation), so statistics hold from t = 0.

First-order Gauss-Markov (sigma, correlation time tau):
    A = -1/tau, B = 1, C = 1, q = 2 sigma^2 / tau  ->  Var y = sigma^2, R(tau) = sigma^2 e^-1.
    Discrete: y_{k+1} = e^{-dt/tau} y_k + sigma sqrt(1 - e^{-2 dt/tau}) n_k.
    Seed 001 (eq. 28) names this process for the x/y wind; its text form d_j = d_{j-1} + A rand()
    is a random walk, see sitl_plant/scenarios/seed001_wind.toml.

Dryden, MIL-F-8785C sec. 3.7.2 (same shape as MIL-HDBK-1797 with L_v,1797 = L_v,8785C / 2),
frozen turbulence at airspeed V, T = L / V:
    H_u(s) = sigma_u sqrt(2 T / pi) / (1 + T s)
    H_v(s) = sigma_v sqrt(T / pi) (1 + sqrt(3) T s) / (1 + T s)^2      (H_w likewise)
  with PSD convention Var = integral_0^inf |H(j omega)|^2 d omega = sigma^2, i.e. q = pi here.
  Low-altitude scales (h in ft, 10 < h < 1000): L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
  sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4.
"""
from __future__ import annotations

import math

import numpy as np

from sitl_plant.environment.noise import NoiseStream

FT_M = 0.3048
KT_M_S = 0.514444
# MIL-F-8785C fig. 11: wind speed at 20 ft for light / moderate / severe turbulence (knots).
W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}


class Filter:
    """One scalar output of order 1 or 2; continuous model (A, B, C, q) as nested tuples."""

    __slots__ = ("A", "B", "C", "q", "_dt", "_coef", "x")

    def __init__(self, A, B, C, q: float) -> None:
        self.A, self.B, self.C, self.q = (np.array(A, float), np.array(B, float),
                                          np.array(C, float), float(q))
        self._dt = None
        self._coef = None
        self.x = [0.0] * len(B)

    def stationary_cov(self) -> np.ndarray:
        bqb = self.q * np.outer(self.B, self.B)
        from scipy.linalg import solve_continuous_lyapunov  # lazy: scipy costs ~0.15 s of start-up
        return solve_continuous_lyapunov(self.A, -bqb)

    def stationary_var(self) -> float:
        """Variance of the output y in the stationary state (the model's sigma^2)."""
        return float(self.C @ self.stationary_cov() @ self.C)

    def discretise(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(Ad, Lq) for step dt_s by Van Loan's method (exact for piecewise-white input)."""
        n = len(self.B)
        m = np.zeros((2 * n, 2 * n))
        m[:n, :n] = -self.A
        m[:n, n:] = self.q * np.outer(self.B, self.B)
        m[n:, n:] = self.A.T
        from scipy.linalg import expm   # lazy, as above: only scenarios with a process need it
        e = expm(m * dt_s)
        ad = e[n:, n:].T
        qd = ad @ e[:n, n:]
        w, v = np.linalg.eigh(0.5 * (qd + qd.T))
        # Any square root of Qd gives the right covariance; eigh tolerates a nearly singular Qd.
        return ad, v * np.sqrt(np.clip(w, 0.0, None))

    def reset(self, stream: NoiseStream) -> None:
        w, v = np.linalg.eigh(self.stationary_cov())
        root = v * np.sqrt(np.clip(w, 0.0, None))
        self.x = (root @ np.array([stream.next() for _ in self.B])).tolist()

    def step(self, dt_s: float, stream: NoiseStream) -> float:
        """Return y for the current step, then advance the state by dt_s (no advance if dt <= 0)."""
        x = self.x
        c = self.C
        y = float(c[0]) * x[0] if len(x) == 1 else float(c[0]) * x[0] + float(c[1]) * x[1]
        if dt_s <= 0.0:
            return y
        # Tolerant compare: a dt recomputed from float times jitters in the last bits, and a
        # fresh expm per step would cost ~100 us.
        if self._dt is None or abs(dt_s - self._dt) > 1e-9 * self._dt:
            ad, lq = self.discretise(dt_s)
            self._dt = dt_s
            self._coef = (ad.tolist(), lq.tolist(), c.tolist())
        ad, lq, _ = self._coef
        if len(x) == 1:
            x[0] = ad[0][0] * x[0] + lq[0][0] * stream.next()
        else:
            n0, n1 = stream.next(), stream.next()
            x0, x1 = x
            x[0] = ad[0][0] * x0 + ad[0][1] * x1 + lq[0][0] * n0 + lq[0][1] * n1
            x[1] = ad[1][0] * x0 + ad[1][1] * x1 + lq[1][0] * n0 + lq[1][1] * n1
        return y


def gauss_markov(sigma: float, tau_s: float) -> Filter:
    """First-order Gauss-Markov filter: stationary std sigma, autocorrelation e^{-|lag|/tau_s}."""
    return Filter(((-1.0 / tau_s,),), (1.0,), (1.0,), 2.0 * sigma * sigma / tau_s)


def dryden_u(sigma: float, length_m: float, airspeed_m_s: float) -> Filter:
    """MIL-F-8785C longitudinal gust filter H_u (first order)."""
    T = length_m / airspeed_m_s
    k = sigma * math.sqrt(2.0 * T / math.pi)
    return Filter(((-1.0 / T,),), (1.0,), (k / T,), math.pi)


def dryden_vw(sigma: float, length_m: float, airspeed_m_s: float) -> Filter:
    """MIL-F-8785C lateral / vertical gust filter H_v = H_w (second order)."""
    T = length_m / airspeed_m_s
    k = sigma * math.sqrt(T / math.pi)
    # Controllable canonical form of k (1 + sqrt3 T s) / (T^2 s^2 + 2 T s + 1).
    A = ((0.0, 1.0), (-1.0 / (T * T), -2.0 / T))
    C = (k / (T * T), k * math.sqrt(3.0) / T)
    return Filter(A, (0.0, 1.0), C, math.pi)


def dryden_low_altitude(altitude_m: float, w20_m_s: float) -> tuple[tuple, tuple]:
    """MIL-F-8785C low-altitude ((L_u, L_v, L_w) m, (sigma_u, sigma_v, sigma_w) m/s).

    Valid for 10 ft < h < 1000 ft (3.048 m to 304.8 m); the caller checks the range.
    """
    h_ft = altitude_m / FT_M
    denom = 0.177 + 0.000823 * h_ft
    l_uv_m = h_ft / denom ** 1.2 * FT_M
    sigma_w = 0.1 * w20_m_s
    sigma_uv = sigma_w / denom ** 0.4
    return (l_uv_m, l_uv_m, altitude_m), (sigma_uv, sigma_uv, sigma_w)
