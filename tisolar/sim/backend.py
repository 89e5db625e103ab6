"""Taichi initialisation, once per process."""
from __future__ import annotations

import os

from .taichi_workarounds import cpu_thread_count, fork_options, patch_front_end

__all__ = ["init", "current_arch", "current_compile", "compile_mode", "ARCHES", "COMPILE_MODES",
           "AUTO_OPTIMIZED_WORK"]

ARCHES = ("cpu", "cuda", "vulkan", "gpu")
"""The Taichi backends tisolar can be started on (``gpu``: whichever GPU backend Taichi finds)."""

COMPILE_MODES = ("auto", "fast", "optimized")
"""How the kernels are compiled (docs/performance.md, "Compile modes"): ``optimized`` runs
Taichi's advanced IR optimisation (its control-flow-graph passes are quadratic in the size
of the stepping kernel: minutes cold), ``fast`` skips it (6× shorter cold compile,
clearance-joint steps 15 % slower); both give the same numbers (no pass changes floating-point semantics;
tested bit for bit against the golden tables). ``auto``: ``optimized`` for a first batch of
at least :data:`AUTO_OPTIMIZED_WORK` instance-seconds, else ``fast`` (a study in one process
counts all the shards it will run, :class:`tisolar.study.executors.LocalExecutor`)."""

AUTO_OPTIMIZED_WORK = 20_000.0
"""Instance-seconds (instances × t_end) from which ``auto`` compiles optimized: ~10 minutes
of clearance-joint stepping, where the optimized steps repay the longer compile."""

_ARCH = None
_COMPILE = None


def compile_mode(requested: str | None = None, *, work: float = 0.0) -> str:
    """The compile mode to start Taichi with: ``requested``, else ``TISOLAR_COMPILE``, else
    ``auto``; ``auto`` resolved by the first batch's ``work`` [instance-seconds]."""
    mode = requested or os.environ.get("TISOLAR_COMPILE", "").strip() or "auto"
    if mode not in COMPILE_MODES:
        raise ValueError(f"compile mode {mode!r} is invalid: allowed {', '.join(COMPILE_MODES)} "
                         "(argument or TISOLAR_COMPILE)")
    if mode == "auto":
        mode = "optimized" if work >= AUTO_OPTIMIZED_WORK else "fast"
    return mode


def init(arch: str = "cpu", *, debug: bool = False, cpu_threads: int | None = None,
         compile: str | None = None, work: float = 0.0) -> None:
    """Initialise Taichi with f64 and no fast-math (fast-math changes f64 results).

    Calling again with the same arch is a no-op; another arch is an error, since Taichi
    fields of the first runtime would silently become invalid.

    Args:
        cpu_threads: threads of the CPU backend (default: the environment variable
            ``TISOLAR_CPU_THREADS``, else Taichi's default, all cores). Several Dask workers
            on one machine each take their share so they do not oversubscribe the cores;
            results do not depend on it (instances are independent).
        compile, work: the compile mode (:data:`COMPILE_MODES`, :func:`compile_mode`); fixed
            for the process by the first call, like the arch.
    """
    global _ARCH, _COMPILE
    if _ARCH is not None:
        if arch != _ARCH:
            raise RuntimeError(f"Taichi is already initialised with arch={_ARCH!r}; "
                               f"cannot switch to {arch!r} in the same process")
        return
    import taichi as ti
    if arch not in ARCHES:
        raise ValueError(f"arch = {arch!r} is invalid: allowed {', '.join(ARCHES)}")
    archs = {"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan, "gpu": ti.gpu}
    if cpu_threads is None:
        cpu_threads = env_cpu_threads()
    extra = {}
    if cpu_threads is not None:
        if cpu_threads < 1:
            raise ValueError(f"cpu_threads = {cpu_threads!r} must be >= 1")
        extra["cpu_max_num_threads"] = int(cpu_threads)
    mode = compile_mode(compile, work=work)
    patch_front_end()
    # explicit both ways: taichi-forge derives it from its compile tier otherwise
    extra["advanced_optimization"] = mode != "fast"
    extra.update(fork_options(ti))
    ti.init(arch=archs[arch], default_fp=ti.f64, default_ip=ti.i32, fast_math=False,
            debug=debug, log_level=ti.WARN, **extra)
    _ARCH = arch
    _COMPILE = mode


def env_cpu_threads() -> int | None:
    """The CPU threads ``TISOLAR_CPU_THREADS`` asks for, or None (Taichi's default: all cores)."""
    text = os.environ.get("TISOLAR_CPU_THREADS")
    return int(text) if text else None


def current_arch() -> str | None:
    return _ARCH


def cpu_threads() -> int | None:
    """The threads Taichi's CPU backend steps a batch on (None before :func:`init` or off the CPU)."""
    return cpu_thread_count() if _ARCH == "cpu" else None


def current_compile() -> str | None:
    """The compile mode Taichi was started with (None before :func:`init`)."""
    return _COMPILE
