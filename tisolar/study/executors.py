"""The one seam between a study's plan and where its shards run.

An executor maps :func:`tisolar.study.shard_run.run_shard` over the shards a plan still needs
and yields each shard as it finishes (:class:`LocalExecutor` one after another in this
process, :class:`tisolar.study.scaleout.DaskExecutor` as Dask tasks). What every executor
shares lives here once: checkpoints are loaded before anything runs, each finished shard is
checkpointed as it arrives, progress is reported, and a stopping rule is asked after every
shard that completes the run's leading run of shards — so a stopped study holds the same
shards whichever executor ran it.
"""
from __future__ import annotations

from typing import Callable, Iterable, Iterator, Protocol

import pandas as pd

from .shard_run import Shard, run_shard
from .shards import ShardProgress, StudyPlan

__all__ = ["Executor", "LocalExecutor", "execute"]


class Executor(Protocol):
    def map(self, plan: StudyPlan, pending: list[int]) -> Iterator[Shard]:
        """Run the plan's shards ``pending`` (indices), yielding each as it finishes (any order)."""

    def cancel(self) -> None:
        """Drop the shards not yet yielded (a stopping rule was met)."""

    def close(self) -> None:
        """Release what the executor opened (clusters, clients)."""


class LocalExecutor:
    """The shards one after another in this process, in order."""

    def __init__(self, arch: str, progress: bool):
        self.arch, self.progress = arch, progress

    def map(self, plan: StudyPlan, pending: list[int]) -> Iterator[Shard]:
        if pending:
            # the compile mode by all the work this process will step, not by its first
            # shard: four shards of 128 × 120 s are 61 440 instance-seconds, which `auto`
            # compiles optimized, though one such shard alone would compile fast
            from ..sim import backend
            backend.init(self.arch, work=plan.work(pending))
        for k in pending:
            yield run_shard(plan.study, plan.shard_params(k), k, plan.starts[k], self.arch, self.progress)

    def cancel(self) -> None:
        pass            # a generator runs nothing it is not asked for

    def close(self) -> None:
        pass


def execute(plan: StudyPlan, executor: Executor, *, progress: bool, stream,
            stop: Callable[[pd.DataFrame], bool] | None = None) -> list[Shard]:
    """Every shard of ``plan``: from its checkpoint, else run by ``executor`` and checkpointed.

    ``stop`` is asked in shard order, after each shard that extends the finished prefix
    0…k: once it returns True the plan keeps shards 0…k (:meth:`StudyPlan.stop_after`) and
    the executor drops the rest.
    """
    prog = ShardProgress(plan, stream, progress)
    n = len(plan.starts)
    done: dict[int, Shard] = {}
    pending = []
    for k in range(n):
        shard = plan.load_checkpoint(k)
        if shard is None:
            pending.append(k)
        else:
            done[k] = shard
            prog.update(shard)
    prefix = 0                           # shards 0 … prefix − 1 are finished

    def stopped() -> bool:
        nonlocal prefix
        while prefix < n and prefix in done:
            prefix += 1
            if stop is not None and prefix < n and stop(pd.concat([done[j].summary for j in range(prefix)])):
                if progress:
                    last = done[prefix - 1]
                    stream.write(f"[{plan.study.name}] stopping rule met after {prefix} of {n} shards "
                                 f"({last.first + last.count} of {plan.instance_count} instances)\n")
                plan.stop_after(prefix)
                return True
        return False

    if stopped():
        return [done[j] for j in range(prefix)]
    shards: Iterable[Shard] = executor.map(plan, pending) if pending else ()
    for shard in shards:
        plan.write_checkpoint(shard)
        done[shard.index] = shard
        prog.update(shard)
        if stopped():
            executor.cancel()
            return [done[j] for j in range(prefix)]
    return [done[j] for j in range(n)]
