"""Hinge mechanisms and body loads as Taichi functions (paper Sect. 2.1–2.3 and eq 62).

The deployment angle φ is measured so that
φ = π/2 when the panel root slope is aligned with the body x axis (the deployed, latched
position, Sect. 2.1). Torques T act on φ: positive T opens the hinge further.
"""

import math

import taichi as ti

__all__ = ["deploy_angle", "spring_torque", "smooth_step", "bistop_torque", "bistop_elastic",
           "drive_force", "rigid_maneuver"]


@ti.func
def deploy_angle(theta: ti.f64, sx: ti.f64, sy: ti.f64):
    """φ = π/2 + atan2(root slope in body frame) [rad], its gradient and Hessian.

    Returns (φ, g, H) with g = ∂φ/∂(θ, s_x, s_y) (3,) and H the 3×3 Hessian.
    """
    c = ti.cos(theta)
    s = ti.sin(theta)
    ux = c * sx + s * sy
    uy = -s * sx + c * sy
    phi = 0.5 * math.pi + ti.atan2(uy, ux)
    r2 = sx * sx + sy * sy
    g = ti.Vector([-1.0, -sy / r2, sx / r2])
    r4 = r2 * r2
    hxx = 2.0 * sx * sy / r4
    hxy = (sy * sy - sx * sx) / r4
    hmat = ti.Matrix([[0.0, 0.0, 0.0], [0.0, hxx, hxy], [0.0, hxy, -hxx]])
    return phi, g, hmat


@ti.func
def spring_torque(phi: ti.f64, stiffness: ti.f64, preload: ti.f64):
    """Eq (1): T = K_s (θ_pre − φ) [N·m] and dT/dφ."""
    return stiffness * (preload - phi), -stiffness


@ti.func
def smooth_step(x: ti.f64, x0: ti.f64, h0: ti.f64, x1: ti.f64, h1: ti.f64):
    """Eq (4), ADAMS STEP: h0 below x0, h1 above x1, cubic in between; value and d/dx."""
    val = h0
    der = 0.0
    if x >= x1:
        val = h1
    elif x > x0:
        u = (x - x0) / (x1 - x0)
        val = h0 + (h1 - h0) * u * u * (3.0 - 2.0 * u)
        der = (h1 - h0) * 6.0 * u * (1.0 - u) / (x1 - x0)
    return val, der


@ti.func
def bistop_torque(phi: ti.f64, phi_dot: ti.f64, x1: ti.f64, x2: ti.f64, k: ti.f64,
                  e: ti.f64, cmax: ti.f64, d: ti.f64):
    """BISTOP latch torque, eqs (2)–(4) [N·m], with ∂T/∂φ and ∂T/∂φ̇.

    ADAMS reading (docs/parameters.md): free between x1 and x2; below x1 the damping
    ramps from C_max at x1 − d to 0 at x1, above x2 from 0 at x2 to C_max at x2 + d;
    the torque never pulls (max/min with 0).
    """
    t = 0.0
    dt_dphi = 0.0
    dt_dphid = 0.0
    if phi < x1:
        pen = x1 - phi
        c, dc = smooth_step(phi, x1 - d, cmax, x1, 0.0)
        val = k * pen ** e - phi_dot * c
        if val > 0.0:
            t = val
            dt_dphi = -k * e * pen ** (e - 1.0) - phi_dot * dc
            dt_dphid = -c
    elif phi > x2:
        pen = phi - x2
        c, dc = smooth_step(phi, x2, 0.0, x2 + d, cmax)
        val = -k * pen ** e - phi_dot * c
        if val < 0.0:
            t = val
            dt_dphi = -k * e * pen ** (e - 1.0) - phi_dot * dc
            dt_dphid = -c
    return t, dt_dphi, dt_dphid


@ti.func
def bistop_elastic(phi: ti.f64, x1: ti.f64, x2: ti.f64, k: ti.f64, e: ti.f64):
    """The conservative part of the BISTOP torque: K(x1 − φ)^e below x1, −K(φ − x2)^e above x2
    [N·m], and its potential K·pen^(e+1)/(e + 1) [J] (−dU/dφ is the torque). The rest of
    :func:`bistop_torque` — the damping and the never-pull clip — is the latch's
    non-conservative part (the energy ledger, tisolar.sim.system.energy)."""
    t = 0.0
    u = 0.0
    if phi < x1:
        pen = x1 - phi
        t = k * pen ** e
        u = k * pen ** (e + 1.0) / (e + 1.0)
    elif phi > x2:
        pen = phi - x2
        t = -k * pen ** e
        u = k * pen ** (e + 1.0) / (e + 1.0)
    return t, u


@ti.func
def _ramp_integrals(s: ti.f64, a: ti.f64):
    """For the cubic ramp u(s) = 3(s/a)² − 2(s/a)³ on [0, a]: u, ∫u, ∬u."""
    u = s * s / (a * a) * (3.0 - 2.0 * s / a)
    iu = s ** 3 / (a * a) - 0.5 * s ** 4 / a ** 3
    iiu = 0.25 * s ** 4 / (a * a) - 0.1 * s ** 5 / a ** 3
    return u, iu, iiu


@ti.func
def drive_force(t: ti.f64, fm: ti.f64, ramp: ti.f64, hold_end: ti.f64) -> ti.f64:
    """Eq (62) driving force F_M(t) [N] (paper: ramp 0.2 s, hold to 1 s)."""
    f = 0.0
    if t <= 0.0:
        f = 0.0
    elif t <= ramp:
        u, _, _ = _ramp_integrals(t, ramp)
        f = fm * u
    elif t <= hold_end:
        f = fm
    elif t <= hold_end + ramp:
        u, _, _ = _ramp_integrals(t - hold_end, ramp)
        f = fm * (1.0 - u)
    return f


@ti.func
def rigid_maneuver(t: ti.f64, fm: ti.f64, ramp: ti.f64, hold_end: ti.f64, mass: ti.f64):
    """Displacement [m] and velocity [m/s] of a rigid mass under F_M(t): ∬F/m, ∫F/m.

    Closed-form integrals of eq (62); the reference trajectory of the controller in the
    manoeuvre cases.
    """
    y = 0.0
    v = 0.0
    if t > 0.0:
        tt = ti.min(t, ramp)
        _, iu, iiu = _ramp_integrals(tt, ramp)
        v = fm * iu
        y = fm * iiu
        if t > ramp:
            tt = ti.min(t, hold_end) - ramp
            y += v * tt + 0.5 * fm * tt * tt
            v += fm * tt
        if t > hold_end:
            tt = ti.min(t - hold_end, ramp)
            _, iu, iiu = _ramp_integrals(tt, ramp)
            y += v * tt + 0.5 * fm * tt * tt - fm * iiu
            v += fm * tt - fm * iu
        if t > hold_end + ramp:
            y += v * (t - hold_end - ramp)
    return y / mass, v / mass
