"""Every place tisolar works around Taichi, in one table; the patches and helpers are here.

All were measured on the pinned Taichi 1.7.4 (LLVM 15) on a 2-core x86-64 machine; the
patches of Taichi's own code check that version and do nothing on another. None changes a
floating-point result (the golden tables hold bit for bit with and without them).

| what | where | why | Taichi | justified by |
|---|---|---|---|---|
| source excerpts not re-wrapped (`_plain_source_excerpts`) | here, at `backend.init` | the front end wraps a caret excerpt for every AST node it transforms: 18 % of a warm start | 1.7.4 only | `benchmarks/compile_time.py` (warm rows), docs/performance.md "The warm start" |
| `ti.func` source lines cached (`_cached_function_sources`) | here, at `backend.init` | the front end re-reads a function's source at every inlined call: ~6 % of a warm start | 1.7.4 only | `benchmarks/compile_time.py` (warm rows) |
| virtual loop indices per instance (`instance_spread`) | here; the instance loops of `integrator.py` and `system/recorder.py` | the CPU range-for gives each thread a block of ≥ 512 iterations: a small batch left threads idle | 1.7 CPU backend | `benchmarks/throughput.py` (small batches), docs/performance.md |
| the stepping kernel's instances taken from a queue, one at a time, by one worker per thread (`worker_slots`) | here; `integrator._advance` | the CPU range-for splits a loop into one contiguous block per thread, fixed before the launch: a thread whose instances step less waited for the other at every launch's end (a 32-member stability grid used 66 % of its 2 cores) | 1.7 CPU backend | `benchmarks/load_balance.py`, docs/performance.md |
| compile mode `fast` = `advanced_optimization=False` | `backend.init`, `backend.COMPILE_MODES` | the advanced IR passes are quadratic in the stepping kernel's size: 588 s → 117 s cold | 1.7.4 | `benchmarks/compile_time.py --modes fast,optimized` |
| one kernel loads every parameter member, unrolled in groups of 16 | `model.Model._load_par` | `StructField.from_numpy` launches a template kernel per member (87), each through the front end on every start; Taichi warns on a static loop over 32 | 1.7.4 | `benchmarks/compile_time.py` (warm rows) |
| runtime (not `ti.static`) loops over Gauss points and the 8 × 8 element blocks | `kernels/ancf.py`, `system/assembly.py` | unrolling multiplies the compile time of every kernel that assembles (×5 for the Gauss loop, > ×2 for the blocks) | 1.7.4 | `benchmarks/compile_time.py` |
| taichi-forge's compile tier set to `balanced` (`fork_options`) | `backend.init` | forge's default tier `fast` compiles the CPU code at LLVM O0 and leaves out the advanced IR passes unless asked: slower steps than Taichi 1.7.4's and, in forge's own words, possibly other rounding; `balanced` keeps LLVM's configured level, as 1.7.4 does | taichi-forge 0.7.0 | `benchmarks/taichi_forks.py` |
| taichi-forge's soft warning on statically expanded statements raised from 1024 to 4096 per kernel (`fork_options`) | `backend.init` | the stepping kernel expands ≈ 1100 (the panel's element lanes, the parameter loads); the warning changes nothing compiled | taichi-forge 0.7.0 | `benchmarks/start_phases.py` (the front end's time) |
| field updates written `x = x + v`, not `x += v`, in every engine kernel (guarded by `tests/unit/test_field_updates.py`) | `kernels/`, `system/`, `integrator.py`, `statics.py` | on a field `+=` compiles to an atomic add (a compare-and-swap loop for f64), although each instance's thread owns its rows: the re-solve ≈ 1.5× and the dense LU 3.3× slower, the whole ideal-joint step 1.6–1.7× (the integrator's Newton update), and LLVM does not vectorise lanes across it | measured on taichi-forge 0.7.0; 1.7.4 emits the same atomic (3.6× in the design notes' prototype) | `benchmarks/lanes.py`, `benchmarks/profile_step.py`, `benchmarks/vs_exudyn.py` |
| outputs written straight into ndarrays of the active rows | `system/recorder.py` (`_record_segment`, `_record`, `_invariants`) | copying a capacity-sized field at every output time cost ~0.5 ms, more than a step of a small batch | 1.7.4 | `benchmarks/throughput.py` |
"""
from __future__ import annotations

