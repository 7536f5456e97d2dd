"""Truncated Taylor series ("jets") of order 4: exact derivatives up to snap with plain floats.

A jet is a 5-tuple of Taylor coefficients ``(f, f', f''/2!, f'''/3!, f''''/4!)`` of a function of
time at one instant.  Sums, products, quotients, sin/cos and polynomials of jets follow the
Leibniz / chain rules exactly (this is forward-mode automatic differentiation, not a finite
difference), so every trajectory writes only its formula and gets analytic velocity,
acceleration, jerk and snap.  The arithmetic is unrolled because it runs every control tick.
"""
from __future__ import annotations

import math

Jet = tuple[float, float, float, float, float]

ZERO: Jet = (0.0, 0.0, 0.0, 0.0, 0.0)
_FACT = (1.0, 1.0, 2.0, 6.0, 24.0)


def const(c: float) -> Jet:
    """Jet of a constant."""
    return (c, 0.0, 0.0, 0.0, 0.0)


def affine(a: Jet, scale: float, offset: float = 0.0) -> Jet:
    """scale * a + offset."""
    return (scale * a[0] + offset, scale * a[1], scale * a[2], scale * a[3], scale * a[4])


def add(a: Jet, b: Jet) -> Jet:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4])


def mul(a: Jet, b: Jet) -> Jet:
    """Cauchy product of the two series (Leibniz rule)."""
    a0, a1, a2, a3, a4 = a
    b0, b1, b2, b3, b4 = b
    return (a0 * b0,
            a0 * b1 + a1 * b0,
            a0 * b2 + a1 * b1 + a2 * b0,
            a0 * b3 + a1 * b2 + a2 * b1 + a3 * b0,
            a0 * b4 + a1 * b3 + a2 * b2 + a3 * b1 + a4 * b0)


def div(a: Jet, b: Jet) -> Jet:
    """a / b by series division (b[0] must not be 0)."""
    a0, a1, a2, a3, a4 = a
    b0, b1, b2, b3, b4 = b
    q0 = a0 / b0
    q1 = (a1 - b1 * q0) / b0
    q2 = (a2 - b1 * q1 - b2 * q0) / b0
    q3 = (a3 - b1 * q2 - b2 * q1 - b3 * q0) / b0
    q4 = (a4 - b1 * q3 - b2 * q2 - b3 * q1 - b4 * q0) / b0
    return (q0, q1, q2, q3, q4)


def sin_cos_linear(rate: float, t_s: float, phase: float = 0.0) -> tuple[Jet, Jet]:
    """Jets of sin and cos of (rate * t + phase): the k-th derivative is rate^k sin(. + k pi/2)."""
    s = math.sin(rate * t_s + phase)
    c = math.cos(rate * t_s + phase)
    r2 = rate * rate / 2.0
    r3 = rate * r2 / 3.0
    r4 = rate * r3 / 4.0
    return ((s, rate * c, -r2 * s, -r3 * c, r4 * s),
            (c, -rate * s, -r2 * c, r3 * s, r4 * c))


def sin_cos(u: Jet) -> tuple[Jet, Jet]:
    """Jets of sin(u) and cos(u) for a general jet u (from s' = c u', c' = -s u')."""
    u1, u2, u3, u4 = u[1], 2.0 * u[2], 3.0 * u[3], 4.0 * u[4]   # k * u_k
    s0, c0 = math.sin(u[0]), math.cos(u[0])
    s1, c1 = u1 * c0, -u1 * s0
    s2 = (u1 * c1 + u2 * c0) / 2.0
    c2 = -(u1 * s1 + u2 * s0) / 2.0
    s3 = (u1 * c2 + u2 * c1 + u3 * c0) / 3.0
    c3 = -(u1 * s2 + u2 * s1 + u3 * s0) / 3.0
    s4 = (u1 * c3 + u2 * c2 + u3 * c1 + u4 * c0) / 4.0
    c4 = -(u1 * s3 + u2 * s2 + u3 * s1 + u4 * s0) / 4.0
    return (s0, s1, s2, s3, s4), (c0, c1, c2, c3, c4)


PolyTables = tuple[tuple[float, ...], ...]


def poly_tables(coeffs: tuple[float, ...]) -> PolyTables:
    """Precompute, for k = 0..4, the weights C(n, k) * coeffs[n] (n = k..N) of p^(k)/k!."""
    return tuple(tuple(math.comb(n, k) * coeffs[n] for n in range(k, len(coeffs)))
                 for k in range(5))


def poly_of_time(tables: PolyTables, tau: float, period_s: float) -> Jet:
    """Jet in t of p(tau) = sum coeffs[n] tau^n with tau = t / period_s (tables: poly_tables).

    The k-th Taylor coefficient in t is sum_n C(n, k) coeffs[n] tau^(n-k) / period_s^k.
    """
    out = [0.0, 0.0, 0.0, 0.0, 0.0]
    scale = 1.0
    for k in range(5):
        acc = 0.0
        for w in reversed(tables[k]):   # Horner in tau
            acc = acc * tau + w
        out[k] = acc * scale
        scale /= period_s
    return (out[0], out[1], out[2], out[3], out[4])


def derivatives(a: Jet) -> Jet:
    """Taylor coefficients -> (f, f', f'', f''', f'''')."""
    return (a[0], a[1], 2.0 * a[2], 6.0 * a[3], 24.0 * a[4])
