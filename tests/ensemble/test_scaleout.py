"""Scale-out on Dask distributed: same tables as a local run, no instance lost to a dead worker.

Local clusters on loopback only; skipped where the optional ``distributed`` is not installed.
"""
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from tisolar import EnsembleStudy, run_ensemble
from tisolar.study.sampling import grid

distributed = pytest.importorskip("distributed")


def _study(n_preload: int, n_friction: int, chunk: int, t_end: float, name: str) -> EnsembleStudy:
    table = grid({"preload_angle": list(pd.Series(range(n_preload)) * 0.1 + 2.0),
                  "friction_coefficient": [0.05 + 0.05 * i for i in range(n_friction)]})
    return EnsembleStudy(params=table, base="CJ-M", t_end=t_end, chunk_size=chunk, name=name,
                         timeseries_columns=["body_theta", "contact_force"], timeseries_dt=0.1)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    # the workers start as on fresh machines: an empty Taichi cache of their own
    fresh = tmp_path_factory.mktemp("fresh-worker-cache")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, env={"TI_OFFLINE_CACHE_FILE_PATH": str(fresh)}) as c, \
            distributed.Client(c) as client:
        yield c, client


def test_dask_run_gives_the_local_tables_bit_for_bit(cluster, tmp_path):
    _, client = cluster
    study = _study(3, 2, chunk=2, t_end=0.3, name="equiv")
    local = run_ensemble(study, out_dir=tmp_path / "local", progress=False)
    lines = []

    class Stream:
        def write(self, s):
            lines.append(s)

        def flush(self):
            pass

    dask = run_ensemble(study, out_dir=tmp_path / "dask", scheduler="dask", client=client, stream=Stream())
    pd.testing.assert_frame_equal(dask.summary, local.summary, check_exact=True)
    pd.testing.assert_frame_equal(dask.timeseries, local.timeseries, check_exact=True)
    pd.testing.assert_frame_equal(dask.wear_profiles, local.wear_profiles, check_exact=True)
    assert len(dask.wear_profiles) and dask.summary["max_abs_contact_force"].gt(0).all()
    # the per-shard timing table: every shard once, where it ran, how long it took
    sh = dask.shards
    assert sh["shard"].tolist() == [0, 1, 2] and sh["instances"].sum() == 6
    assert (sh["wall_s"] >= sh["sim_wall_s"]).all() and (sh["sim_wall_s"] > 0).all()
    assert set(sh["worker"]) <= {f"{h}:{p}" for h, p in client.run(lambda: (os.uname().nodename, os.getpid())).values()}
    assert (tmp_path / "dask" / "shards.csv").exists()
    text = "".join(lines)
    assert "3/3 shards, 6/6 instances" in text and "submitted to 2 Dask worker(s)" in text
    assert "shipped to the workers" in text


def test_workers_start_on_the_kernels_the_driver_shipped(cluster, tmp_path):
    """Every worker's Taichi reads the bundle the driver made (not its own empty cache), the
    bundle holds compiled kernels, and a second study on the same mesh takes them from the
    driver's store instead of compiling again."""
    from tisolar.sim import kernel_cache
    from tisolar.study.scaleout import DaskExecutor
    from tisolar.study.shards import plan_study
    _, client = cluster
    run_ensemble(_study(2, 1, chunk=1, t_end=0.1, name="ship"), out_dir=tmp_path / "a", scheduler="dask",
                 client=client, progress=False)

    def cache_path():
        from taichi.lang import impl
        return impl.current_cfg().offline_cache_file_path
    paths = set(client.run(cache_path).values())
    assert len(paths) == 1, paths
    folder = Path(paths.pop())
    assert folder.parent.name == "tisolar-kernels" and folder.name.startswith(
        kernel_cache.bundle_key("cpu", "fast")), folder
    assert list(folder.glob("*.tic")) or list(folder.glob("*/*.tic")), "the bundle holds no compiled kernel"
    # the same mesh again: from the store, nothing compiled on the driver
    plan = plan_study(_study(1, 2, chunk=1, t_end=0.1, name="again"))
    ex = DaskExecutor(arch="cpu", client=client, progress=False)
    again = ex.ship_kernels(plan, [0, 1])
    assert again["shipped"] and not again["compiled"] and again["key"] == kernel_cache.bundle_key("cpu", "fast")


