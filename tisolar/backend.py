"""Taichi initialisation, once per process."""
from __future__ import annotations

import os

__all__ = ["init", "current_arch", "ARCHES"]

ARCHES = ("cpu", "cuda", "vulkan", "gpu")
"""The Taichi backends tisolar can be started on (``gpu``: whichever GPU backend Taichi finds)."""

_ARCH = None


def init(arch: str = "cpu", *, debug: bool = False, cpu_threads: int | None = None) -> None:
    """Initialise Taichi with f64 and no fast-math (fast-math changes f64 results).

    Calling again with the same arch is a no-op; another arch is an error, since Taichi
    fields of the first runtime would silently become invalid.

    Args:
        cpu_threads: threads of the CPU backend (default: the environment variable
            ``TISOLAR_CPU_THREADS``, else Taichi's default, all cores). Several Dask workers
            on one machine each take their share so they do not oversubscribe the cores;
            results do not depend on it (instances are independent).
    """
    global _ARCH
    if _ARCH is not None:
        if arch != _ARCH:
            raise RuntimeError(f"Taichi is already initialised with arch={_ARCH!r}; "
                               f"cannot switch to {arch!r} in the same process")
        return
    import taichi as ti
    if arch not in ARCHES:
        raise ValueError(f"arch = {arch!r} is invalid: allowed {', '.join(ARCHES)}")
    archs = {"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan, "gpu": ti.gpu}
    if cpu_threads is None and os.environ.get("TISOLAR_CPU_THREADS"):
        cpu_threads = int(os.environ["TISOLAR_CPU_THREADS"])
    extra = {}
    if cpu_threads is not None:
        if cpu_threads < 1:
            raise ValueError(f"cpu_threads = {cpu_threads!r} must be >= 1")
        extra["cpu_max_num_threads"] = int(cpu_threads)
    ti.init(arch=archs[arch], default_fp=ti.f64, default_ip=ti.i32, fast_math=False,
            debug=debug, log_level=ti.WARN, **extra)
    _ARCH = arch


def current_arch() -> str | None:
    return _ARCH
