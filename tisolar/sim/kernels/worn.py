"""The worn sleeve: a wear-depth profile around the sleeve, fed back into the contact.

The sleeve's local radius in the body frame is R_s + w(φ). The profile w is a periodic
uniform cubic B-spline whose control points are the wear bins (bin k centred at
φ_k = −π + (k + ½)·2π/bins): C², never negative and never deeper than the deepest bin
(convex hull), and it keeps the worn area (each basis integrates to one bin width).

Contact with a nearly conforming pin is decided by support functions (docs/wear.md): the
disc of radius R_p centred at the eccentricity d (sleeve frame) penetrates the worn hole by

    δ = max_φ [ d·u(φ) − H(φ) ] − c,   u(φ) = (cos φ, sin φ),   c = R_s − R_p,

along the normal u(φ*) at the maximiser φ*, where R_s + H(φ) is the support function of the
worn hole r(φ) = R_s + w(φ): H = w + w′²/(2 (R_s + w)) to second order in the profile's
slope (the support point of a polar curve lies at ψ ≈ φ + r′/r). For w ≡ 0 this is the
classical δ = |d| − c along d/|d|; for a hole that is an eccentric circle it is exact to
O(w′³/R_s²) (validation record). A pin of radius ≈ R_s cannot enter a groove narrower than
itself, so it meets the hole's convex hull, which is what the max over directions gives.
By the envelope theorem ∂δ/∂d = u(φ*), so the normal force −K δⁿ u(φ*) is the gradient of
the contact energy (tested).
"""
import math

import taichi as ti

__all__ = ["profile_value", "profile_node_value", "support_depth", "worn_gap", "NO_START"]


@ti.func
def profile_value(prof: ti.template(), i: ti.i32, bins: ti.i32, phi: ti.f64):
    """w(φ), w′(φ), w″(φ) of instance i's profile [m, m/rad, m/rad²], φ in the body frame [rad]."""
    h = 2.0 * math.pi / bins
    u = (phi + math.pi) / h - 0.5
    k = int(ti.floor(u))
    t = u - k
    p0 = prof[i, (k - 1 + 2 * bins) % bins]
    p1 = prof[i, (k + 2 * bins) % bins]
    p2 = prof[i, (k + 1 + 2 * bins) % bins]
    p3 = prof[i, (k + 2 + 2 * bins) % bins]
    s = 1.0 - t
    w = (p0 * s * s * s + p1 * (3.0 * t * t * t - 6.0 * t * t + 4.0)
         + p2 * (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) + p3 * t * t * t) / 6.0
    w1 = (-p0 * s * s + p1 * (3.0 * t * t - 4.0 * t) + p2 * (-3.0 * t * t + 2.0 * t + 1.0) + p3 * t * t) / (2.0 * h)
    w2 = (p0 * s + p1 * (3.0 * t - 2.0) + p2 * (1.0 - 3.0 * t) + p3 * t) / (h * h)
    return w, w1, w2


@ti.func
def profile_node_value(prof: ti.template(), i: ti.i32, bins: ti.i32, k: ti.i32) -> ti.f64:
    """w at the centre of bin k: (P_{k−1} + 4 P_k + P_{k+1}) / 6 [m]."""
    return (prof[i, (k - 1 + bins) % bins] + 4.0 * prof[i, k] + prof[i, (k + 1) % bins]) / 6.0


@ti.func
def support_depth(prof: ti.template(), i: ti.i32, bins: ti.i32, rs: ti.f64, phi: ti.f64):
    """H(φ) = w + w′²/(2 (R_s + w)) [m], its derivative H′ [m/rad], an approximation of H″
    (w″, for Newton steps only) and w(φ) [m]."""
    w, w1, w2 = profile_value(prof, i, bins, phi)
    r = rs + w
    hd = w + 0.5 * w1 * w1 / r
    hd1 = w1 + w1 * w2 / r - 0.5 * w1 * w1 * w1 / (r * r)
    return hd, hd1, w2, w


