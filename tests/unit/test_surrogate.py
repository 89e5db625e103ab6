"""The polynomial-chaos surrogate (tisolar.study.surrogate, OpenTURNS): Sobol indices from its
coefficients equal the closed forms of functions the chaos can represent, across the marginals
tisolar maps (uniform, normal, lognormal, a scipy law); noise goes to 1 − Q2, not into the
indices; the intervals cover at about their level; bad arguments are named."""
import numpy as np
import pandas as pd
import pytest

pytest.importorskip("openturns")

from tisolar.arguments import ArgumentError  # noqa: E402
from tisolar.study.sampling import LogNormal, Normal, ScipyDistribution, Uniform, latin_hypercube  # noqa: E402
from tisolar.study.surrogate import chaos_indices  # noqa: E402

DISTS = {"a": Uniform(-1.0, 1.0), "b": Uniform(-1.0, 1.0), "c": Uniform(-1.0, 1.0)}


def _g(t):
    # V = 1/3 + 4/3 + 1/9 = 16/9: S_a = 3/16, S_b = 12/16, S_c = 0, S_ac = 1/16
    return t["a"] + 2 * t["b"] + t["a"] * t["c"]


def test_indices_equal_the_closed_form_of_a_polynomial():
    t = latin_hypercube(DISTS, 200, seed=1)
    t["y"] = _g(t)
    r = chaos_indices(t, list(DISTS), "y", DISTS, degrees=(2, 3), n_boot=20)
    ix = r.indices.set_index("input")
    np.testing.assert_allclose(ix["S1"], [3 / 16, 12 / 16, 0.0], atol=1e-8)
    np.testing.assert_allclose(ix["ST"], [4 / 16, 12 / 16, 1 / 16], atol=1e-8)
    pairs = r.pairs.set_index(["input_a", "input_b"])["S2"]
    assert pairs[("a", "c")] == pytest.approx(1 / 16, abs=1e-8) and abs(pairs[("a", "b")]) < 1e-8
    assert r.q2 > 0.999999 and r.degree in (2, 3) and r.rows == 200
    assert set(r.validation["degree"]) == {2, 3} and r.validation["chosen"].sum() == 1


def test_each_marginal_gets_its_own_orthonormal_polynomials():
    # a linear function is exact in any basis; its variance from the coefficients is right only
    # if each input's polynomials are orthonormal for that input's own law
    d = {"u": Uniform(0.0, 2.0), "n": Normal(5.0, 0.5), "l": LogNormal(2.0, 0.3),
         "g": ScipyDistribution("gamma", (("a", 3.0),))}
    t = latin_hypercube(d, 300, seed=2)
    t["y"] = (t["u"] - 1.0) + 2 * (t["n"] - 5.0) + 3 * t["l"] + 0.1 * t["g"]
    var_l = 4.0 * np.exp(0.09) * (np.exp(0.09) - 1.0)
    v = np.array([1 / 3, 4 * 0.25, 9 * var_l, 0.01 * 3.0])      # gamma(a = 3): variance 3
    r = chaos_indices(t, list(d), "y", d, degrees=(1, 2), n_boot=10)
    np.testing.assert_allclose(r.indices.set_index("input").loc[list(d), "S1"], v / v.sum(), atol=1e-8)


def test_noise_goes_to_the_residual_and_the_intervals_cover():
    rng = np.random.default_rng(3)
    hits, q2 = 0, []
    reps = 12
    for k in range(reps):
        t = latin_hypercube(DISTS, 128, seed=10 + k)
        t["y"] = _g(t) + rng.normal(0.0, np.sqrt(16 / 9 * 0.25), len(t))     # noise: 20 % of the variance
        r = chaos_indices(t, list(DISTS), "y", DISTS, degrees=(2,), n_boot=40, seed=k)
        row = r.indices.set_index("input").loc["b"]
        hits += row["ST_low"] <= 0.75 <= row["ST_high"]
        q2.append(r.q2)
    assert 0.70 < np.mean(q2) < 0.86              # 1 − 0.2 = 0.8, less the cross-validation's own cost
    assert hits >= 9, f"the 95 % interval of S_Tb covered {hits} of {reps}"


