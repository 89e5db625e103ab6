"""Global sensitivity of any summary metric to the sampled inputs.

**Sobol indices** from a Saltelli design (Saltelli et al. 2010, *Comput. Phys. Commun.* 181):
two independent scrambled-Sobol matrices A, B (N × d, as quantiles of the inputs'
distributions) and, for each input i, A with its column i taken from B (AB_i): N (d + 2)
runs. First order S_i = mean(f_B (f_ABi − f_A)) / V (Saltelli 2010, eq. b), total order
S_Ti = mean((f_A − f_ABi)²) / (2V) (Jansen 1999), V the variance of f over A and B (ddof 0),
on the output **centred** by its mean over every run of the design, as SALib does: S_i's
estimator is not shift-invariant, and on the raw output its variance grows as (mean/std)²
(Ishigami with 1000 added: the spread of S_1 over seeds went from 0.06 to 5.7 at n = 256).
Intervals by bootstrap over the N rows (resampled jointly, seeded). Tested on Ishigami and
Sobol's G function against their closed forms and against SALib on the same runs, offset
included (tests/unit/test_sensitivity.py).

**First-order indices from given data** for any random sample (Monte Carlo, LHS; not a
grid): S_i = Var(E[Y | X_i]) / Var(Y) by EASI (Plischke 2010, *Reliab. Eng. Syst. Saf.* 95):
the outputs ordered by X_i in a zig-zag (odd ranks up, even ranks down) make a periodic
signal whose first M = 6 Fourier harmonics carry the variance of E[Y | X_i]; the estimate is
unskewed for the noise those harmonics pick up, S − λ/(1 − λ)(1 − S) with λ = 2M/n (Tissot &
Prieur 2012, as SALib's RBD-FAST does). One sample of n runs gives every input's S_i (a
Saltelli design needs n (d + 2) runs, and its S_i estimator is the noisy one); it cannot
give total-order indices. Intervals: **Ŝ ± z·sd*** with sd* the standard deviation of the
estimate over bootstrap resamples of the rows (the normal approximation, as SALib reports its
``conf``), symmetric about the estimate. The plain percentile interval of a weak input sits
above its estimate: a resample's repeated rows lie side by side in the ordering and add
low-harmonic power the λ term does not remove (a null input at n = 128: bootstrap mean 0.020
above the estimate). Coverage of 95 % intervals over 150 samples at n = 128 / 75 at n = 512
(``python studies/validation/easi_intervals.py``, 76 s): Ishigami x1 96 / 97 %, x2 97 / 99 %,
x3 (first order 0, interacting) 100 / 100 %, a null input 99 / 100 %, a weak input (S = 0.001)
99 / 97 %. Rejected on the same cases: BCa (79–87 % on the null, x3 and weak inputs: EASI's
jackknife is unstable — leaving a point out flips the zig-zag parity of every later point —
and its bias correction moves a weak input's interval the wrong way) and the percentile
interval recentred by the bootstrap's bias (59 % / 16 % on a dominant input). No bootstrap
covers EASI's own bias for a dominant smooth effect: y = 3a² + 0.1b (S_a = 0.99896) gives
Ŝ_a ≈ 0.996 at n = 256 with intervals of ±0.003; this interval covers it 94 % / 53 % of the
time, the percentile one never — the zig-zag of a dominant smooth function leaks power beyond
the M harmonics. Tested in
tests/unit/test_sensitivity.py.

**Rank measures** for any sample (Monte Carlo, LHS, a grid): Spearman's ρ of output and each
input, and partial rank correlation coefficients (PRCC: the correlation of the ranks'
residuals after regressing out the other inputs' ranks).

**The noise floor.** A rattling pin makes the outputs chaotic: members whose inputs differ by
1e-9 of a tolerance scatter by per cents (docs/clearance.md). That scatter is variance no
input explains, and it adds σ²_noise/V to every total-order index (and noise to every
first-order one). :func:`add_noise_replicates` repeats R rows of a design with every sampled
input moved by 1e-9 of its distribution's standard deviation; :func:`noise_floor` estimates
σ²_noise/V from the R pairs, Σ d²/(2R) over the design's variance, with a χ²_R interval. An
index at or below the floor is not an effect the design can show.
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = ["SaltelliDesign", "saltelli_design", "sobol_indices", "first_order_given_data",
           "rank_correlations", "add_noise_replicates", "noise_floor", "NOISE_STEP"]

NOISE_STEP = 1e-9
"""The replicates' input change, in standard deviations of each input's distribution."""


class SaltelliDesign:
    """The runs of a Saltelli design and how to read the outputs back.

    Attributes:
        table: one row per run (N (d + 2) rows; column ``_block`` = "A", "B" or "AB:<input>",
            ``_row`` = the row of A/B it came from), the inputs' values as columns.
        inputs: the sampled inputs, in order; n: N.
    """

    def __init__(self, table: pd.DataFrame, inputs: Sequence[str], n: int):
        self.table, self.inputs, self.n = table, list(inputs), n

    def split(self, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Outputs in run order → (f_A (N,), f_B (N,), f_AB (d, N))."""
        y = np.asarray(y, float)
        if len(y) != len(self.table):
            raise ValueError(f"{len(y)} outputs for a design of {len(self.table)} runs")
        blocks = self.table["_block"].to_numpy()
        f_a = y[blocks == "A"]
        f_b = y[blocks == "B"]
        f_ab = np.stack([y[blocks == f"AB:{k}"] for k in self.inputs])
        return f_a, f_b, f_ab


