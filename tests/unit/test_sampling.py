"""Correlated and discrete inputs (tisolar.study.sampling): a Gaussian copula imposed by Iman and
Conover's reordering reproduces the declared rank correlations and keeps every marginal exactly
(a Latin hypercube stays one); a discrete law gives its values with their weights; bad
declarations are named before anything runs."""
import numpy as np
import pandas as pd
import pytest
from scipy import stats

from tisolar.study.sampling import (Discrete, LogNormal, Normal, Uniform, copula_from_dict, distribution_from_dict,
                              sample)

DISTS = {"c": Uniform(1e-4, 4e-4), "mu": Uniform(0.1, 0.2), "k": LogNormal(7.39e10, 0.1), "t": Normal(5.0, 1.0)}


@pytest.mark.parametrize("method", ["lhs", "mc", "sobol"])
def test_a_copula_reproduces_the_declared_rank_correlations(method):
    cop = copula_from_dict({"kind": "gaussian", "pairs": [["c", "mu", 0.6], ["mu", "k", -0.4]]}, list(DISTS))
    n = 2048
    independent = sample(method, DISTS, n, seed=5)
    t = sample(method, DISTS, n, seed=5, copula=cop)
    rho = stats.spearmanr(t[list(DISTS)]).statistic
    names = list(DISTS)
    want = {("c", "mu"): 0.6, ("mu", "k"): -0.4, ("c", "k"): 0.0, ("c", "t"): 0.0, ("mu", "t"): 0.0, ("k", "t"): 0.0}
    for (a, b), r in want.items():
        got = rho[names.index(a), names.index(b)]
        if r is None:
            continue
        # the copula's own pairs have their chance correlation removed; a pair with an input
        # outside it is a random pairing: Spearman's ρ then has a standard deviation 1/√n
        tol = 0.03 if r else 4 / np.sqrt(n)
        assert got == pytest.approx(r, abs=tol), (a, b, got)
    # every input keeps exactly the values the design drew: the marginals (and an LHS's strata)
    for k in DISTS:
        np.testing.assert_array_equal(np.sort(t[k].to_numpy()), np.sort(independent[k].to_numpy()))
    pd.testing.assert_frame_equal(sample(method, DISTS, n, seed=5, copula=cop), t)        # seeded


def test_a_student_copula_keeps_kendalls_tau_and_joins_the_extremes():
    """Kendall's τ of an elliptical copula is (2/π) asin r whatever its kind: both give the
    declared τ; each puts the two inputs' top 2 % together as often as its law says (within 3
    Poisson standard deviations), and the Student's (ν = 3) law 1.5 times as often as the
    Gaussian's of the same τ: tail dependence."""
    d = {"a": Uniform(0.0, 1.0), "b": Uniform(0.0, 1.0)}
    n = 8192
    got = {}
    for kind in ("gaussian", "student"):
        spec = {"kind": kind, "measure": "kendall", "pairs": [["a", "b", 0.5]], **({"dof": 3} if kind == "student" else {})}
        t = sample("mc", d, n, seed=7, copula=copula_from_dict(spec, list(d)))
        assert stats.kendalltau(t["a"], t["b"]).statistic == pytest.approx(0.5, abs=0.02), kind
        got[kind] = int(((t["a"] > 0.98) & (t["b"] > 0.98)).sum())
    # P(U > 0.98, V > 0.98) under each law (r = sin(π/4)); the counts are Poisson about n·P
    from scipy.stats import multivariate_normal, multivariate_t, norm, t
    r = np.sin(np.pi / 4)
    qn, qt = norm.ppf(0.98), t.ppf(0.98, 3)
    want = {"gaussian": n * (1 - 2 * 0.98 + multivariate_normal(cov=[[1, r], [r, 1]]).cdf([qn, qn])),
            "student": n * (1 - 2 * 0.98 + multivariate_t(shape=[[1, r], [r, 1]], df=3).cdf([qt, qt]))}
    assert want["student"] > 1.4 * want["gaussian"]          # the law's tail dependence (78.7 against 52.5)
    for kind in got:
        assert abs(got[kind] - want[kind]) < 3 * np.sqrt(want[kind]), (kind, got[kind], want[kind])


def test_a_lhs_with_a_copula_is_still_a_latin_hypercube():
    cop = copula_from_dict({"pairs": [["c", "mu", 0.8]]}, list(DISTS))
    n = 64
    t = sample("lhs", DISTS, n, seed=1, copula=cop)
    for k in ("c", "mu"):
        u = (t[k].to_numpy() - DISTS[k].lo) / (DISTS[k].hi - DISTS[k].lo)
        assert sorted(np.floor(u * n).astype(int)) == list(range(n))      # one draw per stratum


