"""Comparing a run of the regression cases with the golden tables, and measuring the tolerances."""
from __future__ import annotations

import numpy as np
import pandas as pd


def numeric_columns(df: pd.DataFrame) -> list[str]:
    return [c for c in df.columns if c != "case" and df[c].dtype.kind in "biuf"]


def bitwise_same(a: np.ndarray, b: np.ndarray):
    """(same, a, b): where two columns agree bit for bit, NaN matching NaN; numbers as floats."""
    if b.dtype.kind in "biuf":
        a, b = a.astype(float), b.astype(float)
        return (a == b) | (np.isnan(a) & np.isnan(b)), a, b
    return a == b, a, b


def tolerances(golden: pd.DataFrame, perturbed: list[pd.DataFrame], factor: float, floor: float) -> pd.DataFrame:
    """Per row's case and numeric column: ``factor`` × the largest change a perturbed run made to
    it (over the rows of that case), at least ``floor`` × the case's largest |value| of the column."""
    cols = numeric_columns(golden)
    base = golden[cols].astype(float)
    change = np.zeros(base.shape)
    for p in perturbed:
        d = np.abs(p[cols].astype(float).to_numpy() - base.to_numpy())
        change = np.fmax(change, d)          # fmax passes over NaN: a NaN moved is no size
    ch = pd.DataFrame(change, columns=cols)
    ch.insert(0, "case", golden["case"].to_numpy())
    worst = ch.groupby("case", sort=False)[cols].max()
    scale = base.abs().assign(case=golden["case"].to_numpy()).groupby("case", sort=False)[cols].max().fillna(0.0)
    tol = np.fmax(factor * worst, floor * scale)
    return tol.reset_index()


def differences(now: pd.DataFrame, golden: pd.DataFrame, tol: pd.DataFrame | None) -> list[str]:
    """What differs: every column of the golden table, bit for bit (``tol`` None) or within the
    case's tolerance; NaN where and only where the golden table has NaN."""
    out = []
    missing = [c for c in golden.columns if c not in now.columns]
    added = [c for c in now.columns if c not in golden.columns]
    if missing or added:
        out.append(f"columns: missing {missing}, not in the golden table {added} (update_golden.py adds them)")
    if len(now) != len(golden) or list(now["case"]) != list(golden["case"]):
        return out + [f"rows: {len(now)} now, {len(golden)} golden, or in another order of cases"]
    per_row = None if tol is None else tol.set_index("case").loc[golden["case"]].reset_index(drop=True)
    for c in golden.columns:
        if c not in now.columns or c == "case":
            continue
        same, a, b = bitwise_same(now[c].to_numpy(), golden[c].to_numpy())
        if per_row is not None and c in per_row.columns:
            same |= ~np.isnan(a) & ~np.isnan(b) & (np.abs(a - b) <= per_row[c].to_numpy())
        if not np.all(same):
            j = int(np.argmin(same))
            lim = "" if per_row is None or c not in per_row.columns else f", tolerance {per_row[c].iloc[j]:.3g}"
            out.append(f"{c} ({int((~same).sum())} rows; first: case {golden['case'].iloc[j]}, "
                       f"{a[j]!r} vs golden {b[j]!r}{lim})")
    return out


def moved(now: pd.DataFrame, golden: pd.DataFrame) -> list[str]:
    """For the update script: each column that changed, by how much and in which cases."""
    lines = []
    for c in golden.columns:
        if c == "case":
            continue
        if c not in now.columns:
            lines.append(f"  {c}: removed")
            continue
        a, b = now[c].to_numpy(), golden[c].to_numpy()
        if len(a) != len(b):
            lines.append(f"  {c}: {len(a)} rows now, {len(b)} before")
            continue
        same, a, b = bitwise_same(a, b)
        if same.all():
            continue
        cases = sorted(set(golden["case"].to_numpy()[~same]))
        if b.dtype.kind == "f":
            d = np.abs(a - b)[~same]
            nan = int((np.isnan(a) != np.isnan(b)).sum())
            size = f"max |Δ| {np.nanmax(d):.3g}" if np.isfinite(d).any() else "no finite change"
            lines.append(f"  {c}: {int((~same).sum())} rows ({nan} NaN now or before), {size} in {cases}")
        else:
            lines.append(f"  {c}: words changed in {cases}")
    lines += [f"  {c}: new" for c in now.columns if c not in golden.columns]
    return lines
