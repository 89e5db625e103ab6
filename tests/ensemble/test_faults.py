"""A result folder that cannot lie: a fault and tamper campaign in quick form.

Every case ends in tables identical to an uninterrupted run's, or in a one-line refusal —
never a traceback, never a mixed or stale result (docs/refusals.md, "Faults").
"""
import errno
import io
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

import tisolar.io.files
from tisolar import load
from tisolar.cli import main
from tisolar.study.ensemble import EnsembleStudy, StudyError, run_ensemble
from tisolar.io.files import write_parquet
from tisolar.io.manifest import Manifest, ResultError

ROOT = Path(__file__).parents[2]
KINDS = ("summary", "timeseries", "wear")


def _study(**kw) -> EnsembleStudy:
    table = pd.DataFrame({"preload_angle": [2.0, 2.1, 2.2, 2.3, 2.4]})
    args = dict(params=table, base="IJ-M", t_end=0.2, chunk_size=2, name="faults", timeseries_columns=["body_theta"])
    args.update(kw)
    return EnsembleStudy(**args)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    res = run_ensemble(_study(), out_dir=out, progress=False)
    return out, res


@pytest.fixture(scope="module")
def other(tmp_path_factory):
    """A folder of another study (same shape, other values): the source of foreign files."""
    out = tmp_path_factory.mktemp("other")
    run_ensemble(_study(params=pd.DataFrame({"preload_angle": [1.0, 1.1, 1.2, 1.3, 1.4]})), out_dir=out,
                 progress=False)
    return out


def _copy(src, dst):
    shutil.copytree(src, dst)
    (dst / ".tisolar.lock").unlink(missing_ok=True)
    return dst


def _same(res, ref):
    pd.testing.assert_frame_equal(res.summary, ref.summary)
    pd.testing.assert_frame_equal(res.timeseries, ref.timeseries)
    pd.testing.assert_frame_equal(res.wear_profiles, ref.wear_profiles, check_dtype=False, check_index_type=False)


def _chunk(out, k, kind):
    return out / "chunks" / f"chunk_{k:05d}_{kind}.parquet"


def _no_temporaries(out):
    left = [p for p in Path(out).rglob(".*") if p.name not in (".tisolar.lock", ".tisolar.json")]
    assert not left, f"temporaries left: {left}"


# -- checkpoints tampered with: re-run, never merged ---------------------------------------------
def _truncate(p, out, other):
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _swap(p, out, other):
    q = p.with_name(p.name.replace("chunk_00001", "chunk_00000"))
    shutil.copyfile(q, p)


def _foreign(p, out, other):
    shutil.copyfile(other / "chunks" / p.name, p)


def _resaved(p, out, other):
    pd.read_parquet(p).to_parquet(p)           # same values, without tisolar's metadata


def _garbage(p, out, other):
    p.write_bytes(b"\x00not parquet" * 10)


def _deleted(p, out, other):
    p.unlink()


TAMPERS = [_truncate, _swap, _foreign, _resaved, _garbage, _deleted]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("tamper", TAMPERS, ids=[t.__name__[1:] for t in TAMPERS])
def test_a_tampered_checkpoint_is_run_again(kind, tamper, reference, other, tmp_path):
    out = _copy(reference[0], tmp_path / "s")
    p = _chunk(out, 1, kind)
    tamper(p, out, other)
    log = io.StringIO()
    res = run_ensemble(_study(), out_dir=out, resume=True, progress=True, stream=log)
    assert f"checkpoint of shard 2 is incomplete (chunk_00001_{kind}.parquet" in log.getvalue(), log.getvalue()
    assert list(res.shards["from_checkpoint"]) == [True, False, True]
    _same(res, reference[1])
    _same(load(out), reference[1])


@pytest.mark.parametrize("damage", ["deleted", "garbage", "foreign"])
def test_a_checkpoint_record_lost_or_damaged_is_run_again(damage, reference, other, tmp_path):
    out = _copy(reference[0], tmp_path / "s")
    rec = out / "chunks" / "chunk_00002.json"
    if damage == "deleted":
        rec.unlink()
    elif damage == "garbage":
        rec.write_text("{not json")
    else:       # another study's record: refused for the whole folder, before any work
        shutil.copyfile(other / "chunks" / rec.name, rec)
        before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != ".tisolar.lock"}
        with pytest.raises(StudyError, match="chunk_00002.json belongs to another study"):
            run_ensemble(_study(), out_dir=out, resume=True, progress=False)
        after = {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != ".tisolar.lock"}
        assert before == after, "a refused resume changed the folder"
        return
    log = io.StringIO()
    res = run_ensemble(_study(), out_dir=out, resume=True, progress=True, stream=log)
    assert "checkpoint of shard 3 is incomplete (no readable record chunk_00002.json" in log.getvalue()
    _same(res, reference[1])


