"""Fixed-time disturbance observer (FTDO) of seed 004, vector form.

Source: 004_cf4a66b9fcae3b79.txt, "Fixed-Time Disturbance Observer" paragraph (the observer
equations, sig^a, alpha1 = 1 - 1/(1+mu), alpha2 = 1 + 1/(1+mu)); it is applied to the payload
translation (Delta_v), the swing (Delta_omega) and the vehicle rotation (Delta_Omega)
(offboard/controllers/ftc004.py).

The channel, per component i of an n-vector, is

    x_dot = G(t) + Delta(t)

with x = zeta measured, G the known part (the model's f + g u with the input actually applied)
and Delta the unknown disturbance. 004 prints

    eta_hat_dot = -beta1 sig^alpha1(eta_hat - zeta) - beta2 sig^alpha2(eta_hat - zeta) + G
    Delta_hat   = eta_hat + gamma (eta_hat - zeta)

Reconstruction (what we implement, why): read literally, eta_hat tracks zeta (a state, e.g.
a velocity) while Delta_hat is a rate of that state, so "eta_hat + gamma(...)" adds quantities
of different units, and a first-order observer gives Delta only through its injection term,
which has no initial value to converge from. We use the second-order form whose first line is
004's (with the estimate fed back), the bi-homogeneous "uniform robust exact differentiator"
of Cruz-Zavala, Moreno and Fridman (IEEE TAC 56(11), 2011), whose exponents are 004's
alpha1, alpha2 (alpha1 + alpha2 = 2):

    eps            = eta_hat - zeta
    phi1(eps)      = beta1 sig^alpha1(eps) + beta2 sig^alpha2(eps)
    phi2(eps)      = phi1'(eps) phi1(eps)
                   = beta1^2 alpha1 sig^(2 alpha1 - 1)(eps) + 2 beta1 beta2 eps
                     + beta2^2 alpha2 sig^(2 alpha2 - 1)(eps)
    eta_hat_dot    = G + Delta_hat - phi1(eps)                       (004's first line + Delta_hat)
    Delta_hat_dot  = -gamma phi2(eps)                                 (004's gamma: the gain of
                                                                       the estimate's stage)

With mu = 1 (alpha1 1/2, alpha2 3/2, the defaults) phi2 has the discontinuous term
beta1^2/2 sign(eps): exact for a Lipschitz Delta, converging in a time bounded uniformly in the
initial error (the 3/2 power dominates far away, the 1/2 power near zero). For mu != 1 the
first term is continuous (exponent 1 - 2/(1+mu)); mu > 1 keeps it positive.

Discretisation (honest, and stated): the observer is integrated by explicit Euler in
``substeps`` equal sub-steps per update, zeta linearly interpolated between the previous and
the current measurement and G held over it (the caller gives G of the interval just ended: the
input it applied at the previous update, with the model evaluated at the current state). Each update therefore returns the estimate at the time of the current
measurement, from measurements up to it. With the sign term of phi2 the estimate chatters by
about gamma beta1^2 alpha1 h per sub-step h; the default 10 sub-steps at 100 Hz (h = 1 ms)
keep that below a few % of the gains' scale.

Fixed-time bound (``first_order_settling_bound``): the scalar reaching dynamics
eps_dot = -beta1 sig^alpha1(eps) - beta2 sig^alpha2(eps) settle within
1 / (beta1 (1 - alpha1)) + 1 / (beta2 (alpha2 - 1)) whatever eps(0) (Polyakov, IEEE TAC 57(8),
2012, Lemma 1). The second-order observer's bound has no closed form; its test measures the
convergence time from initial errors 1000x apart (tests/test_controllers_004.py).
"""
from __future__ import annotations

import math
from typing import Sequence


def sig(x: float, a: float) -> float:
    """sig^a(x) = |x|^a sign(x) (004)."""
    if x == 0.0:
        return 0.0
    return math.copysign(abs(x) ** a, x)


