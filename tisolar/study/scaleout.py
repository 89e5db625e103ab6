"""Scale-out: the shards of a study as Dask ``distributed`` tasks.

The driver (:class:`DaskExecutor` through :func:`tisolar.study.executors.execute`) plans the study exactly as a local run does
(:func:`tisolar.study.shards.plan_study`: same validation, same shard boundaries, same
fingerprint), submits one task per shard that is not already checkpointed, and writes each
shard's checkpoint as its result arrives — so a driver that dies resumes with ``--resume``
like a local run, and a worker that dies only costs the shards it was running: the scheduler
re-runs them elsewhere (Dask reschedules tasks of lost workers; ``retries`` re-runs tasks
that raised). Each task is one tisolar batch (:func:`tisolar.study.shard_run.run_shard`) in the
worker's process; Taichi is initialised once per worker process and its compiled engines
are reused by every later shard of that size, so the compile cost is paid once per worker
(and cut to seconds by Taichi's offline cache on that machine).

Instances are independent and a batch's results do not depend on which slots or how many
neighbours an instance has (tested bitwise in ``tests/batch``), so a Dask run gives the
same tables as a local run, to the last bit.

``distributed`` is an optional dependency (``pip install tisolar[dask]``); nothing else in
tisolar imports this module.
"""
from __future__ import annotations

import dataclasses
import os
import platform
import socket
import sys
import threading
import time
import uuid
from typing import Iterator

from .shard_run import Shard, run_shard
from .shards import StudyPlan

__all__ = ["DaskExecutor", "dask_shard_task", "require_distributed", "connect", "parse_address"]

_PROCESS_LOCK = threading.Lock()
"""Taichi's runtime and tisolar's engines are per process: one shard at a time per worker
process, even if the worker was started with several threads."""


def require_distributed():
    try:
        import distributed
    except ImportError:
        raise ImportError("scheduler 'dask' needs the optional dependency 'distributed': "
                          "pip install 'tisolar[dask]'") from None
    return distributed


def dask_shard_task(study, params, index: int, first: int, arch: str, cpu_threads: int | None,
                    work: float | None = None) -> Shard:
    """What a Dask worker runs for one shard (a module-level function, so it pickles by name).
    ``work``: the instance-seconds of the study's pending shards, by which a worker that starts
    Taichi here picks its compile mode, as the driver did for the shipped kernels (this
    shard's own by default)."""
    from ..sim import backend
    with _PROCESS_LOCK:
        backend.init(arch, cpu_threads=cpu_threads, work=len(params) * study.t_end if work is None else work)
        return run_shard(study, params, index, first, arch, progress=False,
                         worker=f"{socket.gethostname()}:{os.getpid()}")


def _taichi_threads() -> int:
    """The CPU threads a worker's Taichi will run on when the study sets none (``backend.init``)."""
    from ..sim.backend import env_cpu_threads
    return env_cpu_threads() or os.cpu_count() or 1


def parse_address(address: str) -> tuple[str, str, int]:
    """``(scheme, host, port)`` of a scheduler address, or a ConnectionError naming the form."""
    from urllib.parse import urlsplit
    try:
        u = urlsplit(address if "://" in address else f"tcp://{address}")
        port = u.port
    except ValueError:
        port = None
        u = None
    if u is None or u.scheme not in ("tcp", "tls") or not u.hostname or port is None:
        raise ConnectionError(f"--address {address!r}: expected tcp://HOST:PORT or tls://HOST:PORT")
    return u.scheme, u.hostname, port