def test_a_discrete_law_gives_its_values_with_their_weights():
    d = distribution_from_dict("lot", {"dist": "discrete", "values": [3.0, 1.0, 2.0], "weights": [1, 2, 1]})
    assert isinstance(d, Discrete) and d.values == (1.0, 2.0, 3.0) and d.weights == (2.0, 1.0, 1.0)
    x = sample("mc", {"lot": d}, 40000, seed=2)["lot"]
    freq = x.value_counts(normalize=True).sort_index()
    np.testing.assert_allclose(freq.to_numpy(), [0.5, 0.25, 0.25], atol=0.01)
    np.testing.assert_array_equal(d.ppf([0.0, 0.5, 0.5001, 0.75, 1.0]), [1.0, 1.0, 2.0, 2.0, 3.0])


@pytest.mark.parametrize("spec,match", [
    ({"pairs": [["c", "mu", 1.0]]}, "-1 < ρ < 1"),
    ({"pairs": [["c", "x", 0.5]]}, "'x' is not a sampled input"),
    ({"pairs": [["c", "c", 0.5]]}, "two different inputs"),
    ({"pairs": [["c", "mu", 0.5], ["mu", "c", 0.4]]}, "given twice"),
    ({"pairs": [["c", "mu", 0.9], ["mu", "k", 0.9], ["c", "k", -0.9]]}, "not positive definite"),
    ({"kind": "clayton", "pairs": [["c", "mu", 0.5]]}, "kind = 'clayton'"),
    ({"kind": "student", "dof": 4, "measure": "spearman", "pairs": [["c", "mu", 0.5]]}, "takes Kendall"),
    ({"kind": "student", "pairs": [["c", "mu", 0.5]]}, "needs dof"),
    ({"kind": "gaussian", "dof": 4, "pairs": [["c", "mu", 0.5]]}, "dof is for kind = 'student'"),
    ({"measure": "pearson", "pairs": [["c", "mu", 0.5]]}, "measure = 'pearson'"),
    ({"pairs": "c,mu"}, "a list of"),
    ({"pairs": [["c", "mu", "0.5"]]}, "is invalid"),
    ({"pairs": [["c", "mu", 0.5]], "rho": 1}, "unknown keys"),
])
def test_bad_copulas_are_named(spec, match):
    with pytest.raises(ValueError, match=match):
        copula_from_dict(spec, list(DISTS))


@pytest.mark.parametrize("spec,match", [
    ({"dist": "discrete"}, "values"),
    ({"dist": "discrete", "values": [1.0, 1.0]}, "repeat"),
    ({"dist": "discrete", "values": [1.0, 2.0], "weights": [1.0]}, "weights"),
    ({"dist": "discrete", "values": [1.0, 2.0], "weights": [0.0, 0.0]}, "weights"),
])
def test_bad_discrete_laws_are_named(spec, match):
    with pytest.raises(ValueError, match=match):
        distribution_from_dict("lot", spec)


def test_a_study_file_with_correlated_and_discrete_inputs(tmp_path):
    from tisolar.studyfile import StudyFileError, load_study
    f = tmp_path / "s.toml"
    body = ("base = 'CJ-M'\nt_end = 0.2\n[sample]\nmethod = 'lhs'\nn = 400\nnoise_replicates = 0\n"
            "[sample.dists.clearance]\ndist = 'uniform'\nlo = 1e-4\nhi = 4e-4\n"
            "[sample.dists.friction_coefficient]\ndist = 'uniform'\nlo = 0.1\nhi = 0.2\n"
            "[sample.dists.'wear.bin_count']\ndist = 'discrete'\nvalues = [180, 360]\nweights = [1, 3]\n")
    f.write_text(body + "[sample.copula]\nkind = 'gaussian'\npairs = [['clearance', 'friction_coefficient', 0.5]]\n")
    t = load_study(f).study.params
    assert stats.spearmanr(t["clearance"], t["friction_coefficient"]).statistic == pytest.approx(0.5, abs=0.05)
    assert set(t["wear.bin_count"]) == {180.0, 360.0}
    f.write_text(body + "[sample.copula]\npairs = [['clearance', 'nope', 0.5]]\n")
    with pytest.raises(StudyFileError, match=r"\[sample.copula\]: .*'nope' is not a sampled input"):
        load_study(f)
    f.write_text(body + "[sample.copula]\npairs = [['clearance', 'friction_coefficient', 0.5]]\n"
                 "[mc]\ncolumns = ['max_abs_contact_force']\n[surrogate]\n")
    with pytest.raises(StudyFileError, match="assume independent inputs"):
        load_study(f)
