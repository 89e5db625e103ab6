"""Ensembles: a base model and a parameter table in, pandas tables out.

``run_ensemble(EnsembleStudy(...))`` builds every instance up front from the table (errors
name the row and column), runs them in chunks of ``chunk_size`` (each chunk one parallel
batch, so studies larger than memory stream through), and reduces each chunk to per-instance
metrics. With ``out_dir`` every finished chunk is written atomically to
``out_dir/chunks/`` — these files are the checkpoints: ``resume=True`` skips the chunks
already on disk (after checking they belong to the same study), so an interrupted study
ends with the same tables as an uninterrupted one. Failed instances are rows with
``status = "failed"`` and a reason; they never stop the study.
"""
from __future__ import annotations

import hashlib
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import pandas as pd

from .params import InstanceParams, preset
from .params.table import MODEL_COLUMN, instances_from_table
from .results import read_parquet_metadata, write_parquet

__all__ = ["EnsembleStudy", "EnsembleResult", "Shard", "run_ensemble", "run_shard", "plan_study"]


@dataclass
class EnsembleStudy:
    """One study.

    Attributes:
        params: one row per instance; columns are parameter keys (and optionally ``model``).
        base: preset name (or params) the rows start from; ``overrides`` apply to all rows.
        t_end: simulated time per instance [s].
        output_dt: output interval used for the metrics [s].
        timeseries_columns: channels to keep as a long time-series table (None: none).
        timeseries_dt: interval of the kept series [s] (a multiple of output_dt).
        chunk_size: instances per parallel batch.
        settle_time, attitude_threshold, settle_by: metric settings (tables.instance_metrics).
        seed: the sampler's seed (recorded in the metadata).
        name, source: study name and the text of its study file (metadata).
        arch: Taichi arch the shards run on (``cpu``, ``cuda``…; not part of the fingerprint).
    """
    params: pd.DataFrame
    base: str | InstanceParams = "III"
    t_end: float = 10.0
    overrides: dict = field(default_factory=dict)
    output_dt: float = 0.05
    timeseries_columns: Sequence[str] | None = None
    timeseries_dt: float | None = None
    chunk_size: int = 256
    settle_time: float = 0.0
    attitude_threshold: float = 1e-4
    settle_by: float | None = None
    seed: int | None = None
    name: str = "study"
    source: str = ""
    arch: str = "cpu"

    def instances(self) -> list[InstanceParams]:
        base = preset(self.base) if isinstance(self.base, str) else self.base
        if self.overrides:
            base = base.replace(self.overrides)
        return instances_from_table(self.params, base=base)

    def fingerprint(self) -> str:
        """Hash of everything that determines the results (not chunk size or arch)."""
        blob = json.dumps(dict(params=self.params.to_dict(orient="list"), base=str(self.base),
                               t_end=self.t_end, overrides=self.overrides, output_dt=self.output_dt,
                               ts=list(self.timeseries_columns or []), ts_dt=self.timeseries_dt,
                               settle=[self.settle_time, self.attitude_threshold, self.settle_by]),
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


@dataclass
class EnsembleResult:
    """``summary`` (parameters, status, counters, metrics per instance), ``timeseries``
    (long: instance, t, variable, value) and ``wear_profiles`` (instance, angle_deg, wear_depth)."""
    summary: pd.DataFrame
    timeseries: pd.DataFrame
    wear_profiles: pd.DataFrame
    metadata: dict
    wall_time: float = 0.0
    shards: pd.DataFrame = field(default_factory=pd.DataFrame)

    def save(self, out_dir) -> dict[str, Path]:
        out = Path(out_dir)
        files = {"summary": write_parquet(self.summary, out / "summary.parquet", self.metadata)}
        if len(self.timeseries):
            files["timeseries"] = write_parquet(self.timeseries, out / "timeseries.parquet", self.metadata)
        if len(self.wear_profiles):
            files["wear_profiles"] = write_parquet(self.wear_profiles, out / "wear_profiles.parquet",
                                                   self.metadata)
        if len(self.shards):
            self.shards.to_csv(out / "shards.csv", index=False)
            files["shards"] = out / "shards.csv"
        return files


def _chunk_paths(out: Path, k: int) -> dict[str, Path]:
    base = out / "chunks" / f"chunk_{k:05d}"
    return {"summary": base.with_name(base.name + "_summary.parquet"),
            "timeseries": base.with_name(base.name + "_timeseries.parquet"),
            "wear": base.with_name(base.name + "_wear.parquet")}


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


def run_shard(study: EnsembleStudy, params: list[InstanceParams], index: int, first: int, arch: str,
              progress: bool = False, worker: str = "local") -> Shard:
    """Simulate one chunk and reduce it to the study's tables (instance numbers global)."""
    from .runner import simulate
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
    summ.loc[summ["status"] != "finished", "settled"] = False
    long = pd.DataFrame(columns=["instance", "t", "variable", "value"])
    if study.timeseries_columns:
        every = max(1, int(round((study.timeseries_dt or study.output_dt) / study.output_dt)))
        kept = ts[ts.groupby("instance").cumcount() % every == 0]
        long = kept.melt(id_vars=["instance", "t"], value_vars=list(study.timeseries_columns),
                         var_name="variable", value_name="value")
    wear = res.wear_profiles.copy()
    if len(wear):
        wear["instance"] += first
    return Shard(index, first, len(params), summ, long, wear, wall_s=time.perf_counter() - t0,
                 sim_wall_s=res.wall_time, worker=worker)


@dataclass
class StudyPlan:
    """What both executors share: the validated instances, the shard boundaries, the
    metadata and the checkpoint directory."""
    study: EnsembleStudy
    instances: list[InstanceParams]
    starts: list[int]
    meta: dict
    out: Path | None
    resume: bool

    @property
    def fingerprint(self) -> str:
        return self.meta["fingerprint"]

    def shard_params(self, k: int) -> list[InstanceParams]:
        first = self.starts[k]
        return self.instances[first:first + self.study.chunk_size]

    def load_checkpoint(self, k: int) -> Shard | None:
        """The shard from its checkpoint files, if this is a resumed run and they exist."""
        if not self.resume or self.out is None:
            return None
        paths = _chunk_paths(self.out, k)
        if not paths["summary"].exists():
            return None
        got = read_parquet_metadata(paths["summary"]).get("fingerprint")
        if got != self.fingerprint:
            raise ValueError(f"checkpoint {paths['summary']} belongs to another study "
                             f"(fingerprint {got} ≠ {self.fingerprint}); use a fresh --out")
        summ = pd.read_parquet(paths["summary"])
        long = pd.read_parquet(paths["timeseries"]) if paths["timeseries"].exists() else None
        wear = pd.read_parquet(paths["wear"]) if paths["wear"].exists() else None
        return Shard(k, self.starts[k], len(summ), summ, long, wear, worker="checkpoint", from_checkpoint=True)

    def write_checkpoint(self, shard: Shard) -> None:
        if self.out is None or shard.from_checkpoint:
            return
        paths = _chunk_paths(self.out, shard.index)
        cmeta = dict(self.meta, chunk=shard.index)
        if shard.timeseries is not None and len(shard.timeseries):
            write_parquet(shard.timeseries, paths["timeseries"], cmeta)
        if shard.wear is not None and len(shard.wear):
            write_parquet(shard.wear, paths["wear"], cmeta)
        write_parquet(shard.summary, paths["summary"], cmeta)   # last: marks the chunk complete


def plan_study(study: EnsembleStudy, out_dir=None, resume: bool = False) -> StudyPlan:
    """Validate every row (before anything runs), fix the shards, prepare the checkpoints."""
    from . import __version__
    instances = study.instances()
    n = len(instances)
    if n == 0:
        raise ValueError("the study has no instances")
    if study.chunk_size < 1:
        raise ValueError(f"chunk_size = {study.chunk_size!r} must be >= 1")
    if study.timeseries_columns:
        from .dims import OUTPUT_NAMES
        bad = [c for c in study.timeseries_columns if c not in OUTPUT_NAMES]
        if bad:
            raise ValueError(f"outputs.timeseries: unknown channels {bad}; known: {', '.join(OUTPUT_NAMES)}")
    fp = study.fingerprint()
    meta = dict(study=study.name, fingerprint=fp, version=__version__, seed=study.seed, t_end=study.t_end,
                base=str(study.base), overrides=study.overrides, study_file=study.source,
                parameter_table=study.params.to_dict(orient="list"), instance_count=n)
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        (out / "chunks").mkdir(parents=True, exist_ok=True)
        if not resume and any((out / "chunks").glob("chunk_*_summary.parquet")):
            raise FileExistsError(f"{out / 'chunks'} holds checkpoints of an earlier run: pass --resume "
                                  "to continue it, or choose another --out")
    return StudyPlan(study, instances, list(range(0, n, study.chunk_size)), meta, out, resume)


class ShardProgress:
    """One line per finished shard: shards and instances done, failures, elapsed, ETA."""

    def __init__(self, plan: StudyPlan, stream, enabled: bool):
        self.plan, self.stream, self.enabled = plan, stream, enabled
        self.t0 = time.perf_counter()
        self.shards = self.instances = self.failed = 0

    def update(self, shard: Shard) -> None:
        self.shards += 1
        self.instances += shard.count
        self.failed += int((shard.summary["status"] == "failed").sum())
        if not self.enabled:
            return
        n = len(self.plan.instances)
        el = time.perf_counter() - self.t0
        eta = el / self.instances * (n - self.instances)
        src = "checkpoint" if shard.from_checkpoint else f"{shard.wall_s:.1f} s on {shard.worker}"
        self.stream.write(f"[{self.plan.study.name}] shard {shard.index + 1} done ({src}); "
                          f"{self.shards}/{len(self.plan.starts)} shards, {self.instances}/{n} instances, "
                          f"{self.failed} failed, {el:.1f} s elapsed, ETA {eta:.1f} s\n")
        self.stream.flush()


def shard_timing_table(shards: Sequence[Shard]) -> pd.DataFrame:
    """Per-shard timing, to size shards: instances, where it ran, wall and integration time."""
    rows = [dict(shard=s.index, first_instance=s.first, instances=s.count, worker=s.worker,
                 from_checkpoint=s.from_checkpoint, wall_s=s.wall_s, sim_wall_s=s.sim_wall_s,
                 setup_s=max(s.wall_s - s.sim_wall_s, 0.0) if not s.from_checkpoint else 0.0,
                 failed=int((s.summary["status"] == "failed").sum()))
            for s in sorted(shards, key=lambda s: s.index)]
    return pd.DataFrame(rows)


def merge_shards(plan: StudyPlan, shards: Sequence[Shard], wall_time: float) -> EnsembleResult:
    """The study's tables from its shards, in instance order whatever order they finished in."""
    study, meta = plan.study, dict(plan.meta)
    shards = sorted(shards, key=lambda s: s.index)
    got = [s.index for s in shards]
    if got != list(range(len(plan.starts))):
        raise RuntimeError(f"shards missing or repeated: have {got}, need 0..{len(plan.starts) - 1}")
    summary = pd.concat([s.summary for s in shards], ignore_index=True)
    if MODEL_COLUMN in study.params.columns:
        summary["model"] = study.params[MODEL_COLUMN].to_numpy()
    series = [s.timeseries for s in shards if s.timeseries is not None and len(s.timeseries)]
    wears = [s.wear for s in shards if s.wear is not None and len(s.wear)]
    ts = pd.concat(series, ignore_index=True) if series else pd.DataFrame(
        columns=["instance", "t", "variable", "value"])
    wp = pd.concat(wears, ignore_index=True) if wears else pd.DataFrame(
        columns=["instance", "angle_deg", "wear_depth"])
    meta["wall_time"] = wall_time
    res = EnsembleResult(summary=summary, timeseries=ts, wear_profiles=wp, metadata=meta,
                         wall_time=wall_time, shards=shard_timing_table(shards))
    if plan.out is not None:
        res.save(plan.out)
    return res


def run_ensemble(study: EnsembleStudy, *, arch: str | None = None, out_dir=None, resume: bool = False,
                 progress: bool = True, stream=None, scheduler: str = "local", client=None,
                 address: str | None = None, **dask_options) -> EnsembleResult:
    """Run a study; see the module docstring for checkpointing and failure handling.

    Args:
        arch: Taichi arch (default: the study's ``arch``).
        scheduler: ``"local"`` runs the shards one after another in this process;
            ``"dask"`` runs them as Dask tasks (see :func:`tisolar.scaleout.run_on_dask`),
            on ``client`` (a ``dask.distributed.Client``), on the scheduler at ``address``,
            or on a new ``LocalCluster``. Both give the same tables.
        dask_options: passed to :func:`tisolar.scaleout.run_on_dask` (``n_workers``,
            ``cpu_threads``, ``retries``).
    """
    arch = arch or study.arch
    stream = stream or sys.stderr
    if scheduler not in ("local", "dask"):
        raise ValueError(f"scheduler = {scheduler!r} is invalid: allowed 'local', 'dask'")
    if scheduler == "local" and (client is not None or address is not None or dask_options):
        raise ValueError("client/address/dask options need scheduler='dask'")
    plan = plan_study(study, out_dir, resume)
    t0 = time.perf_counter()
    if scheduler == "dask":
        from .scaleout import run_on_dask
        shards = run_on_dask(plan, arch=arch, client=client, address=address, progress=progress,
                             stream=stream, **dask_options)
    else:
        shards = []
        prog = ShardProgress(plan, stream, progress)
        for k in range(len(plan.starts)):
            shard = plan.load_checkpoint(k)
            if shard is None:
                shard = run_shard(study, plan.shard_params(k), k, plan.starts[k], arch, progress)
                plan.write_checkpoint(shard)
            shards.append(shard)
            prog.update(shard)
    return merge_shards(plan, shards, time.perf_counter() - t0)
