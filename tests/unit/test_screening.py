"""Morris screening (tisolar.study.screening on SALib): on functions whose elementary effects are
known, μ* and σ are the closed forms; the design maps the trajectories onto each input's own
distribution; a failed run drops its trajectory; a study file runs it end to end."""
import numpy as np
import pandas as pd
import pytest

pytest.importorskip("SALib")

from tisolar.arguments import ArgumentError  # noqa: E402
from tisolar.study.sampling import Normal, Uniform  # noqa: E402
from tisolar.study.screening import morris_design  # noqa: E402

D = {"a": Uniform(0.0, 1.0), "b": Uniform(0.0, 1.0), "c": Uniform(0.0, 1.0), "dummy": Uniform(0.0, 1.0)}


def test_known_elementary_effects():
    design = morris_design(D, trajectories=20, seed=3, levels=4)
    t = design.table
    assert len(t) == 20 * 5
    # y = 3a + b·c: an input's effect per unit of the trajectories' grid is its slope times
    # dx/du = (hi − lo)(p − 1)/p = 0.75; a is linear (σ = 0), the dummy does nothing
    y = 3 * t["a"] + t["b"] * t["c"]
    tab = design.analyze(y.to_numpy(), n_boot=200).set_index("input")
    assert tab.loc["a", "mu_star"] == pytest.approx(3 * 0.75, rel=1e-12)
    assert tab.loc["a", "sigma"] == pytest.approx(0.0, abs=1e-12)
    assert tab.loc["dummy", "mu_star"] == 0.0 and tab.loc["dummy", "sigma"] == 0.0
    assert tab.loc["b", "sigma"] > 0 and tab.loc["c", "sigma"] > 0      # the interaction
    assert (tab["mu_star_low"] <= tab["mu_star"]).all() and (tab["mu_star"] <= tab["mu_star_high"]).all()
    assert (tab["trajectories"] == 20).all()


def test_the_grid_lands_on_each_inputs_own_strata():
    design = morris_design({"n": Normal(5.0, 2.0), "u": Uniform(10.0, 20.0)}, trajectories=10, seed=1, levels=4)
    from scipy.stats import norm
    centres = norm.ppf((np.arange(4) + 0.5) / 4, loc=5.0, scale=2.0)
    assert np.all(np.isfinite(design.table["n"]))
    assert set(np.round(design.table["n"], 12)) <= set(np.round(centres, 12))
    assert set(np.round(design.table["u"], 12)) <= {11.25, 13.75, 16.25, 18.75}


def test_a_failed_run_drops_its_trajectory_and_bad_arguments_are_named():
    design = morris_design(D, trajectories=6, seed=2)
    y = design.table["a"].to_numpy().copy()
    y[7] = np.nan                                     # trajectory 1 of 6 (5 runs each)
    assert (design.analyze(y, n_boot=50)["trajectories"] == 5).all()
    with pytest.raises(ArgumentError, match="outputs for a design of 30 runs"):
        design.analyze(y[:-1])
    with pytest.raises(ArgumentError, match="levels = 3"):
        morris_design(D, trajectories=4, seed=0, levels=3)
    with pytest.raises(ArgumentError, match="trajectories"):
        morris_design(D, trajectories=1, seed=0)


def test_a_study_file_screening_end_to_end(run_study):
    from tisolar import load
    rc, out, _ = run_study("name = 'screen'\nbase = 'IJ-M'\nt_end = 0.2\nchunk_size = 32\n"
                           "[sensitivity]\nmethod = 'morris'\nn = 6\nnoise_replicates = 0\n"
                           "outputs = ['max_abs_body_theta']\n"
                           "[sensitivity.dists.preload_angle]\ndist = 'uniform'\nlo = 2.0\nhi = 2.4\n"
                           "[sensitivity.dists.'spring.stiffness']\ndist = 'uniform'\nlo = 0.5\nhi = 1.5\n"
                           "[sensitivity.dists.'body.mass']\ndist = 'normal'\nmean = 1000.0\nstd = 1.0\n")
    assert rc == 0
    tab = pd.read_csv(out / "morris_indices.csv").set_index("input")
    assert len(load(out).summary) == 6 * 4 and (tab["trajectories"] == 6).all()
    # the preload moves the attitude far more than a 0.1 % body mass tolerance
    assert tab.loc["preload_angle", "mu_star"] > 10 * tab.loc["body.mass", "mu_star"]
    assert (out / "morris_max_abs_body_theta.png").is_file()