def connect(address: str, timeout: float = 10.0):
    """A client of the scheduler at ``address``, or a ConnectionError saying why not, within
    about ``timeout`` seconds: distributed itself retries for 30 s and then raises from deep
    inside, and waits for ever on a server that accepts the connection and says nothing."""
    distributed = require_distributed()
    scheme, host, port = parse_address(address)
    try:
        probe = socket.create_connection((host, port), timeout=timeout)
    except OSError as e:
        raise ConnectionError(f"cannot reach a Dask scheduler at {address} ({e.strerror or e}); is it running "
                              "and reachable from here?") from None
    with probe:
        if scheme == "tcp":
            # a Dask scheduler sends its handshake as soon as it accepts a connection
            probe.settimeout(timeout)
            try:
                first = probe.recv(1)
            except TimeoutError:
                raise ConnectionError(f"{address} accepted a connection but sent nothing in {timeout:g} s: "
                                      "not a Dask scheduler (is the port right?)") from None
            except OSError as e:
                raise ConnectionError(f"{address}: the connection failed ({e.strerror or e})") from None
            if not first:
                raise ConnectionError(f"{address} closed the connection at once: not a Dask scheduler")
    # a server that answers with something else (an SSH banner) can still hold the client's
    # handshake for ever: the client is made in a thread that is given up after the timeout
    made: dict = {}

    def make():
        try:
            made["client"] = distributed.Client(address, timeout=timeout)
        except BaseException as e:      # noqa: BLE001 - handed to the caller below
            made["error"] = e
    worker = threading.Thread(target=make, daemon=True, name="tisolar-dask-connect")
    worker.start()
    worker.join(timeout + 5.0)
    if worker.is_alive():
        raise ConnectionError(f"{address} accepted a connection but did not complete a Dask handshake in "
                              f"{timeout + 5.0:g} s: not a Dask scheduler (is the port right?)")
    e = made.get("error")
    if isinstance(e, Exception):      # an OSError, or a MemoryError from a banner read as a frame length
        raise ConnectionError(f"{address} accepted a connection but is not a Dask scheduler that answers "
                              f"({type(e).__name__}: {e})") from None
    if e is not None:
        raise e
    return made["client"]