def test_an_edited_study_is_refused_for_the_whole_folder_before_any_work(reference, tmp_path):
    out = _copy(reference[0], tmp_path / "s")
    _chunk(out, 0, "summary").unlink()           # a shard that would be re-run first
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != ".tisolar.lock"}
    edited = _study(params=pd.DataFrame({"preload_angle": [2.0, 2.1, 2.2, 2.3, 2.5]}))
    with pytest.raises(StudyError, match="belongs to another study"):
        run_ensemble(edited, out_dir=out, resume=True, progress=False)
    after = {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != ".tisolar.lock"}
    assert before == after, "a refused resume wrote into the folder (marker, parameters or a shard)"
    # and the study that wrote it still resumes
    _same(run_ensemble(_study(), out_dir=out, resume=True, progress=False), reference[1])


@pytest.mark.parametrize("damage", ["truncated", "foreign"])
def test_the_parameter_table_is_rewritten_from_the_plan(damage, reference, other, tmp_path):
    out = _copy(reference[0], tmp_path / "s")
    p = out / "parameters.parquet"
    if damage == "truncated":
        p.write_bytes(p.read_bytes()[:100])
    else:
        shutil.copyfile(other / "parameters.parquet", p)
    run_ensemble(_study(), out_dir=out, resume=True, progress=False)
    assert pd.read_parquet(p)["preload_angle"].tolist() == [2.0, 2.1, 2.2, 2.3, 2.4]
    assert Manifest.read(out).inputs["parameters.parquet"]["rows"] == 5


# -- the final result: load checks every file -----------------------------------------------------
@pytest.mark.parametrize("name", ["summary.parquet", "timeseries.parquet", "parameters.parquet", "shards.csv"])
def test_load_refuses_a_result_file_that_is_not_the_one_written(name, reference, other, tmp_path):
    out = _copy(reference[0], tmp_path / "s")
    shutil.copyfile(other / name, out / name)
    if name == "parameters.parquet":
        load(out)                         # an input of the run, not read by load
        return
    with pytest.raises(ResultError, match=name.replace(".", r"\.")):
        load(out)


def test_an_interrupted_merge_is_never_loaded_as_a_result(reference, tmp_path, monkeypatch):
    out = _copy(reference[0], tmp_path / "s")
    import tisolar.study.spec

    def fail(self, out_dir):
        write_parquet(self.summary.iloc[:0], Path(out_dir) / "summary.parquet", self.metadata)
        raise KeyboardInterrupt
    monkeypatch.setattr(tisolar.study.spec.EnsembleResult, "save", fail)
    with pytest.raises(KeyboardInterrupt):
        run_ensemble(_study(), out_dir=out, resume=True, progress=False)
    monkeypatch.undo()
    with pytest.raises(ResultError, match="did not finish writing its result"):
        load(out)
    _same(run_ensemble(_study(), out_dir=out, resume=True, progress=False), reference[1])
    _same(load(out), reference[1])


def test_a_folder_holds_one_result(tmp_path, capsys):
    """A study resumed with its reductions changed: the old tables of the reductions it no
    longer makes are removed (they are not part of the fingerprint, which covers the runs)."""
    study = tmp_path / "s.toml"
    body = ("name = 'one'\nbase = 'IJ-M'\nt_end = 0.2\nchunk_size = 2\n[grid]\npreload_angle = [2.0, 2.1, 2.2]\n")
    study.write_text(body + "[mc]\ncolumns = ['max_abs_body_theta']\n")
    out = tmp_path / "out"
    assert main(["ensemble", str(study), "--out", str(out), "--quiet"]) == 0
    assert (out / "mc_statistics.csv").is_file()
    study.write_text(body)
    assert main(["ensemble", str(study), "--out", str(out), "--quiet", "--resume"]) == 0
    assert not (out / "mc_statistics.csv").exists() and not (out / "mc_distributions.png").exists()
    m = Manifest.read(out)
    assert m.state == "complete" and not [f for f in m.files if f.startswith("mc_")]
    load(out)


