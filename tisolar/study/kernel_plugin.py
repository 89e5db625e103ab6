"""The Dask worker plugin that starts every worker warm (needs ``distributed``; imported only by
:class:`tisolar.study.scaleout.DaskExecutor`): the driver's kernel bundle
(:mod:`tisolar.sim.kernel_cache`) unpacked on the worker's machine and named as its Taichi
offline cache before the worker's first shard starts Taichi."""
from __future__ import annotations

import hashlib
import os
import platform
import tempfile
from pathlib import Path

import distributed

__all__ = ["KernelBundle", "bundle_folder"]


def bundle_folder(key: str) -> Path:
    """Where a worker's machine keeps the bundle ``key``."""
    return Path(tempfile.gettempdir()) / "tisolar-kernels" / key


class KernelBundle(distributed.WorkerPlugin):
    """Runs in each worker process, present and future (a restarted or added worker too)."""

    def __init__(self, key: str, blob: bytes, machine: str):
        # the folder is named by the bundle's content: a later bundle of the same key that
        # holds more meshes is unpacked anew, not mistaken for the one already there
        self.key = f"{key}-{hashlib.sha256(blob).hexdigest()[:12]}"
        self.blob, self.machine = blob, machine

    def setup(self, worker=None):
        from ..sim import backend, kernel_cache
        # a worker whose Taichi is running has its cache path fixed (and its engines built);
        # another machine architecture cannot use these modules
        if backend.current_arch() is not None or platform.machine() != self.machine:
            return
        folder = kernel_cache.unpack(self.blob, bundle_folder(self.key))
        os.environ["TI_OFFLINE_CACHE_FILE_PATH"] = str(folder)
