"""What is checked of a study before any row is built or anything runs: its settings, its size,
the columns its summary will have, and whether a column can be a statistic's value (a number
that the study's models have)."""
from __future__ import annotations

import pandas as pd

from ..params.table import MODEL_COLUMN
from .spec import EnsembleStudy, StudyError

__all__ = ["study_estimate", "study_summary_columns", "check_study_settings", "statistic_column_problem",
           "check_statistic_columns"]


def study_estimate(study: EnsembleStudy):
    """The study's estimated memory per shard, disk and wall time (:mod:`tisolar.sim.limits`)."""
    from ..sim.dims import OUTPUT_NAMES
    from ..sim.limits import estimate_job
    n = len(study.params)
    base = study.base_params()
    clear = float(base.joint.kind == "clearance")
    if MODEL_COLUMN in study.params.columns:
        from ..params.presets import PRESETS
        models = study.params[MODEL_COLUMN]
        clear = float(models.map(lambda m: PRESETS.get(m, {}).get("joint.kind") == "clearance"
                                 if isinstance(m, str) else base.joint.kind == "clearance").mean())
    return estimate_job(instances=n, batch=min(study.chunk_size, max(n, 1)), t_end=study.t_end,
                        output_dt=study.output_dt, output_count=len(OUTPUT_NAMES), clearance_fraction=clear,
                        kept_channels=len(study.timeseries_columns or []), kept_dt=study.timeseries_dt)


def study_summary_columns(study: EnsembleStudy) -> list[str]:
    """The columns a study's summary will have: parameters (dotted paths and the table's own
    column names), the run's counters and metrics and the study's instance metrics."""
    return _builtin_columns(study) + list(study.metrics)


def _builtin_columns(study: EnsembleStudy) -> list[str]:
    from ..sim.runner import summary_metric_columns
    from .tables import INSTANCE_METRIC_COLUMNS
    return (list(study.params.columns) + list(study.base_params().flat()) + summary_metric_columns()
            + list(INSTANCE_METRIC_COLUMNS))


def _capabilities(study: EnsembleStudy) -> dict[str, bool]:
    """Which of the model features that some metrics need any instance of the study has (read
    from its first 4096 rows)."""
    params = study.params
    sample = study.instances(0, min(len(params), 4096)) if len(params) else [study.base_params()]
    return {"clearance": any(p.joint.kind == "clearance" for p in sample),
            "fem": any(p.thermal.load == "fem" for p in sample),
            "ledger": any(p.metrics.energy_balance for p in sample)}


def statistic_column_problem(study: EnsembleStudy, column: str, have: dict | None = None) -> str | None:
    """Why summary column ``column`` cannot be a statistic's or a map's value for this study
    (a word, such as ``status``; a metric no instance's model has), or None. ``have``: the
    study's :func:`_capabilities`, when the caller checks several columns."""
    from ..channels import TABLE
    from ..sim.runner import NON_NUMERIC_SUMMARY_COLUMNS
    base = study.base_params()
    words = set(NON_NUMERIC_SUMMARY_COLUMNS) | {k for k, v in base.flat().items() if isinstance(v, str)}
    params = study.params
    if column in params.columns and not pd.api.types.is_numeric_dtype(params[column]):
        words.add(column)
    if column in words:
        return "it is a word, not a number"
    need = TABLE.needs(column)
    if need is None:
        return None
    have = have if have is not None else _capabilities(study)
    if not have[need]:
        why = {"clearance": "a clearance joint (joint.kind = 'clearance')",
               "fem": "the thermal FEM (thermal.load = 'fem')",
               "ledger": "the energy ledger (metrics.energy_balance = true)"}[need]
        return f"only a model with {why} has it, and no instance of the study has one"
    return None


def check_study_settings(study: EnsembleStudy) -> None:
    """Everything about a study that can be wrong before a row is looked at."""
    import math
    import numbers
    for name in ("t_end", "output_dt"):
        v = getattr(study, name)
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) or not v > 0:
            raise StudyError(f"{name} = {v!r} is invalid: a finite number of seconds > 0 is required")
    if isinstance(study.chunk_size, bool) or not isinstance(study.chunk_size, numbers.Integral) \
            or study.chunk_size < 1:
        raise StudyError(f"chunk_size = {study.chunk_size!r} is invalid: an integer >= 1 is required")
    if study.output_dt > study.t_end:
        raise StudyError(f"output_dt = {study.output_dt!r} s is longer than t_end = {study.t_end!r} s")
    if study.timeseries_dt is not None and not (math.isfinite(study.timeseries_dt) and study.timeseries_dt > 0):
        raise StudyError(f"outputs.timeseries_dt = {study.timeseries_dt!r} is invalid: a number > 0 is required")
    if study.settle_by is not None and not math.isfinite(study.settle_by):
        raise StudyError(f"settle_by = {study.settle_by!r} is invalid: a finite time [s] is required")
    for name in ("settle_time", "attitude_threshold"):
        v = getattr(study, name)
        if not math.isfinite(v) or v < 0:
            raise StudyError(f"{name} = {v!r} is invalid: a finite number >= 0 is required")
    from .spec import Metric
    if not isinstance(study.metrics, dict):
        raise StudyError(f"metrics = {study.metrics!r} is invalid: a dict of column name → Metric is required")
    for name, m in list(study.metrics.items()):
        if callable(m) and not isinstance(m, Metric):
            study.metrics[name] = m = Metric(m)
        if not isinstance(name, str) or not name.isidentifier() or not isinstance(m, Metric) or not callable(m.function):
            raise StudyError(f"metrics[{name!r}] is invalid: an identifier → Metric(function, unit, doc) (or a "
                             "function of one instance's series) is required")
    taken = set(study.metrics) & set(_builtin_columns(study))
    if taken:
        raise StudyError(f"metrics {sorted(taken)}: the summary has columns of these names already; choose others")
    from ..sim.dims import SERIES_NAMES
    for key, channels in (("bands", study.bands), ("timeseries", study.timeseries_columns)):
        if channels:
            listed = isinstance(channels, (list, tuple)) and all(isinstance(c, str) for c in channels)
            bad = [c for c in channels if c not in SERIES_NAMES] if listed else []
            if bad or not listed:
                raise StudyError(f"outputs.{key}: unknown channels {bad or channels!r}; known: {', '.join(SERIES_NAMES)}")


def check_statistic_columns(study: EnsembleStudy, maps: dict, mc: dict, sens_outputs, *, where: str,
                            error=StudyError, others=()) -> None:
    """The values that a study file's reductions take statistics of are numbers its models
    have (checked now, not after the whole study has run): ``error(message)`` otherwise."""
    valued = [(f"[maps.{m}] value", spec["value"]) for m, spec in maps.items() if "value" in spec]
    valued += [("[mc] columns", c) for c in mc.get("columns", [])] + [("[mc.exceed]", c) for c in mc.get("exceed", {})]
    valued += [("[sensitivity] outputs", c) for c in sens_outputs] + list(others)
    if "wear" in maps and "value" not in maps["wear"]:
        valued.append(("[maps.wear] value (default)", "max_wear_depth"))
    if mc and "columns" not in mc:
        valued.append(("[mc] columns (default)", "max_wear_depth"))
    known = set(study_summary_columns(study))
    have = _capabilities(study) if valued else None       # instances built once, not per column
    for label, c in valued:
        if c not in known:
            raise error(f"{where} {label} = {c!r}: not a column of the summary")
        why = statistic_column_problem(study, c, have)
        if why is not None:
            raise error(f"{where} {label} = {c!r}: {why}")
