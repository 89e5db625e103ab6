"""The shards of a study, shared by every executor: the plan (settings and size checked,
rows validated in bounded memory, output folder held, shard boundaries fixed), the shards'
checkpoint files, their records and their check on resume, progress, and the merge into the
study's tables (one shard's run and reduction: :mod:`tisolar.study.shard_run`). :mod:`tisolar.study.ensemble`
runs the shards in this process, :mod:`tisolar.study.scaleout` as Dask tasks; both import this module
and neither imports the other.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import pandas as pd

from ..io.files import read_parquet_metadata, write_parquet
from ..io.manifest import FORMAT, Manifest, ResultError, file_record, read_checked_table, read_record, write_record
from ..params import InstanceParams
from ..params.table import MODEL_COLUMN
from .shard_run import Shard
from .spec import EnsembleResult, EnsembleStudy, StudyError, StudyExistsError

__all__ = ["StudyPlan", "plan_study", "merge_shards", "ShardProgress",
           "shard_timing_table", "shard_report"]


def _record_path(out: Path, k: int) -> Path:
    return out / "chunks" / f"chunk_{k:05d}.json"


def checkpoint_count(out: Path) -> int:
    """How many shards of the study folder ``out`` have a checkpoint record (the message after a fault)."""
    chunks = Path(out) / "chunks"
    return sum(1 for _ in chunks.glob("chunk_*.json")) if chunks.is_dir() else 0


def _chunk_paths(out: Path, k: int) -> dict[str, Path]:
    base = out / "chunks" / f"chunk_{k:05d}"
    return {"summary": base.with_name(base.name + "_summary.parquet"),
            "timeseries": base.with_name(base.name + "_timeseries.parquet"),
            "wear": base.with_name(base.name + "_wear.parquet"),
            "bands": base.with_name(base.name + "_bands.parquet")}


@dataclass
class StudyPlan:
    """What both executors share: the validated study, the shard boundaries, the metadata
    and the checkpoint directory. Instances are built per shard, when the shard runs."""
    study: EnsembleStudy
    starts: list[int]
    meta: dict
    out: Path | None
    resume: bool
    holder: object = None        # the OutDir lock, released when the study ends
    stream: object = None
    manifest: Manifest | None = None

    @property
    def fingerprint(self) -> str:
        return self.meta["fingerprint"]

    @property
    def instance_count(self) -> int:
        return len(self.study.params)

    def shard_params(self, k: int) -> list[InstanceParams]:
        return self.study.instances(self.starts[k], self.study.chunk_size)

    def shard_count(self, k: int) -> int:
        return min(self.study.chunk_size, self.instance_count - self.starts[k])

    def work(self, pending: list[int]) -> float:
        """Instance-seconds the shards ``pending`` will step: what a process that runs them
        decides its compile mode by (``backend.compile_mode``), not its first shard alone."""
        return sum(self.shard_count(k) for k in pending) * self.study.t_end

    def _read_checkpoint(self, k: int, paths: dict[str, Path], record: dict):
        """The checkpoint's tables, or why they cannot be used: (tables, None) or (None, why)."""
        want = list(range(self.starts[k], self.starts[k] + self.shard_count(k)))
        if record.get("first") != want[0] or record.get("count") != len(want):
            return None, f"it holds instances {record.get('first')}… ({record.get('count')}), " \
                         f"the plan needs {want[0]}…{want[-1]} ({len(want)})"
        tables = {}
        for kind, path in paths.items():
            rec = record.get("files", {}).get(kind)
            if rec is None:
                return None, f"its record lists no {kind} file"
            tables[kind], why = read_checked_table(path, rec)
            if why is not None:
                return None, why
        summ = tables["summary"]
        if "instance" not in summ.columns or summ["instance"].tolist() != want:
            return None, f"its summary holds other instances than {want[0]}…{want[-1]}"
        return tables, None

    def load_checkpoint(self, k: int) -> Shard | None:
        """The shard from its checkpoint files, if this is a resumed run and they are complete,
        match their record (bytes and content) and the plan; a damaged, incomplete or
        unrecorded checkpoint is reported and re-run."""
        if not self.resume or self.out is None:
            return None
        paths = _chunk_paths(self.out, k)
        record_path = _record_path(self.out, k)
        if not record_path.exists() and not any(p.exists() for p in paths.values()):
            return None
        record = read_record(record_path)
        problem = None
        if record is None:
            problem = f"no readable record {record_path.name} (a write that was interrupted, or an older tisolar)"
        elif record.get("fingerprint") != self.fingerprint:     # checked for the whole folder in plan_study
            raise StudyError(f"checkpoint {record_path} belongs to another study or setting")
        else:
            tables, problem = self._read_checkpoint(k, paths, record)
        if problem is not None:
            if self.stream is not None:
                self.stream.write(f"[{self.study.name}] checkpoint of shard {k + 1} is incomplete ({problem}): "
                                  "running it again\n")
            return None
        return Shard(k, self.starts[k], len(tables["summary"]), tables["summary"], tables["timeseries"],
                     tables["wear"], worker="checkpoint", from_checkpoint=True, bands=tables["bands"])

    def write_checkpoint(self, shard: Shard) -> None:
        if self.out is None or shard.from_checkpoint:
            return
        paths = _chunk_paths(self.out, shard.index)
        cmeta = dict(self.meta, chunk=shard.index, first_instance=shard.first, instance_count=shard.count)
        # every per-chunk file is written, empty or not, so that resume can tell complete from lost
        tables = dict(summary=shard.summary,
                      timeseries=shard.timeseries if shard.timeseries is not None else pd.DataFrame(
                          columns=["instance", "t", "variable", "value"]),
                      wear=shard.wear if shard.wear is not None else pd.DataFrame(
                          columns=["instance", "angle_deg", "wear_depth"]),
                      bands=shard.bands if shard.bands is not None else pd.DataFrame(columns=["channel", "frame"]))
        for kind, frame in tables.items():
            write_parquet(frame, paths[kind], cmeta)
        # last: the record, with what each file must be, marks the chunk complete
        write_record(dict(format=FORMAT, fingerprint=self.fingerprint, chunk=shard.index, first=shard.first,
                          count=shard.count,
                          files={kind: file_record(paths[kind], kind, frame) for kind, frame in tables.items()}),
                     _record_path(self.out, shard.index))

    def stop_after(self, k: int) -> None:
        """Keep the first ``k`` shards only (a stopping rule was met): the result holds their
        rows; the metadata says how many were planned."""
        import dataclasses
        end = self.starts[k - 1] + self.shard_count(k - 1)
        planned = self.instance_count
        self.study = dataclasses.replace(self.study, params=self.study.params.iloc[:end].reset_index(drop=True))
        self.starts = self.starts[:k]
        self.meta = dict(self.meta, instance_count=end, planned_instance_count=planned, stopped_after_shards=k)

    def complete(self, res, finish=None) -> None:
        """Write the result's reductions (``finish``) and mark the folder's result complete,
        removing what the previous result had written and this one did not."""
        if self.manifest is None:
            if finish is not None:
                finish(res)
            return
        if finish is not None:
            with self.manifest.recording():
                finish(res)
        removed = self.manifest.complete()
        if removed and self.stream is not None:
            self.stream.write(f"[{self.study.name}] removed {len(removed)} file(s) of the folder's previous result "
                              f"that this one does not have: {', '.join(p.name for p in removed)}\n")

    def close(self) -> None:
        if self.holder is not None:
            self.holder.release()
            self.holder = None


