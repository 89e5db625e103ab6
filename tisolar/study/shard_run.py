"""One shard of a study as it runs: its instances simulated as one parallel batch and reduced
to the study's tables — the per-instance metrics, the user's own metrics, the kept series
(thinned, with the peaks between kept frames) and the wear profiles — in whichever process
runs it (this one, or a Dask worker). The plan, checkpoints and merge are :mod:`tisolar.study.shards`."""
from __future__ import annotations

import time
from dataclasses import dataclass

import pandas as pd

from ..sim.dims import PEAK_NAMES
from ..params import InstanceParams
from .spec import EnsembleStudy

__all__ = ["Shard", "run_shard"]


@dataclass
class Shard:
    """One chunk of a study as it comes back from whoever ran it (this process or a Dask
    worker): its tables and how long it took."""
    index: int
    first: int
    count: int
    summary: pd.DataFrame
    timeseries: pd.DataFrame | None
    wear: pd.DataFrame | None
    wall_s: float = 0.0          # the whole shard, engine set-up and compilation included
    sim_wall_s: float = 0.0      # integration only (SimulationResult.wall_time)
    worker: str = "local"
    from_checkpoint: bool = False
    bands: pd.DataFrame | None = None     # tisolar.study.bands.shard_bands of the study's band channels
    thread_utilisation: float | None = None  # SimulationResult.metadata's: CPU s / (threads × stepping wall s)


def run_shard(study: EnsembleStudy, params: list[InstanceParams], index: int, first: int, arch: str,
              progress: bool = False, worker: str = "local") -> Shard:
    """Simulate one chunk and reduce it to the study's tables (instance numbers global)."""
    from ..sim.runner import simulate
    from .tables import instance_metrics
    t0 = time.perf_counter()
    res = simulate(params, t_end=study.t_end, output_dt=study.output_dt, arch=arch, progress=progress,
                   names=[str(study.base) if not isinstance(study.base, InstanceParams) else "custom"] * len(params))
    summ = res.summary
    summ["instance"] += first
    ts = res.timeseries
    ts["instance"] += first
    mets = instance_metrics(ts, settle_time=study.settle_time, attitude_threshold=study.attitude_threshold,
                            settle_by=study.settle_by if study.settle_by is not None else study.t_end)
    summ = summ.merge(mets, on="instance", how="left")
    if study.metrics:
        summ = _user_metrics(study, summ, ts)
    failed = summ["status"] != "finished"
    summ.loc[failed, "settled"] = False
    # a run that stopped early has no settling time (it is 'stays settled to the end'); one
    # that recorded nothing after t = 0 has no metrics at all
    summ.loc[failed, "settling_time"] = float("nan")
    nodata = failed & summ["max_abs_body_theta"].isna()
    summ.loc[nodata, [c for c in mets.columns if c not in ("instance", "settled")]] = float("nan")
    long = pd.DataFrame(columns=["instance", "t", "variable", "value"])
    if study.timeseries_columns:
        every = max(1, int(round((study.timeseries_dt or study.output_dt) / study.output_dt)))
        if every > 1:
            # a kept envelope covers every interval since the previously kept time, not only
            # the last one: no peak is lost by thinning the series
            ts = ts.copy()
            for c in PEAK_NAMES:
                ts[c] = _window_max(ts, c, every)
        kept = ts[ts.groupby("instance").cumcount() % every == 0]
        long = kept.melt(id_vars=["instance", "t"], value_vars=list(study.timeseries_columns),
                         var_name="variable", value_name="value")
    wear = res.wear_profiles.copy()
    if len(wear):
        wear["instance"] += first
    bands = None
    if study.bands:
        from .bands import shard_bands
        every = max(1, int(round((study.timeseries_dt or study.output_dt) / study.output_dt)))
        bands = shard_bands(res.timeseries, study.bands, every, study.output_dt)
    return Shard(index, first, len(params), summ, long, wear, wall_s=time.perf_counter() - t0,
                 sim_wall_s=res.wall_time, worker=worker, bands=bands,
                 thread_utilisation=res.metadata.get("thread_utilisation"))


def _user_metrics(study: EnsembleStudy, summ: pd.DataFrame, ts: pd.DataFrame) -> pd.DataFrame:
    """The study's own metrics (:class:`tisolar.study.spec.Metric`), one value per instance from its
    series; NaN where the function raises or gives no finite number (a warning says so)."""
    import math
    import warnings

    from .spec import StudyWarning
    by = dict(tuple(ts.groupby("instance", sort=False)))
    values, errors = {}, {}
    for name, metric in study.metrics.items():
        col = []
        for i in summ["instance"]:
            series = by.get(i)
            try:
                v = float(metric.function(series.reset_index(drop=True))) if series is not None else math.nan
                if not math.isfinite(v):
                    raise ValueError(f"gave {v}")
            except Exception as e:      # noqa: BLE001 - the user's code: any error is that instance's NaN
                errors.setdefault(name, [0, f"instance {i}: {type(e).__name__}: {e}"])[0] += 1
                v = math.nan
            col.append(v)
        values[name] = col
    for name, (count, first) in errors.items():
        warnings.warn(StudyWarning(f"metric {name!r} gave no value for {count} instance(s) of shard at "
                                   f"{int(summ['instance'].iloc[0])} (NaN there); first: {first}"), stacklevel=3)
    return pd.concat([summ, pd.DataFrame(values, index=summ.index)], axis=1)


def _window_max(ts: pd.DataFrame, col: str, every: int) -> pd.Series:
    """Per instance, the max of ``col`` over the frames since the previous kept frame (the
    frames kept are every ``every``-th: 0, every, 2 every, …)."""
    k = ts.groupby("instance").cumcount()
    block = (k + every - 1) // every          # frame 0 alone, then (1..every), (every+1..2 every), …
    return ts.groupby([ts["instance"], block])[col].transform("max")
