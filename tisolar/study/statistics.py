"""Honest intervals for ensemble statistics, and their convergence with the sample count.

- means: Student-t intervals (exact for normal data, and the right width at small n, where
  the fixed z = 1.96 was 29 % too narrow at n = 5), or a percentile bootstrap;
- quantiles: distribution-free intervals from order statistics (the coverage of
  [X_(l), X_(u)] for the q-quantile is a binomial sum, whatever the distribution);
- exceedance probabilities: Wilson score intervals, NaN for n = 0;
- convergence: every statistic's running estimate and interval over the first n members,
  n = 8, 16, 32, … N, so a user sees whether the sample was large enough.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pandas as pd

__all__ = ["mean_interval", "quantile_interval", "wilson_interval", "statistic", "convergence_table",
           "convergence_counts"]


def mean_interval(x, level: float = 0.95, *, method: str = "t", n_boot: int = 2000, seed: int = 0):
    """(mean, low, high) of the sample ``x`` (NaNs dropped); NaN bounds below two values.

    Args:
        method: ``"t"`` (Student-t with n − 1 degrees of freedom) or ``"bootstrap"``
            (percentile bootstrap of ``n_boot`` resamples, seeded).
    """
    from scipy import stats

    from .. import arguments as arg
    level = arg.level(level)
    if method not in ("t", "bootstrap"):
        raise arg.ArgumentError(f"method = {method!r} is invalid: allowed 't', 'bootstrap'")
    if method == "bootstrap":
        n_boot = arg.count(n_boot, "n_boot")
    v = arg.sample(x)
    v = v[~np.isnan(v)]
    n = len(v)
    if n == 0:
        return math.nan, math.nan, math.nan
    m = float(v.mean())
    if n < 2:
        return m, math.nan, math.nan
    if method == "t":
        half = stats.t.ppf(0.5 + level / 2, n - 1) * v.std(ddof=1) / math.sqrt(n)
        return m, m - half, m + half
    if method == "bootstrap":
        rng = np.random.default_rng(seed)
        means = v[rng.integers(0, n, size=(n_boot, n))].mean(axis=1)
        lo, hi = np.quantile(means, [0.5 - level / 2, 0.5 + level / 2])
        return m, float(lo), float(hi)
    raise ValueError(f"method = {method!r} is invalid: allowed 't', 'bootstrap'")


def quantile_interval(x, q: float, level: float = 0.95):
    """(estimate, low, high) of the q-quantile: the distribution-free interval
    [X_(l), X_(u)] of order statistics with P(X_(l) ≤ ξ_q < X_(u)) ≥ level (binomial
    counts); a bound the sample is too small to give is NaN."""
    from scipy import stats

    from .. import arguments as arg
    q, level = arg.probability(q, "q"), arg.level(level)
    v = arg.sample(x)
    v = np.sort(v[~np.isnan(v)])
    n = len(v)
    if n == 0:
        return math.nan, math.nan, math.nan
    est = float(np.quantile(v, q))
    a = 1.0 - level
    # ranks (1-based): the number of values below ξ_q is Binomial(n, q)
    lo_rank = int(stats.binom.ppf(a / 2, n, q))
    hi_rank = int(stats.binom.ppf(1 - a / 2, n, q)) + 1
    lo = float(v[lo_rank - 1]) if lo_rank >= 1 else math.nan
    hi = float(v[hi_rank - 1]) if hi_rank <= n else math.nan
    return est, lo, hi


def wilson_interval(successes, n, level: float = 0.95):
    """Wilson score interval of a binomial proportion (vectorised): (low, high); NaN where n = 0."""
    from scipy import stats

    from .. import arguments as arg
    z = stats.norm.ppf(0.5 + arg.level(level) / 2)
    k = np.asarray(successes, float)
    n = np.asarray(n, float)
    if np.any(k < 0) or np.any(k > n) or np.any(n < 0):
        raise arg.ArgumentError("successes and n: 0 <= successes <= n is required")
    with np.errstate(divide="ignore", invalid="ignore"):
        safe = np.where(n > 0, n, 1.0)
        p = k / safe
        den = 1 + z * z / safe
        centre = (p + z * z / (2 * safe)) / den
        half = z * np.sqrt(p * (1 - p) / safe + z * z / (4 * safe * safe)) / den
        # exact ends: no successes → 0, all successes → 1 (round-off would leave ±1e-17)
        lo = np.where(n > 0, np.where(k == 0, 0.0, np.clip(centre - half, 0.0, 1.0)), np.nan)
        hi = np.where(n > 0, np.where(k == n, 1.0, np.clip(centre + half, 0.0, 1.0)), np.nan)
    return lo, hi


def statistic(x, name: str, *, level: float = 0.95, threshold: float | None = None):
    """One named statistic of a sample with its interval: ``mean``, ``qNN`` (the NN-th
    percentile, e.g. ``q95``) or ``p_exceed`` (P(x > threshold), Wilson)."""
    from .. import arguments as arg
    v = arg.sample(x)
    v = v[~np.isnan(v)]
    if name == "mean":
        return mean_interval(v, level)
    if name.startswith("q") and name[1:].isdigit():
        return quantile_interval(v, int(name[1:]) / 100.0, level)
    if name == "p_exceed":
        if threshold is None:
            raise arg.ArgumentError("p_exceed needs a threshold")
        threshold = arg.real(threshold, "threshold")
        k, n = int(np.sum(v > threshold)), len(v)
        lo, hi = wilson_interval(k, n, level)
        return (k / n if n else math.nan), float(lo), float(hi)
    raise arg.ArgumentError(f"statistic {name!r} is invalid: allowed mean, qNN (e.g. q95), p_exceed")


def convergence_counts(n: int, first: int = 8) -> list[int]:
    """Sample counts at which the running estimates are taken: first, 2·first, … and n."""
    counts, k = [], first
    while k < n:
        counts.append(k)
        k *= 2
    return counts + [n] if n > 0 else []


def convergence_table(summary: pd.DataFrame, columns: Sequence[str], *,
                      stats: Sequence[str] = ("mean", "q05", "q50", "q95"),
                      exceed: dict | None = None, level: float = 0.95) -> pd.DataFrame:
    """The running estimate and interval of every statistic of every column over the first
    n finished members (in instance order, which is the sampler's order), at
    :func:`convergence_counts` of the sample size.

    Columns: ``metric, statistic, n, estimate, low, high, half_width_rel`` (the interval's
    half width over |estimate|: the relative precision the first n members give).
    """
    from .. import arguments as arg
    from ..io.units import unit
    arg.columns(summary, ["instance", "status"], "summary", numeric=False)
    arg.columns(summary, columns, "columns")
    level = arg.level(level)
    ok = summary[summary["status"] == "finished"].sort_values("instance")
    rows = []
    for c in columns:
        v = ok[c].to_numpy(float)
        v = v[~np.isnan(v)]
        names = list(stats) + (["p_exceed"] if exceed and c in exceed else [])
        for n in convergence_counts(len(v)):
            for s in names:
                est, lo, hi = statistic(v[:n], s, level=level, threshold=(exceed or {}).get(c))
                rel = (hi - lo) / 2 / abs(est) if est and np.isfinite(lo) and np.isfinite(hi) else math.nan
                rows.append(dict(metric=c, unit="-" if s == "p_exceed" else unit(c), statistic=s, n=n, estimate=est,
                                 estimate_low=lo, estimate_high=hi, half_width_rel=rel))
    return pd.DataFrame(rows, columns=["metric", "unit", "statistic", "n", "estimate", "estimate_low",
                                       "estimate_high", "half_width_rel"])
