"""A study as data: the base model and the parameter table in (:class:`EnsembleStudy`),
the tables out (:class:`EnsembleResult`). How a study is cut into shards, checkpointed and
merged is :mod:`tisolar.study.shards`; who runs the shards is :mod:`tisolar.study.ensemble` (this
process) or :mod:`tisolar.study.scaleout` (Dask)."""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import pandas as pd

from ..io.files import write_csv, write_parquet, write_text
from ..params import InstanceParams, ParamError, preset
from ..params.table import instances_from_table

__all__ = ["Metric", "StudyError", "LifeError", "StudyExistsError", "StudyWarning", "EnsembleStudy", "EnsembleResult"]


class StudyError(ValueError):
    """A study cannot run as asked (a setting, or a folder holding another study's checkpoints)."""


@dataclass(frozen=True)
class Metric:
    """A per-instance metric of the user's: ``function(series)`` gets one instance's output-rate
    series (a DataFrame: ``t`` and every output channel, ``tisolar params``/docs) and returns a
    number; it runs inside the shard, so no series need be kept. ``unit`` and ``doc`` go into the
    summary's Parquet metadata like tisolar's own columns. An instance on which it raises or
    returns no finite number gets NaN, and the study warns with the first error."""
    function: object
    unit: str = "-"
    doc: str = ""

    def identity(self) -> str:
        """What the fingerprint records of it: its qualified name and source (so a changed
        function is another study: checkpoints made with the old one are not reused)."""
        import inspect
        f = self.function
        name = f"{getattr(f, '__module__', '?')}.{getattr(f, '__qualname__', repr(f))}"
        try:
            src = inspect.getsource(f)
        except (OSError, TypeError):
            src = ""
        return hashlib.sha256(f"{name}\n{src}\n{self.unit}".encode()).hexdigest()[:16]


class LifeError(StudyError):
    """A life study cannot run as asked."""


class StudyWarning(UserWarning):
    """A study ran, but part of what it was asked for could not be made (e.g. no instance
    finished, so there is nothing to map)."""


