"""Ensembles: samplers, study files, reductions, failure isolation, kill-and-resume."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tisolar.cli import main
from tisolar import EnsembleStudy, run_ensemble
from tisolar.study.sampling import LogNormal, TruncNormal, Uniform, grid, latin_hypercube, monte_carlo
from tisolar.studyfile import StudyFileError, load_study
from tisolar.study.tables import mc_statistics, stability_map, wilson_interval

ROOT = Path(__file__).parents[2]


def test_samplers_are_seeded_and_stratified():
    d = {"clearance": TruncNormal(2e-4, 2e-5, 1.5e-4, 2.5e-4), "friction_coefficient": Uniform(0.1, 0.2),
         "contact_stiffness": LogNormal(7.39e10, 0.1)}
    a, b = latin_hypercube(d, 50, seed=3), latin_hypercube(d, 50, seed=3)
    pd.testing.assert_frame_equal(a, b)
    assert not latin_hypercube(d, 50, seed=4).equals(a)
    # one sample per stratum of the uniform
    strata = np.floor((a["friction_coefficient"] - 0.1) / 0.1 * 50).astype(int)
    assert sorted(strata) == list(range(50))
    assert a["clearance"].between(1.5e-4, 2.5e-4).all()
    m = monte_carlo(d, 2000, seed=1)
    assert abs(np.log(m["contact_stiffness"]).std() - 0.1) < 0.01
    g = grid({"clearance": [1e-4, 2e-4], "sunrise_time": [0, 5, 10]})
    assert len(g) == 6 and list(g.iloc[1]) == [1e-4, 5]


def test_wilson_interval_and_stats():
    lo, hi = wilson_interval(0, 10)
    assert lo == 0 and 0.25 < hi < 0.35             # the classic 0/10 upper bound ≈ 0.31
    s = pd.DataFrame({"status": "finished", "x": np.arange(100.0)})
    st = mc_statistics(s, ["x"], {"x": 89.5})
    assert st.loc[0, "p_exceed"] == pytest.approx(0.10)
    assert st.loc[0, "p_exceed_low"] < 0.10 < st.loc[0, "p_exceed_high"]
    sm = stability_map(pd.DataFrame({"a": [1, 1, 2, 2], "b": [0, 0, 0, 0], "settled": [True, False, True, True]}),
                       "a", "b")
    assert list(sm["fraction"]) == [0.5, 1.0]


def test_study_files_reject_unknown_keys(tmp_path):
    for text, match in [("nme = 'x'\n[grid]\nclearance=[1e-4]", "unknown key.*'nme'"),
                        ("[grid]\nclearance=[1e-4]\n[outputs]\ntimeseriess=['t']", r"\[outputs\].*'timeseriess'"),
                        ("[sample]\nn=4\n[sample.dists.clearance]\ndist='gauss'", "dist = 'gauss' is invalid"),
                        ("[grid]\npreload_angel=[1.0]", "preload_angel"),
                        ("[grid]\nclearance=[-1e-4]", r"joint\.clearance = -0\.0001"),
                        ("t_end = 1.0", "give a \\[grid\\], a \\[sample\\]")]:
        f = tmp_path / "s.toml"
        f.write_text(text)
        with pytest.raises(StudyFileError, match=match):
            load_study(f)


@pytest.mark.parametrize("name", ["wear_vs_clearance", "monte_carlo_clearance", "stability_map",
                                  "sensitivity_clearance_first_order"])
def test_shipped_studies_load(name):
    full = load_study(ROOT / "studies" / f"{name}.toml")
    quick = load_study(ROOT / "studies" / f"{name}.toml", quick=True)
    # quick = less total simulated time (the MC variant runs more instances, far shorter)
    assert len(quick.study.params) * quick.study.t_end < len(full.study.params) * full.study.t_end
    assert quick.study.t_end < full.study.t_end


def test_quick_wear_study_end_to_end(tmp_path, capsys):
    out = tmp_path / "w"
    assert main(["ensemble", str(ROOT / "studies" / "wear_vs_clearance.toml"), "--quick", "--out", str(out)]) == 0
    s = pd.read_parquet(out / "summary.parquet")
    assert len(s) == 4 and (s["status"] == "finished").all()
    assert {"joint.clearance", "thermal.sunrise_time", "max_wear_depth", "settled", "steps",
            "attitude_rms_after_settle", "impacts"} <= set(s.columns)
    wm = pd.read_csv(out / "wear_map.csv")
    assert len(wm) == 4 and (wm["mean"] > 0).all()
    assert (out / "wear_map.png").exists() and (out / "wear_vs_x.png").exists()
    ts = pd.read_parquet(out / "timeseries.parquet")
    assert set(ts["variable"]) == {"body_theta", "contact_force", "wear_depth_max"}
    err = capsys.readouterr().err
    assert "1/1 shards, 4/4 instances" in err and "ETA" in err


def test_failures_are_isolated():
    table = pd.DataFrame({"integrator.newton_max_iter": [12, 1, 12, 1],
                          "integrator.newton_tol": [1e-10, 1e-15, 1e-10, 1e-15],
                          "integrator.dt_min": [1e-7, 1e-4, 1e-7, 1e-4]})
    res = run_ensemble(EnsembleStudy(params=table, base="IJ-M", t_end=0.5, chunk_size=2), progress=False)
    s = res.summary
    assert list(s["status"]) == ["finished", "failed", "finished", "failed"]
    assert (s.loc[[1, 3], "fail_reason"] == "newton_diverged").all()
    assert not s.loc[1, "settled"]
    good = run_ensemble(EnsembleStudy(params=table.iloc[[0]].reset_index(drop=True), base="IJ-M", t_end=0.5),
                        progress=False).summary
    assert s.loc[0, "final_body_theta"] == good.loc[0, "final_body_theta"]


def test_killed_study_resumes_to_the_same_result(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text('name = "resume"\nbase = "IJ-M"\nt_end = 1.5\nchunk_size = 2\nseed = 5\n'
                     "[sample]\nmethod = 'mc'\nn = 8\nnoise_replicates = 0\n[sample.dists.preload_angle]\n"
                     "dist = 'uniform'\nlo = 2.0\nhi = 2.6\n")
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "tisolar.cli", "ensemble", str(study), "--out", str(out),
                             "--quiet"], cwd=tmp_path, env=dict(os.environ, PYTHONUNBUFFERED="1"))
    deadline = time.time() + 300
    while time.time() < deadline and not list((out / "chunks").glob("chunk_00000_summary.parquet")):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = sorted((out / "chunks").glob("chunk_*_summary.parquet"))
    assert 1 <= len(done) < 4, "the study was killed mid-way"
    assert not (out / "summary.parquet").exists()
    spec = load_study(study)
    with pytest.raises(FileExistsError):
        run_ensemble(spec.study, out_dir=out, progress=False)
    resumed = run_ensemble(spec.study, out_dir=out, resume=True, progress=False).summary
    clean = run_ensemble(spec.study, out_dir=tmp_path / "clean", progress=False).summary
    pd.testing.assert_frame_equal(resumed, clean)
    assert len(resumed) == 8 and resumed["instance"].tolist() == list(range(8))
