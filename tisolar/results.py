"""Simulation results as pandas tables, saved atomically as Parquet with provenance metadata."""
from __future__ import annotations

import contextlib
import json
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

__all__ = ["SimulationResult", "write_atomic", "write_csv", "write_text", "write_parquet",
           "read_parquet_metadata"]


def _exclusive_temporary(path: Path) -> str:
    """Create (O_EXCL, never through a link) an empty file beside ``path`` with a random name
    and the permissions an ordinary file gets (0666 less the umask, unlike mkstemp's 0600)."""
    for _ in range(100):
        tmp = path.with_name(f".{path.stem}.{secrets.token_hex(6)}{path.suffix}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return str(tmp)
    raise FileExistsError(f"no free temporary name beside {path}")


def write_atomic(path: str | os.PathLike, write: Callable[[Path], object]) -> Path:
    """Write a file atomically: ``write(tmp)`` fills a temporary file that this call created
    exclusively (``O_EXCL``, random name, same folder, same extension), which then replaces
    ``path``. A link planted at any name in the folder is never followed (the temporary name
    is new; ``os.replace`` replaces a link at ``path`` itself, not what it points to), and two
    writers of one file never share a temporary file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _exclusive_temporary(path)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def write_csv(df: pd.DataFrame, path: str | os.PathLike) -> Path:
    """``df.to_csv(path, index=False)``, atomically (:func:`write_atomic`)."""
    return write_atomic(path, lambda tmp: df.to_csv(tmp, index=False))


def write_text(text: str, path: str | os.PathLike) -> Path:
    return write_atomic(path, lambda tmp: tmp.write_text(text))


def write_parquet(df: pd.DataFrame, path: str | os.PathLike, metadata: dict | None = None) -> Path:
    """Write ``df`` to ``path`` atomically (:func:`write_atomic`) with JSON metadata under b"tisolar"."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[b"tisolar"] = json.dumps(metadata or {}, default=str).encode()
    table = table.replace_schema_metadata(meta)
    return write_atomic(path, lambda tmp: pq.write_table(table, tmp))


def read_parquet_metadata(path: str | os.PathLike) -> dict:
    import pyarrow.parquet as pq
    meta = pq.read_schema(path).metadata or {}
    return json.loads(meta.get(b"tisolar", b"{}"))


@dataclass
class SimulationResult:
    """Outputs of one batch run.

    Attributes:
        summary: one row per instance: ``instance``, ``model``, every parameter (dotted
            names), ``status``, ``fail_reason``, ``fail_time``, step and Newton counters,
            ``final_<channel>`` and ``max_abs_<metric>`` (running max over every step).
        timeseries: wide table, one row per instance and output time: ``instance``, then
            the :data:`tisolar.dims.OUTPUT_NAMES` channels (SI units, radians).
        wear_profiles: long table ``instance, angle_deg, wear_depth`` [deg, m] of the sleeve's
            wear profile (body frame) for the clearance-joint instances.
        wall_time: seconds spent stepping (excluding compilation).
        compile_time: seconds spent compiling/loading kernels on first use.
        metadata: provenance (package version, t_end, output_dt, arch).
    """
    summary: pd.DataFrame
    timeseries: pd.DataFrame
    wear_profiles: pd.DataFrame = field(default_factory=pd.DataFrame)
    wall_time: float = 0.0
    compile_time: float = 0.0
    metadata: dict = field(default_factory=dict)

    def instance(self, i: int) -> pd.DataFrame:
        """Time series of one instance."""
        return self.timeseries[self.timeseries["instance"] == i].reset_index(drop=True)

    def save(self, out_dir: str | os.PathLike, *, plot: bool = True) -> dict[str, Path]:
        """Write ``summary.parquet``, ``timeseries.parquet`` (and ``overview.png``) under ``out_dir``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        meta = dict(self.metadata, wall_time=self.wall_time, compile_time=self.compile_time)
        files = {
            "summary": write_parquet(self.summary, out / "summary.parquet", meta),
            "timeseries": write_parquet(self.timeseries, out / "timeseries.parquet", meta),
        }
        if plot:
            from .plotting import plot_overview, plot_temperature
            files["overview"] = plot_overview(self, out / "overview.png")
            if self.timeseries["dT_root"].notna().any():
                files["temperature"] = plot_temperature(self, out / "temperature.png")
            if len(self.wear_profiles):
                from .plotting import plot_clearance
                files["clearance"] = plot_clearance(self, out / "clearance.png")
        if len(self.wear_profiles):
            files["wear_profiles"] = write_parquet(self.wear_profiles, out / "wear_profiles.parquet", meta)
        return files

    @property
    def all_finished(self) -> bool:
        return bool(np.all(self.summary["status"] == "finished"))
