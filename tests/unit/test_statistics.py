"""Statistics and sensitivity estimators against closed forms: Sobol indices of the Ishigami
function, interval coverage on known distributions, samplers' stratification and
discrepancy, seeds independent of chunking."""
import math

import numpy as np
import pandas as pd
import pytest

from tisolar.study.sampling import Uniform
from tisolar.study.sensitivity import first_order_given_data, rank_correlations, saltelli_design, sobol_indices
from tisolar.study.statistics import (convergence_counts, convergence_table, mean_interval, quantile_interval,
                                wilson_interval)


def ishigami(x1, x2, x3, a=7.0, b=0.1):
    return np.sin(x1) + a * np.sin(x2) ** 2 + b * x3 ** 4 * np.sin(x1)


def ishigami_indices(a=7.0, b=0.1):
    """Closed forms (Ishigami & Homma 1990; Sobol & Levitan 1999)."""
    v1 = 0.5 * (1 + b * math.pi ** 4 / 5) ** 2
    v2 = a ** 2 / 8
    v13 = b ** 2 * math.pi ** 8 * (1 / 18 - 1 / 50)
    v = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v


def test_sobol_indices_of_the_ishigami_function():
    dists = {f"x{k}": Uniform(-math.pi, math.pi) for k in (1, 2, 3)}
    design = saltelli_design(dists, 2 ** 13, seed=4)
    t = design.table
    y = ishigami(t["x1"], t["x2"], t["x3"])
    res = sobol_indices(design, y, n_boot=300, seed=1)
    s1, st = ishigami_indices()
    # S1 = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424, 0.2437
    assert np.allclose(res["S1"], s1, atol=0.02) and np.allclose(res["ST"], st, atol=0.02)
    for k in range(3):
        assert res["S1_low"][k] - 0.005 <= s1[k] <= res["S1_high"][k] + 0.005
        assert res["ST_low"][k] - 0.005 <= st[k] <= res["ST_high"][k] + 0.005
    assert (res["S1_high"] - res["S1_low"] < 0.1).all()
    assert len(t) == 2 ** 13 * 5 and set(t["_block"]) == {"A", "B", "AB:x1", "AB:x2", "AB:x3"}


def _ishigami_sample(n, seed):
    from scipy.stats import qmc
    u = qmc.LatinHypercube(d=3, seed=seed).random(n) * 2 * math.pi - math.pi
    t = pd.DataFrame(u, columns=["x1", "x2", "x3"])
    t["y"] = ishigami(t["x1"], t["x2"], t["x3"])
    return t


def test_first_order_indices_from_given_data_on_the_ishigami_function():
    s1, _ = ishigami_indices()
    for seed in range(3):
        res = first_order_given_data(_ishigami_sample(4096, seed), ["x1", "x2", "x3"], "y", n_boot=200,
                                     seed=seed)
        assert np.allclose(res["S1"], s1, atol=0.015), res
        assert ((res["S1_low"] <= s1) & (s1 <= res["S1_high"])).all(), res
        assert (res["S1_high"] - res["S1_low"] < 0.06).all()
    # coverage of the 95 % intervals at a study's size (n = 512): 30 intervals, ~28 expected
    hits = 0
    for seed in range(10):
        res = first_order_given_data(_ishigami_sample(512, 100 + seed), ["x1", "x2", "x3"], "y", n_boot=200,
                                     seed=seed)
        hits += int(((res["S1_low"] <= s1) & (s1 <= res["S1_high"])).sum())
    assert hits >= 25
    # an input without effect, and NaN rows dropped
    t = _ishigami_sample(1024, 7)
    t.loc[[5, 9], "y"] = np.nan
    res = first_order_given_data(t, ["x3"], "y", n_boot=100).iloc[0]
    assert res["rows"] == 1022 and abs(res["S1"]) < 0.03


def test_first_order_indices_refuse_a_grid_and_a_tiny_sample():
    t = pd.DataFrame({"a": np.repeat([1.0, 2.0, 3.0, 4.0], 64), "y": np.arange(256.0)})
    with pytest.raises(ValueError, match="grid"):
        first_order_given_data(t, ["a"], "y")
    with pytest.raises(ValueError, match="too few"):
        first_order_given_data(t.head(20).assign(a=np.arange(20.0)), ["a"], "y")


