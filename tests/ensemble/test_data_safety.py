"""Study folders that cannot lose or mix data: resume checks its checkpoints against the plan,
temporary files never follow a planted link, and huge studies are refused before they start."""
import io

import pandas as pd
import pytest

from tisolar.study.ensemble import EnsembleStudy, StudyError, run_ensemble
from tisolar.io.files import read_parquet_metadata, write_parquet


def _study(chunk: int, **kw) -> EnsembleStudy:
    table = pd.DataFrame({"preload_angle": [2.0, 2.1, 2.2, 2.3, 2.4]})
    return EnsembleStudy(params=table, base="IJ-M", t_end=0.2, chunk_size=chunk, name="safety",
                         timeseries_columns=["body_theta"], **kw)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("finished")
    res = run_ensemble(_study(2), out_dir=out, progress=False)
    return out, res


def _copy(src, dst):
    import shutil
    shutil.copytree(src, dst)
    (dst / ".tisolar.lock").unlink(missing_ok=True)
    return dst


def test_resume_with_another_chunking_is_refused(finished, tmp_path):
    out = _copy(finished[0], tmp_path / "s")
    for chunk in (1, 3):
        with pytest.raises(StudyError, match=r"chunk_size 2 there, %d now" % chunk):
            run_ensemble(_study(chunk), out_dir=out, resume=True, progress=False)


def test_resume_reruns_a_chunk_whose_file_is_missing_or_whose_rows_are_wrong(finished, tmp_path):
    out = _copy(finished[0], tmp_path / "s")
    (out / "chunks" / "chunk_00001_timeseries.parquet").unlink()
    # a summary with the right fingerprint but a row lost
    p = out / "chunks" / "chunk_00002_summary.parquet"
    write_parquet(pd.read_parquet(p).iloc[:0], p, read_parquet_metadata(p))
    log = io.StringIO()
    res = run_ensemble(_study(2), out_dir=out, resume=True, progress=True, stream=log)
    text = log.getvalue()
    assert "checkpoint of shard 2 is incomplete (chunk_00001_timeseries.parquet: missing)" in text
    assert "checkpoint of shard 3 is incomplete (chunk_00002_summary.parquet: " in text
    shards = res.shards.set_index("shard")
    assert list(shards["from_checkpoint"]) == [True, False, False]
    pd.testing.assert_frame_equal(res.summary, finished[1].summary)
    pd.testing.assert_frame_equal(res.timeseries, finished[1].timeseries)


def test_checkpoints_carry_the_plan_not_the_table(finished):
    out, res = finished
    meta = read_parquet_metadata(out / "chunks" / "chunk_00000_summary.parquet")
    assert "parameter_table" not in meta
    assert meta["chunk_size"] == 2 and meta["first_instance"] == 0 and meta["instance_count"] == 2
    assert meta["version"] == res.metadata["version"]
    table = pd.read_parquet(out / "parameters.parquet")
    assert table["preload_angle"].tolist() == [2.0, 2.1, 2.2, 2.3, 2.4]
    # the user's column is in the summary exactly as given, beside the parameter it sets
    assert res.summary["preload_angle"].tolist() == [2.0, 2.1, 2.2, 2.3, 2.4]
    # the columns a study file's maps are checked against are the columns a summary has
    from tisolar.study.checks import study_summary_columns
    assert set(res.summary.columns) == set(study_summary_columns(_study(2)))


def test_another_study_into_a_finished_folder_is_refused(finished, tmp_path):
    out = _copy(finished[0], tmp_path / "s")
    other = EnsembleStudy(params=pd.DataFrame({"preload_angle": [1.9]}), base="IJ-M", t_end=0.2, name="other")
    with pytest.raises(FileExistsError, match="--resume"):
        run_ensemble(other, out_dir=out, progress=False)
    with pytest.raises(StudyError, match="belongs to another study"):
        run_ensemble(other, out_dir=out, resume=True, progress=False)
    assert pd.read_parquet(out / "summary.parquet").equals(finished[1].summary)


def test_a_planted_link_is_never_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("not yours")
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.parquet.tmp").symlink_to(victim)        # the old fixed temporary name
    (out / "summary.parquet").symlink_to(victim)            # and the target name itself
    df = pd.DataFrame({"a": [1.0, 2.0]})
    write_parquet(df, out / "summary.parquet", {"k": 1})
    assert victim.read_text() == "not yours"
    assert not (out / "summary.parquet").is_symlink()
    pd.testing.assert_frame_equal(pd.read_parquet(out / "summary.parquet"), df)
    assert not [p for p in out.iterdir() if p.name.startswith(".summary")], "temporary file left behind"


def test_a_planted_lock_link_is_refused(tmp_path):
    from tisolar.io.outdir import OutDir, OutDirError
    victim = tmp_path / "victim.txt"
    victim.write_text("not yours")
    out = tmp_path / "out"
    out.mkdir()
    (out / ".tisolar.lock").symlink_to(victim)
    with pytest.raises(OutDirError, match="symbolic link"):
        OutDir(out, "run").acquire()
    assert victim.read_text() == "not yours"


def test_a_huge_study_is_refused_before_it_is_built(monkeypatch):
    import tisolar.study.spec
    monkeypatch.setattr(tisolar.study.spec, "instances_from_table",
                        lambda *a, **k: pytest.fail("a refused study built its instances"))
    from tisolar.sim.limits import LimitError, Limits
    table = pd.DataFrame({"preload_angle": [2.0] * 2_000_000})
    with pytest.raises(LimitError, match="2,000,000 instances"):
        run_ensemble(EnsembleStudy(params=table, base="IJ-M", t_end=1.0), progress=False)
    # the limit is the user's to raise; the memory of one shard is limited too
    with pytest.raises(LimitError, match="GiB of memory per batch"):
        run_ensemble(EnsembleStudy(params=table.iloc[:8], base="IJ-M", t_end=1e6, chunk_size=8), progress=False,
                     limits=Limits(max_memory_gb=1.0))
