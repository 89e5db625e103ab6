"""Simulation results as pandas tables, saved atomically as Parquet with provenance metadata."""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .files import write_parquet

__all__ = ["SimulationResult"]


@dataclass
class SimulationResult:
    """Outputs of one batch run.

    Attributes:
        summary: one row per instance: ``instance``, ``model``, every parameter (dotted
            names), ``status``, ``fail_reason``, ``fail_time``, step and Newton counters,
            ``final_<channel>`` and ``max_abs_<metric>`` (running max over every step).
        timeseries: wide table, one row per instance and output time: ``instance``, then
            the :data:`tisolar.sim.dims.OUTPUT_NAMES` channels (SI units, radians).
        wear_profiles: long table ``instance, angle_deg, wear_depth`` [deg, m] of the sleeve's
            wear profile (body frame) for the clearance-joint instances.
        wall_time: seconds spent stepping (excluding compilation).
        compile_time: seconds spent compiling/loading kernels on first use.
        metadata: provenance (package version, t_end, output_dt, arch).
        interval_walls: where the wall time went: one row per launch of the stepping kernel
            after the first output interval (whose time is in ``compile_time``) and per chunk
            of the batch — ``chunk, t_start, t_end`` [s], ``wall`` [s], the batch's wall
            time to step from t_start to t_end, and ``cpu`` [s], the process's CPU time in it
            (all threads; ``metadata["thread_utilisation"]`` is Σcpu / (threads × Σwall)). A
            launch steps through as many output intervals as take about ``runner.BLOCK_WALL``
            (0.25 s), one where an interval takes longer; rattling bursts and impacts show as a
            high wall per simulated second.
    """
    summary: pd.DataFrame
    timeseries: pd.DataFrame
    wear_profiles: pd.DataFrame = field(default_factory=pd.DataFrame)
    wall_time: float = 0.0
    compile_time: float = 0.0
    metadata: dict = field(default_factory=dict)
    interval_walls: pd.DataFrame = field(default_factory=pd.DataFrame)

    def instance(self, i: int) -> pd.DataFrame:
        """Time series of one instance."""
        return self.timeseries[self.timeseries["instance"] == i].reset_index(drop=True)

    def save(self, out_dir: str | os.PathLike, *, plot: bool = True) -> dict[str, Path]:
        """Write ``summary.parquet``, ``timeseries.parquet`` (and ``overview.png``) under ``out_dir``."""
        from .manifest import write_result
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        meta = dict(self.metadata, wall_time=self.wall_time, compile_time=self.compile_time)

        def write():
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
        return write_result(out, "run", write, dict(summary=self.summary, timeseries=self.timeseries,
                                                    wear_profiles=self.wear_profiles))

    def series(self):
        """The time series as an ``xarray.Dataset`` over instance × frame (:mod:`tisolar.io.series`)."""
        from .series import as_dataset
        return as_dataset(self.timeseries)

    @property
    def all_finished(self) -> bool:
        return bool(np.all(self.summary["status"] == "finished"))
