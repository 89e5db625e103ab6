"""Revolute clearance joint: Lankarani–Nikravesh contact and modified Coulomb friction (Sect. 4).

The local coordinates are the seven that the joint touches, in the global order:
``x = (x_b, y_b, θ_b, x_0, y_0, s_x, s_y)`` (body pose; root node position and slope) and
their rates ``xd``. The sleeve centre is the body's hinge point r_i = r_b + R(θ) h; the pin
centre is the root node r_j. Readings of the text (docs/clearance.md): the normal relative velocity
is δ̇ = n·(ṙ_j − ṙ_i) (eq 52 writes positions), and the contact-point velocities include each
body's rotation (eqs 51, 53): v_t = (ṙ_j − ṙ_i)·t + ω_p R_p − ω_b R_s, with ω_p the rotation
rate of the root slope.
"""
import taichi as ti

from .worn import NO_START, worn_gap

__all__ = ["ln_normal_force", "friction_factor", "relative_motion", "contact_frame",
           "contact_force_local", "add_contact_tangent"]


@ti.func
def ln_normal_force(delta: ti.f64, delta_dot: ti.f64, delta_dot0: ti.f64, k: ti.f64, n: ti.f64,
                    ce: ti.f64) -> ti.f64:
    """Eq (55): F_N = K δⁿ [1 + 3(1 − c_e²) δ̇ / (4 δ̇⁻)] for δ > 0, never pulling [N]."""
    f = 0.0
    if delta > 0.0:
        f = k * delta ** n * (1.0 + 0.75 * (1.0 - ce * ce) * delta_dot / delta_dot0)
        f = ti.max(f, 0.0)
    return f


@ti.func
def friction_factor(vt_abs: ti.f64, v0: ti.f64, v1: ti.f64) -> ti.f64:
    """Eq (58): c_d = 0 below v0, linear to 1 at v1, 1 above."""
    c = 1.0
    if vt_abs <= v0:
        c = 0.0
    elif vt_abs < v1:
        c = (vt_abs - v0) / (v1 - v0)
    return c


@ti.func
def relative_motion(x: ti.template(), xd: ti.template(), hx: ti.f64, hy: ti.f64):
    """Eccentricity d = r_j − r_i (47) [m], its rate ḋ [m/s] (world frame) and the pin's
    rotation rate ω_p, that of the root slope [rad/s]."""
    c = ti.cos(x[2])
    s = ti.sin(x[2])
    ri = ti.Vector([x[0] + c * hx - s * hy, x[1] + s * hx + c * hy])
    vi = ti.Vector([xd[0] - xd[2] * (s * hx + c * hy), xd[1] + xd[2] * (c * hx - s * hy)])
    d = ti.Vector([x[3], x[4]]) - ri
    dd = ti.Vector([xd[3], xd[4]]) - vi
    s2 = x[5] * x[5] + x[6] * x[6]
    omega_p = (x[5] * xd[6] - x[6] * xd[5]) / s2
    return d, dd, omega_p


@ti.func
def contact_frame(x: ti.template(), xd: ti.template(), hx: ti.f64, hy: ti.f64, rs: ti.f64, rp: ti.f64,
                  clearance: ti.f64, prof: ti.template(), i: ti.i32, bins: ti.i32, worn: ti.i32,
                  phi_start: ti.f64):
    """Penetration δ [m], normal n (world), δ̇ [m/s], slip speed v_t [m/s], the sleeve's
    contact radius h = R_s + H(φ*) [m], H′(φ*) [m/rad] and the contact direction φ* in the body
    frame [rad] (where the worn profile was met; ``NO_START`` otherwise).

    A worn instance (``worn`` = 1) meets the worn profile ``prof`` (:mod:`tisolar.sim.kernels.worn`):
    ``phi_start`` is passed to :func:`tisolar.sim.kernels.worn.worn_gap` (``NO_START``: scan);
    the sleeve's contact point is P = h u + h′ t about its centre (h = R_s + H(φ*), the
    support point of the worn hole along u = n), so its velocity adds ω_b (h t − h′ u) and
    δ̇ = n·ḋ + ω_b H′, v_t = t·ḋ + ω_p R_p − ω_b h, the time derivatives of δ and of the
    contact points. An unworn instance takes the classical frame with the same arithmetic.
    """
    d, dd, omega_p = relative_motion(x, xd, hx, hy)
    dist = d.norm()
    n = d / ti.max(dist, 1e-300)
    t = ti.Vector([-n[1], n[0]])
    vt = dd.dot(t) + omega_p * rp - xd[2] * rs
    delta_dot = dd.dot(n)
    delta = dist - clearance
    arm = rs
    w1 = 0.0
    phi = NO_START
    if worn == 1 and dist > clearance:
        c = ti.cos(x[2])
        s = ti.sin(x[2])
        value, phi_w, w, w1_w = worn_gap(prof, i, bins, rs, c * d[0] + s * d[1], -s * d[0] + c * d[1], phi_start)
        phi = phi_w
        w1 = w1_w
        delta = value - clearance
        arm = rs + w
        n = ti.Vector([ti.cos(phi + x[2]), ti.sin(phi + x[2])])
        t = ti.Vector([-n[1], n[0]])
        delta_dot = dd.dot(n) + xd[2] * w1
        vt = dd.dot(t) + omega_p * rp - xd[2] * arm
    return delta, n, delta_dot, vt, arm, w1, phi


