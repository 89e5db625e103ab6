"""Archard wear (eqs 59–60) into angular bins around the sleeve, with the contact pressure of
the normal-force law itself (docs/wear.md, "One contact law").

Eq (55)'s elastic force F = K δⁿ is read as an elastic foundation (Winkler) over the
conformal pin–sleeve pair: a local pressure p = k′ g^m of the radial overlap

    g(u) = δ − ½ κ u²,    u the angle from the contact direction,

κ = |d| on a round sleeve (the overlap of two nearly equal circles, to second order in u) and
d·u(φ*) + w″(φ*) on a worn one (its groove's own conformity). Over the strip |u| ≤ u₀ = √(2δ/κ)
the pressure integrates to F = L R k′ √(2/κ) B(m) δ^(m + ½), so m = n − ½ gives back the force
law's exponent: the paper's n = 1.5 is the linear foundation, its pressure a parabola. (The
Hertz line contact's semi-ellipse is m = ½, a law F ∝ δ: not the paper's.)

Archard's volume for a slip s under F_N is V = (K_W/H) F_N s (eq 59); each bin k receives the
pressure's share of it,

    share_k = [G(t_b) − G(t_a)] / [G(1) − G(−1)],   G(t) = ∫₀ᵗ (1 − τ²)^m dτ,   t = u/u₀,

over the bin's edges (t − t³/3 for m = 1; Gauss–Legendre on τ = sin θ otherwise), as depth over
its arc (R_s + w_k)·Δφ and the hinge length L. The shares of consecutive bins telescope, so the
volume deposited is V to round-off whether the strip is a tenth of a bin or many bins wide (the
earlier scheme sampled a Hertz pressure at bin centres and put the peak into the whole bin of a
narrow strip: 2.7× the volume at 10 N, 8× at 1 N).
"""
import math

import taichi as ti

__all__ = ["strip_cumulative", "strip_half_angle", "archard_deposit", "bin_radius"]

_GL_X = (-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
         0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363)
_GL_W = (0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
         0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763)


@ti.func
def strip_cumulative(t: ti.f64, m: ti.f64) -> ti.f64:
    """G(t) = ∫₀ᵗ (1 − τ²)^m dτ for t in [−1, 1] (odd in t): the pressure profile's
    cumulative share, unnormalised. m = 1 in closed form; otherwise ∫₀^asin t cos^(2m+1) θ dθ by
    8-point Gauss–Legendre: to ~1e-10 where 2m + 1 is an integer (the integrand is then a
    power of cos θ, analytic to the ends), to ~1e-8 otherwise (it behaves as (π/2 − θ)^(2m+1)
    at t = ±1). The shares a deposit takes are differences of G normalised by the same rule, so
    the volume is exact either way; only the shape carries this error."""
    g = 0.0
    if m == 1.0:
        g = t - t * t * t / 3.0
    else:
        top = ti.asin(ti.min(1.0, ti.max(-1.0, t)))
        half = 0.5 * top
        for k in ti.static(range(8)):
            g += _GL_W[k] * ti.cos(half * (_GL_X[k] + 1.0)) ** (2.0 * m + 1.0)
        g *= half
    return g


@ti.func
def strip_half_angle(delta: ti.f64, kappa: ti.f64, clearance: ti.f64) -> ti.f64:
    """u₀ = √(2δ/κ) [rad], the half-angle of the contact strip where the overlap g(u) =
    δ − ½κu² is positive; κ is floored at 1 % of the clearance (a sleeve more curved than the
    pin, outside the curvature limit of docs/wear.md) and u₀ capped at π."""
    k = ti.max(kappa, 0.01 * clearance)
    return ti.min(ti.sqrt(2.0 * ti.max(delta, 0.0) / k), math.pi)


@ti.func
def bin_radius(prof: ti.template(), i: ti.i32, k: ti.i32, rs: ti.f64, worn: ti.i32) -> ti.f64:
    """The sleeve's radius at bin k, R_s + w_k (the worn profile's control point) [m]."""
    r = rs
    if worn == 1:
        r += prof[i, k]
    return r


@ti.func
def archard_deposit(wear: ti.template(), i: ti.i32, bins: ti.i32, centre: ti.f64, half_angle: ti.f64,
                    fn: ti.f64, slip: ti.f64, k_over_h: ti.f64, length: ti.f64, m: ti.f64, rs: ti.f64,
                    prof: ti.template(), worn: ti.i32) -> ti.f64:
    """Add Archard's volume (K_W/H) F_N s [m³], shared over the bins under the strip centred at
    ``centre`` (body frame, rad) with half-angle u₀ = ``half_angle`` [rad] by the pressure
    profile (1 − t²)^m, to ``wear[i, ·]`` as depth [m] (module docstring); returns the volume."""
    width = 2.0 * math.pi / bins
    u0 = ti.max(half_angle, 1e-300)
    volume = k_over_h * fn * slip
    total = 2.0 * strip_cumulative(1.0, m)
    k_lo = int(ti.floor((centre - half_angle + math.pi) / width))
    k_hi = int(ti.floor((centre + half_angle + math.pi) / width))
    g_lo = strip_cumulative(ti.min(1.0, ti.max(-1.0, (-math.pi + k_lo * width - centre) / u0)), m)
    for kk in range(k_hi - k_lo + 1):
        # edges computed once and shared by neighbouring bins: the shares telescope
        edge = -math.pi + (k_lo + kk + 1) * width
        g_hi = strip_cumulative(ti.min(1.0, ti.max(-1.0, (edge - centre) / u0)), m)
        k = (k_lo + kk) % bins
        if k < 0:
            k += bins
        wear[i, k] = wear[i, k] + (volume * (g_hi - g_lo) / total / (length * bin_radius(prof, i, k, rs, worn) * width))
        g_lo = g_hi
    return volume
