"""The structured (bordered block-tridiagonal) Newton solve against the dense LU and numpy,
by substitution and by its block inverses.

Its precondition — interior panel nodes couple only to their neighbours, everything else
lives in the 10×10 root block of body, node 0 and multipliers — is checked on assembled
matrices of every joint kind with every mechanism active; then both solvers are compared
with ``numpy.linalg.solve`` on the same systems, and whole trajectories with each other.
"""
import numpy as np
import pytest

from tisolar.sim.engine import get_engine
from tisolar import preset, simulate

_BY_INVERSES = {}


def _resolve_by_inverses(eng, rhs):
    """The stored structured factors' block inverses made, then rhs solved by them (the
    re-solve of factors that outlive their step); the structured instances' solutions."""
    import taichi as ti
    ig = eng.integrator
    if id(ig) not in _BY_INVERSES:
        @ti.kernel
        def run(n: ti.i32):
            for i in range(n):
                if ig.linear.structured(i):
                    ig.linear.invert_blocks(i)
                    ig.linear.resolve(i)
        _BY_INVERSES[id(ig)] = run
    full = eng.workspace.rhs.to_numpy()
    full[:len(rhs), :rhs.shape[1]] = rhs
    eng.workspace.rhs.from_numpy(full)
    _BY_INVERSES[id(ig)](len(rhs))
    return eng.workspace.rhs.to_numpy()[:len(rhs), :rhs.shape[1]]


def structure_mask(n_elem: int) -> np.ndarray:
    """The entries the structured factors occupy: the root block and, per panel node k ≥ 1,
    its diagonal block and its couplings to node k − 1 (test_factor_spare.py uses it too)."""
    nq = 3 + 4 * (n_elem + 1)
    ns = nq + 3
    root = list(range(7)) + [nq, nq + 1, nq + 2]
    mask = np.zeros((ns, ns), bool)
    mask[np.ix_(root, root)] = True
    for k in range(1, n_elem + 1):
        r = slice(3 + 4 * k, 7 + 4 * k)
        p = slice(4 * k - 1, 3 + 4 * k)
        mask[r, r] = mask[r, p] = mask[p, r] = True
    return mask


def _batch(solver: str):
    over = {"integrator.linear_solver": solver, "thermal.load": "prescribed", "drive.enabled": True,
            "tip_load.force_y": 3.0}
    return [preset("IJ-T-M", over), preset("CJ-T-M", over), preset("I", over),
            preset("IJ-T-M", {**over, "body.fixed": True}), preset("CJ-M", {**over, "joint.clearance": 1e-6})]


def _disturbed(eng, rng):
    """A state away from the reference: pins in contact, latch loaded, panel bent."""
    st, nq = eng.state, eng.dims.q_count
    eng.integrator.initialize()
    q, v, lam = st.q.to_numpy(), st.v.to_numpy(), st.lam.to_numpy()
    n = eng.integrator.n_active
    q[:n] += 1e-4 * rng.standard_normal((n, nq))
    v[:n] += 1e-2 * rng.standard_normal((n, nq))
    lam[:n] = rng.standard_normal((n, 3))
    st.q.from_numpy(q)
    st.v.from_numpy(v)
    st.lam.from_numpy(lam)


@pytest.mark.parametrize("t,cm,cc,ck,s", [(12.0, 1.0, 5e-4, 2.5e-7, 2.5e-7),   # a step of h = 1e-3
                                          (12.0, 1.0, 0.0, 0.0, 1.0),          # consistent accelerations
                                          (0.0, 0.0, 0.0, 1.0, 1.0)])          # statics