@ti.func
def contact_force_local(x: ti.template(), hx: ti.f64, hy: ti.f64, rp: ti.f64, delta: ti.f64,
                        nrm: ti.template(), delta_dot: ti.f64, vt: ti.f64, arm: ti.f64, w1: ti.f64,
                        k: ti.f64, n_exp: ti.f64, ce: ti.f64, delta_dot0: ti.f64, cf: ti.f64, v0: ti.f64,
                        v1: ti.f64):
    """Generalized contact forces on the 7 local coordinates, and F_N, F_T, from the contact
    frame of :func:`contact_frame`.

    The pin force F = −F_N n + F_T t acts at the pin's contact point Q (moment R_p F_T about
    the pin centre, applied through the root slope angle ψ = atan2(s_y, s_x)); its reaction
    acts at the sleeve's point P = h n + h′ t about the sleeve centre (moment −h F_T − h′ F_N;
    ``arm`` h = R_s and ``w1`` h′ = 0 unworn) and reaches the body through r_i(x_b, y_b, θ). Virtual work
    gives the generalized forces below.
    """
    fn = ln_normal_force(delta, delta_dot, delta_dot0, k, n_exp, ce)
    ft = -cf * friction_factor(ti.abs(vt), v0, v1) * fn * ti.math.sign(vt)
    tng = ti.Vector([-nrm[1], nrm[0]])
    f = -fn * nrm + ft * tng                       # on the pin
    c = ti.cos(x[2])
    s = ti.sin(x[2])
    s2 = x[5] * x[5] + x[6] * x[6]
    q = ti.Vector.zero(ti.f64, 7)
    q[3] = f[0]
    q[4] = f[1]
    q[5] = rp * ft * (-x[6] / s2)                  # R_p F_T δψ
    q[6] = rp * ft * (x[5] / s2)
    q[0] = -f[0]
    q[1] = -f[1]
    dri_dth = ti.Vector([-(s * hx + c * hy), c * hx - s * hy])
    q[2] = -f.dot(dri_dth) - arm * ft - fn * w1
    return q, fn, ft


