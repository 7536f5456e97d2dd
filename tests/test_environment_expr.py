"""Safe expression language of scenario files (sitl_plant.environment.expr)."""
import math

import numpy as np
import pytest

from sitl_plant.environment.expr import Expression, ExpressionError


def _seeded(expr: Expression, seed: int = 3) -> Expression:
    for stream, child in zip(expr.noise, np.random.SeedSequence(seed).spawn(len(expr.noise))):
        stream.reset(child)
    return expr


@pytest.mark.parametrize("t", [0.0, 0.1, 0.37, 2.5, 11.0])
def test_paper_formula_values(t):
    e = Expression("10 + 20*sin(2*pi*t)")
    assert e(t, []) == pytest.approx(10 + 20 * math.sin(2 * math.pi * t), abs=1e-12)
    e2 = Expression("0.2*sin(0.8*t) - 0.1*cos(0.6*t)**2 / 3 + exp(-t) + sqrt(abs(-t)) + step(t - 1)")
    expected = (0.2 * math.sin(0.8 * t) - 0.1 * math.cos(0.6 * t) ** 2 / 3 + math.exp(-t)
                + math.sqrt(t) + (1.0 if t >= 1 else 0.0))
    assert e2(t, []) == pytest.approx(expected, abs=1e-12)


def test_signals_and_constant_folding():
    e = Expression("0.15*D + min(t, 2) * max(1, 0)", ("D",))
    assert e(3.0, [10.0]) == pytest.approx(1.5 + 2.0)
    c = Expression("2*pi + -3 ** 2")
    assert c.is_constant and c(0.0, []) == pytest.approx(2 * math.pi - 9)


def test_rand_is_uniform_unit_interval_and_randn_normal():
    u = _seeded(Expression("rand()"))
    draws = np.array([u(0.0, []) for _ in range(20000)])
    assert draws.min() >= 0.0 and draws.max() < 1.0
    assert abs(draws.mean() - 0.5) < 0.01
    n = _seeded(Expression("randn()"))
    draws = np.array([n(0.0, []) for _ in range(20000)])
    assert abs(draws.mean()) < 0.03 and abs(draws.std() - 1.0) < 0.03


@pytest.mark.parametrize("text, fragment", [
    ("__import__('os').system('true')", "plain calls"),  # the call target is an Attribute
    ("__import__('os')", "unknown function"),
    ("().__class__", "not allowed"),
    ("open('x')", "unknown function"),
    ("x + 1", "unknown name"),
    ("sin(t, 2)", "takes 1 argument"),
    ("rand(3)", "takes no arguments"),
    ("sin(x=t)", "plain calls"),
    ("[1, 2][0]", "not allowed"),
    ("lambda: 1", "not allowed"),
    ("t if t else 1", "not allowed"),
    ("'a' * 3", "not a number"),
    ("True + 1", "not a number"),
    ("1 +", "cannot parse"),
    ("sqrt(-1)", "fails"),
])
def test_rejects_everything_outside_the_whitelist(text, fragment):
    with pytest.raises(ExpressionError, match=fragment):
        Expression(text)


def test_noise_before_seeding_is_an_error():
    with pytest.raises(RuntimeError, match="reset"):
        Expression("rand()")(0.0, [])
