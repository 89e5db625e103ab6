"""The panel's residual with its elements as the lanes of vectors (Assembly.panel_residual, a
reused-matrix Newton iteration's path) is the element-by-element loop (Assembly.panel without
the matrix) bit for bit: the same operations in the same order on every lane."""
import numpy as np
import pytest
import taichi as ti

from tisolar import preset
from tisolar.sim.engine import get_engine


@pytest.mark.parametrize("load_factor", [1.0, 0.37])
def test_the_panel_residual_in_lanes_is_the_element_loop_bit_for_bit(rng, load_factor):
    params = [preset(m, {"thermal.sunrise_time": 0.0}) for m in ("IJ-T-M", "CJ-T-M", "I")]
    eng = get_engine(params)
    ig, st, ws = eng.integrator, eng.state, eng.workspace
    n, ns = len(params), ig.ns
    ig.initialize()
    ig.advance(0.3)                 # thermal loads on, the panel bent by the manoeuvre
    q = st.q.to_numpy()
    q[:n, 3:ig.nq] += 1e-3 * rng.standard_normal((n, ig.nq - 3))    # off the trajectory too
    st.q.from_numpy(q)
    acc = st.acc.to_numpy()
    acc[:n, 3:ig.nq] += rng.standard_normal((n, ig.nq - 3))
    st.acc.from_numpy(acc)

    @ti.kernel
    def rows(lanes: ti.i32, s: ti.f64, lf: ti.f64):
        for i in range(n):
            for r in range(ns):
                ws.rhs[i, r] = 0.0
            if lanes == 1:
                ig.assembly.panel_residual(i, s, lf)
            else:
                ig.assembly.panel(i, 1.0, s, s, lf, 0)

    rows(1, 0.29, load_factor)
    lanes = ws.rhs.to_numpy()[:n].copy()
    rows(0, 0.29, load_factor)
    loop = ws.rhs.to_numpy()[:n]
    assert (np.abs(loop[:, 3:ig.nq]) > 0).all()      # every panel row is loaded
    assert np.array_equal(lanes, loop)
