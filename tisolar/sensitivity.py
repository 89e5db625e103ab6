"""Global sensitivity of any summary metric to the sampled inputs.

**Sobol indices** from a Saltelli design (Saltelli et al. 2010, *Comput. Phys. Commun.* 181):
two independent scrambled-Sobol matrices A, B (N × d, as quantiles of the inputs'
distributions) and, for each input i, A with its column i taken from B (AB_i): N (d + 2)
runs. First order S_i = mean(f_B (f_ABi − f_A)) / V (Saltelli 2010, eq. b), total order
S_Ti = mean((f_A − f_ABi)²) / (2V) (Jansen 1999), V the variance of f over A and B;
intervals by bootstrap over the N rows (resampled jointly, seeded). Tested on the Ishigami
function against its closed-form indices (tests/unit/test_statistics.py).

**First-order indices from given data** for any random sample (Monte Carlo, LHS; not a
grid): S_i = Var(E[Y | X_i]) / Var(Y) by EASI (Plischke 2010, *Reliab. Eng. Syst. Saf.* 95):
the outputs ordered by X_i in a zig-zag (odd ranks up, even ranks down) make a periodic
signal whose first M = 6 Fourier harmonics carry the variance of E[Y | X_i]; the estimate is
unskewed for the noise those harmonics pick up, S − λ/(1 − λ)(1 − S) with λ = 2M/n (Tissot &
Prieur 2012, as SALib's RBD-FAST does). One sample of n runs gives every input's S_i (a
Saltelli design needs n (d + 2) runs, and its S_i estimator is the noisy one); it cannot
give total-order indices. Percentile-bootstrap intervals over the rows; tested on the
Ishigami function (estimates and interval coverage).

**Rank measures** for any sample (Monte Carlo, LHS, a grid): Spearman's ρ of output and each
input, and partial rank correlation coefficients (PRCC: the correlation of the ranks'
residuals after regressing out the other inputs' ranks).
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = ["SaltelliDesign", "saltelli_design", "sobol_indices", "first_order_given_data",
           "rank_correlations"]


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
    var = np.var(np.concatenate([f_a, f_b]), ddof=1)
    if not var > 0:
        # a constant output (e.g. no contact yet, no wear): no variance to apportion
        return np.full(len(f_ab), np.nan), np.full(len(f_ab), np.nan)
    s1 = np.mean(f_b[None, :] * (f_ab - f_a[None, :]), axis=1) / var
    st = 0.5 * np.mean((f_a[None, :] - f_ab) ** 2, axis=1) / var
    return s1, st


def sobol_indices(design: SaltelliDesign, y, *, level: float = 0.95, n_boot: int = 1000,
                  seed: int = 0) -> pd.DataFrame:
    """First- and total-order Sobol indices of the output ``y`` (in the design's run order)
    with bootstrap intervals: columns ``input, S1, S1_low, S1_high, ST, ST_low, ST_high``.
    Runs whose output is NaN (a failed instance) drop their whole row of the design."""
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


def _easi(x, y, harmonics: int) -> float:
    """EASI first-order index of y on x (module docstring)."""
    n = len(y)
    ys = y[np.argsort(x, kind="stable")]
    zigzag = np.concatenate([ys[0::2], ys[1::2][::-1]])
    var_n = float(np.sum((y - y.mean()) ** 2)) * n     # Parseval: Σ_k |F_k|² over all k
    if not var_n > 0:
        return float("nan")
    power = np.abs(np.fft.rfft(zigzag - zigzag.mean())[1:harmonics + 1]) ** 2
    s = 2.0 * float(power.sum()) / var_n
    lam = 2.0 * harmonics / n
    return s - lam / (1.0 - lam) * (1.0 - s)


def first_order_given_data(table: pd.DataFrame, inputs: Sequence[str], output: str, *,
                           harmonics: int = 6, level: float = 0.95, n_boot: int = 500,
                           seed: int = 0) -> pd.DataFrame:
    """First-order Sobol indices of ``output`` from a random sample's rows by EASI (module
    docstring), over the rows where inputs and output are finite: columns ``input, S1,
    S1_low, S1_high, rows``."""
    cols = list(inputs) + [output]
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
    rng = np.random.default_rng(seed)
    boots = rng.integers(0, n, size=(n_boot, n))
    lo_q, hi_q = 0.5 - level / 2, 0.5 + level / 2
    rows = []
    for j, k in enumerate(inputs):
        b = [_easi(x[r, j], y[r], harmonics) for r in boots]
        rows.append(dict(input=k, S1=_easi(x[:, j], y, harmonics), S1_low=float(np.nanquantile(b, lo_q)),
                         S1_high=float(np.nanquantile(b, hi_q)), rows=n))
    return pd.DataFrame(rows)


def rank_correlations(table: pd.DataFrame, inputs: Sequence[str], output: str) -> pd.DataFrame:
    """Spearman's ρ and PRCC of ``output`` with each input, over the rows where all are finite."""
    from scipy import stats
    cols = list(inputs) + [output]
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
