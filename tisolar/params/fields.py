"""Parameter declaration helpers.

Each parameter is declared once, as a dataclass field created by :func:`param`, which
carries its unit, its allowed range and a one-line doc. Validation, the DataFrame column
names, the CLI ``--set section.field=value`` paths and the documentation tables are all
derived from these declarations (Exudyn's typed parameter table is the model).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

__all__ = ["param", "validate_section", "ParamError"]


class ParamError(ValueError):
    """A parameter value is invalid; the message names the field, the value and the range."""


def param(default: Any, unit: str, doc: str, *, lo: float | None = None,
          hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
          choices: tuple | None = None, kernel: bool = False):
    """Declare one parameter.

    Args:
        default: default value (the paper's value where the paper gives one).
        unit: SI unit string shown in docs and errors, e.g. ``"N·m/rad"``; ``"-"`` if none.
        doc: one-line description.
        lo, hi: inclusive bounds (exclusive with ``lo_open``/``hi_open``); ``None`` = unbounded.
        choices: allowed values for string/enum parameters.
        kernel: the kernels read the field as it is (a member of ``Model.par``,
            :data:`tisolar.sim.kernel_params.PLAIN_PATHS`).
    """
    meta = dict(unit=unit, doc=doc, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                choices=choices, kernel=kernel)
    return dataclasses.field(default=default, metadata=meta)


def _range_text(m: dict) -> str:
    if m["choices"] is not None:
        return "one of " + ", ".join(repr(c) for c in m["choices"])
    lo = "-inf" if m["lo"] is None else repr(m["lo"])
    hi = "inf" if m["hi"] is None else repr(m["hi"])
    lb = "(" if (m["lo_open"] or m["lo"] is None) else "["
    rb = ")" if (m["hi_open"] or m["hi"] is None) else "]"
    return f"{lb}{lo}, {hi}{rb}"


def validate_section(obj, section: str) -> None:
    """Check every declared field of a section dataclass; raise :class:`ParamError`."""
    for f in dataclasses.fields(obj):
        m = f.metadata
        if not m:
            continue
        v = getattr(obj, f.name)
        where = f"{section}.{f.name}"
        if m["choices"] is not None:
            if v not in m["choices"]:
                raise ParamError(f"{where} = {v!r} is invalid: allowed {_range_text(m)}")
            continue
        if isinstance(f.default, bool):
            if not isinstance(v, (bool, int)) or v not in (0, 1, True, False):
                raise ParamError(f"{where} = {v!r} is invalid: allowed True/False")
            continue
        if isinstance(f.default, int):
            if isinstance(v, float) and v.is_integer():
                v = int(v)
                object.__setattr__(obj, f.name, v)
            if not isinstance(v, int) or isinstance(v, bool):
                raise ParamError(f"{where} = {v!r} is invalid: an integer in {_range_text(m)} is required")
        elif isinstance(f.default, float) or f.default is None:
            if v is None and f.default is None:
                continue
            if isinstance(v, bool):
                # float(True) == 1.0: a yes/no is never a quantity
                raise ParamError(f"{where} = {v!r} is invalid: a number in {_range_text(m)} is required")
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise ParamError(f"{where} = {v!r} is invalid: a number in {_range_text(m)} is required") from None
            object.__setattr__(obj, f.name, v)
        if not math.isfinite(v):
            raise ParamError(f"{where} = {v!r} is invalid: a finite number in {_range_text(m)} is required")
        lo, hi = m["lo"], m["hi"]
        bad = (lo is not None and (v < lo or (m["lo_open"] and v == lo))) or \
              (hi is not None and (v > hi or (m["hi_open"] and v == hi)))
        if bad:
            raise ParamError(f"{where} = {v!r} [{m['unit']}] is out of range: allowed {_range_text(m)}")
