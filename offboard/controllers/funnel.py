"""The decaying error funnel of seed 004 and its barrier-Lyapunov error transform.

Source: 004_cf4a66b9fcae3b79.txt, "output constraints" paragraph: the performance function
kappa(t) = (kappa0 - kappa_inf) e^(-l t) + kappa_inf (004's table: kappa0 0.3 m, kappa_inf
0.02 m, l 0.8), the constraint -kappa(t) < e_p(t) < kappa(t) per axis, the BLF
V_B = 1/2 log(kappa^2 / (kappa^2 - e^2)) (+ the same for the lower bound), and the transformed
error xi = F(e_p) "derived from the BLF structure" that the sliding surface uses.

Reconstruction (004 does not print F): with equal lower and upper bounds, as 004's test uses,
dV_B/de = 2 e / (kappa^2 - e^2), the term every BLF backstepping design carries as its
transformed error. We use it scaled by kappa^2 / 2 so that xi is in metres and equals e near
the funnel's centre (gains in 1/s then mean what they mean for e):

    xi = kappa^2 e / (kappa^2 - e^2)                  (|e| < kappa; xi -> +-inf at the wall)

It is odd, strictly increasing in e, zero only at e = 0, and bounded xi implies |e| < kappa:
driving xi to zero keeps the error inside the funnel. (The log transform
xi = kappa atanh(e / kappa) has the same properties; the rational form is the BLF's own gradient
and needs no transcendental function, and its derivatives below are rational too.)

Derivatives (D = kappa^2 - e^2), for the sliding surface s = xi_dot + H(xi) and its derivative:

    A  = d xi / d e     = kappa^2 (kappa^2 + e^2) / D^2
    B  = d xi / d kappa = -2 kappa e^3 / D^2
    xi_dot  = A e_dot + B kappa_dot
    xi_ddot = A e_ddot + M,
    M  = A_e e_dot^2 + 2 A_k e_dot kappa_dot + B_k kappa_dot^2 + B kappa_ddot
    A_e = 2 kappa^2 e (3 kappa^2 + e^2) / D^3,  A_k = B_e = -2 kappa e^2 (3 kappa^2 + e^2) / D^3,
    B_k = 2 e^3 (3 kappa^2 + e^2) / D^3

The log transform (``transform_log``, ftc_004's default since the plant's payload physics):
xi = kappa atanh(e / kappa), A = kappa^2 / (kappa^2 - e^2): its gain grows as 1 / D instead of
1 / D^2 (3.3 instead of 18 at 004's e = 0.25 m, kappa = 0.3 m). Beyond |e| = ``inside`` kappa
(0.9 by default) it is continued by its tangent in rho = e / kappa (A frozen at
1 / (1 - inside^2), M = B kappa_ddot only): bounded where the cascade's commands saturate
anyway, so the loop's gain does not run away at the wall (reconstruction, not in 004).

Outside the funnel (|e| >= kappa, which a sampled loop can reach) the transform is not
defined: ``transform`` evaluates it at e clipped to ``inside`` kappa (0.999 by default), so the
law keeps pushing back with its largest effort, and the ``FunnelMonitor`` counts the update as
a violation with the amount |e| - kappa.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Sequence


class Funnel(NamedTuple):
    """kappa(t) = (kappa0 - kappa_inf) e^(-l t) + kappa_inf (m), 004's values by default."""

    kappa0_m: float = 0.3
    kappa_inf_m: float = 0.02
    decay_1_s: float = 0.8

    def at(self, t_s: float) -> tuple[float, float, float]:
        """(kappa, kappa_dot, kappa_ddot) at t_s (s; t < 0 counts as 0)."""
        t = t_s if t_s > 0.0 else 0.0
        a = (self.kappa0_m - self.kappa_inf_m) * math.exp(-self.decay_1_s * t)
        return a + self.kappa_inf_m, -self.decay_1_s * a, self.decay_1_s ** 2 * a


class Transformed(NamedTuple):
    """xi, xi_dot, A = d xi/d e and M (xi_ddot = A e_ddot + M) of one axis."""

    xi: float
    xi_dot: float
    a: float
    m: float