def plan_study(study: EnsembleStudy, out_dir=None, resume: bool = False, *, limits=None,
               force: bool = False, stream=None) -> StudyPlan:
    """Check the settings and the size (before anything is built), validate every row in
    bounded memory, fix the shards, take the output folder and prepare the checkpoints."""
    from .._version import __version__
    from ..sim.limits import check_job
    from .checks import check_study_settings, study_estimate
    check_study_settings(study)
    n = len(study.params)
    if n == 0:
        raise StudyError("the study has no instances")
    check_job(study_estimate(study), limits, what=f"study {study.name!r}")
    study.validate()
    fp = study.fingerprint()
    from ..sim.provenance import provenance
    meta = dict(provenance(arch=study.arch), study=study.name, fingerprint=fp, version=__version__, seed=study.seed,
                metric_units={k: (m.unit, m.doc or f"the user's metric {k}") for k, m in study.metrics.items()},
                t_end=study.t_end,
                base=str(study.base), overrides=study.overrides, chunk_size=study.chunk_size,
                study_file=study.source, instance_count=n)
    out = Path(out_dir) if out_dir is not None else None
    holder = manifest = None
    starts = list(range(0, n, study.chunk_size))
    if out is not None:
        from ..io.outdir import OutDir
        holder = OutDir(out, "study", identity=fp, force=force).acquire(name=study.name, mark=False)
        try:
            try:
                old = Manifest.read(out)
            except ResultError as e:
                raise StudyError(str(e)) from None
            chunks = out / "chunks"
            if not resume and (any(chunks.glob("chunk_*")) if chunks.is_dir() else False):
                raise StudyExistsError(f"{chunks} holds checkpoints of an earlier run: pass --resume "
                                      "to continue it, or choose another --out")
            if resume:
                _check_folder_fingerprint(out, old, fp, meta)
            holder.write_marker(study.name)
            chunks.mkdir(exist_ok=True)
            manifest = Manifest(out, "study", fp, dict(instance_count=n, chunk_size=study.chunk_size,
                                                       chunks=len(starts), name=study.name,
                                                       version=meta["version"]))
            # the parameter table, once per study (not in every checkpoint's metadata); written
            # anew on every start, so that a truncated or replaced one never outlives the plan
            params_file = write_parquet(study.params.reset_index(drop=True), out / "parameters.parquet", dict(meta))
            manifest.add(params_file, "parameters", study.params, input=True)
            manifest.begin(old)
        except BaseException:
            holder.release()
            raise
    return StudyPlan(study, starts, meta, out, resume, holder, stream, manifest)


