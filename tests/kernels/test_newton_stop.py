"""Newton's stopping test (``integrator.newton_stop``): the contraction estimate stops earlier
than the last correction and still leaves the step's state within the tolerance.

After iteration k the corrections d_k = max|Δq_k| of a contracting iteration shrink by
θ = d_k / d_{k−1}; the iterate is then within θ/(1 − θ) d_k of the solution (the geometric
tail of the remaining corrections; Hairer & Wanner, Solving ODEs II, IV.8). ``contraction``
stops when that is ≤ newton_tol · max(1, max|q|); ``correction`` waits for d_k itself to be
that small, one iteration more on most steps. The states both leave must be the converged
ones to the tolerance: measured here after 50 steps of a deployment's start against a run
converged to round-off (there the iteration contracts so fast that a stop after the first
iteration of every step is off by only 1.5e-12 … 3.6e-12 m; the tolerance is set below that,
so that a stop too early shows).
"""
import numpy as np
import pytest

from tisolar import preset, simulate

H = 1e-3
STEPS = 50
TOL = 1e-13
"""Below what a stop after the first iteration leaves (see above)."""
STATE = ("body_x", "body_y", "body_theta", "tip_x", "tip_y")


def _steps(model, stop, tol):
    p = preset(model, {"integrator.dt": H, "integrator.adaptive": False, "integrator.newton_tol": tol,
                       "integrator.newton_stop": stop, "drive.enabled": True})
    res = simulate([p], t_end=STEPS * H, output_dt=STEPS * H)
    s = res.summary.iloc[0]
    return np.array([s[f"final_{c}"] for c in STATE]), int(s["newton_iterations"])


@pytest.mark.parametrize("model", ["IJ-T-M", "CJ-T-M"])
def test_contraction_stop_meets_the_tolerance_in_fewer_iterations(model):
    converged, _ = _steps(model, "correction", 1e-15)
    bound = TOL * max(1.0, float(np.abs(converged).max()))
    got = {}
    for stop in ("correction", "contraction"):
        q, iters = _steps(model, stop, TOL)
        err = float(np.abs(q - converged).max())
        assert err <= bound, (stop, err, bound)
        got[stop] = iters
    assert got["contraction"] < got["correction"], got
    # one iteration per step (what an estimate that stopped too early would give) misses the
    # bound: the test above can fail
    q_early, iters = _steps(model, "correction", 1e-2)
    assert iters == STEPS and float(np.abs(q_early - converged).max()) > bound


def test_contraction_stop_keeps_the_trajectory():
    """Over a deployment with the latch and the drive, the two stops differ by far less than the
    step's own error (the run at h/4 against the run at h)."""
    over = {"integrator.dt": 4e-3}
    runs = [preset("IJ-T-M", {**over, "integrator.newton_stop": s}) for s in ("correction", "contraction")]
    runs.append(preset("IJ-T-M", {"integrator.dt": 1e-3, "integrator.newton_stop": "correction"}))
    res = simulate(runs, t_end=1.0, output_dt=0.01)
    ts = res.timeseries
    corr, cont, fine = (ts[ts.instance == k]["body_theta"].to_numpy() for k in range(3))
    assert np.abs(cont - corr).max() < 0.05 * np.abs(fine - corr).max()
    s = res.summary
    assert s.loc[1, "newton_iterations"] < s.loc[0, "newton_iterations"]