__all__ = ["patch_front_end", "instance_spread", "worker_slots", "cpu_thread_count", "fork_options"]


def patch_front_end() -> None:
    """The two front-end patches of the table, before Taichi compiles anything."""
    _plain_source_excerpts()
    _cached_function_sources()


def _plain_source_excerpts() -> None:
    """Taichi's front end formats a source excerpt with a caret line for *every* AST node it
    transforms (kept in case an error is raised there), wrapping each line with
    ``textwrap.TextWrapper``: 18 % of a warm start (docs/performance.md). The excerpts stay
    the same, unwrapped; only for the pinned Taichi whose module layout this was measured on."""
    import taichi as ti
    if ti.__version__ != (1, 7, 4):
        return
    from textwrap import TextWrapper

    from taichi.lang.ast import ast_transformer_utils as utils

    class _Unwrapped:
        def __init__(self, *args, **kwargs):
            pass

        def wrap(self, text):
            text = text.rstrip()
            return [text] if text.strip() else []

    if utils.TextWrapper is TextWrapper:
        utils.TextWrapper = _Unwrapped


def _cached_function_sources() -> None:
    """Taichi's front end reads a ``ti.func``'s source lines (``inspect.getsourcelines``)
    again at every call site it inlines, ~6 % of a warm start (docs/performance.md); the
    source of a function does not change within a process, so the lines are cached per
    function (the returned list is only read). Only for the pinned Taichi."""
    import functools

    import taichi as ti
    if ti.__version__ != (1, 7, 4):
        return
    from taichi.lang import kernel_impl
    if not hasattr(kernel_impl.getsourcelines, "cache_info"):
        kernel_impl.getsourcelines = functools.lru_cache(maxsize=None)(kernel_impl.getsourcelines)


def fork_options(ti) -> dict:
    """``ti.init`` options a Taichi fork needs to compile as the pinned Taichi does (the table)."""
    if ti.__name__ == "taichi_forge":
        # the warning counts statically expanded statements per kernel; the stepping kernel's
        # (the panel's element lanes among them, docs/performance.md) are measured, not slips
        return {"compile_tier": "balanced", "unrolling_kernel_warning_limit": 4096}
    return {}


def instance_spread(n_active: int) -> int:
    """Virtual loop indices per instance for the kernels that loop over instances.

    Taichi 1.7's CPU range-for gives each thread one contiguous block of at least 512
    iterations (MakeCPUMultithreadedRangeFor), so a loop over fewer than 512 × threads
    instances would leave threads idle; such a kernel loops over ``n_active × spread``
    indices and runs instance ``j // spread`` where ``j % spread == 0``. The spread is the
    least that gives every thread a block: a fixed 512 made a launch with nothing to do cost
    0.2 ms, a tenth of a segment of the ideal-joint spacecraft at h = 8 ms
    (docs/performance.md). 1 off the CPU."""
    threads = cpu_thread_count()
    if threads is None:
        return 1
    return max(1, -(-512 * threads // max(int(n_active), 1)))


def worker_slots(n_active: int) -> tuple[int, int]:
    """(loop indices, indices per worker) for a kernel whose workers take instances from a
    queue (``integrator._advance``): on the CPU one worker per thread — every thread's block
    of the range-for (MakeCPUMultithreadedRangeFor: ``max(⌈n / threads⌉, 512)`` contiguous
    iterations) holds exactly one index that is a multiple of 512; elsewhere one worker per
    instance, which takes one instance (a GPU thread per instance, as a plain loop)."""
    threads = cpu_thread_count()
    if threads is None:
        return max(int(n_active), 1), 1
    return 512 * threads, 512


def cpu_thread_count() -> int | None:
    """The threads of Taichi's CPU backend as initialised (``cpu_max_num_threads``), None off the CPU."""
    import taichi as ti
    from taichi.lang import impl
    if impl.current_cfg().arch not in (ti.x64, ti.arm64):
        return None
    return max(1, int(impl.current_cfg().cpu_max_num_threads))
