"""Planar ANCF Euler–Bernoulli beam element (paper eqs 6–38), as Taichi functions.

Element coordinates e = [r_A, r'_A, r_B, r'_B] (8 values), cubic Hermite shape functions
eq (8). The strain energies are the definition; forces are their exact gradients and the
tangent their exact Hessians (checked against finite differences in the tests):

* axial, eq (13)/(14): U_a = ½ EA ∫ (ε − ε_T)² dx, ε = ½(r′ᵀr′ − 1);
* bending, eq (24)/(28): U_b = ½ EI ∫ (κ − κ_T)² dx with the exact signed curvature
  κ = (r′ × r″)/|r′|³. This is eq (24) with M_T = EI κ_T, up to a constant. We keep the
  exact curvature instead of the constant-stretch simplification of eqs (33)–(35); see
  docs/ancf.md for why.

Both integrands are evaluated with 5-point Gauss–Legendre quadrature (exact for the axial
polynomial of degree 8; the rational bending integrand converges far beyond what the
mesh error allows).
"""

import numpy as np
import taichi as ti

__all__ = ["GAUSS_XI", "GAUSS_W", "hermite_d1", "hermite_d2", "hermite_values",
           "element_mass_pattern", "gauss_tables", "ancf_element", "ancf_element_tabulated",
           "ancf_element_energy", "ancf_element_energy_tabulated"]

_gx, _gw = np.polynomial.legendre.leggauss(5)
GAUSS_XI = [float(0.5 * (x + 1.0)) for x in _gx]
GAUSS_W = [float(0.5 * w) for w in _gw]


@ti.func
def hermite_values(xi: ti.f64, l: ti.f64):
    """Shape coefficients [s1, s2·l, s3, s4·l] of eq (7)–(8) at ξ."""
    return ti.Vector([1.0 - 3.0 * xi ** 2 + 2.0 * xi ** 3,
                      (xi - 2.0 * xi ** 2 + xi ** 3) * l,
                      3.0 * xi ** 2 - 2.0 * xi ** 3,
                      (xi ** 3 - xi ** 2) * l])


@ti.func
def hermite_d1(xi: ti.f64, l: ti.f64):
    """d/dx of the shape coefficients (x = ξ l) [1/m]."""
    return ti.Vector([(-6.0 * xi + 6.0 * xi ** 2) / l,
                      1.0 - 4.0 * xi + 3.0 * xi ** 2,
                      (6.0 * xi - 6.0 * xi ** 2) / l,
                      3.0 * xi ** 2 - 2.0 * xi])


@ti.func
def hermite_d2(xi: ti.f64, l: ti.f64):
    """d²/dx² of the shape coefficients [1/m²]."""
    return ti.Vector([(-6.0 + 12.0 * xi) / l ** 2,
                      (-4.0 + 6.0 * xi) / l,
                      (6.0 - 12.0 * xi) / l ** 2,
                      (6.0 * xi - 2.0) / l])


@ti.func
def centreline(e: ti.template(), n1, n2):
    """The centreline's r′ = Σ n′_k r_k [-] and r″ = Σ n″_k r_k [1/m] of the element's nodal
    coordinates ``e`` from the shape coefficients' derivatives n′, n″ at a point."""
    rp = ti.Vector([0.0, 0.0])
    rpp = ti.Vector([0.0, 0.0])
    for k in ti.static(range(4)):
        rp += n1[k] * ti.Vector([e[2 * k], e[2 * k + 1]])
        rpp += n2[k] * ti.Vector([e[2 * k], e[2 * k + 1]])
    return rp, rpp


@ti.func
def gauss_tables(l: ti.f64):
    """The 5 Gauss points' weights times l [m] and the shape coefficients' derivatives n′
    and n″ there (:func:`hermite_d1`, :func:`hermite_d2`; one row per point). They depend
    on the element length only: a panel of equal elements evaluates them once per assembly
    instead of once per element (six divisions per point), the same values bit for bit."""
    gx = ti.Vector(GAUSS_XI)
    gw = ti.Vector(GAUSS_W)
    w = ti.Vector.zero(ti.f64, 5)
    d1 = ti.Matrix.zero(ti.f64, 5, 4)
    d2 = ti.Matrix.zero(ti.f64, 5, 4)
    for g in range(5):
        xi = gx[g]
        w[g] = gw[g] * l
        n1 = hermite_d1(xi, l)
        n2 = hermite_d2(xi, l)
        for k in ti.static(range(4)):
            d1[g, k] = n1[k]
            d2[g, k] = n2[k]
    return w, d1, d2


def element_mass_pattern() -> np.ndarray:
    """∫₀¹ Sᵀ S dξ for unit ρA and unit l, as a 4×4 table over shape coefficients.

    The element mass matrix is ``rho_a * l * P[k, m] * scale_k * scale_m`` on each of the
    two directions, with ``scale = [1, l, 1, l]`` (the slope coefficients carry l).
    """
    return np.array([[156.0, 22.0, 54.0, -13.0],
                     [22.0, 4.0, 13.0, -3.0],
                     [54.0, 13.0, 156.0, -22.0],
                     [-13.0, -3.0, -22.0, 4.0]]) / 420.0