NO_START = -10.0
"""``phi_start`` of :func:`worn_gap` when no start direction is known: scan the cone."""


@ti.func
def worn_gap(prof: ti.template(), i: ti.i32, bins: ti.i32, rs: ti.f64, dx: ti.f64, dy: ti.f64,
             phi_start: ti.f64):
    """max_φ [d·u(φ) − H(φ)] for the eccentricity d = (dx, dy) in the body frame [m].

    Returns (value [m], φ* [rad], H(φ*) [m], H′(φ*) [m/rad]): R_s + H and H′ are the sleeve
    contact point's normal and tangential offsets from the sleeve centre.

    Where the profile is zero under the pin (H(φ_d) = 0) the pin's own direction φ_d wins
    (H ≥ 0 elsewhere) and the classical values are exact. Otherwise a direction φ can only
    win if |d| cos(φ − φ_d) ≥ |d| − H(φ_d), so the bin centres within that cone are scanned
    and the best is refined by Newton on the spline (C²), bracketed to ± one bin, until the
    step is below 1e-14 rad (at most 8 steps; the result is φ* to round-off, a smooth
    function of d for the finite-difference tangent). ``phi_start`` (≠ :data:`NO_START`)
    skips the scan and starts Newton there: the tangent's perturbed evaluations start from the
    unperturbed φ*, which they move by ≪ one bin.
    """
    h = 2.0 * math.pi / bins
    dist = ti.sqrt(dx * dx + dy * dy)
    phi_d = ti.atan2(dy, dx)
    w_d, _h1d, _h2d, _wd = support_depth(prof, i, bins, rs, phi_d)
    value = dist
    phi = phi_d
    hd = 0.0
    hd1 = 0.0
    if w_d > 0.0:
        centre = phi_start
        if phi_start <= NO_START + 1.0:
            cos_cone = 1.0 - w_d / ti.max(dist, 1e-300)
            half = bins // 2
            if cos_cone > -1.0:
                half = ti.min(int(ti.ceil(ti.acos(cos_cone) / h)) + 1, bins // 2)
            k_d = int(ti.round((phi_d + math.pi) / h - 0.5))
            best_k = (k_d + bins) % bins
            best = -1e300
            ch = ti.cos(h)
            sh = ti.sin(h)
            phi0 = -math.pi + (k_d - half + 0.5) * h
            c = ti.cos(phi0)
            s = ti.sin(phi0)
            for j in range(2 * half + 1):
                k = (k_d - half + j + 2 * bins) % bins
                g = dx * c + dy * s - profile_node_value(prof, i, bins, k)
                if g > best:
                    best = g
                    best_k = k
                c_next = c * ch - s * sh                   # rotate to the next bin centre
                s = s * ch + c * sh
                c = c_next
            centre = -math.pi + (best_k + 0.5) * h
            phi = centre
            # start from the pin's own direction when it lies in the best bin's bracket
            dphi = phi_d - centre - 2.0 * math.pi * ti.round((phi_d - centre) / (2.0 * math.pi))
            if ti.abs(dphi) <= h:
                phi = centre + dphi
        else:
            phi = phi_start
        for _it in range(8):
            _hd, w1, w2, _w = support_depth(prof, i, bins, rs, phi)
            sp = ti.sin(phi)
            cp = ti.cos(phi)
            g1 = -dx * sp + dy * cp - w1
            g2 = -dx * cp - dy * sp - w2
            step = 0.0
            if g2 < 0.0:
                step = -g1 / g2
            else:
                step = 0.25 * h * ti.math.sign(g1)
            phi_new = ti.min(ti.max(phi + step, centre - h), centre + h)
            moved = ti.abs(phi_new - phi)
            phi = phi_new
            if moved < 1e-14:
                break
        hd, hd1, _h2, _w = support_depth(prof, i, bins, rs, phi)
        value = dx * ti.cos(phi) + dy * ti.sin(phi) - hd
    return value, phi, hd, hd1