def saltelli_design(dists: Mapping[str, object], n: int, seed: int) -> SaltelliDesign:
    """N (d + 2) runs over the inputs' distributions (each with a ``ppf``); N should be a
    power of two (the Sobol sequence's balance properties)."""
    from scipy.stats import qmc
    names = list(dists)
    d = len(names)
    if d < 1 or n < 2:
        raise ValueError("a Saltelli design needs at least one input and n >= 2")
    u = qmc.Sobol(d=2 * d, scramble=True, seed=seed).random(n)
    a, b = u[:, :d], u[:, d:]
    blocks = [("A", a), ("B", b)]
    for i, k in enumerate(names):
        ab = a.copy()
        ab[:, i] = b[:, i]
        blocks.append((f"AB:{k}", ab))
    frames = []
    for label, m in blocks:
        f = pd.DataFrame({k: np.asarray(dists[k].ppf(m[:, j]), float) for j, k in enumerate(names)})
        f["_block"] = label
        f["_row"] = np.arange(n)
        frames.append(f)
    return SaltelliDesign(pd.concat(frames, ignore_index=True), names, n)


def _indices(f_a, f_b, f_ab):
    """S_1 (Saltelli 2010) and S_T (Jansen 1999) of each input, on the output centred by its mean
    over every run (SALib's convention: the same numbers as ``SALib.analyze.sobol`` on the same
    runs)."""
    mu = np.mean(np.concatenate([f_a, f_b, f_ab.ravel()]))
    a, b, ab = f_a - mu, f_b - mu, f_ab - mu
    var = np.var(np.concatenate([a, b]))
    if not var > 0:
        # a constant output (e.g. no contact yet, no wear): no variance to apportion
        return np.full(len(f_ab), np.nan), np.full(len(f_ab), np.nan)
    s1 = np.mean(b[None, :] * (ab - a[None, :]), axis=1) / var
    st = 0.5 * np.mean((a[None, :] - ab) ** 2, axis=1) / var
    return s1, st


def sobol_indices(design: SaltelliDesign, y, *, level: float = 0.95, n_boot: int = 1000,
                  seed: int = 0) -> pd.DataFrame:
    """First- and total-order Sobol indices of the output ``y`` (in the design's run order)
    with bootstrap intervals: columns ``input, S1, S1_low, S1_high, ST, ST_low, ST_high``.
    Runs whose output is NaN (a failed instance) drop their whole row of the design."""
    from .. import arguments as arg
    level, n_boot = arg.level(level), arg.count(n_boot, "n_boot")
    f_a, f_b, f_ab = design.split(y)
    keep = np.isfinite(f_a) & np.isfinite(f_b) & np.all(np.isfinite(f_ab), axis=0)
    f_a, f_b, f_ab = f_a[keep], f_b[keep], f_ab[:, keep]
    n = len(f_a)
    if n < 2:
        raise ValueError("fewer than two complete rows of the design")
    s1, st = _indices(f_a, f_b, f_ab)
    rng = np.random.default_rng(seed)
    boot1, boot_t = [], []
    for _ in range(n_boot):
        r = rng.integers(0, n, n)
        b1, bt = _indices(f_a[r], f_b[r], f_ab[:, r])
        boot1.append(b1)
        boot_t.append(bt)
    lo_q, hi_q = 0.5 - level / 2, 0.5 + level / 2
    b1, bt = np.array(boot1), np.array(boot_t)
    return pd.DataFrame({"input": design.inputs, "S1": s1, "S1_low": np.quantile(b1, lo_q, axis=0),
                         "S1_high": np.quantile(b1, hi_q, axis=0), "ST": st,
                         "ST_low": np.quantile(bt, lo_q, axis=0), "ST_high": np.quantile(bt, hi_q, axis=0),
                         "rows": n})