def exponents(mu: float) -> tuple[float, float]:
    """(alpha1, alpha2) = (1 - 1/(1+mu), 1 + 1/(1+mu)) (004), mu > 0."""
    if not mu > 0.0:
        raise ValueError(f"FTDO mu must be > 0, got {mu!r}")
    return 1.0 - 1.0 / (1.0 + mu), 1.0 + 1.0 / (1.0 + mu)


def first_order_settling_bound(beta1: float, beta2: float, mu: float) -> float:
    """T <= 1/(beta1 (1 - alpha1)) + 1/(beta2 (alpha2 - 1)) (s) of eps_dot = -phi1(eps)."""
    a1, a2 = exponents(mu)
    return 1.0 / (beta1 * (1.0 - a1)) + 1.0 / (beta2 * (a2 - 1.0))


class Ftdo:
    """The FTDO on an n-vector channel; ``estimate`` is Delta_hat (units of x_dot)."""

    def __init__(self, n: int, beta1: float, beta2: float, gamma: float, mu: float = 1.0,
                 substeps: int = 10, limit: float = math.inf) -> None:
        self.n = n
        self.beta1, self.beta2, self.gamma = float(beta1), float(beta2), float(gamma)
        self.alpha1, self.alpha2 = exponents(mu)
        self.substeps = max(1, int(substeps))
        self.limit = float(limit)   # |Delta_hat_i| bound (projection; inf = none)
        self.reset()

    def reset(self, estimate0: Sequence[float] | None = None) -> None:
        """Forget the state; the next update starts eta_hat at zeta and Delta_hat at
        estimate0 (0 by default)."""
        self.eta: list[float] | None = None
        self.estimate = list(estimate0) if estimate0 is not None else [0.0] * self.n
        self._zeta_prev: list[float] | None = None

    def _phi(self, e: float) -> tuple[float, float]:
        b1, b2, a1, a2 = self.beta1, self.beta2, self.alpha1, self.alpha2
        phi1 = b1 * sig(e, a1) + b2 * sig(e, a2)
        if e == 0.0:
            first = 0.0
        elif a1 == 0.5:
            first = b1 * b1 * a1 * math.copysign(1.0, e)
        else:
            first = b1 * b1 * a1 * sig(e, 2.0 * a1 - 1.0)
        phi2 = first + 2.0 * b1 * b2 * e + b2 * b2 * a2 * sig(e, 2.0 * a2 - 1.0)
        return phi1, phi2

    def update(self, zeta: Sequence[float], g_known: Sequence[float],
               dt_s: float) -> tuple[float, ...]:
        """Advance by dt_s to the measurement zeta; g_known is the known part G over the
        interval just ended (the input applied since the previous update). Returns Delta_hat."""
        z = [v if v - v == 0.0 else 0.0 for v in zeta]
        gk = [v if v - v == 0.0 else 0.0 for v in g_known]
        if self.eta is None or not dt_s > 0.0:
            if self.eta is None:
                self.eta = list(z)
            self._zeta_prev = z
            return tuple(self.estimate)
        m = self.substeps
        h = dt_s / m
        zp = self._zeta_prev
        for c in range(self.n):
            eta, d, g = self.eta[c], self.estimate[c], gk[c]
            z0, z1 = zp[c], z[c]
            for j in range(m):
                zeta_j = z0 + (z1 - z0) * (j / m)
                phi1, phi2 = self._phi(eta - zeta_j)
                eta += h * (g + d - phi1)
                d -= h * self.gamma * phi2
                if d > self.limit:
                    d = self.limit
                elif d < -self.limit:
                    d = -self.limit
            # a run-away (a huge step, a non-finite input) restarts the channel at the sample
            if not (eta - eta == 0.0 and d - d == 0.0):
                eta, d = z1, 0.0
            self.eta[c], self.estimate[c] = eta, d
        self._zeta_prev = z
        return tuple(self.estimate)


__all__ = ["Ftdo", "sig", "exponents", "first_order_settling_bound"]
