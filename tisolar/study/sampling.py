"""Parameter tables for ensembles: full-factorial grids, Latin hypercube and Monte Carlo.

The table *is* the ensemble's ``prob_func`` (SciML): every row is drawn up front from the
study's seed, so the same seed gives the same table, whatever the chunking.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = ["Uniform", "Normal", "TruncNormal", "LogNormal", "Discrete", "ScipyDistribution",
           "distribution_from_dict", "Copula", "copula_from_dict", "grid", "monte_carlo",
           "latin_hypercube", "sample", "SAMPLERS"]


@dataclass(frozen=True)
class Uniform:
    lo: float
    hi: float

    def ppf(self, u):
        return self.lo + (self.hi - self.lo) * np.asarray(u)


@dataclass(frozen=True)
class Normal:
    mean: float
    std: float

    def ppf(self, u):
        from scipy.stats import norm
        return norm.ppf(u, loc=self.mean, scale=self.std)


@dataclass(frozen=True)
class TruncNormal:
    mean: float
    std: float
    lo: float
    hi: float

    def ppf(self, u):
        from scipy.stats import truncnorm
        a, b = (self.lo - self.mean) / self.std, (self.hi - self.mean) / self.std
        return truncnorm.ppf(u, a, b, loc=self.mean, scale=self.std)


@dataclass(frozen=True)
class LogNormal:
    """ln X ~ N(ln median, sigma²)."""
    median: float
    sigma: float

    def ppf(self, u):
        from scipy.stats import norm
        return self.median * np.exp(self.sigma * norm.ppf(u))


@dataclass(frozen=True)
class Discrete:
    """A finite set of ``values`` with probabilities proportional to ``weights`` (a part number,
    a supplier's lot, an integer count): the ppf is the smallest value whose CDF reaches u."""
    values: tuple
    weights: tuple

    def ppf(self, u):
        cdf = np.cumsum(self.weights) / np.sum(self.weights)
        k = np.searchsorted(cdf, np.asarray(u, float), side="left")
        return np.asarray(self.values, float)[np.minimum(k, len(self.values) - 1)]


def _discrete(name: str, spec: Mapping) -> Discrete:
    extra = set(spec) - {"dist", "values", "weights"}
    values = spec.get("values")
    if extra or not isinstance(values, (list, tuple)) or not values:
        raise ValueError(f"sample.{name} (discrete): values = [...] (a non-empty list) and optional weights "
                         f"are its keys" + (f"; unknown keys {sorted(extra)}" if extra else ""))
    values = tuple(float(v) for v in values)
    if len(set(values)) != len(values):
        raise ValueError(f"sample.{name} (discrete): values {list(values)} repeat a value")
    weights = tuple(float(w) for w in spec.get("weights", [1.0] * len(values)))
    if len(weights) != len(values) or min(weights) < 0 or not sum(weights) > 0:
        raise ValueError(f"sample.{name} (discrete): weights must be {len(values)} numbers >= 0, not all 0")
    order = np.argsort(values)
    return Discrete(tuple(np.asarray(values)[order]), tuple(np.asarray(weights)[order]))


_KINDS = {"uniform": (Uniform, ("lo", "hi")), "normal": (Normal, ("mean", "std")),
          "truncnormal": (TruncNormal, ("mean", "std", "lo", "hi")),
          "lognormal": (LogNormal, ("median", "sigma"))}


@dataclass(frozen=True)
class ScipyDistribution:
    """Any continuous distribution of ``scipy.stats`` by name, with its shape, ``loc`` and
    ``scale`` parameters as keywords (``dist = "beta"``, ``a = 2``, ``b = 5``)."""
    name: str
    params: tuple

    def frozen(self):
        from scipy import stats
        return getattr(stats, self.name)(**dict(self.params))

    def ppf(self, u):
        return self.frozen().ppf(u)


def _scipy_distribution(name: str, kind: str, spec: Mapping) -> ScipyDistribution:
    from scipy import stats
    gen = getattr(stats, kind, None)
    if not isinstance(gen, stats.rv_continuous):
        raise ValueError(f"sample.{name}.dist = {kind!r} is invalid: allowed {', '.join(_KINDS)} or the name of a "
                         "continuous scipy.stats distribution (e.g. 'beta', 'gamma', 'weibull_min')")
    params = {k: float(v) for k, v in spec.items() if k != "dist"}
    allowed = set((gen.shapes or "").replace(" ", "").split(",")) - {""} | {"loc", "scale"}
    extra = sorted(set(params) - allowed)
    missing = sorted(set((gen.shapes or "").replace(" ", "").split(",")) - {""} - set(params))
    if extra or missing:
        raise ValueError(f"sample.{name} (scipy.stats.{kind}): unknown keys {extra}, missing {missing}; "
                         f"its parameters are {', '.join(sorted(allowed))}")
    d = ScipyDistribution(kind, tuple(sorted(params.items())))
    try:
        ok = np.all(np.isfinite(d.ppf([0.25, 0.5, 0.75])))
    except (TypeError, ValueError) as e:
        raise ValueError(f"sample.{name} (scipy.stats.{kind}): {e}") from None
    if not ok:
        raise ValueError(f"sample.{name} (scipy.stats.{kind}): parameters {params} give no finite quantiles")
    return d


def distribution_from_dict(name: str, spec: Mapping) -> object:
    """``{"dist": "truncnormal", "mean": …, …}`` → distribution; errors name the parameter.
    Any other ``dist`` is looked up in ``scipy.stats`` by name."""
    kind = spec.get("dist")
    if not isinstance(kind, str):
        raise ValueError(f"sample.{name}.dist = {kind!r} is invalid: a distribution name is required")
    if kind == "discrete":
        return _discrete(name, spec)
    if kind not in _KINDS:
        return _scipy_distribution(name, kind, spec)
    cls, fields = _KINDS[kind]
    extra = set(spec) - set(fields) - {"dist"}
    missing = [f for f in fields if f not in spec]
    if extra or missing:
        raise ValueError(f"sample.{name} ({kind}): unknown keys {sorted(extra)}, missing {missing}")
    d = cls(**{f: float(spec[f]) for f in fields})
    if kind in ("uniform", "truncnormal") and not d.hi > d.lo:
        raise ValueError(f"sample.{name}: hi = {d.hi} must exceed lo = {d.lo}")
    if kind in ("normal", "truncnormal") and not d.std > 0:
        raise ValueError(f"sample.{name}: std = {d.std} must be > 0")
    if kind == "lognormal" and not (d.median > 0 and d.sigma > 0):
        raise ValueError(f"sample.{name}: median and sigma must be > 0")
    return d


@dataclass(frozen=True)
class Copula:
    """Rank dependence between sampled inputs, imposed on a sample by Iman and Conover's (1982)
    reordering: each input keeps exactly the values its design drew (so a Latin hypercube stays
    one, and every marginal is exact), and the rows are paired so that the ranks follow an
    elliptical copula — ``kind = "gaussian"``, or ``"student"`` with ``dof`` degrees of freedom
    (tail dependence: extremes of correlated inputs come together) — of correlation matrix
    ``matrix``. The matrix is the elliptical law's r, from the declared rank correlations:
    Kendall's τ gives r = sin(π τ / 2) for both kinds exactly, Spearman's ρ_S gives
    r = 2 sin(π ρ_S / 6) for the Gaussian (the Student copula has no closed form for it)."""
    names: tuple
    matrix: tuple            # d × d, nested tuples
    kind: str = "gaussian"
    dof: float = 0.0

    def apply(self, table: pd.DataFrame, seed: int) -> pd.DataFrame:
        from scipy.stats import chi2, norm
        n, d = len(table), len(self.names)
        if n < d + 2:
            return table
        rng = np.random.default_rng([seed, 1982])
        scores = norm.ppf(np.arange(1, n + 1) / (n + 1))
        s = np.column_stack([rng.permutation(scores) for _ in range(d)])
        # remove the scores' own chance correlation, then impose the target
        t = s @ np.linalg.inv(np.linalg.cholesky(np.corrcoef(s, rowvar=False))).T \
            @ np.linalg.cholesky(np.asarray(self.matrix, float)).T
        if self.kind == "student":
            # one χ²_ν draw per row scales all its scores: the Student law's common radius
            t = t / np.sqrt(chi2.ppf((rng.permutation(n) + 0.5) / n, self.dof) / self.dof)[:, None]
        out = table.copy()
        for j, k in enumerate(self.names):
            out[k] = np.sort(table[k].to_numpy())[np.argsort(np.argsort(t[:, j], kind="stable"), kind="stable")]
        return out


def copula_from_dict(spec: Mapping, names: Sequence[str]) -> Copula:
    """``{"kind": "gaussian" | "student", "dof": ν, "measure": "spearman" | "kendall",
    "pairs": [[a, b, ρ], …]}`` → the copula of the inputs it names (the others stay
    independent; pairs not given are 0); ValueError naming what is wrong."""
    extra = set(spec) - {"kind", "pairs", "measure", "dof"}
    if extra:
        raise ValueError(f"copula: unknown keys {sorted(extra)}; its keys are kind, measure, dof, pairs")
    kind = spec.get("kind", "gaussian")
    if kind not in ("gaussian", "student"):
        raise ValueError(f"copula kind = {kind!r} is invalid: allowed 'gaussian', 'student'")
    measure = spec.get("measure", "spearman" if kind == "gaussian" else "kendall")
    if measure not in ("spearman", "kendall"):
        raise ValueError(f"copula measure = {measure!r} is invalid: allowed 'spearman', 'kendall'")
    if kind == "student" and measure != "kendall":
        raise ValueError("copula kind = 'student' takes Kendall's τ (measure = 'kendall'): its Spearman ρ has "
                         "no closed form")
    dof = spec.get("dof")
    if kind == "student" and (isinstance(dof, bool) or not isinstance(dof, (int, float)) or not dof > 0):
        raise ValueError(f"copula dof = {dof!r} is invalid: the Student copula needs dof = a number > 0")
    if kind == "gaussian" and dof is not None:
        raise ValueError("copula dof is for kind = 'student'")
    pairs = spec.get("pairs")
    if not isinstance(pairs, list) or not pairs:
        raise ValueError(f"copula pairs: a list of [input, input, {measure} correlation] is required")
    used: list[str] = []
    given = {}
    for i, p in enumerate(pairs):
        if not (isinstance(p, (list, tuple)) and len(p) == 3 and all(isinstance(x, str) for x in p[:2])
                and isinstance(p[2], (int, float)) and not isinstance(p[2], bool)):
            raise ValueError(f"copula pairs[{i}] = {p!r} is invalid: [input, input, correlation] is required")
        a, b, rho = p
        for k in (a, b):
            if k not in names:
                raise ValueError(f"copula pairs[{i}]: {k!r} is not a sampled input ({', '.join(names)})")
        if a == b or not -1.0 < rho < 1.0:
            raise ValueError(f"copula pairs[{i}] = {p!r}: two different inputs and -1 < ρ < 1 are required")
        key = frozenset((a, b))
        if key in given:
            raise ValueError(f"copula pairs[{i}]: the pair {a}, {b} is given twice")
        given[key] = float(rho)
        used += [k for k in (a, b) if k not in used]
    m = np.eye(len(used))
    for key, rho in given.items():
        a, b = sorted(key, key=used.index)
        r = 2.0 * np.sin(np.pi * rho / 6.0) if measure == "spearman" else np.sin(np.pi * rho / 2.0)
        m[used.index(a), used.index(b)] = m[used.index(b), used.index(a)] = r
    if np.min(np.linalg.eigvalsh(m)) <= 1e-10:
        raise ValueError("copula pairs: these correlations are not a valid correlation matrix (not positive "
                         "definite): no joint law has them")
    return Copula(tuple(used), tuple(map(tuple, m)), kind, float(dof or 0.0))


def grid(axes: Mapping[str, Sequence]) -> pd.DataFrame:
    """Full-factorial table, the last axis varying fastest."""
    names = list(axes)
    rows = list(itertools.product(*[list(axes[n]) for n in names]))
    return pd.DataFrame(rows, columns=names)


def monte_carlo(dists: Mapping[str, object], n: int, seed: int) -> pd.DataFrame:
    """Independent draws (inverse-CDF of uniforms from ``numpy.random.default_rng(seed)``)."""
    rng = np.random.default_rng(seed)
    u = rng.random((n, len(dists)))
    return pd.DataFrame({k: d.ppf(u[:, j]) for j, (k, d) in enumerate(dists.items())})


def latin_hypercube(dists: Mapping[str, object], n: int, seed: int) -> pd.DataFrame:
    """One draw in each of n equal-probability strata per parameter, strata permuted independently."""
    rng = np.random.default_rng(seed)
    cols = {}
    for k, d in dists.items():
        u = (rng.permutation(n) + rng.random(n)) / n
        cols[k] = d.ppf(u)
    return pd.DataFrame(cols)


SAMPLERS = ("lhs", "mc", "sobol", "halton", "lhs-maximin", "lhs-cd")
"""Sample designs: ``lhs`` (one draw per stratum, strata permuted independently), ``mc``
(independent draws), and from ``scipy.stats.qmc``: ``sobol`` (scrambled; n a power of two
keeps its balance), ``halton`` (scrambled), ``lhs-cd`` (LHS improved by random
coordinate-descent on the centred discrepancy), ``lhs-maximin`` (LHS optimised for the
smallest pairwise distance)."""


def sample(method: str, dists: Mapping[str, object], n: int, seed: int,
           copula: Copula | None = None) -> pd.DataFrame:
    """n rows from the named design; every row is fixed by the seed alone (so the table,
    hence the results, do not depend on chunking or on the number of workers); with a
    ``copula``, its rank dependence imposed on the drawn values (:class:`Copula`)."""
    table = _independent(method, dists, n, seed)
    return copula.apply(table, seed) if copula is not None else table


def _independent(method: str, dists: Mapping[str, object], n: int, seed: int) -> pd.DataFrame:
    if method == "lhs":
        return latin_hypercube(dists, n, seed)
    if method == "mc":
        return monte_carlo(dists, n, seed)
    from scipy.stats import qmc
    d = len(dists)
    if method == "sobol":
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)      # "n not a power of 2": allowed, documented
            u = qmc.Sobol(d, scramble=True, seed=seed).random(n)
    elif method == "halton":
        u = qmc.Halton(d, scramble=True, seed=seed).random(n)
    elif method in ("lhs-cd", "lhs-maximin"):
        opt = "random-cd" if method == "lhs-cd" else None
        eng = qmc.LatinHypercube(d, seed=seed, optimization=opt)
        u = eng.random(n)
        if method == "lhs-maximin":
            u = _maximin(u, d, n, seed)
    else:
        raise ValueError(f"sample method = {method!r} is invalid: allowed {', '.join(SAMPLERS)}")
    return pd.DataFrame({k: np.asarray(dist.ppf(u[:, j]), float) for j, (k, dist) in enumerate(dists.items())})


def _maximin(u, d, n, seed, tries: int = 20):
    """The LHS of ``tries`` seeded candidates with the largest smallest pairwise distance."""
    from scipy.spatial.distance import pdist
    from scipy.stats import qmc
    best, score = u, pdist(u).min() if n > 1 else 0.0
    rng = np.random.default_rng(seed)
    for _ in range(tries - 1):
        c = qmc.LatinHypercube(d, seed=rng).random(n)
        sc = pdist(c).min() if n > 1 else 0.0
        if sc > score:
            best, score = c, sc
    return best
