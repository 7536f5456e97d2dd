"""Safe time-function expressions for scenario files (no eval, no exec).

A scenario writes a disturbance as the paper does, e.g. ``"10 + 20*sin(2*pi*t) + rand()"`` (seed 001
eq. 29).  The text is parsed with :func:`ast.parse` and every node is checked against a whitelist;
the accepted tree is then turned into nested Python closures that work on plain floats, so a
sample costs a few closure calls and no interpreter of untrusted code ever runs.

Grammar (docs/scenarios.md, "Expressions"):

- numbers; the names ``t`` (scenario time, s), ``pi``, ``e``; names of signals defined earlier in
  the same file;
- ``+ - * / **`` and unary ``+ -``;
- functions ``sin cos tan tanh exp log sqrt abs`` (one argument), ``min max`` (two),
  ``step(x)`` (1.0 where x >= 0 else 0.0);
- noise ``rand()`` (uniform on [0, 1), as MATLAB's rand in seed 001) and ``randn()`` (standard
  normal); each occurrence is its own stream drawn from the scenario's seed, one fresh value per
  call of :meth:`Expression.__call__` (i.e. per physics step, held over the step).

Sub-trees without ``t``, signals or noise are folded to constants at load time.
"""
from __future__ import annotations

import ast
import math
import operator
from typing import Callable

from mavcore.model.noise import NoiseStream

# A compiled node: f(t_s, signals) -> float, signals being the values of earlier signals.
Node = Callable[[float, list], float]

_CONSTANTS = {"pi": math.pi, "e": math.e}
_FUNCS_1 = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "tanh": math.tanh,
            "exp": math.exp, "log": math.log, "sqrt": math.sqrt, "abs": abs,
            "step": lambda x: 1.0 if x >= 0.0 else 0.0}
_FUNCS_2 = {"min": min, "max": max}
_NOISE = {"rand": "uniform", "randn": "normal"}
_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}


class ExpressionError(ValueError):
    """The text is not a valid expression; the message says what and how to fix it."""


class Expression:
    """A compiled, callable time function ``f(t_s, signals) -> float``.

    ``noise`` lists the noise streams it owns, in the order they appear in the text, so the
    scenario can re-seed them on reset.
    """

    def __init__(self, text: str, signal_names: tuple[str, ...] = ()) -> None:
        self.text = text
        self.noise: list[NoiseStream] = []
        self._signal_index = {name: i for i, name in enumerate(signal_names)}
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            raise ExpressionError(f"cannot parse {text!r}: {exc.msg}; write e.g. "
                                  f"'10 + 20*sin(2*pi*t)'") from None
        fn, const = self._compile(tree.body)
        self.is_constant = const is not None
        self._fn = (lambda t, s, c=const: c) if const is not None else fn

    def __call__(self, t_s: float, signals: list) -> float:
        return self._fn(t_s, signals)

    # Each _compile returns (closure, folded constant or None).
    def _compile(self, node: ast.AST) -> tuple[Node, float | None]:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise ExpressionError(f"in {self.text!r}: {node.value!r} is not a number")
            value = float(node.value)
            return (lambda t, s: value), value
        if isinstance(node, ast.Name):
            return self._name(node.id)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            fn, const = self._compile(node.operand)
            if isinstance(node.op, ast.UAdd):
                return fn, const
            if const is not None:
                return (lambda t, s, c=-const: c), -const
            return (lambda t, s: -fn(t, s)), None
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            return self._binop(_BINOPS[type(node.op)], node)
        if isinstance(node, ast.Call):
            return self._call(node)
        raise ExpressionError(
            f"in {self.text!r}: {type(node).__name__} is not allowed; only numbers, t, pi, e, "
            f"earlier signals, + - * / **, {', '.join(sorted(_FUNCS_1 | _FUNCS_2))}, "
            f"rand(), randn()")

    def _name(self, name: str) -> tuple[Node, float | None]:
        if name == "t":
            return (lambda t, s: t), None
        if name in _CONSTANTS:
            value = _CONSTANTS[name]
            return (lambda t, s: value), value
        if name in self._signal_index:
            i = self._signal_index[name]
            return (lambda t, s: s[i]), None
        known = ["t", *_CONSTANTS, *self._signal_index]
        raise ExpressionError(f"in {self.text!r}: unknown name {name!r}; known names are "
                              f"{', '.join(known)} (signals must be defined before use)")

    def _binop(self, op: Callable[[float, float], float],
               node: ast.BinOp) -> tuple[Node, float | None]:
        fa, ca = self._compile(node.left)
        fb, cb = self._compile(node.right)
        if ca is not None and cb is not None:
            value = self._fold(op, ca, cb)
            return (lambda t, s: value), value
        # Specialise constant operands: they are the common case (20*sin(...)) and save a call.
        if ca is not None:
            return (lambda t, s: op(ca, fb(t, s))), None
        if cb is not None:
            return (lambda t, s: op(fa(t, s), cb)), None
        return (lambda t, s: op(fa(t, s), fb(t, s))), None

    def _fold(self, op: Callable[[float, float], float], a: float, b: float) -> float:
        try:
            return float(op(a, b))
        except (ArithmeticError, ValueError) as exc:
            raise ExpressionError(f"in {self.text!r}: constant part fails: {exc}") from None

    def _call(self, node: ast.Call) -> tuple[Node, float | None]:
        name = node.func.id if isinstance(node.func, ast.Name) else None
        if node.keywords or name is None:
            raise ExpressionError(f"in {self.text!r}: only plain calls like sin(x) are allowed")
        if name not in _NOISE and name not in _FUNCS_1 and name not in _FUNCS_2:
            raise ExpressionError(f"in {self.text!r}: unknown function {name!r}; use one of "
                                  f"{', '.join(sorted(_FUNCS_1 | _FUNCS_2))}, rand, randn")
        args = [self._compile(a) for a in node.args]
        if name in _NOISE:
            if args:
                raise ExpressionError(f"in {self.text!r}: {name}() takes no arguments")
            stream = NoiseStream(_NOISE[name])
            self.noise.append(stream)
            return (lambda t, s: stream.next()), None
        arity, func = (1, _FUNCS_1[name]) if name in _FUNCS_1 else (2, _FUNCS_2[name])
        if len(args) != arity:
            raise ExpressionError(f"in {self.text!r}: {name}() takes {arity} argument(s), "
                                  f"got {len(args)}")
        if all(c is not None for _, c in args):
            try:
                value = float(func(*(c for _, c in args)))
            except (ArithmeticError, ValueError) as exc:
                raise ExpressionError(f"in {self.text!r}: {name}() fails: {exc}") from None
            return (lambda t, s: value), value
        if arity == 1:
            fa = args[0][0]
            return (lambda t, s: func(fa(t, s))), None
        fa, fb = args[0][0], args[1][0]
        return (lambda t, s: func(fa(t, s), fb(t, s))), None