def test_sobol_indices_drop_failed_rows():
    dists = {"a": Uniform(0, 1), "b": Uniform(0, 1)}
    design = saltelli_design(dists, 256, seed=0)
    y = (2 * design.table["a"] + design.table["b"]).to_numpy().copy()
    y[[3, 700]] = np.nan
    res = sobol_indices(design, y, n_boot=50)
    assert res["rows"].iloc[0] == 254
    assert res["ST"].iloc[0] == pytest.approx(0.8, abs=0.05)      # 4/(4+1) for a linear model


def test_rank_measures():
    rng = np.random.default_rng(2)
    t = pd.DataFrame({"a": rng.random(500), "b": rng.random(500), "c": rng.random(500)})
    t["y"] = np.exp(3 * t["a"]) - t["b"] + 0.01 * rng.standard_normal(500)
    r = rank_correlations(t, ["a", "b", "c"], "y").set_index("input")
    assert r.loc["a", "spearman"] > 0.8 and r.loc["b", "spearman"] < -0.1 and abs(r.loc["c", "spearman"]) < 0.15
    assert r.loc["a", "prcc"] > 0.95 and r.loc["b", "prcc"] < -0.7 and abs(r.loc["c", "prcc"]) < 0.15


def test_interval_coverage_on_known_distributions():
    rng = np.random.default_rng(7)
    trials, n = 2000, 5
    hit_t = hit_z = hit_q = 0
    for _ in range(trials):
        x = rng.normal(1.0, 2.0, n)
        m, lo, hi = mean_interval(x)
        hit_t += lo <= 1.0 <= hi
        half_z = 1.96 * x.std(ddof=1) / math.sqrt(n)
        hit_z += abs(x.mean() - 1.0) <= half_z
        y = rng.exponential(1.0, 40)
        _, qlo, qhi = quantile_interval(y, 0.5)
        hit_q += qlo <= math.log(2) <= qhi
    # Student-t holds its 95 % at n = 5; the fixed z = 1.96 covers only ~88 %
    assert 0.93 < hit_t / trials < 0.97
    assert hit_z / trials < 0.91
    assert hit_q / trials >= 0.94          # distribution-free: at least the level
    assert math.isnan(mean_interval([1.0])[1]) and math.isnan(quantile_interval([1.0, 2.0], 0.99)[2])


def test_wilson_is_guarded_at_n_zero():
    lo, hi = wilson_interval(np.array([0, 0, 3]), np.array([0, 10, 10]))
    assert np.isnan(lo[0]) and np.isnan(hi[0])
    assert lo[1] == 0 and 0.25 < hi[1] < 0.35 and lo[2] < 0.3 < hi[2]


def test_convergence_table_narrows_with_n():
    rng = np.random.default_rng(3)
    s = pd.DataFrame({"instance": np.arange(1000), "status": "finished", "w": rng.lognormal(0, 0.5, 1000)})
    s.loc[5, "status"] = "failed"
    tab = convergence_table(s, ["w"], exceed={"w": 2.0})
    assert convergence_counts(999) == [8, 16, 32, 64, 128, 256, 512, 999]
    mean = tab[tab["statistic"] == "mean"].set_index("n")
    assert list(mean.index) == convergence_counts(999)
    assert mean.loc[999, "half_width_rel"] < mean.loc[64, "half_width_rel"] < mean.loc[8, "half_width_rel"]
    assert mean.loc[999, "estimate_low"] < math.exp(0.125) < mean.loc[999, "estimate_high"]     # E = exp(σ²/2)
    assert set(tab["statistic"]) == {"mean", "q05", "q50", "q95", "p_exceed"}


def test_samplers_stratify_and_beat_plain_monte_carlo_on_discrepancy():
    from scipy.stats import qmc

    from tisolar.study.sampling import SAMPLERS, sample
    dists = {"a": Uniform(0, 1), "b": Uniform(0, 1), "c": Uniform(0, 1)}
    n = 128
    mc = sample("mc", dists, n, seed=1).to_numpy()
    for method in SAMPLERS:
        t = sample(method, dists, n, seed=1)
        pd.testing.assert_frame_equal(t, sample(method, dists, n, seed=1))     # the seed alone fixes it
        u = t.to_numpy()
        assert ((u >= 0) & (u < 1)).all()
        if method != "mc":
            # every one of n equal strata of each input holds one point (LHS) or the
            # low-discrepancy sequence's balance (Sobol, Halton: at most 2 per stratum)
            counts = np.stack([np.bincount((u[:, j] * n).astype(int), minlength=n) for j in range(3)])
            assert counts.max() <= (1 if method.startswith("lhs") else 2), method
            assert qmc.discrepancy(u) < qmc.discrepancy(mc), method
    assert qmc.discrepancy(sample("lhs-cd", dists, n, 1).to_numpy()) <= qmc.discrepancy(
        sample("lhs", dists, n, 1).to_numpy())