def _check_folder_fingerprint(out: Path, old: Manifest | None, fp: str, meta: dict) -> None:
    """Before any work: every checkpoint and the folder's manifest belong to this study and
    these settings (else a resume would re-run, shard by shard, what another study wrote)."""
    def differences(got: dict) -> list[str]:
        return [f"{label} {got[key]!r} there, {meta[key]!r} now"
                for key, label in (("version", "tisolar version"), ("chunk_size", "chunk_size"))
                if key in got and got[key] != meta[key]]

    def refuse(where, theirs, why=()):
        raise StudyError(f"{where} belongs to another study or setting (fingerprint {theirs} ≠ {fp}"
                         + (f": {'; '.join(why)}" if why else "") + "); use a fresh --out, "
                         "or run with the settings that wrote it")
    if old is not None and old.job == "study" and old.identity not in (None, fp):
        refuse(out / "manifest.json", old.identity, differences(old.plan))
    for rec_path in sorted((out / "chunks").glob("chunk_*.json")):
        rec = read_record(rec_path)
        if rec is not None and rec.get("fingerprint") != fp:
            refuse(rec_path, rec.get("fingerprint"))
    for summ in sorted((out / "chunks").glob("chunk_*_summary.parquet")):
        if summ.with_name(summ.name.replace("_summary.parquet", ".json")).exists():
            continue                    # the record is the authority: a foreign file under it is re-run
        try:
            got = read_parquet_metadata(summ)
        except Exception:               # noqa: BLE001 - an unreadable file is re-run when its turn comes
            continue
        if got.get("fingerprint") not in (None, fp):
            refuse(f"checkpoint {summ}", got.get("fingerprint"), differences(got))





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
        n = self.plan.instance_count
        el = time.perf_counter() - self.t0
        eta = el / self.instances * (n - self.instances)
        src = "checkpoint" if shard.from_checkpoint else f"{shard.wall_s:.1f} s on {shard.worker}"
        self.stream.write(f"[{self.plan.study.name}] shard {shard.index + 1} done ({src}); "
                          f"{self.shards}/{len(self.plan.starts)} shards, {self.instances}/{n} instances, "
                          f"{self.failed} failed, {el:.1f} s elapsed, ETA {eta:.1f} s\n")
        self.stream.flush()


