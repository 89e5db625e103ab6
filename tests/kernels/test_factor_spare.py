"""The spare factorisation: an adaptive step that moves between two rungs of its ladder and
back finds each rung's last factors stored (LinearSystem.take_factors_for).

Marker values stand in for factors, so the test sees exactly what moves where: the current
and the spare factorisation travel whole (matrix, row exchanges, block inverses and their
flag, step size), a hit makes the spare current, a miss keeps the current one as the spare.
"""
import numpy as np
import pytest

from tisolar import preset
from tisolar.sim.engine import get_engine
from test_linear_solver import structure_mask      # a sibling module: pytest puts this folder on sys.path

_KERNELS = {}
_SNAP = 1e-6


def _take(eng, h: float) -> int:
    import taichi as ti
    lin = eng.integrator.linear
    if id(lin) not in _KERNELS:
        @ti.kernel
        def take(h: ti.f64, snap: ti.f64) -> ti.i32:
            return lin.take_factors_for(0, h, snap)
        _KERNELS[id(lin)] = take
    return int(_KERNELS[id(lin)](h, _SNAP))


def _set(field, value):
    a = field.to_numpy()
    a[0] = value
    field.from_numpy(a)


def _get(field):
    return field.to_numpy()[0]


@pytest.fixture
def eng():
    e = get_engine([preset("CJ-T-M")])
    st = e.state
    _set(st.mat, 1.0)               # "factors of h = 1e-3"
    _set(st.pivots, 11)
    _set(st.factor_inverse, 1.5)
    _set(st.factor_inverse_ready, 1)
    _set(st.jac_h, 1e-3)
    _set(st.mat_spare, 2.0)         # "factors of h = 5e-4"
    _set(st.pivots_spare, 22)
    _set(st.factor_inverse_spare, 2.5)
    _set(st.factor_inverse_ready_spare, 1)
    _set(st.jac_h_spare, 5e-4)
    return e


def _holds(st, current, spare):
    """(h, marker) of the current and of the spare factorisation; the matrix entries outside
    the factors' structure stay where they were."""
    mask = structure_mask(st.dims.elem_count)
    for (h, m), sfx in ((current, ""), (spare, "_spare")):
        assert _get(getattr(st, "jac_h" + sfx)) == h
        mat = _get(getattr(st, "mat" + sfx))
        assert np.all(mat[mask] == m)
        assert np.all(mat[~mask] == (1.0 if sfx == "" else 2.0))
        assert np.all(_get(getattr(st, "pivots" + sfx)) == 11 * m)
        assert np.all(_get(getattr(st, "factor_inverse" + sfx)) == m + 0.5)


def test_the_current_factors_serve_their_own_step(eng):
    assert _take(eng, 1e-3 * (1 + 0.5 * _SNAP)) == 1          # a snapped step: round-off
    _holds(eng.state, (1e-3, 1), (5e-4, 2))


def test_the_spare_serves_its_step_and_becomes_current(eng):
    assert _take(eng, 5e-4) == 1
    _holds(eng.state, (5e-4, 2), (1e-3, 1))
    assert _take(eng, 1e-3) == 1                               # and back
    _holds(eng.state, (1e-3, 1), (5e-4, 2))


def test_a_third_step_size_keeps_the_last_factors_as_the_spare(eng):
    assert _take(eng, 2.5e-4) == 0
    assert _get(eng.state.jac_h_spare) == 1e-3
    assert np.all(_get(eng.state.mat_spare)[structure_mask(eng.dims.elem_count)] == 1.0)


def test_the_flag_of_the_block_inverses_travels_with_its_factors(eng):
    _set(eng.state.factor_inverse_ready_spare, 0)
    _set(eng.state.jac_h_spare, 0.0)                            # no spare stored
    assert _take(eng, 2.5e-4) == 0
    assert _get(eng.state.factor_inverse_ready) == 0           # the empty spare's
    assert _get(eng.state.factor_inverse_ready_spare) == 1
    assert _get(eng.state.jac_h_spare) == 1e-3


def test_without_current_factors_the_spare_serves_its_step(eng):
    _set(eng.state.jac_h, 0.0)              # mat[0] holds no factorisation (e.g. after statics)
    assert _take(eng, 5e-4) == 1
    assert _get(eng.state.jac_h) == 5e-4
    assert np.all(_get(eng.state.mat)[structure_mask(eng.dims.elem_count)] == 2.0)


def test_without_current_factors_a_third_step_size_keeps_the_spare(eng):
    _set(eng.state.jac_h, 0.0)
    assert _take(eng, 2.5e-4) == 0
    assert _get(eng.state.jac_h_spare) == 5e-4
    assert np.all(_get(eng.state.mat_spare) == 2.0)
