"""What a study file asks to be computed from its runs besides maps and Monte Carlo tables:
the polynomial-chaos surrogate and its Sobol indices (``[surrogate]``, :mod:`tisolar.study.surrogate`)
— how the table is read and checked before the run, and the tables and plots it gives after.

``[surrogate]`` (on a ``[sample]`` design, not crossed with a grid): ``method = "chaos"`` (or
``"kriging"``, a Gaussian process, for outputs a chaos fits poorly: its Q2 says which),
``degrees`` (the total degrees tried, the best cross-validated one is used; default [2, 3, 4]),
``outputs`` (default: the ``[mc]`` columns), ``folds`` (K-fold validation, default 10),
``n_boot`` (refits of the intervals: bootstrap for the chaos, default 100; half-samples for the
Kriging, default 30).

``[mc] target`` (a table or a list of tables: ``column``, ``statistic`` = ``mean`` (default),
``qNN`` or ``p_exceed`` with ``threshold``, and ``rel_half_width`` or ``half_width``): the
study's sample is a budget, run shard by shard until every target's interval is that narrow
(:class:`PrecisionTarget`); the rows not needed are not run.
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["parse_metrics", "SURROGATE_KEYS", "parse_surrogate", "write_surrogate", "parse_analyses", "parse_targets",
           "PrecisionTarget"]

SURROGATE_KEYS = {"method", "degrees", "outputs", "folds", "n_boot"}


def _integer(where: str, v, lo: int, hi: int, error) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise error(f"{where} = {v!r} is invalid: an integer in [{lo}, {hi}] is required")
    return v


def parse_surrogate(where: str, table: dict, *, sampled: bool, crossed: bool, default_outputs, error,
                    correlated: bool = False) -> dict:
    """The checked ``[surrogate]`` table (``error``: the exception class to raise)."""
    method = table.get("method", "chaos")
    if method not in ("chaos", "kriging"):
        raise error(f"{where} [surrogate] method = {method!r} is invalid: allowed 'chaos', 'kriging'")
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
    try:
        from .surrogate import require_openturns
        require_openturns()
    except ImportError as e:
        raise error(f"{where} [surrogate]: {e}") from None
    n_boot = _integer(f"{where} [surrogate] n_boot", table.get("n_boot", 100 if method == "chaos" else 30), 2,
                      10000, error)
    return dict(method=method, degrees=degrees, outputs=outputs, folds=folds, n_boot=n_boot)


def write_surrogate(spec, s, out: Path) -> list[Path]:
    """``<method>_indices.csv`` (S1, ST with intervals, the degree and Q2 per output),
    ``<method>_validation.csv`` (Q2 per degree tried), for the chaos ``chaos_pairs.csv``
    (second-order indices), and one plot per output, over the finished design rows ``s``."""
    import pandas as pd

    from ..io.files import write_csv
    from ..io.plotting import plot_sobol
    from .surrogate import chaos_indices, kriging_indices
    from ..io.units import axis_label
    sur = spec.surrogate
    method = sur.get("method", "chaos")
    ok = s[s["status"] == "finished"]
    inputs = [k for k in spec.sampled if k in ok.columns]
    files, idx, pairs, checks = [], [], [], []
    for o in sur["outputs"]:
        try:
            if method == "chaos":
                r = chaos_indices(ok, inputs, o, spec.dists, degrees=sur["degrees"], folds=sur["folds"],
                                  n_boot=sur["n_boot"], seed=spec.study.seed or 0)
            else:
                r = kriging_indices(ok, inputs, o, spec.dists, folds=sur["folds"], n_boot=sur["n_boot"],
                                    seed=spec.study.seed or 0)
        except ValueError:
            continue          # too few finished members, or a constant output (e.g. a --quick run)
        meta = dict(output=o, degree=r.degree, Q2=r.q2, rows=r.rows)
        idx.append(r.indices.assign(**meta))
        pairs.append(r.pairs.assign(**meta))
        checks.append(r.validation.assign(output=o))
        what = f"chaos of degree {r.degree}" if method == "chaos" else "Kriging"
        files.append(plot_sobol(r.indices, out / f"{method}_{o}.png",
                                output_label=f"{axis_label(o)} ({what}, Q² = {r.q2:.2f})"))
    if idx:
        files[:0] = [write_csv(pd.concat(idx, ignore_index=True), out / f"{method}_indices.csv"),
                     write_csv(pd.concat(checks, ignore_index=True), out / f"{method}_validation.csv")]
        if method == "chaos":
            files.insert(1, write_csv(pd.concat(pairs, ignore_index=True), out / "chaos_pairs.csv"))
    return files


_TARGET_KEYS = {"column", "statistic", "rel_half_width", "half_width", "threshold"}


class PrecisionTarget:
    """A stopping rule: stop once every target's interval over the finished design rows so far
    is narrow enough. ``history`` keeps one row per check (shards, n, and per target its
    estimate, interval, half width and whether it is met)."""

    def __init__(self, targets: list[dict]):
        self.targets, self.history = list(targets), []

    def __call__(self, summary) -> bool:
        from ..params.table import REPLICATE_COLUMN
        from .statistics import statistic
        ok = summary[summary["status"] == "finished"]
        if REPLICATE_COLUMN in ok.columns:
            ok = ok[ok[REPLICATE_COLUMN] < 0]
        met_all = True
        for t in self.targets:
            est, lo, hi = statistic(ok[t["column"]].to_numpy(float), t["statistic"], threshold=t.get("threshold"))
            half = (hi - lo) / 2.0
            relative = "rel_half_width" in t
            # a relative width of an estimate of 0 is not a width: never met (NaN, as for n < 2)
            width = (half / abs(est) if est else float("nan")) if relative else half
            goal = t.get("rel_half_width", t.get("half_width"))
            met = bool(width == width and width <= goal)          # NaN (n < 2) is not met
            met_all &= met
            self.history.append(dict(n=len(ok), column=t["column"], statistic=t["statistic"], estimate=est,
                                     estimate_low=lo, estimate_high=hi, half_width=half,
                                     goal=goal, relative=relative, met=met))
        return met_all


def parse_targets(where: str, value, *, sample: dict | None, crossed: bool, error) -> list[dict]:
    """The checked ``[mc] target`` tables."""
    items = value if isinstance(value, list) else [value]
    if not sample or crossed or sample.get("method", "lhs") not in ("mc", "sobol", "halton"):
        raise error(f"{where} [mc] target: a sample that stops early must be one whose first rows are a sample "
                    "themselves: [sample] method = 'mc', 'sobol' or 'halton' (a prefix of a Latin hypercube is "
                    "not one), not crossed with a [grid]")
    out = []
    for i, t in enumerate(items):
        w = f"{where} [mc] target[{i}]"
        if not isinstance(t, dict):
            raise error(f"{w} = {t!r} is invalid: a table (column, statistic, rel_half_width) is required")
        extra = set(t) - _TARGET_KEYS
        if extra:
            raise error(f"{w}: unknown key(s) {sorted(extra)}; allowed {sorted(_TARGET_KEYS)}")
        if not isinstance(t.get("column"), str):
            raise error(f"{w}: column = the summary column whose statistic must be precise, is required")
        stat = t.get("statistic", "mean")
        if not isinstance(stat, str) or not (stat in ("mean", "p_exceed") or (stat[:1] == "q" and stat[1:].isdigit()
                                                                              and 0 < int(stat[1:]) < 100)):
            raise error(f"{w}: statistic = {stat!r} is invalid: allowed mean, qNN (e.g. q95), p_exceed")
        if stat == "p_exceed" and not isinstance(t.get("threshold"), (int, float)):
            raise error(f"{w}: statistic = 'p_exceed' needs threshold = a number")
        goals = [k for k in ("rel_half_width", "half_width") if k in t]
        if len(goals) != 1 or isinstance(t[goals[0]], bool) or not isinstance(t[goals[0]], (int, float)) \
                or not t[goals[0]] > 0:
            raise error(f"{w}: give one of rel_half_width, half_width, a number > 0")
        out.append(dict(column=t["column"], statistic=stat, **{goals[0]: float(t[goals[0]])},
                        **({"threshold": float(t["threshold"])} if "threshold" in t else {})))
    return out


def parse_analyses(where: str, cfg: dict, *, study, maps: dict, mc: dict, sens_outputs, sample, crossed: bool,
                   error) -> dict:
    """``[surrogate]`` and ``[mc] target`` checked, and every column a statistic will be taken
    of checked against the study's models: ``{"surrogate": …, "target": […]}``."""
    from .checks import check_statistic_columns
    surrogate = {}
    if "surrogate" in cfg:
        surrogate = parse_surrogate(where, cfg["surrogate"], sampled=bool(sample), crossed=crossed,
                                    correlated=bool(sample and sample.get("copula")),
                                    default_outputs=mc.get("columns", []), error=error)
    targets = parse_targets(where, mc["target"], sample=sample, crossed=crossed, error=error) if "target" in mc else []
    check_statistic_columns(study, maps, mc, sens_outputs, where=where, error=error,
                            others=[("[surrogate] outputs", c) for c in surrogate.get("outputs", [])]
                            + [("[mc] target column", t["column"]) for t in targets])
    return dict(surrogate=surrogate, target=targets)


