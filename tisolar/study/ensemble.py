"""Ensembles: a base model and a parameter table in, pandas tables out.

``run_ensemble(EnsembleStudy(...))`` checks the study's settings and size, validates every
row (errors name the row and column) before anything runs, and runs it in shards of
``chunk_size`` instances (each one parallel batch whose instances are built when it runs,
so studies larger than memory stream through), reducing each shard to per-instance metrics
(:mod:`tisolar.study.shards`). With ``out_dir`` the folder is held for the run and every finished
shard is written atomically to ``out_dir/chunks/`` — these files are the checkpoints:
``resume=True`` skips the shards already on disk after checking that they belong to the same
study and settings and are complete (a damaged one is run again), so an interrupted study
ends with the same tables as an uninterrupted one. Failed instances are rows with
``status = "failed"`` and a reason; they never stop the study.
"""
from __future__ import annotations

import sys
import time
from typing import Callable

import pandas as pd

from .executors import LocalExecutor, execute
from .shards import merge_shards, plan_study
from .spec import EnsembleResult, EnsembleStudy, StudyError, StudyExistsError

__all__ = ["EnsembleStudy", "EnsembleResult", "StudyError", "StudyExistsError", "run_ensemble"]


def run_ensemble(study: EnsembleStudy, *, arch: str | None = None, out_dir=None, resume: bool = False,
                 progress: bool = True, stream=None, scheduler: str = "local", client=None,
                 address: str | None = None, limits=None, force: bool = False,
                 finish: Callable[[EnsembleResult], object] | None = None,
                 stop: Callable[["pd.DataFrame"], bool] | None = None, **dask_options) -> EnsembleResult:
    """Run a study; see the module docstring for checkpointing and failure handling.

    Args:
        arch: Taichi arch (default: the study's ``arch``).
        out_dir: folder of the tables and checkpoints; held exclusively for the run
            (:class:`tisolar.io.outdir.OutDir`: a second process gets an error naming this one).
        scheduler: ``"local"`` runs the shards one after another in this process;
            ``"dask"`` runs them as Dask tasks (see :class:`tisolar.study.scaleout.DaskExecutor`),
            on ``client`` (a ``dask.distributed.Client``), on the scheduler at ``address``,
            or on a new ``LocalCluster``. Both give the same tables.
        limits: :class:`tisolar.sim.limits.Limits` above which the study is refused before it starts.
        force: write into a folder that tisolar did not make, or that holds another kind of job.
        finish: called with the result while the folder is still held (maps, plots).
        stop: a stopping rule, called with the summary of the shards run so far after each one
            (in shard order, checkpoints included): once it returns True the study ends there
            and its result holds those rows only — the table is a budget (e.g.
            :class:`tisolar.study.analyses.PrecisionTarget`), asked in shard order whichever the scheduler.
        dask_options: passed to :class:`tisolar.study.scaleout.DaskExecutor` (``n_workers``,
            ``cpu_threads``, ``retries``).
    """
    if not isinstance(study, EnsembleStudy):
        raise TypeError(f"study: an EnsembleStudy is required, got {type(study).__name__}")
    if not isinstance(study.params, pd.DataFrame):
        raise StudyError(f"study.params: a pandas DataFrame is required, got {type(study.params).__name__}")
    arch = arch or study.arch
    stream = stream or sys.stderr
    if scheduler not in ("local", "dask"):
        raise ValueError(f"scheduler = {scheduler!r} is invalid: allowed 'local', 'dask'")
    if scheduler == "local" and (client is not None or address is not None or dask_options):
        raise ValueError("client/address/dask options need scheduler='dask'")
    owned_client = None
    if scheduler == "dask" and address is not None:
        if client is not None:
            raise ValueError("give either client or address, not both")
        # the scheduler is reached (or refused) before the folder is taken or anything written
        from .scaleout import connect
        client = owned_client = connect(address)
    try:
        plan = plan_study(study, out_dir, resume, limits=limits, force=force, stream=stream)
    except BaseException:
        if owned_client is not None:
            owned_client.close()
        raise
    executor = None
    try:
        t0 = time.perf_counter()
        if scheduler == "dask":
            from .scaleout import DaskExecutor
            executor = DaskExecutor(arch=arch, client=client, progress=progress, stream=stream, **dask_options)
        else:
            executor = LocalExecutor(arch, progress)
        shards = execute(plan, executor, progress=progress, stream=stream, stop=stop)
        res = merge_shards(plan, shards, time.perf_counter() - t0)
        plan.complete(res, finish)
        return res
    finally:
        if executor is not None:
            executor.close()
        plan.close()
        if owned_client is not None:
            owned_client.close()