def test_bad_arguments_are_named():
    t = latin_hypercube(DISTS, 40, seed=1)
    t["y"] = _g(t)
    with pytest.raises(ArgumentError, match="level"):
        chaos_indices(t, list(DISTS), "y", DISTS, level=1.0)
    with pytest.raises(ArgumentError, match="folds"):
        chaos_indices(t, list(DISTS), "y", DISTS, folds=1)
    with pytest.raises(ArgumentError, match="no distribution for the inputs"):
        chaos_indices(t, ["a", "b"], "y", {"a": DISTS["a"]})
    with pytest.raises(ArgumentError, match="too few"):
        chaos_indices(t.iloc[:10], list(DISTS), "y", DISTS)
    with pytest.raises(ArgumentError, match="constant"):
        chaos_indices(t.assign(y=1.0), list(DISTS), "y", DISTS)
    with pytest.raises(ArgumentError, match="output"):
        chaos_indices(t, list(DISTS), "nope", DISTS)


def test_a_study_file_surrogate_end_to_end(run_study):
    from tisolar import load
    rc, out, _ = run_study("name = 'chaos'\nbase = 'IJ-M'\nt_end = 0.2\nchunk_size = 32\nseed = 4\n"
                           "[sample]\nmethod = 'lhs'\nn = 32\nnoise_replicates = 0\n"
                           "[sample.dists.preload_angle]\ndist = 'uniform'\nlo = 2.0\nhi = 2.4\n"
                           "[sample.dists.'spring.stiffness']\ndist = 'uniform'\nlo = 0.5\nhi = 1.5\n"
                           "[mc]\ncolumns = ['max_abs_body_theta']\n"
                           "[surrogate]\ndegrees = [1, 2, 3]\nn_boot = 10\nfolds = 4\n")
    assert rc == 0
    ix = pd.read_csv(out / "chaos_indices.csv")
    assert set(ix["input"]) == {"preload_angle", "spring.stiffness"} and (ix["Q2"] > 0.9).all()
    assert (out / "chaos_max_abs_body_theta.png").is_file() and (out / "chaos_pairs.csv").is_file()
    load(out)                                   # every written table is in the manifest


def test_kriging_gives_the_indices_of_an_output_a_chaos_cannot_follow():
    """An output that oscillates in one input (sin 3πa): a degree-≤4 chaos misses part of it,
    the Gaussian process follows it; its indices match the closed form within their intervals."""
    from tisolar.study.surrogate import kriging_indices
    d = {"a": Uniform(0.0, 1.0), "b": Uniform(0.0, 1.0)}
    t = latin_hypercube(d, 120, seed=4)
    t["y"] = np.sin(3 * np.pi * t["a"]) + 0.3 * t["b"]
    # V(sin 3πa) = 1/2 − (2/(3π))², V(0.3 b) = 0.09/12; additive: S1 = ST
    va, vb = 0.5 - (2 / (3 * np.pi)) ** 2, 0.09 / 12
    want = np.array([va, vb]) / (va + vb)
    gp = kriging_indices(t, ["a", "b"], "y", d, folds=5, n_boot=8, base_rows=1024)
    pce = chaos_indices(t, ["a", "b"], "y", d, degrees=(2, 3, 4), folds=5, n_boot=5)
    assert gp.q2 > 0.999 and gp.q2 > pce.q2
    ix = gp.indices.set_index("input")
    for k, w in zip("ab", want):
        assert ix.loc[k, "ST_low"] <= w <= ix.loc[k, "ST_high"], (k, w, ix.loc[k].to_dict())
        assert ix.loc[k, "S1"] == pytest.approx(w, abs=0.03)