def _local_cluster(distributed, n_workers: int | None, cpu_threads: int | None):
    cores = os.cpu_count() or 1
    n_workers = n_workers or cores
    if n_workers < 1:
        raise ValueError(f"n_workers = {n_workers!r} must be >= 1")
    threads = cpu_threads or max(1, cores // n_workers)
    cluster = distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
    return cluster, threads


class DaskExecutor:
    """The shards as Dask tasks (:class:`tisolar.study.executors.Executor`), on ``client`` or on a
    ``LocalCluster`` started for the run; :meth:`close` closes what it opened (a scheduler address
    is reached by :func:`connect` before the study's folder is taken, and its client given here).

    Args:
        client: an existing ``dask.distributed.Client`` (used as is, not closed).
        n_workers: without one, a ``LocalCluster`` of this many single-task worker
            processes (default: one per core) is started for the run and closed after it.
        cpu_threads: Taichi CPU threads per worker (default: cores / workers on a local
            cluster, all of the worker machine's cores otherwise).
        retries: re-runs of a shard whose task raised (a lost worker is handled by the
            scheduler independently of this).
        warm_workers: compile the study's kernels once on the driver (or take them from its
            kernel store, :mod:`tisolar.sim.kernel_cache`) and ship them to every worker
            before its first shard, so no worker compiles (CPU only; docs/scale-out.md).
    """

    def __init__(self, *, arch: str, client=None, n_workers: int | None = None, cpu_threads: int | None = None,
                 retries: int = 2, progress: bool = True, stream=None, warm_workers: bool = True):
        self.distributed = require_distributed()
        self.arch, self.retries, self.progress, self.warm_workers = arch, retries, progress, warm_workers
        self.stream = stream or sys.stderr
        self.owned = []
        self.threads = cpu_threads
        if client is None:
            cluster, self.threads = _local_cluster(self.distributed, n_workers, cpu_threads)
            client = self.distributed.Client(cluster)
            self.owned = [client, cluster]
        elif n_workers is not None:
            raise ValueError("n_workers applies to a LocalCluster started here, not to a given client")
        self.client = client
        self.futures = []

    def _say(self, text: str) -> None:
        if self.progress:
            self.stream.write(text + "\n")
            self.stream.flush()

    def ship_kernels(self, plan: StudyPlan, pending: list[int]) -> dict:
        """The study's kernels to every worker before its first shard (``warm_workers``): made
        once on the driver into its kernel store, packed, and registered as a worker plugin
        (:class:`tisolar.study.kernel_plugin.KernelBundle`). What it did, for the record."""
        from ..sim import backend, kernel_cache
        from .kernel_plugin import KernelBundle
        name = plan.study.name
        if not kernel_cache.shippable(self.arch):
            self._say(f"[{name}] arch {self.arch!r}: each worker compiles its own kernels "
                      "(a GPU's kernels are not made on the driver)")
            return {"shipped": False}
        # the workers pick their compile mode by the study's pending work (dask_shard_task)
        mode = backend.compile_mode(None, work=plan.work(pending))
        samples = {}
        for k in pending:
            p = plan.study.instances(plan.starts[k], 1)[0]
            samples.setdefault(tuple(kernel_cache.mesh_key(p, 1)), p)
        samples = list(samples.values())
        # Taichi's cache keys hold the CPU threads: the workers' own count, asked where not set
        threads = {self.threads} if self.threads else set(self.client.run(_taichi_threads).values())
        key = kernel_cache.bundle_key(self.arch, mode)
        folder = kernel_cache.store_dir(key)
        t0 = time.perf_counter()
        if any(kernel_cache.missing(folder, samples, t) for t in threads):
            self._say(f"[{name}] compiling the kernels once on this machine for every worker ({mode} mode, "
                      f"{len(samples)} mesh(es), {'/'.join(map(str, sorted(threads)))} thread(s); from a cold "
                      "cache this takes minutes) …")
        try:
            compiled = [kernel_cache.prime(folder, samples, mode, t, self.arch) for t in sorted(threads)]
        except RuntimeError as e:       # the study itself may still run: each worker compiles then
            self._say(f"[{name}] warning: {e}; each worker compiles its own kernels")
            return {"shipped": False, "error": str(e)}
        compiled = any(compiled)
        blob = kernel_cache.pack(folder)
        self.client.register_plugin(KernelBundle(key, blob, platform.machine()), name=f"tisolar-kernels-{key}")
        wall = time.perf_counter() - t0
        self._say(f"[{name}] kernels {'compiled' if compiled else 'taken from ' + str(folder)} and shipped to "
                  f"the workers: {len(blob) / 1e6:.1f} MB, {wall:.1f} s")
        return {"shipped": True, "compiled": compiled, "bytes": len(blob), "seconds": wall, "key": key}

    def map(self, plan: StudyPlan, pending: list[int]) -> Iterator[Shard]:
        if self.warm_workers and pending:
            self.ship_kernels(plan, pending)
        # the parameter table is not needed on the workers (they get their instances)
        light = dataclasses.replace(plan.study, params=plan.study.params.iloc[:0], source="")
        token = uuid.uuid4().hex[:8]
        work = plan.work(pending)
        self.futures = [self.client.submit(dask_shard_task, light, plan.shard_params(k), k, plan.starts[k],
                                           self.arch, self.threads, work,
                                           key=f"tisolar-{plan.fingerprint}-{token}-shard{k:05d}",
                                           pure=False, retries=self.retries) for k in pending]
        if self.progress:
            nw = len(self.client.scheduler_info()["workers"])
            self.stream.write(f"[{plan.study.name}] {len(self.futures)} shards submitted to {nw} Dask worker(s) "
                              f"at {self.client.scheduler.address}\n")
            self.stream.flush()
        t0 = time.perf_counter()
        for fut, shard in self.distributed.as_completed(self.futures, with_results=True):
            yield shard
            fut.release()
        if self.progress:
            self.stream.write(f"[{plan.study.name}] all shards done in {time.perf_counter() - t0:.1f} s\n")

    def cancel(self) -> None:
        if self.futures:
            self.client.cancel(self.futures)

    def close(self) -> None:
        for obj in self.owned:
            obj.close()
