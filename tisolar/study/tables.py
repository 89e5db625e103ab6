"""pandas reductions of ensemble results: per-instance metrics, wear maps, stability maps,
Monte Carlo statistics with confidence intervals."""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = ["INSTANCE_METRIC_COLUMNS", "instance_metrics", "group_stats", "wear_map", "stability_map", "mc_statistics",
           "wilson_interval"]


INSTANCE_METRIC_COLUMNS = ("attitude_max_after_settle", "attitude_rms_after_settle", "settling_time", "settled",
                           "tip_rms_after_settle")
"""The columns :func:`instance_metrics` adds to a study's summary."""


def instance_metrics(ts: pd.DataFrame, *, settle_time: float, attitude_threshold: float,
                     settle_by: float) -> pd.DataFrame:
    """Per-instance metrics from the output-rate time series (one row per instance).

    Columns: ``attitude_max_after_settle`` and ``attitude_rms_after_settle`` (|body θ| for
    t ≥ settle_time) [rad]; ``settling_time`` — the first output time after which |θ| stays
    ≤ ``attitude_threshold`` (NaN if it never does) [s]; ``settled`` — settling_time ≤
    settle_by; ``tip_rms_after_settle`` — RMS of the panel tip deflection about its mean for
    t ≥ settle_time [m].
    """
    rows = []
    for inst, d in ts.groupby("instance", sort=True):
        t = d["t"].to_numpy()
        th = np.abs(d["body_theta"].to_numpy())
        late = t >= settle_time
        above = np.nonzero(th > attitude_threshold)[0]
        if len(above) == 0:
            t_set = t[0]
        elif above[-1] == len(t) - 1:
            t_set = np.nan
        else:
            t_set = t[above[-1] + 1]
        tip = d["tip_y_rel"].to_numpy()[late]
        rows.append(dict(
            instance=inst,
            attitude_max_after_settle=float(th[late].max()) if late.any() else np.nan,
            attitude_rms_after_settle=float(np.sqrt(np.mean(th[late] ** 2))) if late.any() else np.nan,
            settling_time=t_set,
            settled=bool(np.isfinite(t_set) and t_set <= settle_by),
            tip_rms_after_settle=float(np.std(tip)) if late.any() else np.nan,
        ))
    return pd.DataFrame(rows)


def wilson_interval(successes, n, z: float = 1.96):
    """Wilson score interval of a binomial proportion (vectorised): (low, high); NaN where n = 0
    (:func:`tisolar.study.statistics.wilson_interval` at the level of ``z``)."""
    from scipy import stats

    from .statistics import wilson_interval as wilson
    return wilson(successes, n, level=2 * stats.norm.cdf(z) - 1)


CI_MEMBERS = "95 % Student-t interval of the mean over the cell's members (random draws)"
SPREAD_MEMBERS = "the members are a fixed grid, not random draws: min–max spread, no confidence interval"


def group_stats(summary: pd.DataFrame, by: Sequence[str], value: str,
                quantiles: Sequence[float] = (0.1, 0.5, 0.9), *, random_members: bool = True) -> pd.DataFrame:
    """Mean, std, count, min, max and quantiles of ``value`` per group (finished instances
    only), and — where the group's members are random draws — the mean's 95 % Student-t
    interval (``mean_low``, ``mean_high``; NaN below two members, and NaN for members that are a
    fixed grid, whose spread is ``min``–``max``); ``interval`` says which."""
    from .. import arguments as arg
    from .statistics import mean_interval
    from ..io.units import unit
    by = [by] if isinstance(by, str) else list(by)
    arg.columns(summary, by + ["status"], "by", numeric=False)
    arg.columns(summary, value, "value")
    for q in quantiles:
        arg.probability(q, "quantiles")
    ok = summary[summary["status"] == "finished"]
    g = ok.groupby(by)[value]
    out = pd.DataFrame({"mean": g.mean(), "std": g.std(), "count": g.count(), "min": g.min(), "max": g.max()})
    if random_members:
        # one interval per group, made as a frame (an unstack fails on no groups at all)
        ci = pd.DataFrame([mean_interval(v.to_numpy(float))[1:] for _, v in g], index=out.index,
                          columns=["mean_low", "mean_high"])
        out["mean_low"], out["mean_high"] = ci["mean_low"], ci["mean_high"]
    else:
        out["mean_low"] = out["mean_high"] = float("nan")
    out["interval"] = CI_MEMBERS if random_members else SPREAD_MEMBERS
    for q in quantiles:
        out[f"q{int(round(q * 100)):02d}"] = g.quantile(q)
    # what the statistics are of, so that a CSV read alone says it
    out["value"], out["unit"] = value, unit(value)
    return out.reset_index()


