"""Polynomial chaos from the runs a study has already made: Sobol indices (first order, total,
second order) from the expansion's coefficients, with a validation error, so that a 128-member
sample gives what a Saltelli design needs n (d + 2) runs for.

The expansion is OpenTURNS' (``FunctionalChaosAlgorithm``): polynomials orthonormal for each
input's own distribution (the study's ``[sample.dists]``, mapped to OpenTURNS marginals; an
independent joint law), total degree p, the terms chosen by least-angle regression with the
corrected leave-one-out criterion (sparse: 128 runs cannot fit the 210 terms of degree 4 in six
inputs by least squares). Why OpenTURNS (docs/studies.md, "Surrogates"): on our 128-member
study it gives the Saltelli study's total indices within their intervals, it is the reference
implementation of LARS + corrected LOO chaos and of Sobol indices from chaos coefficients, and
it brings Kriging, copulas and discrete laws too; chaospy 4.3 with numpoly 1.3 fails on NumPy
2.4 (read-only buffer in ``fit_regression``). OpenTURNS is heavy (~100 MB), so it is an extra:
``pip install 'tisolar[uq]'``.

**What the indices mean.** They are the indices of the expansion, i.e. of the part of the
output that is a smooth function of the inputs; the rest — the chaotic scatter of the
rattling, which re-running with an input moved by 1e-9 also gives (the noise floor) — is the
residual, and the validation error says how large it is: ``Q2`` = 1 − (cross-validated
mean squared error) / variance, by K-fold cross-validation in which every fold repeats the term
selection (a leave-one-out of the chosen terms alone would be optimistic). A Saltelli S_T
counts that scatter in every input's total index; the chaos puts it in 1 − Q2.

**Intervals**: Ŝ ± z·sd*, sd* over bootstrap resamples of the runs (each refitted, terms
selected anew), as for EASI (docs/studies.md: percentile and BCa intervals of these
estimators are off-centre).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

__all__ = ["SurrogateIndices", "chaos_indices", "kriging_indices", "require_openturns", "openturns_marginal"]


def require_openturns():
    try:
        import openturns as ot
    except ImportError:
        raise ImportError("polynomial chaos needs the optional dependency 'openturns': "
                          "pip install 'tisolar[uq]'") from None
    ot.Log.Show(ot.Log.NONE)
    return ot


def openturns_marginal(d):
    """The OpenTURNS distribution of one of tisolar's input distributions
    (:mod:`tisolar.study.sampling`)."""
    ot = require_openturns()
    from .sampling import Discrete, LogNormal, Normal, ScipyDistribution, TruncNormal, Uniform
    if isinstance(d, Uniform):
        return ot.Uniform(d.lo, d.hi)
    if isinstance(d, Normal):
        return ot.Normal(d.mean, d.std)
    if isinstance(d, LogNormal):
        return ot.LogNormal(float(np.log(d.median)), d.sigma, 0.0)
    if isinstance(d, TruncNormal):
        return ot.TruncatedNormal(d.mean, d.std, d.lo, d.hi)
    if isinstance(d, Discrete):
        return ot.UserDefined(ot.Sample([[v] for v in d.values]), ot.Point(np.asarray(d.weights) / np.sum(d.weights)))
    if isinstance(d, ScipyDistribution):
        return ot.Distribution(ot.SciPyDistribution(d.frozen()))
    raise TypeError(f"no OpenTURNS marginal for {type(d).__name__}")


@dataclass
class SurrogateIndices:
    """A surrogate's Sobol indices of one output: ``indices`` (input, S1, S1_low, S1_high, ST, ST_low, ST_high),
    ``pairs`` (input_a, input_b, S2, S2_low, S2_high: the second-order interaction indices) and
    ``validation`` (one row per degree tried: degree, terms, Q2; ``chosen`` marks the degree used;
    a Kriging has one row, degree 0, and no pairs)."""
    output: str
    indices: pd.DataFrame
    pairs: pd.DataFrame
    validation: pd.DataFrame
    degree: int
    q2: float
    rows: int


def _rows(table, inputs, output, dists, folds: int, what: str):
    """The complete rows (inputs and output finite) as arrays, after the checks every surrogate
    needs: the columns exist and hold numbers, every input has a law, enough rows, a variance."""
    from .. import arguments as arg
    cols = arg.columns(table, list(inputs), "inputs") + arg.columns(table, output, "output")
    missing = [k for k in inputs if k not in dists]
    if missing:
        raise arg.ArgumentError(f"dists: no distribution for the inputs {missing}")
    data = table[cols].astype(float).replace([np.inf, -np.inf], np.nan).dropna()
    x, y = data[list(inputs)].to_numpy(), data[output].to_numpy()
    if len(y) < 2 * folds or len(y) < len(inputs) + 2:
        raise arg.ArgumentError(f"{len(y)} complete rows are too few for {what} of {len(inputs)} inputs validated "
                                f"in {folds} folds")
    if not np.var(y) > 0:
        raise arg.ArgumentError(f"output {output!r} is constant over the rows: it has no variance to share")
    return x, y


def _fit(ot, x, y, marginals, degree: int):
    basis = ot.OrthogonalProductPolynomialFactory([ot.StandardDistributionPolynomialFactory(m) for m in marginals])
    size = basis.getEnumerateFunction().getStrataCumulatedCardinal(degree)
    selection = ot.LeastSquaresMetaModelSelectionFactory(ot.LARS(), ot.CorrectedLeaveOneOut())
    algo = ot.FunctionalChaosAlgorithm(ot.Sample(x), ot.Sample(y[:, None]), ot.JointDistribution(marginals),
                                       ot.FixedStrategy(basis, size), ot.LeastSquaresStrategy(selection))
    algo.run()
    return algo.getResult()


def _sobol(ot, result, d: int):
    s = ot.FunctionalChaosSobolIndices(result)
    s1 = np.array([s.getSobolIndex(i) for i in range(d)])
    st = np.array([s.getSobolTotalIndex(i) for i in range(d)])
    s2 = np.array([s.getSobolIndex([i, j]) for i in range(d) for j in range(i + 1, d)])
    return s1, st, s2


def _q2(ot, x, y, marginals, degree: int, folds: int, seed: int) -> float:
    """K-fold cross-validated Q2 with the term selection repeated in every fold."""
    fold = np.random.default_rng(seed).permutation(len(y)) % folds
    pred = np.empty(len(y))
    for k in range(folds):
        train, test = fold != k, fold == k
        model = _fit(ot, x[train], y[train], marginals, degree).getMetaModel()
        pred[test] = np.asarray(model(ot.Sample(x[test])))[:, 0]
    var = float(np.var(y))
    return 1.0 - float(np.mean((y - pred) ** 2)) / var if var > 0 else float("nan")


def chaos_indices(table: pd.DataFrame, inputs: Sequence[str], output: str, dists: Mapping[str, object], *,
                  degrees: Sequence[int] = (2, 3, 4), folds: int = 10, n_boot: int = 100, level: float = 0.95,
                  seed: int = 0) -> SurrogateIndices:
    """Sobol indices of ``output`` from a polynomial chaos fitted to the rows of ``table``
    (the study's finished runs: inputs and output finite), at the degree of ``degrees`` with the
    best cross-validated Q2 (module docstring).

    Args:
        inputs: the sampled input columns, in order; ``dists``: their distributions (the
            study's ``[sample.dists]``; an input missing from it is refused).
        folds: K of the K-fold validation (≥ 2). n_boot: bootstrap refits for the intervals
            (≥ 2). level: of the intervals, in (0, 1).
    """
    from scipy import stats

    from .. import arguments as arg
    ot = require_openturns()
    level = arg.level(level)
    folds, n_boot = arg.count(folds, "folds", 2), arg.count(n_boot, "n_boot", 2)
    degrees = [arg.count(p, "degrees", 1) for p in degrees]
    if not degrees:
        raise arg.ArgumentError("degrees: at least one degree is required")
    x, y = _rows(table, inputs, output, dists, folds, "a chaos")
    n, d = len(y), len(inputs)
    marginals = [openturns_marginal(dists[k]) for k in inputs]
    checks = [dict(degree=p, terms=None, Q2=_q2(ot, x, y, marginals, p, folds, seed)) for p in degrees]
    best = max(range(len(checks)), key=lambda i: -np.inf if np.isnan(checks[i]["Q2"]) else checks[i]["Q2"])
    degree = degrees[best]
    result = _fit(ot, x, y, marginals, degree)
    s1, st, s2 = _sobol(ot, result, d)
    rng = np.random.default_rng(seed + 1)
    boot = []
    for _ in range(n_boot):
        pick = rng.integers(0, n, n)
        if np.var(y[pick]) > 0:
            boot.append(np.concatenate(_sobol(ot, _fit(ot, x[pick], y[pick], marginals, degree), d)))
    sd = np.std(np.array(boot), axis=0, ddof=1) if len(boot) > 1 else np.full(2 * d + len(s2), np.nan)
    z = stats.norm.ppf(0.5 + level / 2)
    sd1, sdt, sd2 = sd[:d], sd[d:2 * d], sd[2 * d:]
    indices = pd.DataFrame(dict(input=list(inputs), S1=s1, S1_low=s1 - z * sd1, S1_high=s1 + z * sd1,
                                ST=st, ST_low=st - z * sdt, ST_high=st + z * sdt))
    pairs = [(inputs[i], inputs[j]) for i in range(d) for j in range(i + 1, d)]
    pair_table = pd.DataFrame(dict(input_a=[a for a, _ in pairs], input_b=[b for _, b in pairs], S2=s2,
                                   S2_low=s2 - z * sd2, S2_high=s2 + z * sd2))
    for c in checks:
        c["chosen"] = c["degree"] == degree
    checks[best]["terms"] = int(result.getIndices().getSize())
    validation = pd.DataFrame(checks)
    return SurrogateIndices(output, indices, pair_table, validation, degree, float(checks[best]["Q2"]), n)


def _unit_inputs(ot, x, marginals):
    """The inputs mapped through their own CDFs to (0, 1): the Gaussian process lives there."""
    return np.column_stack([np.asarray(m.computeCDF(ot.Sample(x[:, [j]])))[:, 0] for j, m in enumerate(marginals)])


def _kriging(ot, u, y):
    """A Gaussian process of ``y`` over ``u`` (unit cube): Matérn 5/2 with one length scale per
    input and a constant trend, hyperparameters by maximum likelihood (OpenTURNS)."""
    d = u.shape[1]
    algo = ot.KrigingAlgorithm(ot.Sample(u), ot.Sample(y[:, None]), ot.MaternModel([0.3] * d, [1.0], 2.5),
                               ot.ConstantBasisFactory(d).build())
    algo.setOptimizeParameters(True)
    algo.run()
    return algo.getResult().getMetaModel()


def kriging_indices(table: pd.DataFrame, inputs: Sequence[str], output: str, dists: Mapping[str, object], *,
                    folds: int = 10, n_boot: int = 30, base_rows: int = 2048, level: float = 0.95,
                    seed: int = 0) -> SurrogateIndices:
    """Sobol indices of ``output`` from a Gaussian process (Kriging) fitted to the rows of
    ``table``, where a chaos fits poorly (an output that oscillates in an input: docs/studies.md).

    The process (Matérn 5/2, a length scale per input, maximum likelihood) is fitted on the
    inputs mapped to (0, 1) by their own CDFs; Q2 by K-fold cross-validation, hyperparameters
    refitted in every fold; S1 and ST of its mean by Saltelli/Jansen over ``base_rows`` × (d + 2)
    evaluations (:func:`tisolar.study.sensitivity.sobol_indices`); intervals Ŝ ± z·sd, sd from
    ``n_boot`` refits on half-samples drawn without replacement (each with a fresh design, so
    that they carry both the runs' sampling and the integration; a bootstrap's repeated points
    break the likelihood of an interpolating process). Returned in a :class:`SurrogateIndices` (``degree``
    0, ``pairs`` empty: the process gives no second-order indices here)."""
    from scipy import stats

    from .. import arguments as arg
    from .sampling import Uniform
    from .sensitivity import _indices, saltelli_design
    ot = require_openturns()
    level = arg.level(level)
    folds, n_boot = arg.count(folds, "folds", 2), arg.count(n_boot, "n_boot", 2)
    base_rows = arg.count(base_rows, "base_rows", 64)
    x, y = _rows(table, inputs, output, dists, folds, "a Kriging")
    n, d = len(y), len(inputs)
    u = _unit_inputs(ot, x, [openturns_marginal(dists[k]) for k in inputs])
    ys = (y - y.mean()) / y.std()
    fold = np.random.default_rng(seed).permutation(n) % folds
    pred = np.empty(n)
    for k in range(folds):
        train, test = fold != k, fold == k
        pred[test] = np.asarray(_kriging(ot, u[train], ys[train])(ot.Sample(u[test])))[:, 0]
    q2 = 1.0 - float(np.mean((ys - pred) ** 2)) / float(np.var(ys))
    unit = {k: Uniform(0.0, 1.0) for k in inputs}

    def indices(model, design_seed):
        design = saltelli_design(unit, base_rows, design_seed)
        f = np.asarray(model(ot.Sample(design.table[list(inputs)].to_numpy())))[:, 0]
        return np.concatenate(_indices(*design.split(f)))
    est = indices(_kriging(ot, u, ys), seed)
    # half-samples without replacement, not the bootstrap: a resample's repeated points make the
    # likelihood's length scales collapse (an interpolating process through duplicates); the
    # spread of half-sample estimates, scaled by √(m (n − 1) / (n (n − m))), is the full
    # sample's (for a mean exactly; the classical half-sampling estimate)
    rng = np.random.default_rng(seed + 1)
    m = n // 2
    half = []
    for b in range(n_boot):
        pick = rng.choice(n, m, replace=False)
        if np.var(ys[pick]) > 0:
            half.append(indices(_kriging(ot, u[pick], ys[pick]), seed + 2 + b))
    sd = np.std(np.array(half), axis=0, ddof=1) * np.sqrt(m * (n - 1) / (n * (n - m)))
    z = stats.norm.ppf(0.5 + level / 2)
    s1, st, sd1, sdt = est[:d], est[d:], sd[:d], sd[d:]
    tab = pd.DataFrame(dict(input=list(inputs), S1=s1, S1_low=s1 - z * sd1, S1_high=s1 + z * sd1,
                            ST=st, ST_low=st - z * sdt, ST_high=st + z * sdt))
    validation = pd.DataFrame([dict(degree=0, terms=None, Q2=q2, chosen=True)])
    pairs = pd.DataFrame(columns=["input_a", "input_b", "S2", "S2_low", "S2_high"])
    return SurrogateIndices(output, tab, pairs, validation, 0, q2, n)
