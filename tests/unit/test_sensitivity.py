"""The sensitivity estimators against a well-kept library and closed forms (issue 25): our
Saltelli/Jansen indices equal SALib's on the same runs (Ishigami, Sobol's G, with and without a
large output offset), their spread does not grow with the offset, and EASI's intervals cover
at their level on strong and null inputs."""
import math

import numpy as np
import pytest

from tisolar.study.sampling import Uniform
from tisolar.study.sensitivity import first_order_given_data, saltelli_design, sobol_indices

SALib = pytest.importorskip("SALib")


def ishigami(x, a=7.0, b=0.1):
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


ISHIGAMI_S1 = np.array([0.31391, 0.44241, 0.0])
ISHIGAMI_ST = np.array([0.55758, 0.44241, 0.24367])
G_A = np.array([0.0, 1.0, 4.5, 9.0, 99.0])


def sobol_g(x):
    """Sobol's G on [0, 1]^d with a_i = G_A: S_i = V_i/V, V_i = 1/(3 (1 + a_i)²)."""
    return np.prod((np.abs(4 * x - 2) + G_A) / (1 + G_A), axis=1)


def sobol_g_indices():
    vi = 1 / (3 * (1 + G_A) ** 2)
    v = np.prod(1 + vi) - 1
    st = vi * np.prod(1 + vi) / (1 + vi) / v
    return vi / v, st


CASES = {"ishigami": (ishigami, {f"x{k}": Uniform(-math.pi, math.pi) for k in (1, 2, 3)}),
         "sobol_g": (sobol_g, {f"x{k}": Uniform(0.0, 1.0) for k in range(1, 6)})}


def _design_outputs(case, n, seed, offset=0.0):
    f, dists = CASES[case]
    design = saltelli_design(dists, n, seed=seed)
    return design, f(design.table[design.inputs].to_numpy()) + offset


def _salib_layout(design, y):
    """Our run order (blocks A, B, AB_1 … AB_d) → SALib's (per base row: A, AB_1 … AB_d, B)."""
    f_a, f_b, f_ab = design.split(y)
    return np.column_stack([f_a, f_ab.T, f_b]).ravel()


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("n", [256, 2048])
@pytest.mark.parametrize("offset", [0.0, 1e3])
def test_saltelli_indices_equal_salibs_on_the_same_runs(case, n, offset):
    from SALib.analyze import sobol as salib_sobol
    design, y = _design_outputs(case, n, seed=3, offset=offset)
    ours = sobol_indices(design, y, n_boot=20)
    problem = {"num_vars": len(design.inputs), "names": design.inputs, "bounds": [[0, 1]] * len(design.inputs)}
    theirs = salib_sobol.analyze(problem, _salib_layout(design, y), calc_second_order=False, num_resamples=20,
                                 seed=1)
    assert np.allclose(ours["S1"], theirs["S1"], rtol=0, atol=1e-10)
    assert np.allclose(ours["ST"], theirs["ST"], rtol=0, atol=1e-10)


@pytest.mark.parametrize("case", list(CASES))
def test_saltelli_indices_meet_the_closed_forms(case):
    s1, st = (ISHIGAMI_S1, ISHIGAMI_ST) if case == "ishigami" else sobol_g_indices()
    design, y = _design_outputs(case, 2 ** 13, seed=4, offset=1e3)
    res = sobol_indices(design, y, n_boot=200, seed=1)
    # within the bootstrap interval (widened by 0.01 for the interval's own sampling error)
    assert ((res["S1_low"] - 0.01 <= s1) & (s1 <= res["S1_high"] + 0.01)).all(), res
    assert ((res["ST_low"] - 0.01 <= st) & (st <= res["ST_high"] + 0.01)).all(), res
    assert np.allclose(res["S1"], s1, atol=0.03) and np.allclose(res["ST"], st, atol=0.03)


def test_first_order_spread_does_not_grow_with_an_output_offset():
    # the uncentred estimator's spread over seeds went from 0.06 to 5.7 with +1000 (issue 25)
    spreads = {}
    for offset in (0.0, 1e3):
        s1 = np.array([sobol_indices(*_design_outputs("ishigami", 256, seed, offset), n_boot=2)["S1"].to_numpy()
                       for seed in range(20)])
        spreads[offset] = s1.std(axis=0)
    assert np.all(spreads[1e3] < 1.5 * spreads[0.0] + 1e-3), spreads
    assert spreads[1e3].max() < 0.15


def _easi_coverage(n, trials, seed):
    """Coverage of the 95 % EASI intervals of x1, x2 (strong), x3 (first order 0, interacting)
    and a null input over ``trials`` independent Ishigami samples of n runs."""
    import pandas as pd
    rng = np.random.default_rng(seed)
    truth = np.array([ISHIGAMI_S1[0], ISHIGAMI_S1[1], 0.0, 0.0])
    hits = np.zeros(4)
    for k in range(trials):
        x = rng.uniform(-math.pi, math.pi, size=(n, 4))
        t = pd.DataFrame(x, columns=["x1", "x2", "x3", "null"]).assign(y=ishigami(x))
        r = first_order_given_data(t, ["x1", "x2", "x3", "null"], "y", n_boot=400, seed=k)
        hits += ((r["S1_low"] <= truth) & (truth <= r["S1_high"])).to_numpy()
    return hits / trials


@pytest.mark.parametrize("n, trials", [(128, 150), (512, 80)])
def test_easi_intervals_cover_strong_and_null_inputs(n, trials):
    cov = _easi_coverage(n, trials, seed=n)
    assert np.all(cov >= 0.90), cov


def test_easi_interval_of_a_null_input_is_about_its_estimate():
    # the plain percentile interval of a null input sat above its estimate (the resamples'
    # ties add power: +0.02 at n = 128, issue 25); the interval is now Ŝ ± z·sd*
    import pandas as pd
    rng = np.random.default_rng(9)
    x = rng.uniform(-math.pi, math.pi, size=(128, 2))
    t = pd.DataFrame(x, columns=["a", "null"]).assign(y=np.sin(x[:, 0]) + 0.3 * rng.standard_normal(128))
    r = first_order_given_data(t, ["null"], "y", n_boot=300).iloc[0]
    assert r["S1_low"] < 0 < r["S1_high"]
    assert 0.5 * (r["S1_low"] + r["S1_high"]) == pytest.approx(r["S1"], abs=1e-12)
    assert r["S1_high"] - r["S1_low"] < 0.25
