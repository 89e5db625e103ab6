"""What a study file asks to be computed from its runs besides maps and Monte Carlo tables:
the polynomial-chaos surrogate and its Sobol indices (``[surrogate]``, :mod:`tisolar.surrogate`)
— how the table is read and checked before the run, and the tables and plots it gives after.

``[surrogate]`` (on a ``[sample]`` design, not crossed with a grid): ``method = "chaos"``,
``degrees`` (the total degrees tried, the best cross-validated one is used; default [2, 3, 4]),
``outputs`` (default: the ``[mc]`` columns), ``folds`` (K-fold validation, default 10),
``n_boot`` (bootstrap refits of the intervals, default 100).
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["SURROGATE_KEYS", "parse_surrogate", "write_surrogate"]

SURROGATE_KEYS = {"method", "degrees", "outputs", "folds", "n_boot"}


def _integer(where: str, v, lo: int, hi: int, error) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise error(f"{where} = {v!r} is invalid: an integer in [{lo}, {hi}] is required")
    return v


def parse_surrogate(where: str, table: dict, *, sampled: bool, crossed: bool, default_outputs, error,
                    correlated: bool = False) -> dict:
    """The checked ``[surrogate]`` table (``error``: the exception class to raise)."""
    if table.get("method", "chaos") != "chaos":
        raise error(f"{where} [surrogate] method = {table['method']!r} is invalid: allowed 'chaos'")
    if not sampled or crossed:
        raise error(f"{where} [surrogate]: a chaos is fitted to a random sample of the inputs; it needs a "
                    "[sample] design, not crossed with a [grid] (a [sensitivity] design has its own indices)")
    if correlated:
        raise error(f"{where} [surrogate]: the chaos's Sobol indices assume independent inputs; the "
                    "[sample.copula] correlates them (indices of dependent inputs are another theory)")
    degrees = table.get("degrees", [2, 3, 4])
    if not isinstance(degrees, list) or not degrees:
        raise error(f"{where} [surrogate] degrees = {degrees!r} is invalid: a list of total degrees, e.g. [2, 3, 4]")
    degrees = [_integer(f"{where} [surrogate] degrees[{i}]", p, 1, 8, error) for i, p in enumerate(degrees)]
    outputs = table.get("outputs", list(default_outputs))
    if not isinstance(outputs, list) or not outputs or not all(isinstance(c, str) for c in outputs):
        raise error(f"{where} [surrogate] outputs = {outputs!r} is invalid: a list of summary columns "
                    "(or give [mc] columns)")
    folds = _integer(f"{where} [surrogate] folds", table.get("folds", 10), 2, 100, error)
    n_boot = _integer(f"{where} [surrogate] n_boot", table.get("n_boot", 100), 2, 10000, error)
    try:
        from .surrogate import require_openturns
        require_openturns()
    except ImportError as e:
        raise error(f"{where} [surrogate]: {e}") from None
    return dict(method="chaos", degrees=degrees, outputs=outputs, folds=folds, n_boot=n_boot)


def write_surrogate(spec, s, out: Path) -> list[Path]:
    """``chaos_indices.csv`` (S1, ST with intervals, the degree and Q2 per output),
    ``chaos_pairs.csv`` (second-order indices), ``chaos_validation.csv`` (Q2 per degree tried)
    and one plot per output, over the finished design rows ``s``."""
    import pandas as pd

    from .files import write_csv
    from .plotting import plot_sobol
    from .surrogate import chaos_indices
    from .units import axis_label
    sur = spec.surrogate
    ok = s[s["status"] == "finished"]
    inputs = [k for k in spec.sampled if k in ok.columns]
    files, idx, pairs, checks = [], [], [], []
    for o in sur["outputs"]:
        try:
            r = chaos_indices(ok, inputs, o, spec.dists, degrees=sur["degrees"], folds=sur["folds"],
                              n_boot=sur["n_boot"], seed=spec.study.seed or 0)
        except ValueError:
            continue          # too few finished members, or a constant output (e.g. a --quick run)
        meta = dict(output=o, degree=r.degree, Q2=r.q2, rows=r.rows)
        idx.append(r.indices.assign(**meta))
        pairs.append(r.pairs.assign(**meta))
        checks.append(r.validation.assign(output=o))
        files.append(plot_sobol(r.indices, out / f"chaos_{o}.png",
                                output_label=f"{axis_label(o)} (chaos of degree {r.degree}, Q² = {r.q2:.2f})"))
    if idx:
        files[:0] = [write_csv(pd.concat(idx, ignore_index=True), out / "chaos_indices.csv"),
                     write_csv(pd.concat(pairs, ignore_index=True), out / "chaos_pairs.csv"),
                     write_csv(pd.concat(checks, ignore_index=True), out / "chaos_validation.csv")]
    return files
