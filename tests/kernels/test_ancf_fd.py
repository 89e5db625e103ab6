"""ANCF element: force = ∂U/∂e and tangent = ∂force/∂e, by central finite differences."""
import numpy as np
import pytest
import taichi as ti

from tisolar.sim.kernels.ancf import ancf_element, ancf_element_energy, element_mass_pattern

_e = ti.field(ti.f64, shape=8)
_energy = ti.field(ti.f64, shape=2)
_force = ti.field(ti.f64, shape=8)
_stiff = ti.field(ti.f64, shape=(8, 8))


@ti.kernel
def _eval(l: ti.f64, ea: ti.f64, ei: ti.f64, eps_t: ti.f64, kap_t: ti.f64):
    ev = ti.Vector.zero(ti.f64, 8)
    for a in ti.static(range(8)):
        ev[a] = _e[a]
    u, f, k = ancf_element(ev, l, ea, ei, eps_t, kap_t)
    _energy[0] = u
    _energy[1] = ancf_element_energy(ev, l, ea, ei, eps_t, kap_t)
    for a in range(8):
        _force[a] = f[a]
        for b in range(8):
            _stiff[a, b] = k[a, b]


def element(e, l=1.0, ea=7.0e7, ei=1.15e4, eps_t=0.0, kap_t=0.0):
    _e.from_numpy(np.asarray(e, float))
    _eval(l, ea, ei, eps_t, kap_t)
    return _energy.to_numpy(), _force.to_numpy(), _stiff.to_numpy()


def deformed_element(rng, l=1.0, amp=0.05):
    """A curved, stretched, rotated element: nodes (0,0),(l,0) with slopes (1,0), perturbed."""
    base = np.array([0.0, 0.0, 1.0, 0.0, l, 0.0, 1.0, 0.0])
    e = base + amp * rng.standard_normal(8)
    c, s = np.cos(0.7), np.sin(0.7)
    rot = np.kron(np.eye(4), np.array([[c, -s], [s, c]]))
    return rot @ e


@pytest.mark.parametrize("loads", [(0.0, 0.0), (1e-3, -0.02)])
def test_force_is_energy_gradient(rng, loads):
    e = deformed_element(rng)
    (u, u_only), f, _ = element(e, eps_t=loads[0], kap_t=loads[1])
    assert u == pytest.approx(u_only, rel=1e-13)
    h = 1e-7
    fd = np.array([(element(e + h * d, eps_t=loads[0], kap_t=loads[1])[0][0]
                    - element(e - h * d, eps_t=loads[0], kap_t=loads[1])[0][0]) / (2 * h)
                   for d in np.eye(8)])
    # central differences: truncation ~ h² U''' and round-off ~ eps·U/h
    assert np.max(np.abs(fd - f)) <= 1e-6 * np.max(np.abs(f))


@pytest.mark.parametrize("loads", [(0.0, 0.0), (1e-3, -0.02)])
def test_tangent_is_force_jacobian(rng, loads):
    e = deformed_element(rng)
    _, _, k = element(e, eps_t=loads[0], kap_t=loads[1])
    h = 1e-7
    fd = np.column_stack([(element(e + h * d, eps_t=loads[0], kap_t=loads[1])[1]
                           - element(e - h * d, eps_t=loads[0], kap_t=loads[1])[1]) / (2 * h)
                          for d in np.eye(8)])
    assert np.allclose(k, k.T, rtol=0, atol=1e-9 * np.max(np.abs(k)))
    assert np.max(np.abs(fd - k)) <= 1e-6 * np.max(np.abs(k))


def test_rigid_motion_is_stress_free(rng):
    # a straight unstretched element rotated and translated arbitrarily: U = 0, f = 0
    for ang in (0.0, 0.3, 2.5, -1.9):
        c, s = np.cos(ang), np.sin(ang)
        p0 = rng.standard_normal(2)
        e = np.r_[p0, c, s, p0 + 1.3 * np.array([c, s]), c, s]
        (u, _), f, _ = element(e, l=1.3)
        assert abs(u) < 1e-12 * 7e7
        assert np.max(np.abs(f)) < 1e-6


def test_constant_curvature_energy():
    # a circular arc of curvature k0 has κ = k0 and ε ≈ 0: U_b = ½ EI (k0 − κ_T)² l.
    # Cubic Hermite interpolation of the arc is not exact: the error is O((k0 l)^4).
    l, k0, ei = 1.0, 0.01, 1.15e4
    th = k0 * l
    e = np.array([0, 0, 1, 0, np.sin(th) / k0, (1 - np.cos(th)) / k0, np.cos(th), np.sin(th)])
    (u, _), _, _ = element(e, l=l, ea=0.0, ei=ei, kap_t=k0)
    assert u < 1e-8 * 0.5 * ei * k0 ** 2 * l
    (u0, _), _, _ = element(e, l=l, ea=0.0, ei=ei)
    assert u0 == pytest.approx(0.5 * ei * k0 ** 2 * l, rel=1e-6)


def test_mass_pattern_integrates_shape_functions():
    # ∫ s_k s_m dξ with s2, s4 scaled by l=1, by 8-point Gauss quadrature
    x, w = np.polynomial.legendre.leggauss(8)
    xi = 0.5 * (x + 1)
    s = np.array([1 - 3 * xi ** 2 + 2 * xi ** 3, xi - 2 * xi ** 2 + xi ** 3,
                  3 * xi ** 2 - 2 * xi ** 3, xi ** 3 - xi ** 2])
    ref = (s * (0.5 * w)) @ s.T
    assert np.allclose(element_mass_pattern(), ref, atol=1e-15)
