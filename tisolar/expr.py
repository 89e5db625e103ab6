"""A bounded, whitelisted evaluator for the numbers users type: ``--set`` values and TOML strings.

Accepted: decimal numbers, ``+ - * /``, unary minus/plus, parentheses, integer powers with
``|exponent| <= MAX_EXPONENT`` (``x**2``, ``10**-4``), and the names in :data:`CONSTANTS`
(``pi``, ``deg`` = π/180, ``mm``, ``um``…). Everything is evaluated in floating point and every
intermediate result must be finite, so ``9**9**9`` (exponent too large), ``1/0`` (division by
zero), ``2**10000`` (overflow) and ``'ab'*3`` (not a number) are refused with an
:class:`ExprError` naming the problem, in microseconds. The text length is bounded too, so no
input can make the evaluator hang or allocate. Nothing is ever passed to Python's ``eval``.
"""
from __future__ import annotations

import ast
import math

__all__ = ["ExprError", "evaluate", "looks_numeric", "CONSTANTS", "MAX_EXPONENT", "MAX_LENGTH"]

CONSTANTS = {"pi": math.pi, "deg": math.pi / 180.0, "mm": 1e-3, "um": 1e-6}
"""Named constants [SI]: π, one degree in radians, one millimetre and one micrometre in metres."""

MAX_EXPONENT = 64
"""Largest |exponent| of ``**``; exponents must be integers (no roots of negative numbers)."""

MAX_LENGTH = 200
"""Longest accepted expression [characters]."""

_MAX_NODES = 100


class ExprError(ValueError):
    """The text is not an accepted numeric expression; the message says why."""


def _finite(x: float, text: str) -> float:
    if not math.isfinite(x):
        raise ExprError(f"{text!r}: the result is not a finite number")
    return x


def _eval(node, text: str) -> float:
    if isinstance(node, ast.Expression):
        return _eval(node.body, text)
    if isinstance(node, ast.Constant):
        # bool is an int subclass: True is not a number here
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExprError(f"{text!r}: {node.value!r} is not a number")
        return _finite(float(node.value), text)
    if isinstance(node, ast.Name):
        if node.id not in CONSTANTS:
            raise ExprError(f"{text!r}: unknown name {node.id!r}; known: {', '.join(CONSTANTS)}")
        return CONSTANTS[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _eval(node.operand, text)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp):
        a = _eval(node.left, text)
        b = _eval(node.right, text)
        op = node.op
        if isinstance(op, ast.Add):
            return _finite(a + b, text)
        if isinstance(op, ast.Sub):
            return _finite(a - b, text)
        if isinstance(op, ast.Mult):
            return _finite(a * b, text)
        if isinstance(op, ast.Div):
            if b == 0.0:
                raise ExprError(f"{text!r}: division by zero")
            return _finite(a / b, text)
        if isinstance(op, ast.Pow):
            if not b.is_integer() or abs(b) > MAX_EXPONENT:
                raise ExprError(f"{text!r}: exponents must be integers within ±{MAX_EXPONENT}, got {b:g}")
            if a == 0.0 and b < 0:
                raise ExprError(f"{text!r}: division by zero")
            try:
                return _finite(a ** int(b), text)
            except OverflowError:
                raise ExprError(f"{text!r}: the result is not a finite number") from None
    raise ExprError(f"{text!r}: only numbers, + - * / **, parentheses and {', '.join(CONSTANTS)} are allowed")


def evaluate(text: str) -> float:
    """The value of a numeric expression such as ``0.75*pi``, ``90.5*deg`` or ``2e-4``.

    Raises:
        ExprError: the text is too long, not an expression, uses anything outside the
            whitelist, or its value (or an intermediate one) is not finite.
    """
    if not isinstance(text, str):
        raise ExprError(f"{text!r} is not text")
    if len(text) > MAX_LENGTH:
        raise ExprError(f"expression of {len(text)} characters is too long (at most {MAX_LENGTH})")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise ExprError(f"{text!r} is not a number or an arithmetic expression") from None
    if sum(1 for _ in ast.walk(tree)) > _MAX_NODES:
        raise ExprError(f"{text!r}: expression too complex")
    return _eval(tree, text)


def looks_numeric(text: str) -> bool:
    """Whether ``text`` is meant as a number: it uses only digits, operators, parentheses,
    spaces, exponents and the known constant names (so ``"ideal"`` is a word, ``"1/0"`` a
    number — a wrong one)."""
    if not isinstance(text, str) or not text.strip():
        return False
    rest = text
    for name in sorted(CONSTANTS, key=len, reverse=True):
        rest = rest.replace(name, "")
    return all(c in "0123456789.+-*/()eE _" for c in rest) and any(c.isdigit() or c.isalpha() for c in text)