class StudyExistsError(StudyError, FileExistsError):
    """The output folder holds checkpoints of an earlier run and ``resume`` was not asked for."""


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
        metrics: ``{column: Metric}``, the user's per-instance metrics (:class:`Metric`).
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
    metrics: dict = field(default_factory=dict)
    """``{column: Metric}``: the user's own per-instance metrics, added to the summary."""
    bands: Sequence[str] | None = None
    """Channels whose time-wise band over the members (mean, std, min, max, quantiles at every
    kept time) is accumulated shard by shard (:mod:`tisolar.study.bands`), no series kept."""

    def base_params(self) -> InstanceParams:
        base = preset(self.base) if isinstance(self.base, str) else self.base
        return base.replace(self.overrides) if self.overrides else base

    def instances(self, first: int = 0, count: int | None = None) -> list[InstanceParams]:
        """The instances of rows ``first … first + count`` (all rows by default)."""
        rows = self.params.iloc[first:] if count is None else self.params.iloc[first:first + count]
        try:
            return instances_from_table(rows, base=self.base_params())
        except ParamError as e:
            if first:
                # instances_from_table counts rows from 0 within the slice
                raise ParamError(str(e).replace("row ", f"row (from {first}) ", 1)) from None
            raise

    def validate(self, block: int = 4096) -> None:
        """Check every row, ``block`` rows at a time, without keeping the instances (so a study
        of a million rows is checked in bounded memory); a study validated before is not
        checked again while its fingerprint is unchanged."""
        fp = self.fingerprint()
        if getattr(self, "_validated", None) == fp:
            return
        from ..params.instance import conflicting_keys
        for a, b, fld in conflicting_keys(self.overrides, [str(c) for c in self.params.columns]):
            raise StudyError(f"overrides[{a!r}] and the table's column {b!r} both set {fld} (the column would "
                             "win without a word); give it in one place")
        base = self.base_params()
        from ..params.relevance import inert_reason, warn_inert
        from ..params.table import NON_PARAMETER_COLUMNS
        for key in self.overrides:
            warn_inert(f"overrides[{key!r}]", key, [base])
        # a column warns when it has no effect on any row (a mixed-model table may set the
        # friction of the rows whose joint has clearance and leave the others blank)
        from ..params.instance import column_path
        columns = {str(c): column_path(str(c)) for c in self.params.columns if c not in NON_PARAMETER_COLUMNS}
        inert = {c: set() for c in columns}
        for first in range(0, len(self.params), block):
            rows = self.instances(first, block)
            for c in [c for c in inert if inert[c] is not None]:
                reasons = {inert_reason(p, columns[c]) for p in rows}
                inert[c] = None if None in reasons else inert[c] | reasons
        import warnings

        from ..params.relevance import inert_warning
        for c, reasons in inert.items():
            if reasons:
                warnings.warn(inert_warning(f"the table's column {c!r}", columns[c], reasons), stacklevel=2)
        object.__setattr__(self, "_validated", fp)

    def fingerprint(self) -> str:
        """Hash of everything that determines the shards and the results: the table, the
        base and overrides, times, outputs and metric settings, the chunking and the package
        version (not the arch, nor the scheduler: they do not change a result)."""
        from .._version import __version__
        table = hashlib.sha256()
        table.update(json.dumps([list(map(str, self.params.columns)), [str(t) for t in self.params.dtypes]])
                     .encode())
        table.update(pd.util.hash_pandas_object(self.params, index=False).to_numpy().tobytes())
        blob = json.dumps(dict(params=table.hexdigest(), base=str(self.base),
                               t_end=self.t_end, overrides=self.overrides, output_dt=self.output_dt,
                               ts=list(self.timeseries_columns or []), ts_dt=self.timeseries_dt,
                               **({"bands": list(self.bands)} if self.bands else {}),
                               settle=[self.settle_time, self.attitude_threshold, self.settle_by],
                               chunk_size=self.chunk_size, version=__version__,
                               **({"metrics": {k: (m if isinstance(m, Metric) else Metric(m)).identity()
                                                for k, m in self.metrics.items()}}
                                  if self.metrics else {})),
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
    bands: pd.DataFrame = field(default_factory=pd.DataFrame)
    """The time-wise bands of the study's ``bands`` channels (:func:`tisolar.study.bands.merge_bands`)."""
    files: dict = field(default_factory=dict)
    """What :meth:`save` wrote (name → path), when the study had an ``out_dir``."""
    reductions: dict = field(default_factory=dict)
    """The study's reduction tables by name (``mc_statistics``, ``wear_map``, ``sobol_indices``,
    ``chaos_indices`` …), as :func:`tisolar.load` reads them back from the folder."""

    def series(self):
        """The kept series as an ``xarray.Dataset`` over instance × frame (:mod:`tisolar.io.series`)."""
        from ..io.series import as_dataset
        return as_dataset(self.timeseries)

    def save(self, out_dir) -> dict[str, Path]:
        out = Path(out_dir)
        files = {"summary": write_parquet(self.summary, out / "summary.parquet", self.metadata)}
        if len(self.timeseries):
            files["timeseries"] = write_parquet(self.timeseries, out / "timeseries.parquet", self.metadata)
        if len(self.wear_profiles):
            files["wear_profiles"] = write_parquet(self.wear_profiles, out / "wear_profiles.parquet",
                                                   self.metadata)
        if len(self.bands):
            files["bands"] = write_parquet(self.bands, out / "timeseries_bands.parquet", self.metadata)
        if len(self.shards):
            write_csv(self.shards, out / "shards.csv")
            files["shards"] = out / "shards.csv"
        # the Parquet files carry it in their metadata; the CSVs beside them get it here
        files["provenance"] = write_text(json.dumps(self.metadata, indent=1, sort_keys=True, default=str),
                                         out / "provenance.json")
        return files