def test_temporaries_of_a_killed_write_are_removed(reference, tmp_path):
    out = _copy(reference[0], tmp_path / "s")
    for p in (out / ".summary.0123456789ab.parquet", out / "chunks" / ".chunk_00001_wear.ba9876543210.parquet"):
        p.write_bytes(b"half")
    _same(run_ensemble(_study(), out_dir=out, resume=True, progress=False), reference[1])
    _no_temporaries(out)


# -- a fault at every file write ------------------------------------------------------------------
class _Fault(Exception):
    pass


def _writes_of_a_study(tmp_path) -> int:
    count = []
    tisolar.io.files._OBSERVERS.append(count.append)
    try:
        run_ensemble(_study(), out_dir=tmp_path / "count", progress=False)
    finally:
        tisolar.io.files._OBSERVERS.remove(count.append)
    return len(count)


def _fail_at(monkeypatch, k: int, error):
    """Make the k-th atomic write (0-based) fail inside its write, after part of it is written."""
    real = tisolar.io.files.write_atomic
    seen = [0]

    def write_atomic(path, write):
        if seen[0] == k:
            seen[0] += 1

            def broken(tmp):
                Path(tmp).write_bytes(b"partial")
                raise error()
            return real(path, broken)
        seen[0] += 1
        return real(path, write)
    monkeypatch.setattr(tisolar.io.files, "write_atomic", write_atomic)


def test_a_fault_at_every_file_write_resumes_to_the_same_tables(reference, tmp_path, monkeypatch):
    n = _writes_of_a_study(tmp_path)
    assert n >= 15
    for k in range(n):
        out = tmp_path / f"k{k}"
        _fail_at(monkeypatch, k, KeyboardInterrupt)
        with pytest.raises(KeyboardInterrupt):
            run_ensemble(_study(), out_dir=out, progress=False)
        monkeypatch.undo()
        _no_temporaries(out)
        if Manifest.read(out) is not None:
            with pytest.raises(ResultError):
                load(out)
        res = run_ensemble(_study(), out_dir=out, resume=True, progress=False)
        _same(res, reference[1])
        _same(load(out), reference[1])


@pytest.mark.parametrize("at", ["first chunk", "merge", "plots"])
def test_disk_full_is_one_line_and_resume_continues(at, tmp_path, capsys, monkeypatch):
    study = tmp_path / "s.toml"
    study.write_text("name = 'full'\nbase = 'IJ-M'\nt_end = 0.2\nchunk_size = 2\n[grid]\n"
                     "preload_angle = [2.0, 2.1, 2.2]\n[mc]\ncolumns = ['max_abs_body_theta']\n")
    ref = tmp_path / "ref"
    written = []
    tisolar.io.files._OBSERVERS.append(written.append)
    try:
        assert main(["ensemble", str(study), "--out", str(ref), "--quiet"]) == 0
    finally:
        tisolar.io.files._OBSERVERS.remove(written.append)
    capsys.readouterr()
    out = tmp_path / "out"
    pick = {"first chunk": lambda p: p.parent.name == "chunks", "merge": lambda p: p.name == "summary.parquet",
            "plots": lambda p: p.suffix == ".png"}[at]
    k = next(i for i, p in enumerate(map(Path, written)) if pick(p))
    _fail_at(monkeypatch, k, lambda: OSError(errno.ENOSPC, "No space left on device"))
    rc = main(["ensemble", str(study), "--out", str(out), "--quiet"])
    monkeypatch.undo()
    out_text, err = capsys.readouterr()
    assert rc == 1 and "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: cannot write ") and "No space left on device" in lines[0]
    assert "--resume` continues" in lines[0]
    _no_temporaries(out)
    from tisolar.io.outdir import OutDir
    OutDir(out, "study").acquire().release()          # the lock was released
    assert main(["ensemble", str(study), "--out", str(out), "--quiet", "--resume"]) == 0
    pd.testing.assert_frame_equal(load(out).summary, load(ref).summary)


