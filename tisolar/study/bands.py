"""Time-wise ensemble statistics — the band of a channel over a study's members at every time —
accumulated shard by shard, so that a band plot needs no member's series kept.

Each shard reduces, per channel and per band frame (every ``every``-th output frame, at its
nominal time k·output_dt), its members' values to their count, mean, sum of squared deviations,
min, max and a quantile summary of :data:`POINTS` order statistics. The merge combines the
moments exactly (Chan, Golub and LeVeque's pairwise update: mean and std are those of all
members to round-off) and the quantiles from the summaries as weighted points: each shard's
summary is within 1/(POINTS − 1) of its members' distribution in rank, so a merged quantile is
off by at most that plus one member's rank, 1/n (a rank error of about 1 % at POINTS = 101).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

__all__ = ["POINTS", "BAND_QUANTILES", "shard_bands", "merge_bands"]

POINTS = 101
"""Order statistics kept per shard and frame (probabilities 0, 1/100, …, 1)."""

BAND_QUANTILES = (0.05, 0.5, 0.95)
_SUMMARY = [f"s{j:03d}" for j in range(POINTS)]


def shard_bands(ts: pd.DataFrame, channels: Sequence[str], every: int, output_dt: float) -> pd.DataFrame:
    """One shard's reduction (wide output-rate series ``ts``: instance, t, channels) of every
    ``every``-th frame: channel, frame, t, n, mean, m2, min, max and the summary columns."""
    frame = ts.groupby("instance").cumcount()
    kept = ts.assign(_frame=frame)[frame % every == 0]
    rows = []
    probs = np.linspace(0.0, 1.0, POINTS)
    for c in channels:
        wide = kept.pivot(index="_frame", columns="instance", values=c)
        v = wide.to_numpy(float)
        n = np.sum(np.isfinite(v), axis=1)
        have = n > 0
        v, n, frames = v[have], n[have], wide.index.to_numpy()[have]
        if not len(n):
            continue
        mean = np.nanmean(v, axis=1)
        tab = pd.DataFrame(dict(channel=c, frame=frames, t=frames * output_dt, n=n, mean=mean,
                                m2=np.nansum((v - mean[:, None]) ** 2, axis=1),
                                min=np.nanmin(v, axis=1), max=np.nanmax(v, axis=1)))
        summary = pd.DataFrame(np.nanquantile(v, probs, axis=1).T, columns=_SUMMARY)
        rows.append(pd.concat([tab, summary], axis=1))
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=["channel", "frame", "t", "n"])


def merge_bands(parts: Sequence[pd.DataFrame]) -> pd.DataFrame:
    """The study's bands from its shards' reductions: channel, t, n, mean, std, min, max and
    the :data:`BAND_QUANTILES` (``q05``, ``q50``, ``q95``), one row per channel and frame."""
    parts = [p for p in parts if p is not None and len(p)]
    if not parts:
        return pd.DataFrame(columns=["channel", "t", "n", "mean", "std", "min", "max"]
                            + [f"q{round(q * 100):02d}" for q in BAND_QUANTILES])
    allp = pd.concat(parts, ignore_index=True)
    out = []
    for (c, k), g in allp.groupby(["channel", "frame"], sort=True):
        n_i, mean_i = g["n"].to_numpy(float), g["mean"].to_numpy(float)
        n = n_i.sum()
        mean = float(np.sum(n_i * mean_i) / n)
        m2 = float(g["m2"].sum() + np.sum(n_i * (mean_i - mean) ** 2))
        row = dict(channel=c, t=float(g["t"].iloc[0]), n=int(n), mean=mean,
                   std=float(np.sqrt(m2 / (n - 1))) if n > 1 else np.nan,
                   min=float(g["min"].min()), max=float(g["max"].max()))
        # each shard's summary points as weighted members: its n spread over the POINTS − 1
        # intervals, the end points carrying half
        pts = g[_SUMMARY].to_numpy(float)
        w = np.tile(np.r_[0.5, np.ones(POINTS - 2), 0.5] / (POINTS - 1), (len(g), 1)) * n_i[:, None]
        order = np.argsort(pts, axis=None, kind="stable")
        x, cw = pts.ravel()[order], np.cumsum(w.ravel()[order])
        for q in BAND_QUANTILES:
            row[f"q{round(q * 100):02d}"] = float(np.interp(q * n, cw - w.ravel()[order] / 2, x))
        out.append(row)
    return pd.DataFrame(out)
