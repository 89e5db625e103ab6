"""Through-thickness thermal model of the sandwich panel (paper Sect. 2.4, eqs 39–45).

Per panel element one 1-D column of linear two-node elements (face / core / face), lumped
capacitance and conduction matrices of eq (45), absorbed flux α_s S(t) cos θ_s and
emission ε_up σT⁴ on the upper face, ε_low σT⁴ on the lower face, space at 0 K. The
Taichi functions here are pure; the integrator owns the fields.
"""
import taichi as ti

from ...constants import STEFAN_BOLTZMANN

__all__ = ["STEFAN_BOLTZMANN", "solar_flux", "thomas_solve_inplace"]


@ti.func
def solar_flux(t: ti.f64, s0: ti.f64, t_sun: ti.f64, penumbra: ti.f64, smooth: ti.i32) -> ti.f64:
    """S(t) [W/m²]: 0 in shadow until t_sun, then a transition of length ``penumbra`` to S_0.

    ``smooth = 1``: cubic 3u² − 2u³ (the disk of the sun emerging gives an S-shaped
    flux); ``smooth = 0``: linear in u = (t − t_sun)/penumbra.
    """
    s = 0.0
    if t >= t_sun + penumbra:
        s = s0
    elif t > t_sun:
        u = (t - t_sun) / penumbra
        if smooth == 1:
            u = u * u * (3.0 - 2.0 * u)
        s = s0 * u
    return s


@ti.func
def thomas_solve_inplace(a: ti.template(), b: ti.template(), c: ti.template(), d: ti.template(),
                         i: ti.i32, n: ti.i32):
    """Tridiagonal solve for row i of (N, n) fields: sub a, diagonal b, super c, rhs d → d.

    ``b`` and ``d`` are overwritten. The column Jacobians are diagonally dominant (positive
    capacitance plus an M-matrix conduction term), so no pivoting is needed.
    """
    for k in range(1, n):
        w = a[i, k] / b[i, k - 1]
        b[i, k] = b[i, k] - (w * c[i, k - 1])
        d[i, k] = d[i, k] - (w * d[i, k - 1])
    d[i, n - 1] /= b[i, n - 1]
    for kk in range(1, n):
        k = n - 1 - kk
        d[i, k] = (d[i, k] - c[i, k] * d[i, k + 1]) / b[i, k]