def test_structured_solve_matches_dense_and_numpy(rng, t, cm, cc, ck, s):
    params = _batch("structured") + _batch("dense")
    eng = get_engine(params)
    _disturbed(eng, rng)
    # the same state for the structured and the dense copy of each instance
    for f in (eng.state.q, eng.state.v, eng.state.acc, eng.state.lam):
        a = f.to_numpy()
        m = len(params) // 2
        a[m:2 * m] = a[:m]
        f.from_numpy(a)
    mat, rhs = eng.statics.assemble_all(t, cm, cc, ck, s)
    m = len(params) // 2
    mask = structure_mask(eng.dims.elem_count)
    dense = mat[m:]
    assert np.all(mat[:, ~mask] == 0.0), "an entry outside the bordered block-tridiagonal structure"
    assert np.array_equal(mat[:m], dense) and np.array_equal(rhs[:m], rhs[m:])
    ref = np.linalg.solve(dense, rhs[m:, :, None])[..., 0]
    cond = np.linalg.cond(dense)
    x, bad = eng.statics.solve_all()
    # statics of a clearance joint out of contact is singular (the body floats): only
    # well-posed systems are compared, and all others must be
    ok = cond < 1e13
    assert ok.sum() >= (3 if cm == 0 else m)
    scale = np.abs(ref).max(axis=1)
    by_inverses = _resolve_by_inverses(eng, rhs)[:m]     # the structured factors are still stored
    for half in (x[:m], x[m:], by_inverses):
        assert not bad[:m][ok].any() and not bad[m:][ok].any()
        err = np.abs(half - ref).max(axis=1) / scale
        assert np.all(err[ok] < 1e-15 * cond[ok] * 10), (err, cond)
    assert not np.array_equal(by_inverses, x[:m]), "the inverses' products are another arithmetic"


def test_structured_solve_flags_a_singular_system():
    eng = get_engine([preset("IJ-T-M")])
    eng.integrator.initialize()
    eng.statics.assemble_all(0.0, 0.0, 0.0, 0.0, 1.0)    # cm = ck = 0: the panel blocks are zero
    _, bad = eng.statics.solve_all()
    assert bad[0] == 1


# the clearance joint's impact sequence amplifies round-off (docs/clearance.md: the solvers
# differ by 1e-13 before the first impacts and by 1e-5 after a few), so its comparison
# stops before the impacts
@pytest.mark.parametrize("model,t_end", [("IJ-T-M", 0.6), ("CJ-M", 0.1)])
def test_trajectories_agree_between_solvers(model, t_end):
    over = ({"integrator.linear_solver": "dense"}, {"integrator.jacobian_reuse": False}, {},
            {"integrator.linear_solver": "dense", "integrator.error_tol": 1e-10})
    res = simulate([preset(model, o) for o in over], t_end=t_end, output_dt=0.05)
    ts = res.timeseries
    dense, full, reuse, fine = (ts[ts.instance == k].reset_index(drop=True) for k in range(4))
    # same Newton iterates, another elimination order: round-off only
    for ch, tol in (("body_theta", 1e-12), ("tip_y_rel", 1e-11), ("deploy_angle", 1e-12)):
        assert np.abs(full[ch] - dense[ch]).max() <= tol, ch
    s = res.summary
    assert s.loc[0, "steps"] == s.loc[1, "steps"]
    assert s.loc[0, "jacobian_factorizations"] == s.loc[0, "newton_iterations"]
    if model == "IJ-T-M":
        # fixed step: modified Newton converges to the same tolerance (1e-10 of max|q|)
        # by other iterates
        for ch, tol in (("body_theta", 1e-9), ("tip_y_rel", 1e-8), ("deploy_angle", 1e-8)):
            assert np.abs(reuse[ch] - dense[ch]).max() <= tol, ch
        assert s.loc[2, "jacobian_factorizations"] < 0.2 * s.loc[2, "newton_iterations"]
    else:
        # adaptive step: other iterates change the accepted step sequence, so the runs
        # differ by the integration error — less than the dense run's own, measured
        # against a run at 1/100 of the error tolerance
        for ch in ("body_theta", "tip_y_rel", "deploy_angle"):
            own = np.abs(dense[ch] - fine[ch]).max()
            assert np.abs(reuse[ch] - dense[ch]).max() <= 2 * own, ch