@ti.func
def ancf_element(e: ti.template(), l: ti.f64, ea: ti.f64, ei: ti.f64,
                 eps_t: ti.f64, kappa_t: ti.f64, want_tangent: ti.i32 = 1):
    """Energy [J], elastic force ∂U/∂e [N] (8,), and tangent ∂²U/∂e² (8×8) of one element.

    With ``want_tangent = 0`` the tangent is left zero (a residual-only evaluation for
    the Newton iterations that reuse a factorised iteration matrix; with the matrix scatter
    skipped too, the residual-only assembly costs about a third of the full one,
    benchmarks/profile_step.py).

    Args:
        e: element coordinates (ti.Vector of 8) [m, -].
        l: undeformed element length [m].
        ea, ei: axial [N] and bending [N·m²] stiffness.
        eps_t: free thermal axial strain ε_T [-].
        kappa_t: free thermal curvature κ_T [1/m] (counter-clockwise positive).
    """
    w, d1, d2 = gauss_tables(l)
    return ancf_element_tabulated(e, w, d1, d2, ea, ei, eps_t, kappa_t, want_tangent)


@ti.func
def ancf_element_tabulated(e: ti.template(), gw: ti.template(), d1: ti.template(), d2: ti.template(),
                           ea: ti.f64, ei: ti.f64, eps_t: ti.f64, kappa_t: ti.f64,
                           want_tangent: ti.i32 = 1):
    """:func:`ancf_element` on the tables of :func:`gauss_tables` (the element's length is in them)."""
    energy = 0.0
    force = ti.Vector.zero(ti.f64, 8)
    stiff = ti.Matrix.zero(ti.f64, 8, 8)
    p_aa = ti.Matrix.zero(ti.f64, 4, 4)
    p_gg = ti.Matrix.zero(ti.f64, 4, 4)
    for g in range(5):   # a runtime loop: unrolling it would multiply compile time by 5
        w = gw[g]
        n1 = ti.Vector([d1[g, 0], d1[g, 1], d1[g, 2], d1[g, 3]])
        n2 = ti.Vector([d2[g, 0], d2[g, 1], d2[g, 2], d2[g, 3]])
        rp, rpp = centreline(e, n1, n2)
        a = rp.dot(rp)
        eps = 0.5 * (a - 1.0)
        g_cross = rp[0] * rpp[1] - rp[1] * rpp[0]
        a32 = 1.0 / (a * ti.sqrt(a))    # |r′|⁻³ without pow(), a libm call (benchmarks/lanes.py)
        kappa = g_cross * a32
        # first derivatives w.r.t. the 8 coordinates
        da = ti.Vector.zero(ti.f64, 8)   # ∂a
        dg = ti.Vector.zero(ti.f64, 8)   # ∂(r'×r'')
        for k in ti.static(range(4)):
            da[2 * k] = 2.0 * n1[k] * rp[0]
            da[2 * k + 1] = 2.0 * n1[k] * rp[1]
            dg[2 * k] = n1[k] * rpp[1] - n2[k] * rp[1]
            dg[2 * k + 1] = -n1[k] * rpp[0] + n2[k] * rp[0]
        c1 = -1.5 * a32 / a
        c2 = -1.5 * g_cross * a32 / a
        c3 = 3.75 * g_cross * a32 / (a * a)
        dk = a32 * dg + c2 * da                      # ∂κ
        s_ax = ea * (eps - eps_t)
        s_b = ei * (kappa - kappa_t)
        energy += w * (0.5 * ea * (eps - eps_t) ** 2 + 0.5 * ei * (kappa - kappa_t) ** 2)
        force += w * (s_ax * 0.5 * da + s_b * dk)
        # ∂²U = w [¼EA ∂a∂aᵀ + ½ s_ax ∂²a + EI ∂κ∂κᵀ + s_b ∂²κ] with
        # ∂²κ = a^-3/2 ∂²g + c1 (∂g∂aᵀ + ∂a∂gᵀ) + c2 ∂²a + c3 ∂a∂aᵀ; the rank-one parts are
        # outer products of 8-vectors, ∂²a = 2 (n1 n1ᵀ ⊗ I₂) and ∂²g = (n1 n2ᵀ − n2 n1ᵀ) ⊗ J
        # are constant patterns whose 4×4 factors are summed over the Gauss points first
        if want_tangent == 1:
            # runtime loops: unrolled 8×8 outer products compile several times slower
            ca = w * (0.25 * ea + s_b * c3)
            cb = w * s_b * c1
            cpa = 2.0 * w * (0.5 * s_ax + s_b * c2)
            cpg = w * s_b * a32
            for p in range(8):       # the upper triangle; the Hessian is symmetric
                for q in range(p, 8):
                    stiff[p, q] += ca * da[p] * da[q] + w * ei * dk[p] * dk[q] + cb * (dg[p] * da[q] + da[p] * dg[q])
            for k in range(4):
                for m in range(4):
                    p_aa[k, m] += cpa * n1[k] * n1[m]
                    p_gg[k, m] += cpg * (n1[k] * n2[m] - n2[k] * n1[m])
    if want_tangent == 1:
        for p in range(1, 8):
            for q in range(p):
                stiff[p, q] = stiff[q, p]
        for k in range(4):
            for m in range(4):
                stiff[2 * k, 2 * m] += p_aa[k, m]
                stiff[2 * k + 1, 2 * m + 1] += p_aa[k, m]
                stiff[2 * k, 2 * m + 1] += p_gg[k, m]
                stiff[2 * k + 1, 2 * m] -= p_gg[k, m]
    return energy, force, stiff


