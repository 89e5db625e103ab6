"""Studies as users run them: a sensitivity study end to end, a parameter table read from a
file, results loaded back with their units and provenance."""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tisolar import load
from tisolar.cli import main
from tisolar.io.files import read_parquet_metadata, read_parquet_units
from tisolar.studyfile import load_study

ROOT = Path(__file__).parents[2]


def test_quick_sensitivity_study_end_to_end(tmp_path):
    out = tmp_path / "s"
    assert main(["ensemble", str(ROOT / "studies" / "sensitivity_clearance.toml"), "--quick", "--out", str(out),
                 "--quiet"]) == 0
    sob = pd.read_csv(out / "sobol_indices.csv")
    assert set(sob["output"]) == {"max_abs_contact_force", "max_abs_body_theta"}
    assert set(sob["input"]) == {"clearance", "friction_coefficient", "preload_angle"}
    assert (sob["S1_low"] <= sob["S1"]).all() and (sob["ST"] <= sob["ST_high"]).all()
    ranks = pd.read_csv(out / "rank_correlations.csv").set_index(["output", "input"])
    # the contact force grows with the clearance (the pin flies further before it hits)
    assert ranks.loc[("max_abs_contact_force", "clearance"), "spearman"] > 0.5
    conv = pd.read_csv(out / "mc_convergence.csv")
    assert set(conv["n"]) == {8, 16, 20}
    for f in ("sobol_max_abs_contact_force.png", "scatter_max_abs_body_theta.png", "mc_convergence.png"):
        assert (out / f).stat().st_size > 5000
    res = load(out)
    # the reductions come back with the result, checked like every other file
    assert {"sobol_indices", "rank_correlations", "mc_statistics", "mc_convergence", "noise_floor"} <= set(res.reductions)
    pd.testing.assert_frame_equal(res.reductions["sobol_indices"], sob)
    # the design's n (d + 2) runs, then min(8, n) noise-floor replicates of its first rows
    assert len(res.summary) == 4 * (3 + 2) + 4 and (res.summary["status"] == "finished").all()
    rep = res.summary["replicate_of"].to_numpy()
    assert (rep[:20] == -1).all() and list(rep[20:]) == [0, 1, 2, 3]
    moved = res.summary.loc[20:, "joint.friction_coefficient"].to_numpy() - res.summary.loc[:3, "joint.friction_coefficient"].to_numpy()
    assert np.all(np.abs(moved) > 0) and np.all(np.abs(moved) < 1e-9)
    # a CSV read alone says what its numbers are, and where they came from
    mc = pd.read_csv(out / "mc_statistics.csv").set_index("metric")
    assert mc.loc["max_abs_contact_force", "unit"] == "N" and mc.loc["max_abs_body_theta", "unit"] == "rad"
    assert set(pd.read_csv(out / "mc_convergence.csv")["unit"]) == {"N", "rad"}
    import json
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["fingerprint"] == load(out).metadata["fingerprint"] and "sensitivity" in prov["study_file"]
    # one naming rule for intervals in every table: X_low beside X_high
    import re
    for f in out.glob("*.csv"):
        cols = list(pd.read_csv(f, nrows=0).columns)
        odd = [c for c in cols if re.search(r"(^|_)(lo|hi|low|high)$", c) and not re.search(r"_(low|high)$", c)]
        assert not odd, (f.name, odd)
        lows = {c[:-4] for c in cols if c.endswith("_low")}
        assert lows == {c[:-5] for c in cols if c.endswith("_high")}, f.name
    floor = pd.read_csv(out / "noise_floor.csv").set_index("output")
    assert (floor["noise_pairs"] == 4).all() and (floor["noise_floor"] >= 0).all()
    assert (sob["noise_floor"] >= 0).all() and (sob["noise_pairs"] == 4).all()
    # the user's columns as given, beside the parameters they set
    design = load_study(ROOT / "studies" / "sensitivity_clearance.toml", quick=True).sensitivity["design"]
    assert np.array_equal(res.summary["clearance"].to_numpy()[:20], design.table["clearance"].to_numpy())


def test_table_from_a_file(tmp_path):
    pd.DataFrame({"preload_angle": [2.0, 2.2], "model": ["IJ-M", "III"]}).to_csv(tmp_path / "rows.csv", index=False)
    (tmp_path / "s.toml").write_text('table = "rows.csv"\nt_end = 0.2\n')
    spec = load_study(tmp_path / "s.toml")
    assert spec.study.params["preload_angle"].tolist() == [2.0, 2.2]
    (tmp_path / "bad.toml").write_text('table = "rows.csv"\n[grid]\nclearance = [1e-4]\n')
    from tisolar.studyfile import StudyFileError
    with pytest.raises(StudyFileError, match="cannot be combined"):
        load_study(tmp_path / "bad.toml")