# -- signals, as a user sends them -----------------------------------------------------------------
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_ends_in_one_line_and_resume_gives_the_same_tables(sig, reference, tmp_path):
    study = tmp_path / "s.toml"
    # enough shards that the signal lands inside the run even with the kernels cached (12 shards of
    # 0.2 s finished before it in the warm CI)
    angles = ", ".join(f"{2.0 + 0.05 * k:.2f}" for k in range(24))
    study.write_text(f"name = 'sig'\nbase = 'IJ-M'\nt_end = 0.5\nchunk_size = 1\n[grid]\npreload_angle = [{angles}]\n")
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", "import sys; from tisolar.cli import main; sys.exit(main(sys.argv[1:]))",
           "ensemble", str(study), "--out", str(out)]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    # a terminal's disposition: a job started in the background (as CI may run the suite) inherits
    # SIGINT ignored, which the command rightly honours (as under nohup)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 300
    while not list((out / "chunks").glob("chunk_*.json")) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode != 0, "the study finished before the signal arrived: the signal path went untested"
    assert proc.returncode == (130 if sig == signal.SIGINT else 143), err
    assert "Traceback" not in err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "--resume` continues" in errors[0], err
    _no_temporaries(out)
    assert main(["ensemble", str(study), "--out", str(out), "--quiet", "--resume"]) == 0
    full = tmp_path / "full"
    assert main(["ensemble", str(study), "--out", str(full), "--quiet"]) == 0
    _same(load(out), load(full))


# -- a Dask address where something else listens ----------------------------------------------------
def _listener(banner: bytes):
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(5)
    held = []

    def accept():
        while True:
            try:
                c, _ = s.accept()
            except OSError:
                return
            held.append(c)
            if banner:
                c.sendall(banner)
    threading.Thread(target=accept, daemon=True).start()
    return s, s.getsockname()[1]


@pytest.mark.parametrize("banner", [b"", b"SSH-2.0-OpenSSH_9.6\r\n"], ids=["silent", "ssh-banner"])
def test_a_listener_that_is_not_dask_is_refused_in_seconds(banner):
    pytest.importorskip("distributed")
    from tisolar.study.scaleout import connect
    s, port = _listener(banner)
    t0 = time.perf_counter()
    with pytest.raises(ConnectionError, match="not a Dask scheduler"):
        connect(f"tcp://127.0.0.1:{port}", timeout=1.0)
    assert time.perf_counter() - t0 < 10
    s.close()