def transform_log(e: float, e_dot: float, kappa: float, kappa_dot: float, kappa_ddot: float,
                  inside: float = 0.9) -> Transformed:
    """The log-type BLF transform xi = kappa atanh(e / kappa) of error e (m) at rate e_dot (m/s)
    in the funnel kappa (module doc); beyond |e| = ``inside`` kappa continued by its tangent in
    rho = e / kappa, xi = kappa (atanh(rho_m) + (rho - rho_m) / (1 - rho_m^2)): the gain A
    frozen at 1 / (1 - rho_m^2), its derivatives zero (module doc)."""
    rho = e / kappa
    if -inside <= rho <= inside:
        k2, e2 = kappa * kappa, e * e
        d = k2 - e2
        d2 = d * d
        at = math.atanh(rho)
        a = k2 / d
        b = at - e * kappa / d
        a_e = 2.0 * k2 * e / d2
        a_k = -2.0 * kappa * e2 / d2
        b_k = 2.0 * e2 * e / d2
        m = a_e * e_dot * e_dot + 2.0 * a_k * e_dot * kappa_dot + b_k * kappa_dot ** 2 \
            + b * kappa_ddot
        return Transformed(kappa * at, a * e_dot + b * kappa_dot, a, m)
    rm = math.copysign(inside, rho)
    a = 1.0 / (1.0 - inside * inside)
    at = math.atanh(rm)
    b = at - a * rm                       # d xi / d kappa, constant out here
    return Transformed(kappa * at + a * (e - rm * kappa), a * e_dot + b * kappa_dot, a,
                       b * kappa_ddot)


def transform(e: float, e_dot: float, kappa: float, kappa_dot: float, kappa_ddot: float,
              inside: float = 0.999) -> Transformed:
    """The rational BLF transform xi = kappa^2 e / (kappa^2 - e^2) of error e (m) at rate
    e_dot (m/s) in the funnel kappa (module doc)."""
    lim = inside * kappa
    if e > lim:
        e = lim
    elif e < -lim:
        e = -lim
    k2, e2 = kappa * kappa, e * e
    d = k2 - e2
    d2, d3 = d * d, d * d * d
    xi = k2 * e / d
    a = k2 * (k2 + e2) / d2
    b = -2.0 * kappa * e2 * e / d2
    c = 3.0 * k2 + e2
    a_e = 2.0 * k2 * e * c / d3
    a_k = -2.0 * kappa * e2 * c / d3
    b_k = 2.0 * e2 * e * c / d3
    m = a_e * e_dot * e_dot + 2.0 * a_k * e_dot * kappa_dot + b_k * kappa_dot ** 2 \
        + b * kappa_ddot
    return Transformed(xi, a * e_dot + b * kappa_dot, a, m)


class ViolationReport(NamedTuple):
    """Per axis (NED x, y, z): updates seen, updates with |e| >= kappa, and the largest
    |e| - kappa (m; 0 if never outside)."""

    updates: int
    violations: tuple[int, int, int]
    max_excess_m: tuple[float, float, float]

    @property
    def violated(self) -> bool:
        return any(self.violations)


class FunnelMonitor:
    """Counts every update at which an axis' error leaves the funnel (the node publishes it)."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.updates = 0
        self.violations = [0, 0, 0]
        self.max_excess = [0.0, 0.0, 0.0]

    def observe(self, e: Sequence[float], kappa: float) -> None:
        self.updates += 1
        for i in range(3):
            x = abs(e[i]) - kappa
            if x >= 0.0:
                self.violations[i] += 1
                if x > self.max_excess[i]:
                    self.max_excess[i] = x

    def report(self) -> ViolationReport:
        return ViolationReport(self.updates, tuple(self.violations),   # type: ignore[arg-type]
                               tuple(self.max_excess))                 # type: ignore[arg-type]


__all__ = ["Funnel", "Transformed", "transform", "transform_log", "ViolationReport", "FunnelMonitor"]