def test_run_folder_loads_back_with_units_and_provenance(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "--model", "IJ-M", "--t-end", "0.2", "--output-dt", "0.1", "--quiet", "--out", str(out)]) == 0
    res = load(out)
    assert len(res.timeseries) == 3 and res.summary.loc[0, "model"] == "IJ-M"
    units = read_parquet_units(out / "timeseries.parquet")
    assert units["body_theta"] == "rad" and units["t"] == "s" and units["contact_force"] == "N"
    s_units = read_parquet_units(out / "summary.parquet")
    assert s_units["spring.preload_angle"] == "rad" and s_units["max_abs_latch_torque"] == "N·m"
    assert s_units["joint.friction_coefficient"] == "-" and s_units["fail_time"] == "s"
    meta = read_parquet_metadata(out / "summary.parquet")
    assert meta["arch"] == "cpu" and meta["libraries"]["taichi"] == "1.7.4" and meta["host"] and meta["created"]
    assert "run" in meta["command"] or "pytest" in meta["command"]
    with pytest.raises(FileNotFoundError):
        load(tmp_path)


def test_a_sample_crossed_with_a_grid_is_reduced_per_cell(run_study):
    """[mc] on a grid × sample study: one row per cell (its 6 members), never the pooled 12."""
    rc, out, _ = run_study("name = 'cells'\nbase = 'IJ-M'\nt_end = 0.2\nchunk_size = 12\n"
                           "[grid]\npreload_angle = [2.0, 2.3]\n"
                           "[sample]\nmethod = 'lhs'\nn = 6\n[sample.dists.'spring.stiffness']\ndist = 'uniform'\n"
                           "lo = 0.5\nhi = 1.5\n[mc]\ncolumns = ['max_abs_body_theta']\n")
    assert rc == 0
    st = pd.read_csv(out / "mc_statistics.csv")
    assert list(st["preload_angle"]) == [2.0, 2.3] and list(st["count"]) == [6, 6]
    s = load(out).summary
    for cell, row in st.set_index("preload_angle").iterrows():
        members = s.loc[s["preload_angle"] == cell, "max_abs_body_theta"]
        assert row["mean"] == pytest.approx(members.mean(), rel=1e-12)
    conv = pd.read_csv(out / "mc_convergence.csv")
    assert set(conv["preload_angle"]) == {2.0, 2.3} and conv["n"].max() == 6
    ranks = pd.read_csv(out / "rank_correlations.csv")
    assert set(ranks["preload_angle"]) == {2.0, 2.3}
    assert not (out / "mc_distributions.png").exists()        # a pooled plot would mix the cells
    from tisolar import Study
    from tisolar.arguments import ArgumentError
    with pytest.raises(ArgumentError, match="crossed with a grid \\(preload_angle\\): no pooled distributions"):
        Study.load(out).plot_distributions(out / "pooled.png")


def test_a_precision_target_stops_the_sample_where_the_interval_is_narrow_enough(tmp_path, capsys):
    """[mc] target: the sample is a budget, run shard by shard until the mean's interval is
    within 1 % of it; the result holds the shards run, and a full run's first rows say that the
    rule was met there and not one shard earlier."""
    from tisolar.study.statistics import mean_interval
    body = ("name = 'target'\nbase = 'IJ-M'\nt_end = 0.2\nchunk_size = 4\nseed = 3\n"
            "[sample]\nmethod = 'mc'\nn = 40\nnoise_replicates = 0\n"
            "[sample.dists.preload_angle]\ndist = 'uniform'\nlo = 2.0\nhi = 2.4\n"
            "[mc]\ncolumns = ['max_abs_body_theta']\n")
    study = tmp_path / "s.toml"
    study.write_text(body)
    full = tmp_path / "full"
    assert main(["ensemble", str(study), "--out", str(full), "--quiet"]) == 0
    y = load(full).summary["max_abs_body_theta"].to_numpy()

    def met(n):
        m, lo, hi = mean_interval(y[:n])
        return (hi - lo) / 2 / abs(m) <= 0.01
    first = next(n for n in range(4, 41, 4) if met(n))
    assert first < 40, "pick a looser target: the rule must stop before the budget"
    study.write_text(body + "[mc.target]\ncolumn = 'max_abs_body_theta'\nrel_half_width = 0.01\n")
    out = tmp_path / "stopped"
    capsys.readouterr()
    assert main(["ensemble", str(study), "--out", str(out), "--quiet"]) == 0
    assert f"{first} instances of 40 planned" in capsys.readouterr().out
    res = load(out)
    pd.testing.assert_frame_equal(res.summary, load(full).summary.iloc[:first], check_dtype=False)
    hist = res.reductions["mc_target"]
    assert list(hist["n"])[:len(range(4, first + 1, 4))] == list(range(4, first + 1, 4))
    assert hist["met"].iloc[-1] and not hist.loc[hist["n"] < first, "met"].any()
    # the same with a resume of the stopped folder: the same result
    assert main(["ensemble", str(study), "--out", str(out), "--quiet", "--resume"]) == 0
    pd.testing.assert_frame_equal(load(out).summary, res.summary)
    # a Latin hypercube's first rows are no sample: refused before anything runs
    study.write_text(body.replace("method = 'mc'", "method = 'lhs'")
                     + "[mc.target]\ncolumn = 'max_abs_body_theta'\nrel_half_width = 0.01\n")
    assert main(["ensemble", str(study), "--out", str(tmp_path / "lhs"), "--quiet"]) == 2
    assert "a prefix of a Latin hypercube is not one" in capsys.readouterr().err


