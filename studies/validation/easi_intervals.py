"""Which bootstrap interval for EASI's first-order indices covers at its level (issue 25)?

For known cases — Ishigami's x1, x2 (strong), x3 (first order 0 but interacting) and a pure
null input; and y = 3a² + 0.1b (a dominant smooth effect, S_a = 0.99896, and a weak one,
S_b = 0.00104) — draws ``--trials`` independent samples of n runs, computes EASI's estimate
(tisolar.study.sensitivity) and four 95 % intervals from the same 400 bootstrap resamples:

- ``percentile``: the resamples' 2.5 / 97.5 % quantiles (tisolar's interval before issue 25);
- ``bca``: bias-corrected and accelerated (Efron 1987), acceleration from the jackknife;
- ``recentred``: the percentile interval shifted by the bootstrap's bias mean(S*) − Ŝ;
- ``normal``: Ŝ ± 1.96 sd(S*) (what tisolar reports now),

and writes their coverage and mean width (``easi_intervals.csv``).

Command:
    python studies/validation/easi_intervals.py --out out/easi_intervals [--trials 150]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from tisolar.io.files import write_csv
from tisolar.study.sensitivity import _easi_batch

M = 6


def ishigami(n, rng):
    x = rng.uniform(-np.pi, np.pi, size=(n, 4))
    y = np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])
    return {"ishigami x1": (x[:, 0], 0.31391), "ishigami x2": (x[:, 1], 0.44241),
            "ishigami x3 (interacting)": (x[:, 2], 0.0), "null": (x[:, 3], 0.0)}, y


def dominant(n, rng):
    a, b = rng.random(n), rng.random(n)
    return {"dominant smooth a": (a, 0.99896), "weak b": (b, 0.00104)}, 3 * a ** 2 + 0.1 * b


def _jackknife(x, y):
    n = len(y)
    keep = np.array([np.delete(np.arange(n), i) for i in range(n)])
    return _easi_batch(x[keep], y[keep], M)


def intervals(x, y, rng, n_boot=400):
    n = len(y)
    est = float(_easi_batch(x[None], y[None], M)[0])
    r = rng.integers(0, n, size=(n_boot, n))
    b = _easi_batch(x[r], y[r], M)
    q = np.quantile(b, [0.025, 0.975])
    prop = (np.sum(b < est) + 0.5 * np.sum(b == est)) / n_boot
    z0 = stats.norm.ppf(np.clip(prop, 1e-6, 1 - 1e-6))
    d = _jackknife(x, y)
    d = d.mean() - d
    acc = np.sum(d ** 3) / (6 * np.sum(d ** 2) ** 1.5) if np.sum(d ** 2) > 0 else 0.0
    zs = stats.norm.ppf([0.025, 0.975])
    bca = np.quantile(b, stats.norm.cdf(z0 + (z0 + zs) / (1 - acc * (z0 + zs))))
    bias = b.mean() - est
    sd = b.std(ddof=1)
    return {"percentile": q, "bca": bca, "recentred": q - bias, "normal": (est - 1.96 * sd, est + 1.96 * sd)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/easi_intervals")
    ap.add_argument("--trials", type=int, default=150)
    ap.add_argument("--seed", type=int, default=31)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    rows = []
    for scenario in (ishigami, dominant):
        for n in (128, 512):
            hits, widths = {}, {}
            trials = args.trials if n == 128 else max(args.trials // 2, 1)
            for _ in range(trials):
                inputs, y = scenario(n, rng)
                for name, (x, truth) in inputs.items():
                    for method, (lo, hi) in intervals(x, y, rng).items():
                        key = (name, method)
                        hits[key] = hits.get(key, 0) + int(lo <= truth <= hi)
                        widths[key] = widths.get(key, 0.0) + (hi - lo)
            for (name, method), h in hits.items():
                rows.append(dict(input=name, n=n, trials=trials, method=method, coverage=h / trials,
                                 mean_width=widths[(name, method)] / trials))
    tab = pd.DataFrame(rows)
    write_csv(tab, out / "easi_intervals.csv")
    print(tab.pivot_table(index=["input", "n"], columns="method", values="coverage").round(3).to_string())
    print(f"wall {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