def test_a_silent_dask_address_writes_nothing(tmp_path, capsys):
    pytest.importorskip("distributed")
    s, port = _listener(b"")
    study = tmp_path / "s.toml"
    study.write_text("base = 'IJ-M'\nt_end = 0.1\n[grid]\npreload_angle = [2.0]\n")
    out = tmp_path / "out"
    rc = main(["ensemble", str(study), "--scheduler", "dask", "--address", f"tcp://127.0.0.1:{port}",
               "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    s.close()
    assert rc == 2 and "not a Dask scheduler" in err and "Traceback" not in err
    assert not out.exists(), "the folder was made before the scheduler answered"


@pytest.mark.parametrize("address", ["tcp://127.0.0.1", "http://h:1", "tcp://h:notaport"])
def test_a_malformed_dask_address_is_refused_before_anything(address, tmp_path, capsys):
    pytest.importorskip("distributed")
    study = tmp_path / "s.toml"
    study.write_text("base = 'IJ-M'\nt_end = 0.1\n[grid]\npreload_angle = [2.0]\n")
    out = tmp_path / "out"
    rc = main(["ensemble", str(study), "--scheduler", "dask", "--address", address, "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and "expected tcp://HOST:PORT" in err and not out.exists()


# -- failed instances: NaN, never 0.0; a study where all fail still ends in a result ---------------
def test_instances_that_recorded_nothing_have_no_metrics(run_study, capsys):
    text = ("name = 'fail'\nbase = 'IJ-M'\nt_end = 0.2\nchunk_size = 4\n[overrides]\n"
            "'integrator.newton_tol' = 1e-15\n[grid]\npreload_angle = [2.0, 2.1]\n"
            "'integrator.newton_max_iter' = [1, 8]\n[maps.stability]\nx = 'preload_angle'\n"
            "y = 'integrator.newton_max_iter'\n[mc]\ncolumns = ['max_abs_body_theta']\n")
    rc, out, _ = run_study(text, name="part")
    assert rc == 0
    s = load(out).summary
    failed = s["status"] == "failed"
    assert failed.sum() == 2 and (s.loc[failed, "fail_time"] < 0.05).all()
    for c in ("max_abs_body_theta", "final_body_theta", "attitude_rms_after_settle", "settling_time",
              "max_abs_tip_y_rel"):
        assert s.loc[failed, c].isna().all(), c
        assert s.loc[~failed, c].notna().all(), c
    assert not s.loc[failed, "settled"].any()
    mc = pd.read_csv(out / "mc_statistics.csv")
    assert int(mc["count"].iloc[0]) == 2
    capsys.readouterr()
    # every instance fails: the summary is the result, the reductions are a warning line
    rc, out, _ = run_study(text.replace("[1, 8]", "[1]"), name="all")
    assert rc == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "warning: no instance of the study finished (2 failed: newton_diverged 2)" in err
    assert load(out).summary["max_abs_body_theta"].isna().all()
    assert not (out / "mc_statistics.csv").exists()


# -- life studies ---------------------------------------------------------------------------------
def test_a_refused_life_resume_releases_its_folder(tmp_path):
    from tisolar.life.mission import LifeError, LifeSettings, run_life
    from tisolar.io.outdir import OutDir
    out = tmp_path / "life"
    (out / "life").mkdir(parents=True)
    (out / "life" / "update_0001.npz").write_bytes(b"x")
    (out / ".tisolar.json").write_text('{"kind": "life"}')
    study = EnsembleStudy(params=pd.DataFrame({"clearance": [1e-4]}), base="CJ-M", t_end=0.2)
    with pytest.raises(LifeError, match="--resume"):
        run_life(study, LifeSettings(cycles=10), out_dir=out, progress=False, cycle=lambda a, w: None)
    OutDir(out, "life").acquire().release()       # the lock is not kept by this process


def test_a_life_study_survives_a_full_disk_and_a_damaged_update(tmp_path, monkeypatch):
    from test_life import _groove_cycle, _synthetic_study

    from tisolar.io.files import WriteError
    from tisolar.life.mission import LifeSettings, run_life
    settings = LifeSettings(cycles=5e6, max_update_fraction=0.02)
    ref = run_life(_synthetic_study(), settings, cycle=_groove_cycle([]), progress=False)
    out = tmp_path / "life"
    # writes: the manifest, then per update its rows and its record (the arrays are written
    # directly): the 7th write is update 3's record, so updates 1 and 2 are complete
    _fail_at(monkeypatch, 6, lambda: OSError(errno.ENOSPC, "No space left on device"))
    with pytest.raises(WriteError, match="No space left on device"):
        run_life(_synthetic_study(), settings, cycle=_groove_cycle([]), out_dir=out, progress=False)
    monkeypatch.undo()
    _no_temporaries(out)
    with pytest.raises(ResultError, match="did not finish"):
        load(out)
    # update 3 has no record; the latest complete one (2) damaged: update 1 is taken
    updates = sorted((out / "life").glob("update_*.npz"))
    assert [u.name for u in updates] == ["update_0001.npz", "update_0002.npz", "update_0003.npz"]
    assert not (out / "life" / "update_0003.json").exists()
    updates[1].write_bytes(updates[1].read_bytes()[:50])
    log = io.StringIO()
    res = run_life(_synthetic_study(), settings, cycle=_groove_cycle([]), out_dir=out, resume=True, progress=True,
                   stream=log)
    text = log.getvalue()
    assert "skipping damaged checkpoint update_0003.npz (no readable record" in text, text
    assert "skipping damaged checkpoint update_0002.npz (update_0002.npz: " in text, text
    assert "resuming after 1 updates" in text
    pd.testing.assert_frame_equal(res.updates, ref.updates)
    back = load(out)
    pd.testing.assert_frame_equal(back.profiles, ref.profiles)
    (out / "life_summary.parquet").write_bytes(b"x")
    with pytest.raises(ResultError, match="life_summary.parquet"):
        load(out)


def test_a_folder_of_an_older_tisolar_loads_with_a_warning(reference, tmp_path):
    out = _copy(reference[0], tmp_path / "s")
    (out / "manifest.json").unlink()
    with pytest.warns(UserWarning, match="no manifest.json"):
        _same(load(out), reference[1])