def _theta_rms(series):
    return float(np.sqrt(np.mean(series["body_theta"] ** 2)))


def test_a_users_metric_is_computed_in_the_shard_with_its_unit(tmp_path):
    """A metric of the user's runs inside each shard on the instance's series (none kept) and
    lands in the summary with its unit; one that raises gives NaN there and a warning; a name
    the summary has is refused; a changed function is another study."""
    from tisolar import EnsembleStudy, run_ensemble
    from tisolar.study.spec import Metric, StudyError, StudyWarning

    def picky(series):
        if series["body_theta"].abs().max() > 0.0 and len(series) and series.attrs.get("never"):
            return 0.0
        raise RuntimeError("no luck")
    table = pd.DataFrame({"preload_angle": [2.0, 2.2, 2.4]})
    study = EnsembleStudy(params=table, base="IJ-M", t_end=0.2, chunk_size=2, timeseries_columns=["body_theta"],
                          metrics={"theta_rms": Metric(_theta_rms, "rad", "RMS of the body rotation"),
                                   "picky": picky})
    out = tmp_path / "m"
    with pytest.warns(StudyWarning, match="metric 'picky' gave no value for 2 instance"):
        res = run_ensemble(study, out_dir=out, progress=False)
    ts = res.timeseries[res.timeseries["variable"] == "body_theta"]
    want = ts.groupby("instance")["value"].apply(lambda v: np.sqrt(np.mean(v ** 2)))
    np.testing.assert_allclose(res.summary["theta_rms"], want.to_numpy(), rtol=1e-12)
    assert res.summary["picky"].isna().all()
    assert read_parquet_units(out / "summary.parquet")["theta_rms"] == "rad"
    with pytest.raises(StudyError, match="the summary has columns of these names"):
        run_ensemble(EnsembleStudy(params=table, base="IJ-M", t_end=0.2, metrics={"settled": _theta_rms}),
                     progress=False)
    other = EnsembleStudy(params=table, base="IJ-M", t_end=0.2, chunk_size=2, timeseries_columns=["body_theta"],
                          metrics={"theta_rms": Metric(lambda d: 0.0, "rad"), "picky": picky})
    assert other.fingerprint() != study.fingerprint()


def test_a_study_file_names_its_metric_by_module(tmp_path):
    (tmp_path / "my_metrics.py").write_text(
        "import numpy as np\n\ndef peak_tip(series):\n    return float(series['tip_y_rel'].abs().max())\n")
    study = tmp_path / "s.toml"
    study.write_text("name = 'own'\nbase = 'IJ-M'\nt_end = 0.2\n[grid]\npreload_angle = [2.0, 2.2]\n"
                     "[outputs.metrics.peak_tip]\nfunction = 'my_metrics:peak_tip'\nunit = 'm'\n"
                     "[mc]\ncolumns = ['peak_tip']\n")
    out = tmp_path / "out"
    assert main(["ensemble", str(study), "--out", str(out), "--quiet"]) == 0
    s = load(out).summary
    assert (s["peak_tip"] > 0).all() and read_parquet_units(out / "summary.parquet")["peak_tip"] == "m"
    # the built-in running max sees every step, the user's metric the output frames: never above it
    assert (s["peak_tip"] <= s["max_abs_tip_y_rel"] * (1 + 1e-12)).all()
    assert "peak_tip" in set(pd.read_csv(out / "mc_statistics.csv")["metric"])
    study.write_text(study.read_text().replace("my_metrics:peak_tip", "my_metrics:nothing"))
    from tisolar.studyfile import StudyFileError
    with pytest.raises(StudyFileError, match=r"\[outputs.metrics.peak_tip\]: cannot import"):
        load_study(study)