def _easi_batch(x: np.ndarray, y: np.ndarray, harmonics: int) -> np.ndarray:
    """EASI first-order index (module docstring) of each row's y on its x, (B, n) → (B,)."""
    n = y.shape[1]
    ys = np.take_along_axis(y, np.argsort(x, axis=1, kind="stable"), axis=1)
    zigzag = np.concatenate([ys[:, 0::2], ys[:, 1::2][:, ::-1]], axis=1)
    var_n = np.sum((y - y.mean(axis=1, keepdims=True)) ** 2, axis=1) * n   # Parseval: Σ_k |F_k|² over all k
    power = np.abs(np.fft.rfft(zigzag - zigzag.mean(axis=1, keepdims=True), axis=1)[:, 1:harmonics + 1]) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(var_n > 0, 2.0 * power.sum(axis=1) / var_n, np.nan)
    lam = 2.0 * harmonics / n
    return s - lam / (1.0 - lam) * (1.0 - s)


def _easi(x, y, harmonics: int) -> float:
    """EASI first-order index of y on x (module docstring)."""
    return float(_easi_batch(np.asarray(x, float)[None], np.asarray(y, float)[None], harmonics)[0])


def first_order_given_data(table: pd.DataFrame, inputs: Sequence[str], output: str, *,
                           harmonics: int = 6, level: float = 0.95, n_boot: int = 500,
                           seed: int = 0) -> pd.DataFrame:
    """First-order Sobol indices of ``output`` from a random sample's rows by EASI (module
    docstring), over the rows where inputs and output are finite: columns ``input, S1,
    S1_low, S1_high, rows``; the interval is Ŝ ± z·sd* over ``n_boot`` bootstrap resamples
    (module docstring)."""
    from .. import arguments as arg
    level, n_boot = arg.level(level), arg.count(n_boot, "n_boot")
    harmonics = arg.count(harmonics, "harmonics")
    cols = arg.columns(table, list(inputs), "inputs") + arg.columns(table, output, "output")
    data = table[cols].apply(pd.to_numeric, errors="coerce").dropna()
    n = len(data)
    if n < 8 * harmonics:
        raise ValueError(f"{n} finite rows are too few for the given-data first-order indices "
                         f"(need >= {8 * harmonics})")
    y = data[output].to_numpy(float)
    x = data[list(inputs)].to_numpy(float)
    for j, k in enumerate(inputs):
        # tied inputs (a grid column) have no order to read E[Y | X_i] from
        if len(np.unique(x[:, j])) < n // 2:
            raise ValueError(f"input {k!r} has many tied values: the given-data estimator needs a "
                             "random sample, not a grid")
    from scipy import stats
    rng = np.random.default_rng(seed)
    boots = rng.integers(0, n, size=(n_boot, n))
    z = stats.norm.ppf(0.5 + level / 2)
    rows = []
    for j, k in enumerate(inputs):
        est = _easi(x[:, j], y, harmonics)
        half = z * float(np.nanstd(_easi_batch(x[boots, j], y[boots], harmonics), ddof=1))
        rows.append(dict(input=k, S1=est, S1_low=est - half, S1_high=est + half, rows=n))
    return pd.DataFrame(rows)


