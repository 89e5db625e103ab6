"""Read a run's or a study's output folder back into the object that wrote it."""
from __future__ import annotations

import json
from pathlib import Path

__all__ = ["load"]


def load(path):
    """The result in a folder written by tisolar.

    Returns a :class:`tisolar.io.results.SimulationResult` for ``tisolar run`` / ``paper``
    folders (wide time series), a :class:`tisolar.study.spec.EnsembleResult` for study
    folders (long time series, wear profiles, the shard timing table) and a
    :class:`tisolar.life.mission.LifeResult` for ``tisolar life`` folders; metadata (provenance,
    the study file) as written. Units of every column: :func:`tisolar.io.files.read_parquet_units`.

    Every file read is first checked against the folder's ``manifest.json`` (its bytes, rows
    and instance ids, :mod:`tisolar.io.manifest`).

    Raises:
        FileNotFoundError: no tisolar result in the folder.
        tisolar.io.manifest.ResultError: the result did not finish, or a file is not the one written.
    """
    from .io.manifest import Manifest
    out = Path(path)
    if not out.is_dir():
        raise FileNotFoundError(f"{out}: no such folder")
    manifest = Manifest.read(out)
    if manifest is None:
        return _load_unchecked(out)
    manifest.require_complete()
    from .io.files import read_parquet_metadata
    return _result(manifest.job, manifest.read_table, lambda name: name in manifest.files,
                   lambda name: read_parquet_metadata(manifest.checked_path(name)), list(manifest.files))


_MAIN_TABLES = {"summary.parquet", "timeseries.parquet", "wear_profiles.parquet", "shards.csv", "parameters.parquet",
                "timeseries_bands.parquet"}


def _result(job: str, read, has, meta_of, names=()):
    """The result object of a folder from its files: ``read(name)`` a table, ``has(name)``
    whether the result has that file, ``meta_of(name)`` a Parquet file's tisolar metadata."""
    import pandas as pd

    def table(name, columns):
        return read(name) if has(name) else pd.DataFrame(columns=columns)

    if job == "life":
        from .life.mission import LifeResult
        meta = meta_of("life_summary.parquet")
        tables = {k: read(f"life_{k}.parquet") for k in ("updates", "profiles", "summary")}
        return LifeResult(**tables, metadata=meta, wall_time=float(meta.get("wall_time_s", 0.0)))
    meta = meta_of("summary.parquet")
    summary = read("summary.parquet")
    wear = table("wear_profiles.parquet", ["instance", "angle_deg", "wear_depth"])
    if job == "study":
        from .study.spec import EnsembleResult
        # every other table of the result, by name (a map's Parquet file wins over its CSV twin)
        reductions = {}
        for name in sorted(names, key=lambda n: n.endswith(".parquet")):
            if name not in _MAIN_TABLES and "/" not in name and name.endswith((".csv", ".parquet")):
                reductions[Path(name).stem] = read(name)
        return EnsembleResult(summary=summary, timeseries=table("timeseries.parquet", ["instance", "t", "variable", "value"]),
                              wear_profiles=wear, metadata=meta, wall_time=float(meta.get("wall_time", 0.0)),
                              shards=table("shards.csv", []), reductions=reductions,
                              bands=table("timeseries_bands.parquet", []))
    from .io.results import SimulationResult
    return SimulationResult(summary=summary, timeseries=table("timeseries.parquet", ["instance", "t"]),
                            wear_profiles=wear, wall_time=float(meta.get("wall_time", 0.0)),
                            compile_time=float(meta.get("compile_time", 0.0)), metadata=meta)


def _load_unchecked(out: Path):
    """A folder written before results had a manifest: read as it is, with a warning."""
    import warnings

    import pandas as pd

    from .io.files import read_parquet_metadata
    from .io.outdir import MARKER_NAME
    if (out / "life_summary.parquet").is_file():
        job = "life"
    elif (out / "summary.parquet").is_file():
        kind = None
        if (out / MARKER_NAME).is_file():
            try:
                kind = json.loads((out / MARKER_NAME).read_text()).get("kind")
            except ValueError:
                kind = None
        job = "study" if kind == "study" or "fingerprint" in read_parquet_metadata(out / "summary.parquet") else "run"
    else:
        raise FileNotFoundError(f"{out}: no summary.parquet (not a finished tisolar run or study)")
    warnings.warn(f"{out}: no manifest.json (written by an older tisolar): its files cannot be checked",
                  stacklevel=3)
    return _result(job, lambda name: pd.read_parquet(out / name) if name.endswith(".parquet") else pd.read_csv(out / name),
                   lambda name: (out / name).is_file(), lambda name: read_parquet_metadata(out / name),
                   [p.name for p in out.iterdir() if p.is_file()])