def test_the_study_object_gives_the_study_files_tables(tmp_path):
    """tisolar.Study: from a study file, run, and every analysis a method returning the table
    the CLI writes; Study.load rebuilds it from the folder alone (its recorded study file, the
    --quick variant found by the fingerprint)."""
    from tisolar import Study
    out = tmp_path / "s"
    study = Study.from_file(ROOT / "studies" / "sensitivity_clearance.toml", quick=True).run(out, progress=False)
    sob = study.sobol("max_abs_contact_force")
    written = pd.read_csv(out / "sobol_indices.csv")
    written = written[written["output"] == "max_abs_contact_force"].reset_index(drop=True)
    np.testing.assert_allclose(sob["ST"], written["ST"], rtol=1e-12)
    st = study.statistics()
    pd.testing.assert_frame_equal(st, pd.read_csv(out / "mc_statistics.csv"), check_dtype=False, rtol=1e-9)
    back = Study.load(out)
    np.testing.assert_allclose(back.sobol("max_abs_contact_force")["ST"], sob["ST"], rtol=0, atol=0)
    assert len(back.summary) == 20                     # the design's rows, the replicates left out
    from tisolar.arguments import ArgumentError
    with pytest.raises(ArgumentError, match="not a Morris design"):
        back.morris("max_abs_contact_force")
    # the files and plots: the study file's tables again from the loaded folder, one plot each
    again = back.write(tmp_path / "again")
    assert {p.name for p in again} >= {"sobol_indices.csv", "sobol_max_abs_contact_force.png"}
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "again" / "sobol_indices.csv"),
                                  pd.read_csv(out / "sobol_indices.csv"))
    plots = [back.plot_sensitivity("max_abs_contact_force", tmp_path / "sobol.png", method="sobol"),
             back.plot_scatter("max_abs_contact_force", tmp_path / "scatter.png"),
             back.plot_distributions(tmp_path / "dist.png", columns=["max_abs_contact_force"]),
             back.plot_convergence(tmp_path / "conv.png", columns=["max_abs_contact_force"])]
    for png in plots:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert back.plot_distributions(tmp_path / "mc.png").is_file()       # the study's [mc] columns
    with pytest.raises(ArgumentError, match="not_a_column not in the summary"):
        back.plot_convergence(tmp_path / "x.png", columns=["not_a_column"])
    with pytest.raises(ArgumentError, match="one of first_order, sobol, morris"):
        back.plot_sensitivity("max_abs_contact_force", tmp_path / "x.png", method="pce")
    from tisolar.study.spec import StudyError
    with pytest.raises(StudyError, match="has not run"):
        Study.from_file(ROOT / "studies" / "sensitivity_clearance.toml", quick=True).write(tmp_path / "never")


def test_time_wise_bands_are_accumulated_shard_by_shard(run_study):
    """[outputs] bands: mean and std over the members at every kept time equal those of all the
    members' series (kept here only to check), the quantiles within 2 % in rank, whatever the
    chunking; the band plot is drawn and loads back with the result."""
    text = ("name = 'bands'\nbase = 'IJ-M'\nt_end = 0.4\nchunk_size = 3\n[grid]\n"
            "preload_angle = [2.0, 2.05, 2.1, 2.15, 2.2, 2.25, 2.3, 2.35]\n"
            "[outputs]\nbands = ['body_theta', 'tip_y_rel']\ntimeseries = ['body_theta', 'tip_y_rel']\n"
            "timeseries_dt = 0.1\n")
    rc, out, _ = run_study(text)
    assert rc == 0 and (out / "timeseries_bands.png").is_file()
    res = load(out)
    b, ts = res.bands, res.timeseries
    assert set(b["channel"]) == {"body_theta", "tip_y_rel"} and (b["n"] == 8).all()
    for c in ("body_theta", "tip_y_rel"):
        kept = ts[ts["variable"] == c]
        k = kept.groupby("instance").cumcount()
        exact = kept.assign(k=k).groupby("k")["value"]
        bc = b[b["channel"] == c].reset_index(drop=True)
        np.testing.assert_allclose(bc["mean"], exact.mean().to_numpy(), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(bc["std"], exact.std().to_numpy(), rtol=1e-9, atol=1e-15)
        np.testing.assert_array_equal(bc["max"], exact.max().to_numpy())
        for q in (0.05, 0.5, 0.95):
            col = f"q{round(q * 100):02d}"
            for (_, v), est in zip(exact, bc[col]):
                lo, hi = np.quantile(v, max(q - 0.02 - 1 / len(v), 0)), np.quantile(v, min(q + 0.02 + 1 / len(v), 1))
                assert lo - 1e-15 <= est <= hi + 1e-15, (c, col)
    # the same members in one shard: the same moments
    rc, out1, _ = run_study(text.replace("chunk_size = 3", "chunk_size = 8"), name="one")
    np.testing.assert_allclose(load(out1).bands["mean"], b["mean"], rtol=1e-12, atol=1e-15)