def shard_timing_table(shards: Sequence[Shard]) -> pd.DataFrame:
    """Per-shard timing, to size shards: instances, where it ran, wall and integration time, and
    how busy the CPU threads were while it stepped (runner._thread_use)."""
    rows = [dict(shard=s.index, first_instance=s.first, instances=s.count, worker=s.worker,
                 from_checkpoint=s.from_checkpoint, wall_s=s.wall_s, sim_wall_s=s.sim_wall_s,
                 setup_s=max(s.wall_s - s.sim_wall_s, 0.0) if not s.from_checkpoint else 0.0,
                 thread_utilisation=s.thread_utilisation if s.thread_utilisation is not None else float("nan"),
                 failed=int((s.summary["status"] == "failed").sum()))
            for s in sorted(shards, key=lambda s: s.index)]
    return pd.DataFrame(rows)


def shard_report(shards: pd.DataFrame) -> str:
    """One line on the shards this run ran (not those from checkpoints): how many, on how many
    processes, their wall times and set-up share, the cost per instance; "" if none ran."""
    ran = shards[~shards["from_checkpoint"]] if len(shards) else shards
    if not len(ran):
        return ""
    return (f"{len(ran)} shards run on {ran['worker'].nunique()} process(es): wall per shard "
            f"{ran['wall_s'].mean():.2f} s (min {ran['wall_s'].min():.2f}, max {ran['wall_s'].max():.2f}), "
            f"of which set-up/compile {ran['setup_s'].mean():.2f} s; "
            f"{ran['wall_s'].sum() / ran['instances'].sum():.4f} s per instance"
            + (f"; CPU threads {busy:.0%} busy while stepping"
               if (busy := ran.get("thread_utilisation", pd.Series(dtype=float)).mean()) > 0 else ""))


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
    # the user's own columns, exactly as given (an alias such as `clearance` beside the
    # derived `joint.clearance`, which is re-computed from the radii)
    extra = {col: study.params[col].to_numpy() for col in study.params.columns if col not in summary.columns}
    if extra:
        summary = pd.concat([summary, pd.DataFrame(extra, index=summary.index)], axis=1)
    series = [s.timeseries for s in shards if s.timeseries is not None and len(s.timeseries)]
    wears = [s.wear for s in shards if s.wear is not None and len(s.wear)]
    ts = pd.concat(series, ignore_index=True) if series else pd.DataFrame(
        columns=["instance", "t", "variable", "value"])
    wp = pd.concat(wears, ignore_index=True) if wears else pd.DataFrame(
        columns=["instance", "angle_deg", "wear_depth"])
    meta["wall_time"] = wall_time
    bands = pd.DataFrame()
    if study.bands:
        from .bands import merge_bands
        bands = merge_bands([s.bands for s in shards])
    res = EnsembleResult(summary=summary, timeseries=ts, wear_profiles=wp, metadata=meta,
                         wall_time=wall_time, shards=shard_timing_table(shards), bands=bands)
    if plan.out is not None:
        plan.manifest.merging()
        with plan.manifest.recording():
            res.files = {"parameters": plan.out / "parameters.parquet", **res.save(plan.out)}
        for kind, frame in (("summary", res.summary), ("timeseries", res.timeseries),
                            ("wear_profiles", res.wear_profiles)):
            if kind in res.files:
                plan.manifest.add(res.files[kind], kind, frame)
    return res
