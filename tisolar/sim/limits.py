"""What a job will cost, estimated before it starts, and the limits above which tisolar refuses.

A typo (``n = 10_000_000``, ``--t-end 1e9``) should cost a second and an error line, not an
hour of swapping: :func:`check_run` and :func:`check_study` estimate the memory of the largest
batch (its recorded output frames), the disk of the tables and a rough wall time, and raise
:class:`LimitError` with those estimates when a limit is exceeded. The limits are defaults a
user raises on purpose (``--max-instances``, ``--max-memory-gb``, ``--max-disk-gb`` or the
``TISOLAR_MAX_*`` environment variables).

The wall-time figure is an order of magnitude, from the throughputs measured on the project's
2-core machine (docs/performance.md): ~18 instance-seconds per wall-second with a clearance
joint, ~150 with an ideal or fixed one. It is printed, never used to refuse.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

__all__ = ["Limits", "LimitError", "Estimate", "estimate_job", "check_job", "output_frame_count"]

_GIB = 1024 ** 3

# measured on the 2-core machine (docs/performance.md): instance-seconds per wall-second
_RATE_CLEARANCE = 18.0
_RATE_OTHER = 150.0
# bytes per summary row (≈ 150 numeric columns) and per long time-series value (instance, t,
# variable as a category, value)
_SUMMARY_ROW_BYTES = 150 * 8
_LONG_VALUE_BYTES = 24


class LimitError(ValueError):
    """A job's estimated size exceeds a limit; the message gives the estimate and the way to raise it."""


def _env(name: str, default: float) -> float:
    v = os.environ.get(name)
    if v is None:
        return default
    try:
        return float(v)
    except ValueError:
        raise LimitError(f"environment variable {name} = {v!r} is not a number") from None


@dataclass(frozen=True)
class Limits:
    """Refuse a job above these (``None`` fields take the environment's, else the default).

    Attributes:
        max_instances: instances in one study [-] (default 1,000,000).
        max_memory_gb: memory of the recorded outputs of one batch [GiB] (default 8).
        max_disk_gb: tables written [GiB] (default 20).
    """
    max_instances: float | None = None
    max_memory_gb: float | None = None
    max_disk_gb: float | None = None

    def resolved(self) -> "Limits":
        return Limits(
            max_instances=self.max_instances if self.max_instances is not None
            else _env("TISOLAR_MAX_INSTANCES", 1_000_000),
            max_memory_gb=self.max_memory_gb if self.max_memory_gb is not None
            else _env("TISOLAR_MAX_MEMORY_GB", 8.0),
            max_disk_gb=self.max_disk_gb if self.max_disk_gb is not None
            else _env("TISOLAR_MAX_DISK_GB", 20.0))


@dataclass(frozen=True)
class Estimate:
    instances: int
    batch: int
    memory_bytes: float
    disk_bytes: float
    wall_s: float

    def text(self) -> str:
        wall = self.wall_s
        wall_txt = f"{wall / 3600:.3g} h" if wall >= 3600 else f"{wall:.3g} s"
        return (f"{self.instances:,} instances in batches of {self.batch:,}: ≈ {self.memory_bytes / _GIB:.3g} GiB "
                f"of memory per batch, ≈ {self.disk_bytes / _GIB:.3g} GiB on disk, roughly {wall_txt} on 2 cores")


def output_frame_count(t_end: float, output_dt: float) -> float:
    """Output frames of one instance (t = 0, every output_dt, and t_end) [-]."""
    return math.floor(t_end / output_dt) + 2


def estimate_job(*, instances: int, batch: int, t_end: float, output_dt: float, output_count: int,
                 clearance_fraction: float = 1.0, kept_channels: int | None = None,
                 kept_dt: float | None = None) -> Estimate:
    """Estimate one job.

    Args:
        instances: instances in all; ``batch`` of them run at once.
        t_end, output_dt: simulated time and output interval [s].
        output_count: channels per output frame.
        clearance_fraction: share of the instances with a clearance joint (sets the time).
        kept_channels, kept_dt: channels and interval [s] of the time series written to disk
            (``None``: the whole wide table, as ``tisolar run`` writes it).
    """
    frames = output_frame_count(t_end, output_dt)
    # the frames as recorded, stacked, masked and as a DataFrame: ~3 copies
    memory = 3.0 * batch * frames * output_count * 8
    if kept_channels is None:
        series = instances * frames * output_count * 8
    else:
        series = instances * output_frame_count(t_end, kept_dt or output_dt) * kept_channels * _LONG_VALUE_BYTES
    disk = instances * _SUMMARY_ROW_BYTES + series
    rate = 1.0 / (clearance_fraction / _RATE_CLEARANCE + (1 - clearance_fraction) / _RATE_OTHER)
    return Estimate(instances=int(instances), batch=int(batch), memory_bytes=memory, disk_bytes=disk,
                    wall_s=instances * t_end / rate)


def check_job(est: Estimate, limits: Limits | None = None, *, what: str = "the job") -> Estimate:
    """Raise :class:`LimitError` if ``est`` exceeds a limit."""
    lim = (limits or Limits()).resolved()
    over = []
    if est.instances > lim.max_instances:
        over.append(f"more than {lim.max_instances:,.0f} instances (--max-instances, TISOLAR_MAX_INSTANCES)")
    if est.memory_bytes > lim.max_memory_gb * _GIB:
        over.append(f"more than {lim.max_memory_gb:g} GiB per batch (--max-memory-gb, TISOLAR_MAX_MEMORY_GB; "
                    "or a larger output interval or smaller chunks)")
    if est.disk_bytes > lim.max_disk_gb * _GIB:
        over.append(f"more than {lim.max_disk_gb:g} GiB on disk (--max-disk-gb, TISOLAR_MAX_DISK_GB; "
                    "or fewer or sparser time series)")
    if over:
        raise LimitError(f"{what} is too large: {est.text()}; that is " + " and ".join(over)
                         + ". Raise the limit if you mean it")
    return est