def parse_metrics(where: str, table, folder, error) -> dict:
    """``[outputs.metrics.<name>]`` → ``{name: Metric}``: ``function = "module:function"`` (a
    module importable from the study file's folder or the Python path), ``unit``, ``doc``."""
    import importlib
    import sys

    from .spec import Metric
    if not isinstance(table, dict):
        raise error(f"{where} [outputs.metrics] must be a table of [outputs.metrics.<name>] tables")
    out = {}
    for name, spec in table.items():
        w = f"{where} [outputs.metrics.{name}]"
        if not isinstance(spec, dict) or set(spec) - {"function", "unit", "doc"} or not isinstance(spec.get("function"), str):
            raise error(f"{w}: function = \"module:function\" (and optional unit, doc) is required")
        module, _, attr = spec["function"].partition(":")
        if not module or not attr:
            raise error(f"{w}: function = {spec['function']!r} is invalid: \"module:function\" is required")
        added = str(folder) not in sys.path
        if added:
            sys.path.insert(0, str(folder))
        try:
            fn = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise error(f"{w}: cannot import {spec['function']!r} ({type(e).__name__}: {e})") from None
        finally:
            if added:
                sys.path.remove(str(folder))
        if not callable(fn):
            raise error(f"{w}: {spec['function']!r} is not a function")
        out[name] = Metric(fn, str(spec.get("unit", "-")), str(spec.get("doc", "")))
    return out