@ti.func
def ancf_element_energy(e: ti.template(), l: ti.f64, ea: ti.f64, ei: ti.f64,
                        eps_t: ti.f64, kappa_t: ti.f64) -> ti.f64:
    """Strain energy only (cheap; used by energy monitors) [J]; arguments as :func:`ancf_element`."""
    w, d1, d2 = gauss_tables(l)
    return ancf_element_energy_tabulated(e, w, d1, d2, ea, ei, eps_t, kappa_t)


@ti.func
def ancf_element_energy_tabulated(e: ti.template(), gw: ti.template(), d1: ti.template(), d2: ti.template(),
                                  ea: ti.f64, ei: ti.f64, eps_t: ti.f64, kappa_t: ti.f64) -> ti.f64:
    """:func:`ancf_element_energy` on the tables of :func:`gauss_tables`: the energy monitors
    evaluate a panel's elements on one table, as the assembly does."""
    energy = 0.0
    for g in range(5):   # a runtime loop: unrolling it would multiply compile time by 5
        n1 = ti.Vector([d1[g, 0], d1[g, 1], d1[g, 2], d1[g, 3]])
        n2 = ti.Vector([d2[g, 0], d2[g, 1], d2[g, 2], d2[g, 3]])
        rp, rpp = centreline(e, n1, n2)
        a = rp.dot(rp)
        kappa = (rp[0] * rpp[1] - rp[1] * rpp[0]) * (1.0 / (a * ti.sqrt(a)))
        energy += gw[g] * (0.5 * ea * (0.5 * (a - 1.0) - eps_t) ** 2 + 0.5 * ei * (kappa - kappa_t) ** 2)
    return energy


@ti.func
def ancf_forces_lanes(x: ti.template(), gw: ti.template(), d1: ti.template(), d2: ti.template(),
                      ea: ti.f64, ei: ti.f64, eps_t: ti.template(), kappa_t: ti.template()):
    """The elastic forces ∂U/∂e [N] of L elements of equal length at once, element c in lane c:
    ``x`` the 8 coordinates as 8 rows of L lanes (a ti.Matrix 8 × L), ``eps_t``, ``kappa_t``
    the elements' free thermal strain and curvature (ti.Vectors of L), the tables of
    :func:`gauss_tables`. Returns the 8 × L forces, each lane the force of
    :func:`ancf_element_tabulated` bit for bit: the same operations in the same order on
    every lane, which LLVM emits as vector instructions (the elements of a panel are the
    lanes; docs/performance.md)."""
    L = ti.static(x.m)
    f = ti.Matrix.zero(ti.f64, 8, L)
    for g in range(5):   # a runtime loop, as in ancf_element_tabulated
        w = gw[g]
        rp0 = ti.Vector.zero(ti.f64, L)
        rp1 = ti.Vector.zero(ti.f64, L)
        rpp0 = ti.Vector.zero(ti.f64, L)
        rpp1 = ti.Vector.zero(ti.f64, L)
        for k in ti.static(range(4)):
            rp0 += d1[g, k] * x[2 * k, :]
            rp1 += d1[g, k] * x[2 * k + 1, :]
            rpp0 += d2[g, k] * x[2 * k, :]
            rpp1 += d2[g, k] * x[2 * k + 1, :]
        a = rp0 * rp0 + rp1 * rp1
        eps = 0.5 * (a - 1.0)
        g_cross = rp0 * rpp1 - rp1 * rpp0
        a32 = 1.0 / (a * ti.sqrt(a))
        kappa = g_cross * a32
        c2 = -1.5 * g_cross * a32 / a
        s_ax = ea * (eps - eps_t)
        s_b = ei * (kappa - kappa_t)
        for k in ti.static(range(4)):
            n1 = d1[g, k]
            n2 = d2[g, k]
            da0 = 2.0 * n1 * rp0
            da1 = 2.0 * n1 * rp1
            dk0 = a32 * (n1 * rpp1 - n2 * rp1) + c2 * da0
            dk1 = a32 * (-n1 * rpp0 + n2 * rp0) + c2 * da1
            f[2 * k, :] += w * (s_ax * 0.5 * da0 + s_b * dk0)
            f[2 * k + 1, :] += w * (s_ax * 0.5 * da1 + s_b * dk1)
    return f