def rank_correlations(table: pd.DataFrame, inputs: Sequence[str], output: str) -> pd.DataFrame:
    """Spearman's ρ and PRCC of ``output`` with each input, over the rows where all are finite."""
    from scipy import stats

    from .. import arguments as arg
    cols = arg.columns(table, list(inputs), "inputs") + arg.columns(table, output, "output")
    data = table[cols].apply(pd.to_numeric, errors="coerce").dropna()
    ranks = data.rank().to_numpy()
    x, y = ranks[:, :-1], ranks[:, -1]
    rows = []
    for j, name in enumerate(inputs):
        rho = stats.spearmanr(data[name], data[output]).statistic if len(data) > 2 else np.nan
        others = np.delete(x, j, axis=1)
        design = np.column_stack([np.ones(len(x)), others])
        rx = x[:, j] - design @ np.linalg.lstsq(design, x[:, j], rcond=None)[0]
        ry = y - design @ np.linalg.lstsq(design, y, rcond=None)[0]
        den = np.sqrt((rx @ rx) * (ry @ ry))
        rows.append(dict(input=name, spearman=float(rho), prcc=float(rx @ ry / den) if den > 0 else np.nan,
                         rows=len(data)))
    return pd.DataFrame(rows)


def add_noise_replicates(table: pd.DataFrame, dists: Mapping[str, object], count: int, *,
                         step: float = NOISE_STEP) -> pd.DataFrame:
    """``table`` with ``count`` replicate rows appended: copies of its first rows with every
    input of ``dists`` moved by ``step`` of its distribution's spread (half the distance between
    its 15.9 % and 84.1 % quantiles: the standard deviation of a normal), and the
    column ``replicate_of`` (:data:`tisolar.params.table.REPLICATE_COLUMN`): the row each
    repeats, −1 for the table's own rows."""
    from ..params.table import REPLICATE_COLUMN
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise ValueError(f"noise replicates = {count!r} is invalid: a count >= 0 is required")
    if count > len(table):
        raise ValueError(f"noise replicates = {count} exceeds the design's {len(table)} rows")
    out = table.copy()
    out[REPLICATE_COLUMN] = -1
    if count == 0:
        return out
    rep = table.iloc[:count].copy()
    for k, d in dists.items():
        lo, hi = (float(v) for v in np.asarray(d.ppf(np.array([0.15865525, 0.84134475])), float))
        spread = 0.5 * (hi - lo)
        rep[k] = rep[k].to_numpy(float) + step * (spread if np.isfinite(spread) and spread > 0 else 1.0)
    rep[REPLICATE_COLUMN] = np.arange(count)
    return pd.concat([out, rep], ignore_index=True)


def noise_floor(summary: pd.DataFrame, output: str, *, level: float = 0.95) -> dict:
    """σ²_noise / V of ``output`` from a study's replicate pairs (rows with ``replicate_of`` ≥ 0
    and the rows they repeat), V its variance over the design's finished rows: ``noise_floor``
    with ``noise_floor_low``/``noise_floor_high`` (χ² interval over the pairs) and
    ``noise_pairs``; NaN without pairs or variance."""
    from scipy import stats

    from .. import arguments as arg
    from ..params.table import REPLICATE_COLUMN
    level = arg.level(level)
    arg.columns(summary, output, "output")
    nan = dict(noise_floor=np.nan, noise_floor_low=np.nan, noise_floor_high=np.nan, noise_pairs=0)
    if REPLICATE_COLUMN not in summary.columns:
        return nan
    ok = summary["status"] == "finished" if "status" in summary.columns else pd.Series(True, summary.index)
    rep = summary[(summary[REPLICATE_COLUMN] >= 0) & ok]
    main = summary[(summary[REPLICATE_COLUMN] < 0) & ok]
    ids = main["instance"] if "instance" in main.columns else pd.Series(main.index, index=main.index)
    of = dict(zip(ids.astype(int), main[output].to_numpy(float)))
    d = np.array([float(y) - of[int(j)] for y, j in zip(rep[output], rep[REPLICATE_COLUMN]) if int(j) in of], float)
    d = d[np.isfinite(d)]
    values = main[output].to_numpy(float)
    values = values[np.isfinite(values)]
    var = float(np.var(values, ddof=1)) if len(values) > 1 else np.nan
    if len(d) == 0 or not var > 0:
        return {**nan, "noise_pairs": int(len(d))}
    ss = float(np.sum(d * d)) / 2.0              # Σd²/2: σ²_noise times a χ²_R variable
    r = len(d)
    return dict(noise_floor=ss / r / var,
                noise_floor_low=ss / stats.chi2.ppf(0.5 + level / 2, r) / var,
                noise_floor_high=ss / stats.chi2.ppf(0.5 - level / 2, r) / var, noise_pairs=r)