@ti.func
def add_contact_tangent(mat: ti.template(), i: ti.i32, x: ti.template(), xd: ti.template(), hx: ti.f64,
                        hy: ti.f64, rs: ti.f64, rp: ti.f64, clearance: ti.f64, k: ti.f64, n_exp: ti.f64,
                        ce: ti.f64, in_contact: ti.i32, delta_dot0: ti.f64, min_impact_velocity: ti.f64,
                        cf: ti.f64, v0: ti.f64, v1: ti.f64, ck: ti.f64, cc: ti.f64):
    """mat[i, a, b] += −ck ∂q_a/∂x_b − cc ∂q_a/∂ẋ_b for the contact forces q of an unworn
    sleeve (:func:`contact_frame` then :func:`contact_force_local`), by the chain rule.

    Forward mode, one input direction at a time (x_0…x_6, then ẋ_0…ẋ_6): the shared values
    (trigonometry, the frame, F_N, F_T) are computed once, each direction costs a few dozen
    multiplications, and the code stays one copy in the kernel. While no contact is recorded
    (``in_contact`` = 0) δ̇⁻ = max(δ̇, v_min) moves with δ̇, as in :meth:`Joint.contact_force`.
    Derivatives are those of the active branch of each piecewise law (the kinks of eq 58
    and of the onset are measure-zero sets).
    """
    c = ti.cos(x[2])
    s = ti.sin(x[2])
    g = ti.Vector([-(s * hx + c * hy), c * hx - s * hy])    # ∂r_i/∂θ
    g_th = ti.Vector([-g[1], g[0]])                           # ∂²r_i/∂θ²
    d, dd, omega_p = relative_motion(x, xd, hx, hy)
    s2 = x[5] * x[5] + x[6] * x[6]
    dist = d.norm()
    n = d / ti.max(dist, 1e-300)
    t = ti.Vector([-n[1], n[0]])
    delta = dist - clearance
    delta_dot = dd.dot(n)
    dd_t = dd.dot(t)
    vt = dd_t + omega_p * rp - xd[2] * rs
    v_imp = delta_dot0
    imp_moves = 0
    if in_contact == 0:
        v_imp = ti.max(delta_dot, min_impact_velocity)
        if delta_dot > min_impact_velocity:
            imp_moves = 1
    fn = ln_normal_force(delta, delta_dot, v_imp, k, n_exp, ce)
    fn_delta = 0.0        # ∂F_N/∂δ, ∂F_N/∂δ̇, ∂F_N/∂δ̇⁻ on the branch where F_N > 0
    fn_rate = 0.0
    fn_imp = 0.0
    if fn > 0.0:
        damp = 0.75 * (1.0 - ce * ce)
        pw = delta ** n_exp
        fn_delta = k * n_exp * delta ** (n_exp - 1.0) * (1.0 + damp * delta_dot / v_imp)
        fn_rate = k * pw * damp / v_imp
        fn_imp = -k * pw * damp * delta_dot / (v_imp * v_imp)
    sg = ti.math.sign(vt)
    va = ti.abs(vt)
    cd = friction_factor(va, v0, v1)
    cd_slope = 0.0        # ∂c_d/∂|v_t| on the ramp of eq (58)
    if va > v0 and va < v1:
        cd_slope = 1.0 / (v1 - v0)
    ft = -cf * cd * fn * sg
    f = -fn * n + ft * t
    for b in range(14):
        # the seed: unit perturbation of x_b (b < 7) or of ẋ_(b−7)
        ex = ti.Vector.zero(ti.f64, 7)
        ev = ti.Vector.zero(ti.f64, 7)
        if b < 7:
            ex[b] = 1.0
        else:
            ev[b - 7] = 1.0
        d_d = ti.Vector([ex[3] - ex[0], ex[4] - ex[1]]) - ex[2] * g
        d_dd = ti.Vector([ev[3] - ev[0], ev[4] - ev[1]]) - ev[2] * g - ex[2] * xd[2] * g_th
        d_om = (ex[5] * (xd[6] - 2.0 * x[5] * omega_p) - ex[6] * (xd[5] + 2.0 * x[6] * omega_p)
                + ev[6] * x[5] - ev[5] * x[6]) / s2
        turn = t.dot(d_d) / ti.max(dist, 1e-300)    # rotation of the frame: ∂n = t·turn, ∂t = −n·turn
        d_n = t * turn
        d_t = -n * turn
        d_delta = n.dot(d_d)
        d_rate = n.dot(d_dd) + dd_t * turn
        d_vt = t.dot(d_dd) - delta_dot * turn + rp * d_om - rs * ev[2]
        d_imp = d_rate * imp_moves
        d_fn = fn_delta * d_delta + fn_rate * d_rate + fn_imp * d_imp
        d_ft = -cf * sg * (cd_slope * sg * d_vt * fn + cd * d_fn)
        d_f = -d_fn * n - fn * d_n + d_ft * t + ft * d_t
        dq = ti.Vector.zero(ti.f64, 7)
        dq[3] = d_f[0]
        dq[4] = d_f[1]
        dq[0] = -d_f[0]
        dq[1] = -d_f[1]
        inv_x6 = (ex[6] - 2.0 * x[6] * (x[5] * ex[5] + x[6] * ex[6]) / s2) / s2    # ∂(s_y/s²)
        inv_x5 = (ex[5] - 2.0 * x[5] * (x[5] * ex[5] + x[6] * ex[6]) / s2) / s2    # ∂(s_x/s²)
        dq[5] = -rp * (d_ft * x[6] / s2 + ft * inv_x6)
        dq[6] = rp * (d_ft * x[5] / s2 + ft * inv_x5)
        dq[2] = -d_f.dot(g) - ex[2] * f.dot(g_th) - rs * d_ft
        col = b % 7
        w = ck if b < 7 else cc
        for a in ti.static(range(7)):
            mat[i, a, col] = mat[i, a, col] + (-w * dq[a])
