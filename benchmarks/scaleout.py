"""Scale-out on Dask: one study, run in-process and on local clusters of 1 and 2 workers.

Shows: wall time of the same study (same shards) in this process (Taichi on all cores),
on a LocalCluster of 1 worker and of 2 workers (Taichi threads per worker as given), the
speed-up of 2 workers over 1, and that all runs give the same summary bit for bit. Each
cluster first runs a one-shard warm-up study so the timed run excludes the workers' Taichi
start-up and (offline-cached) kernel compilation, which is reported separately.

``--cold-workers``: instead, a worker's first shard on a fresh machine, before and after the
driver ships its kernels (docs/scale-out.md, "Workers start warm"): two LocalClusters of
``--workers`` processes whose Taichi caches start empty, one with ``warm_workers=False`` (each
worker compiles on its first shard, as before) and one with the kernels shipped; the driver's
kernel store starts empty too, so the driver's compile (cold) and a second study's (from the
store) are shown apart. The compile mode is the environment's (``TISOLAR_COMPILE``, else the
auto rule).

Command:
    python benchmarks/scaleout.py [--instances 256] [--chunk 32] [--t-end 2.0] [--base IJ-T-M]
    python benchmarks/scaleout.py --cold-workers [--workers 2] [--instances 32] [--chunk 4] [--t-end 0.5]
"""
from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
import pandas as pd


def _study(n: int, chunk: int, t_end: float, base: str, name: str):
    from tisolar import EnsembleStudy
    rng = np.random.default_rng(7)
    table = pd.DataFrame({"preload_angle": rng.uniform(0.7 * math.pi, 0.8 * math.pi, n),
                          "thermal.sunrise_time": rng.uniform(0.0, 1.0, n)})
    return EnsembleStudy(params=table, base=base, t_end=t_end, chunk_size=chunk, name=name)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--instances", type=int, default=256)
    ap.add_argument("--chunk", type=int, default=32)
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--base", default="IJ-T-M")
    ap.add_argument("--threads-per-worker", type=int, default=1, help="Taichi CPU threads per worker")
    ap.add_argument("--cold-workers", action="store_true", help="a fresh worker's first shard, before and after")
    ap.add_argument("--workers", type=int, default=2, help="workers of the --cold-workers clusters")
    args = ap.parse_args(argv)
    import distributed
    if args.cold_workers:
        return cold_workers(distributed, args)

    from tisolar import run_ensemble
    study = _study(args.instances, args.chunk, args.t_end, args.base, "scaleout")
    warm = _study(2, 2, 0.01, args.base, "warm-up")
    rows, summaries = [], {}

    t0 = time.perf_counter()
    run_ensemble(warm, progress=False)
    warm_local = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = run_ensemble(study, progress=False)
    rows.append(dict(run="in-process (Taichi on all cores)", workers=1, threads_per_worker=os.cpu_count(),
                     warm_up_s=warm_local, wall_s=time.perf_counter() - t0))
    summaries["local"] = res.summary
    for nw in (1, 2):
        with distributed.LocalCluster(n_workers=nw, threads_per_worker=1, processes=True, host="127.0.0.1",
                                      dashboard_address=None) as cluster, distributed.Client(cluster) as client:
            t0 = time.perf_counter()
            run_ensemble(warm, scheduler="dask", client=client, cpu_threads=args.threads_per_worker,
                         progress=False)
            client.run(lambda: None)
            warm_s = time.perf_counter() - t0
            # every worker must have compiled before timing: one tiny shard per worker
            if nw > 1:
                w2 = _study(2 * nw, 2, 0.01, args.base, "warm-up-all")
                run_ensemble(w2, scheduler="dask", client=client, cpu_threads=args.threads_per_worker,
                             progress=False)
                warm_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            res = run_ensemble(study, scheduler="dask", client=client, cpu_threads=args.threads_per_worker,
                               progress=False)
            rows.append(dict(run=f"dask LocalCluster, {nw} worker(s)", workers=nw,
                             threads_per_worker=args.threads_per_worker, warm_up_s=warm_s,
                             wall_s=time.perf_counter() - t0))
            summaries[nw] = res.summary
            shards = res.shards
            print(f"{nw} worker(s): per-shard wall {shards['wall_s'].mean():.2f} s "
                  f"(set-up {shards['setup_s'].mean():.3f} s), shards per worker "
                  f"{shards.groupby('worker').size().tolist()}")
    tab = pd.DataFrame(rows)
    steps = args.instances * args.t_end / 1e-3
    tab["instance_steps_per_s"] = steps / tab["wall_s"]
    print(f"\n{args.instances} × {args.base}, {args.t_end} s simulated, {args.chunk} instances per shard "
          f"({math.ceil(args.instances / args.chunk)} shards), {os.cpu_count()} cores")
    print(tab.to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    one, two = tab.loc[tab.workers.eq(1) & tab.run.str.startswith("dask"), "wall_s"].item(), tab["wall_s"].iloc[-1]
    print(f"speed-up of 2 workers over 1: {one / two:.2f}×")
    same = all(summaries["local"].equals(summaries[k]) for k in (1, 2))
    print(f"summaries identical to the in-process run: {same}")


def cold_workers(distributed, args) -> None:
    import tempfile

    from tisolar import run_ensemble
    from tisolar.study.scaleout import DaskExecutor
    from tisolar.study.shards import plan_study
    os.environ["TISOLAR_KERNEL_STORE"] = tempfile.mkdtemp(prefix="tisolar-store-")
    study = _study(args.instances, args.chunk, args.t_end, args.base, "cold")
    rows = []
    for warm in (False, True):
        fresh = tempfile.mkdtemp(prefix="tisolar-fresh-worker-")
        with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                      dashboard_address=None, env={"TI_OFFLINE_CACHE_FILE_PATH": fresh}) as cluster, \
                distributed.Client(cluster) as client:
            # the threads the study gives its workers: Taichi's cache keys hold them
            ex = DaskExecutor(arch="cpu", client=client, cpu_threads=args.threads_per_worker, progress=False)
            made = ex.ship_kernels(plan_study(study), [0]) if warm else None    # the driver's compile, timed apart
            t0 = time.perf_counter()
            res = run_ensemble(study, scheduler="dask", client=client, cpu_threads=args.threads_per_worker,
                               progress=False, warm_workers=warm)
            wall = time.perf_counter() - t0
            again = ex.ship_kernels(plan_study(study), [0]) if warm else None   # a second study, same mesh
        sh = res.shards
        first = sh.groupby("worker")["setup_s"].idxmax()
        rows.append(dict(kernels="shipped by the driver" if warm else "each worker compiles",
                         driver_compile_s=made["seconds"] if warm else float("nan"), study_wall_s=wall,
                         first_shard_setup_s=f"{sh.loc[first, 'setup_s'].min():.1f}–{sh.loc[first, 'setup_s'].max():.1f}",
                         later_shard_setup_s=sh.drop(index=first)["setup_s"].median()))
        if warm:
            print(f"driver: bundle {made['bytes'] / 1e6:.2f} MB made in {made['seconds']:.1f} s (compiled: "
                  f"{made['compiled']}); a second study took it from the store in {again['seconds']:.2f} s "
                  f"(compiled: {again['compiled']})")
    tab = pd.DataFrame(rows)
    print(f"\n{args.instances} × {args.base}, {args.t_end} s, {args.chunk} per shard, {args.workers} workers with "
          f"empty Taichi caches, compile mode {os.environ.get('TISOLAR_COMPILE') or 'auto'}")
    print(tab.to_string(index=False, float_format=lambda v: f"{v:.2f}"))


if __name__ == "__main__":
    main()