def test_a_killed_worker_loses_no_instance(cluster, tmp_path):
    _, client = cluster
    study = _study(4, 3, chunk=1, t_end=1.0, name="kill")
    out = tmp_path / "kill"
    killed = {}
    stop = threading.Event()

    def kill_a_busy_worker():
        # wait until shards are flowing, then SIGKILL a worker process that is running one
        deadline = time.time() + 300
        while not stop.is_set() and time.time() < deadline and \
                not list((out / "chunks").glob("chunk_*_summary.parquet")):
            time.sleep(0.05)
        while not stop.is_set() and time.time() < deadline:
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                killed.update(address=busy[0], pid=pid, tasks=list(client.processing()[busy[0]]))
                os.kill(pid, signal.SIGKILL)
                return
            time.sleep(0.01)

    killer = threading.Thread(target=kill_a_busy_worker, daemon=True)
    killer.start()
    try:
        res = run_ensemble(study, out_dir=out, scheduler="dask", client=client, progress=False)
    finally:
        stop.set()
        killer.join()
    assert killed.get("tasks"), "no worker was killed while running a shard"
    s = res.summary
    assert sorted(s["instance"]) == list(range(12)) and s["instance"].is_unique
    assert (s["status"] == "finished").all()
    assert res.shards["shard"].tolist() == list(range(12))
    # and the re-run shards agree with a local run of the same study
    clean = run_ensemble(study, progress=False).summary
    pd.testing.assert_frame_equal(s, clean, check_exact=True)


def test_a_stopping_rule_on_dask_keeps_the_shards_the_local_run_keeps(cluster, tmp_path):
    """One executor seam: the rule is asked in shard order whatever order Dask finishes them in,
    so both schedulers stop after the same shards and give the same rows."""
    _, client = cluster
    study = _study(4, 2, chunk=2, t_end=0.1, name="stop")
    asked = []

    def after_two_shards(summary):
        asked.append(len(summary))
        return len(summary) >= 4

    local = run_ensemble(study, out_dir=tmp_path / "local", progress=False, stop=after_two_shards)
    assert asked == [2, 4] and len(local.summary) == 4
    asked.clear()
    dask = run_ensemble(study, out_dir=tmp_path / "dask", progress=False, stop=after_two_shards,
                        scheduler="dask", client=client)
    assert asked == [2, 4]
    pd.testing.assert_frame_equal(dask.summary, local.summary, check_exact=True)
    assert dask.metadata["stopped_after_shards"] == 2 and dask.metadata["planned_instance_count"] == 8


def test_scheduler_arguments_are_checked():
    study = _study(1, 1, chunk=1, t_end=0.1, name="args")
    with pytest.raises(ValueError, match="scheduler"):
        run_ensemble(study, scheduler="slurm", progress=False)
    with pytest.raises(ValueError, match="scheduler='dask'"):
        run_ensemble(study, address="tcp://127.0.0.1:1", progress=False)