def wear_map(summary: pd.DataFrame, x: str, y: str | None = None, value: str = "max_wear_depth",
             quantiles: Sequence[float] = (0.1, 0.5, 0.9), *, random_members: bool = True) -> pd.DataFrame:
    """Wear depth statistics over a clearance × (another parameter) grid."""
    return group_stats(summary, [x] if y is None else [x, y], value, quantiles, random_members=random_members)


def stability_map(summary: pd.DataFrame, x: str, y: str, settled: str = "settled", *,
                  random_members: bool = True) -> pd.DataFrame:
    """Fraction of instances whose attitude settled, per (x, y) cell, with Wilson 95 % bounds
    where the cell's members are random draws (NaN where they are a fixed grid: the fraction
    of a grid is a count over its values, not an estimate); ``interval`` says which.

    Failed instances count as not settled.
    """
    from .. import arguments as arg
    arg.columns(summary, [x, y], "x, y", numeric=False)
    arg.columns(summary, settled, "settled")
    g = summary.groupby([x, y])
    out = pd.DataFrame({"count": g.size(), "settled": g[settled].sum()})
    out["fraction"] = out["settled"] / out["count"]
    if random_members:
        lo, hi = wilson_interval(out["settled"], out["count"])
        out["fraction_low"], out["fraction_high"] = lo, hi
        out["interval"] = "95 % Wilson interval (random members)"
    else:
        out["fraction_low"] = out["fraction_high"] = float("nan")
        out["interval"] = SPREAD_MEMBERS
    return out.reset_index()


def mc_statistics(summary: pd.DataFrame, columns: Sequence[str],
                  exceed: Mapping[str, float] | None = None,
                  quantiles: Sequence[float] = (0.05, 0.5, 0.95), level: float = 0.95) -> pd.DataFrame:
    """Monte Carlo statistics per metric: the mean with its Student-t interval
    (``mean_low``, ``mean_high``; ``mean_ci_half`` its half width), the std, quantiles with
    distribution-free intervals (``qNN_low``, ``qNN_high``: NaN where n is too small to give
    one) and P(metric > threshold) with its Wilson interval (NaN for n = 0)."""
    from .. import arguments as arg
    from .statistics import mean_interval, quantile_interval, statistic
    from ..io.units import unit
    arg.columns(summary, "status", "summary", numeric=False)
    arg.columns(summary, columns, "columns")
    arg.columns(summary, list(exceed or {}), "exceed")
    level = arg.level(level)
    for q in quantiles:
        arg.probability(q, "quantiles")
    ok = summary[summary["status"] == "finished"]
    rows = []
    for c in columns:
        v = ok[c].dropna().to_numpy(float)
        n = len(v)
        m, lo, hi = mean_interval(v, level)
        row = dict(metric=c, unit=unit(c), count=n, mean=m, mean_low=lo, mean_high=hi,
                   mean_ci_half=(hi - lo) / 2 if n > 1 else np.nan, std=v.std(ddof=1) if n > 1 else np.nan)
        for q in quantiles:
            key = f"q{int(round(q * 100)):02d}"
            row[key], row[f"{key}_low"], row[f"{key}_high"] = quantile_interval(v, q, level)
        if exceed and c in exceed:
            p, plo, phi = statistic(v, "p_exceed", level=level, threshold=exceed[c])
            row.update(threshold=exceed[c], p_exceed=p, p_exceed_low=plo, p_exceed_high=phi)
        rows.append(row)
    return pd.DataFrame(rows)