def test_scipy_distributions_by_name():
    from tisolar.study.sampling import distribution_from_dict
    d = distribution_from_dict("x", {"dist": "beta", "a": 2.0, "b": 5.0, "scale": 3.0})
    assert d.ppf(0.5) == pytest.approx(3.0 * 0.26444998329566, rel=1e-9)
    for spec, match in [({"dist": "betta"}, "continuous scipy.stats distribution"),
                        ({"dist": "beta", "a": 2.0}, r"missing \['b'\]"),
                        ({"dist": "beta", "a": 2.0, "b": 1.0, "c": 3.0}, r"unknown keys \['c'\]"),
                        ({"dist": "norm", "scale": -1.0}, "no finite quantiles")]:
        with pytest.raises(ValueError, match=match):
            distribution_from_dict("x", spec)


def test_a_sampled_study_reports_first_order_indices(tmp_path):
    from types import SimpleNamespace

    from tisolar.study.reductions import write_study_reductions
    rng = np.random.default_rng(3)
    s = pd.DataFrame({"a": rng.random(256), "b": rng.random(256), "status": "finished"})
    s["y"] = 3 * s["a"] ** 2 + 0.1 * s["b"]
    s["instance"] = np.arange(len(s))
    spec = SimpleNamespace(maps={}, mc={"columns": ["y"]}, sampled=["a", "b"], sensitivity={},
                           study=SimpleNamespace(attitude_threshold=1e-3, settle_by=None, t_end=1.0))
    files = write_study_reductions(spec, SimpleNamespace(summary=s, metadata={}), tmp_path)
    tab = pd.read_csv(tmp_path / "first_order_indices.csv").set_index("input")
    assert tmp_path / "first_order_y.png" in files
    # y's variance is ~99.6 % a's (a linear-quadratic main effect), b's ~0.4 %
    assert tab.loc["a", "S1_low"] > 0.9 and tab.loc["b", "S1_high"] < 0.1


def test_intervals_are_named_for_what_they_are():
    # members drawn at random get a confidence interval; members that are a fixed grid get
    # their spread and no interval (issue 25: the life maps' "t-intervals" over three fixed
    # restitution values were not confidence intervals)
    from tisolar.life.reports import life_map
    from tisolar.study.tables import SPREAD_MEMBERS, group_stats, stability_map
    s = pd.DataFrame({"x": [1, 1, 1, 2, 2, 2], "y": [0, 0, 0, 0, 0, 0], "v": [1.0, 2.0, 4.0, 3.0, 3.5, 4.0],
                      "status": "finished", "settled": [True, False, True, True, True, False],
                      "life_status": "finished", "life_wear_depth": [1.0, 2.0, 4.0, 3.0, 3.5, 4.0]})
    rnd = group_stats(s, ["x"], "v")
    fix = group_stats(s, ["x"], "v", random_members=False)
    assert np.isfinite(rnd["mean_low"]).all() and np.isnan(fix["mean_low"]).all()
    assert (fix["interval"] == SPREAD_MEMBERS).all() and list(fix["min"]) == [1.0, 3.0] and list(fix["max"]) == [4.0, 4.0]
    assert np.allclose(rnd["mean"], fix["mean"])
    sm = stability_map(s, "x", "y", random_members=False)
    assert np.isnan(sm["fraction_low"]).all() and list(sm["fraction"]) == [2 / 3, 2 / 3]
    assert np.isfinite(stability_map(s, "x", "y")["fraction_low"]).all()
    lm = life_map(s, ["x", "y"])
    assert np.isnan(lm["life_wear_depth_ci_low"]).all() and list(lm["life_wear_depth_max"]) == [4.0, 4.0]
    assert np.isfinite(life_map(s, ["x", "y"], random_members=True)["life_wear_depth_ci_low"]).all()