def test_cli_runs_a_study_on_a_local_cluster(tmp_path):
    # as users run it: its own process, which starts and closes its own LocalCluster
    study = tmp_path / "s.toml"
    study.write_text('name = "cli"\nbase = "IJ-M"\nt_end = 0.2\nchunk_size = 2\n'
                     "[grid]\npreload_angle = [2.0, 2.2, 2.4]\n")
    out = tmp_path / "o"
    run = subprocess.run([sys.executable, "-m", "tisolar.cli", "ensemble", str(study), "--out", str(out),
                          "--scheduler", "dask", "--workers", "1"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    s = pd.read_parquet(out / "summary.parquet")
    assert s["instance"].tolist() == [0, 1, 2] and (s["status"] == "finished").all()
    shards = pd.read_csv(out / "shards.csv")
    assert shards["instances"].tolist() == [2, 1] and shards["worker"].nunique() == 1
    assert "thread_utilisation" in shards.columns
    assert "2 shards run on 1 process(es)" in run.stdout and "2/2 shards, 3/3 instances" in run.stderr


def test_cli_rejects_dask_options_without_the_dask_scheduler(tmp_path, capsys):
    from tisolar.cli import main
    study = tmp_path / "s.toml"
    study.write_text('base = "IJ-M"\nt_end = 0.2\n[grid]\npreload_angle = [2.0]\n')
    assert main(["ensemble", str(study), "--out", str(tmp_path / "p"), "--address", "tcp://127.0.0.1:1"]) == 2
    assert "need --scheduler dask" in capsys.readouterr().err


_NO_COMPILE = r"""
import sys, tempfile
from pathlib import Path
import distributed
sys.path.insert(0, sys.argv[1])
from test_scaleout import _study
from tisolar import run_ensemble

fresh = Path(tempfile.mkdtemp(prefix="fresh-worker-cache-"))
with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                              dashboard_address=None, env={"TI_OFFLINE_CACHE_FILE_PATH": str(fresh)}) as c, \
        distributed.Client(c) as client:
    run_ensemble(_study(2, 1, chunk=1, t_end=0.1, name="nocompile"), scheduler="dask", client=client, progress=False)
    from taichi.lang import impl
    folder = Path(client.run(lambda: impl.current_cfg().offline_cache_file_path).popitem()[1])
    shipped = sorted(p.name for p in folder.glob("*.tic"))
# the worker has exited: Taichi writes what it compiled into its cache folder as it ends
print(len(shipped), sorted(p.name for p in folder.glob("*.tic")) == shipped, list(fresh.iterdir()) == [])
"""


def test_a_worker_on_shipped_kernels_compiles_none():
    """Run last (the driver's store is warm by then): a worker started with an empty cache runs
    on the bundle, and when it ends — when Taichi writes every kernel it compiled into its
    cache folder — the bundle has gained no kernel and the empty cache stayed empty."""
    r = subprocess.run([sys.executable, "-c", _NO_COMPILE, os.path.dirname(__file__)], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    count, unchanged, fresh_empty = r.stdout.strip().splitlines()[-1].split()
    assert int(count) > 0 and unchanged == "True" and fresh_empty == "True", r.stdout[-2000:]


def test_the_kernels_are_made_for_the_threads_the_workers_run_on(monkeypatch):
    """Taichi's cache keys hold the CPU threads (a kernel cached for 2 threads is compiled again
    for 1): the driver makes the bundle for the threads it gives the workers, or for each
    worker's own count where it gives none."""
    from tisolar.sim import kernel_cache
    from tisolar.study.scaleout import DaskExecutor
    from tisolar.study.shards import plan_study
    made = []
    monkeypatch.setattr(kernel_cache, "prime", lambda folder, samples, mode, threads, arch="cpu": made.append(threads))
    monkeypatch.setattr(kernel_cache, "pack", lambda folder: b"bundle")

    class Client:
        plugins = []

        def run(self, fn):
            return {"tcp://a": fn(), "tcp://b": 3}

        def register_plugin(self, plugin, name):
            self.plugins.append(name)

    plan = plan_study(_study(1, 1, chunk=1, t_end=0.1, name="threads"))
    DaskExecutor(arch="cpu", client=Client(), cpu_threads=1, progress=False).ship_kernels(plan, [0])
    assert made == [1]
    made.clear()
    monkeypatch.setenv("TISOLAR_CPU_THREADS", "5")
    DaskExecutor(arch="cpu", client=Client(), progress=False).ship_kernels(plan, [0])
    assert made == [3, 5] and len(Client.plugins) == 2


def test_the_driver_and_its_workers_pick_the_compile_mode_by_the_study_s_work(monkeypatch):
    """`auto` compiles optimized from backend.AUTO_OPTIMIZED_WORK instance-seconds: a study of
    many shards below it each must count whole, on the driver that ships the kernels and on
    every worker that starts Taichi for a shard (a worker by its first shard would compile the
    mode the driver did not ship)."""
    from tisolar.sim import backend, kernel_cache
    from tisolar.study import scaleout
    from tisolar.study.shards import plan_study
    monkeypatch.delenv("TISOLAR_COMPILE", raising=False)
    modes, asked = [], []
    monkeypatch.setattr(kernel_cache, "prime", lambda folder, samples, mode, threads, arch="cpu": modes.append(mode))
    monkeypatch.setattr(kernel_cache, "pack", lambda folder: b"bundle")
    monkeypatch.setattr(backend, "init", lambda arch, **kw: asked.append(kw["work"]))
    monkeypatch.setattr(scaleout, "run_shard", lambda study, params, k, first, arch, **kw: len(params))

    class Client:
        def run(self, fn):
            return {"tcp://a": 1}

        def register_plugin(self, plugin, name):
            pass

    t_end = 1.2 * backend.AUTO_OPTIMIZED_WORK / 4      # 4 instances, 2 per shard: a shard 0.6 of the rule, all 1.2
    plan = plan_study(_study(2, 2, chunk=2, t_end=t_end, name="modes"))
    assert backend.compile_mode(None, work=plan.work([0])) == "fast"
    ex = scaleout.DaskExecutor(arch="cpu", client=Client(), cpu_threads=1, progress=False)
    assert ex.ship_kernels(plan, [0, 1])["key"] == kernel_cache.bundle_key("cpu", "optimized")
    assert modes == ["optimized"]
    assert ex.ship_kernels(plan, [1])["key"] == kernel_cache.bundle_key("cpu", "fast")   # resumed: what is left
    work = plan.work([0, 1])
    assert scaleout.dask_shard_task(plan.study, plan.shard_params(0), 0, 0, "cpu", 1, work) == 2
    assert scaleout.dask_shard_task(plan.study, plan.shard_params(1), 1, 2, "cpu", 1) == 2
    assert asked == [work, 2 * t_end]
