"""Checks of the arguments of tisolar's Python functions, so that a wrong argument ends in an
error that names it (as the command line does), not in a ZeroDivisionError from deep inside or
a silent NaN. Numbers may be Python or NumPy scalars; a yes/no is never a number."""
from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["ArgumentError", "real", "level", "count", "probability", "sample", "columns"]


class ArgumentError(ValueError):
    """A function was given an argument it cannot use; the message names the argument."""


def real(value, name: str, *, positive: bool = False, finite: bool = True) -> float:
    """``value`` as a float: a real number (NumPy scalars too), finite, and > 0 if asked."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ArgumentError(f"{name} = {value!r} is invalid: a number is required")
    v = float(value)
    if finite and not math.isfinite(v):
        raise ArgumentError(f"{name} = {value!r} is invalid: a finite number is required")
    if positive and not v > 0:
        raise ArgumentError(f"{name} = {value!r} is invalid: a number > 0 is required")
    return v


def level(value, name: str = "level") -> float:
    """A confidence level, strictly between 0 and 1."""
    v = real(value, name)
    if not 0.0 < v < 1.0:
        raise ArgumentError(f"{name} = {value!r} is invalid: a confidence level in (0, 1) is required, e.g. 0.95")
    return v


def probability(value, name: str) -> float:
    v = real(value, name)
    if not 0.0 <= v <= 1.0:
        raise ArgumentError(f"{name} = {value!r} is invalid: a probability in [0, 1] is required")
    return v


def count(value, name: str, minimum: int = 1) -> int:
    """An integer ≥ ``minimum`` (Python or NumPy integer)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ArgumentError(f"{name} = {value!r} is invalid: an integer >= {minimum} is required")
    if int(value) < minimum:
        raise ArgumentError(f"{name} = {value!r} is invalid: an integer >= {minimum} is required")
    return int(value)


def sample(x, name: str = "x") -> np.ndarray:
    """A one-dimensional sample of numbers as a float array (NaN allowed: a missing value)."""
    try:
        v = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name}: numbers are required") from None
    if v.ndim != 1:
        raise ArgumentError(f"{name}: a one-dimensional sample is required (got shape {v.shape})")
    return v


def columns(frame, names, argument: str, *, numeric: bool = True) -> list[str]:
    """Check that ``frame`` (a DataFrame) has every column of ``names`` and that they hold numbers."""
    import pandas as pd
    if not isinstance(frame, pd.DataFrame):
        raise ArgumentError(f"a DataFrame is required, got {type(frame).__name__}")
    names = [names] if isinstance(names, str) else list(names)
    missing = [c for c in names if c not in frame.columns]
    if missing:
        raise ArgumentError(f"{argument}: {missing} not among the table's columns")
    if numeric:
        words = [c for c in names if not (pd.api.types.is_numeric_dtype(frame[c]) or pd.api.types.is_bool_dtype(frame[c]))]
        if words:
            raise ArgumentError(f"{argument}: {words} do not hold numbers")
    return names
