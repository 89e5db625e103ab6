"""Validation of the worn sleeve and of wear over a mission: contact with a worn
profile against geometry, Archard over cycles, extrapolation convergence, zero wear."""

import math

import numpy as np
import taichi as ti

from ..sim.kernels.contact import contact_force_local, contact_frame
from ..sim.kernels.wear import archard_deposit, strip_half_angle
from ..sim.kernels.worn import NO_START, profile_value
from .records import Record

__all__ = ["WEAR_CASES", "worn_contact", "MAX_PROBE_BINS"]

MAX_PROBE_BINS = 3600
_prof = _xin = _out = None   # probe fields, allocated after Taichi starts


def _ensure_fields():
    global _prof, _xin, _out
    if _prof is None:
        from ..sim import backend
        backend.init(backend.current_arch() or "cpu")
        _prof = ti.field(ti.f64, shape=(1, MAX_PROBE_BINS))
        _xin = ti.field(ti.f64, shape=14)
        _out = ti.field(ti.f64, shape=17)


@ti.kernel
def _probe(hx: ti.f64, hy: ti.f64, rs: ti.f64, rp: ti.f64, k: ti.f64, n_exp: ti.f64, ce: ti.f64, dd0: ti.f64,
           cf: ti.f64, fv0: ti.f64, fv1: ti.f64, bins: ti.i32, worn: ti.i32):
    x = ti.Vector.zero(ti.f64, 7)
    xd = ti.Vector.zero(ti.f64, 7)
    for a in ti.static(range(7)):
        x[a] = _xin[a]
        xd[a] = _xin[7 + a]
    delta, nrm, ddot, vt, arm, h1, phi = contact_frame(x, xd, hx, hy, rs, rp, rs - rp, _prof, 0, bins, worn, NO_START)
    q, fn, ft = contact_force_local(x, hx, hy, rp, delta, nrm, ddot, vt, arm, h1, k, n_exp, ce, dd0, cf, fv0, fv1)
    for a in ti.static(range(7)):
        _out[a] = q[a]
    _out[7] = fn
    _out[8] = ft
    _out[9] = delta
    _out[10] = nrm[0]
    _out[11] = nrm[1]
    _out[12] = ddot
    _out[13] = vt
    _out[14] = arm
    _out[15] = h1
    _out[16] = phi


PROBE_HINGE = (0.05, -0.02)
"""The hinge point h on the body [m] of the probe's local coordinates."""


def worn_contact(profile, x, xd=None, *, hinge=PROBE_HINGE, rs=0.0102, rp=0.01, k=7.39e10, n_exp=1.5, ce=0.9,
                 delta_dot0=0.01, friction=0.0, friction_v=(1e-4, 1e-3), worn=True) -> dict:
    """The clearance joint's contact on one set of local coordinates (x_b, y_b, θ, x_0, y_0,
    s_x, s_y) and rates, with the sleeve worn by ``profile`` (bins,) [m]: the kernels'
    own functions, for tests and records. Returns q (7,), fn, ft, delta, normal (2,),
    delta_dot, vt, arm, arm_slope, phi."""
    _ensure_fields()
    prof = np.asarray(profile, float)
    if not 8 <= prof.size <= MAX_PROBE_BINS:
        raise ValueError(f"profile: {prof.size} bins, 8 … {MAX_PROBE_BINS} allowed")
    full = np.zeros((1, MAX_PROBE_BINS))
    full[0, :prof.size] = prof
    _prof.from_numpy(full)
    xin = np.zeros(14)
    xin[:7] = x
    if xd is not None:
        xin[7:] = xd
    _xin.from_numpy(xin)
    _probe(hinge[0], hinge[1], rs, rp, k, n_exp, ce, delta_dot0, friction, friction_v[0], friction_v[1],
           prof.size, int(worn))
    o = _out.to_numpy()
    return dict(q=o[:7].copy(), fn=o[7], ft=o[8], delta=o[9], normal=o[10:12].copy(), delta_dot=o[12],
                vt=o[13], arm=o[14], arm_slope=o[15], phi=o[16])


def local_coordinates(d_body, *, theta=0.3, hinge=PROBE_HINGE, body=(0.1, 0.2), slope_angle=0.4):
    """Local joint coordinates that put the pin centre at ``d_body`` from the sleeve centre
    (body frame) with the body rotated by ``theta`` [rad]."""
    c, s = math.cos(theta), math.sin(theta)
    ri = np.array(body) + np.array([c * hinge[0] - s * hinge[1], s * hinge[0] + c * hinge[1]])
    rj = ri + np.array([c * d_body[0] - s * d_body[1], s * d_body[0] + c * d_body[1]])
    return np.array([body[0], body[1], theta, rj[0], rj[1], math.cos(slope_angle), math.sin(slope_angle)])


def bin_centres(bins: int) -> np.ndarray:
    return -math.pi + (np.arange(bins) + 0.5) * 2 * math.pi / bins


def eccentric_profile(bins: int, a: float, phi_a: float, rs: float) -> np.ndarray:
    """Wear depth per bin of a sleeve worn into a circle of radius R_s + a whose centre moved
    by a along φ_a (so it touches the original at φ_a + π): r(φ) − R_s, exact polar form."""
    ph = bin_centres(bins) - phi_a
    return a * np.cos(ph) + np.sqrt((rs + a) ** 2 - (a * np.sin(ph)) ** 2) - rs


def case_worn_geometry(ctx):
    """(d) A pin in a worn sleeve against geometry: penetration and normal (i) in an eccentric
    circle (the direct answer |d − a u_a| − (R_s + a − R_p) along d − a u_a) and (ii) in an
    ellipse (semi-axes R_s + a, R_s), whose exact support function √(A² cos² + B² sin²)
    gives δ = max_φ [d·u + R_p − h(φ)] by a dense scan of 2·10⁶ directions."""
    rs, rp, bins, a = 0.0102, 0.01, 360, 50e-6
    recs = []
    worst_d = worst_n = 0.0
    for phi_a in (0.7, -2.0):
        prof = eccentric_profile(bins, a, phi_a, rs)
        centre = a * np.array([math.cos(phi_a), math.sin(phi_a)])
        for ang, pen in ((phi_a, 5e-6), (phi_a + 0.6, 3e-6), (phi_a + 1.5, 8e-6)):
            u = np.array([math.cos(ang), math.sin(ang)])
            # place the pin so that the direct penetration is `pen` along u from the hole's centre
            d = centre + (rs + a - rp + pen) * u
            r = worn_contact(prof, local_coordinates(d), rs=rs, rp=rp)
            nb = np.array([math.cos(r["phi"]), math.sin(r["phi"])])
            worst_d = max(worst_d, abs(r["delta"] - pen))
            worst_n = max(worst_n, math.acos(min(1.0, float(nb @ u))))
    h = 2 * math.pi / bins
    smooth1 = a * (1 - math.cos(h)) / 3          # the B-spline's loss on the cos φ mode of amplitude a
    recs.append(Record("worn_eccentric_penetration", worst_d, 0.0, 1.2 * smooth1, "m",
                       "max |δ − δ_direct| over 6 pin positions in two eccentric-circle sleeves (a = 50 µm, "
                       "penetrations 3–8 µm, 360 bins)",
                       f"the cubic B-spline on the bins shrinks a cos φ mode of amplitude a by a(1 − cos h)/3 = "
                       f"{smooth1:.3g} m at h = 1°; the error is that smoothing (measured within 1 % of it), "
                       "tolerance 1.2× it"))
    recs.append(Record("worn_eccentric_normal", worst_n, 0.0, 1e-4, "rad",
                       "max angle between the contact normal and the direct normal (same positions)",
                       "normal error ≈ profile slope error / |d| ≈ 1e-9/2.5e-4: ≪ 1e-4"))
    # ellipse A = R_s + a (along x of the body), B = R_s: r(φ) = AB/√(B² cos² + A² sin²)
    A, B = rs + a, rs
    ph = bin_centres(bins)
    prof = A * B / np.sqrt((B * np.cos(ph)) ** 2 + (A * np.sin(ph)) ** 2) - rs
    dense = np.linspace(-math.pi, math.pi, 2_000_001)
    support = np.sqrt((A * np.cos(dense)) ** 2 + (B * np.sin(dense)) ** 2)
    worst = 0.0
    for ang in (0.0, 0.5, 1.2):
        d = (A - rp + 4e-6) * np.array([math.cos(ang), math.sin(ang)])
        gap = d[0] * np.cos(dense) + d[1] * np.sin(dense) + rp - support
        ref = float(gap.max())
        r = worn_contact(prof, local_coordinates(d), rs=rs, rp=rp)
        worst = max(worst, abs(r["delta"] - ref))
    smooth2 = 0.5 * a * (1 - math.cos(2 * h)) / 3   # the ellipse's profile is ≈ (a/2)(1 + cos 2φ)
    recs.append(Record("worn_ellipse_penetration", worst, 0.0, 1.2 * smooth2, "m",
                       "max |δ − δ_direct| for a pin in an ovalised sleeve (ellipse, semi-axes R_s + 50 µm and "
                       "R_s), three directions, against the ellipse's exact support function",
                       f"the B-spline's loss on the cos 2φ mode of amplitude a/2, (a/2)(1 − cos 2h)/3 = {smooth2:.3g} m "
                       "(measured within 1 % of it); the support function's second-order form adds O(w′³/R²) "
                       "≈ 1e-14 m; tolerance 1.2× the smoothing"))
    ctx["worn_geometry"] = (worst_d, worst_n, worst)
    return recs


WEAR_CASES = {
    "worn_geometry": case_worn_geometry,
}


_geo = _dw = None


def _ensure_cycle_fields(bins):
    global _geo, _dw
    if _geo is None or _geo.shape[1] != bins:
        from ..sim import backend
        backend.init(backend.current_arch() or "cpu")
        _geo = ti.field(ti.f64, shape=(1, bins))
        _dw = ti.field(ti.f64, shape=(1, bins))


@ti.kernel
def _rotating_load_cycle(bins: ti.i32, fn: ti.f64, slip_per_bin: ti.f64, k_over_h: ti.f64, rs: ti.f64,
                         length: ti.f64, contact_k: ti.f64, clearance: ti.f64, worn: ti.i32):
    """One cycle of a load F that turns once around the sleeve, slipping s/bins at each bin
    centre, pressed with the force law's own (Winkler) strip on the sleeve as worn so far."""
    for _ in range(1):
        delta = (fn / contact_k) ** (1.0 / 1.5)
        for k in range(bins):
            phi = -math.pi + (k + 0.5) * 2.0 * math.pi / bins
            w, _w1, _w2 = profile_value(_geo, 0, bins, phi)
            half = strip_half_angle(delta, clearance + w + delta, clearance + w)
            archard_deposit(_dw, 0, bins, phi, half, fn, slip_per_bin, k_over_h, length, 1.0, rs, _geo, worn)


def archard_rotating_load_depth(cycles, *, fn, slip, k_over_h, rs, length):
    """Closed form of the uniform wear depth h(N) under a rotating load: Archard's volume per
    cycle, (K/H) F s, spread over the ring's arc 2π (R_s + h) and the hinge length L, gives
    dh/dN = A/(R_s + h), A = (K/H) F s/(2π L), so h(N) = √(R_s² + 2AN) − R_s."""
    a = k_over_h * fn * slip / (2 * math.pi * length)
    return math.sqrt(rs * rs + 2 * a * cycles) - rs


def case_life_archard(ctx):
    """(a) Constant load and slip over N cycles: the life loop on a rotating-load duty cycle
    against Archard's closed form on the growing sleeve radius."""
    from ..life.mission import LifeSettings, extrapolate_wear
    bins, fn, slip = 360, 1.0, 0.05
    k_w, hard, rs, rp, length, k_c = 6e-4, 0.93e9, 0.0102, 0.01, 0.05, 7.39e10
    _ensure_cycle_fields(bins)
    kh = k_w / hard
    c = rs - rp

    def cycle(active, W):
        out = np.zeros_like(W)
        for j in range(len(active)):
            _geo.from_numpy(W[j][None])
            _dw.fill(0.0)
            _rotating_load_cycle(bins, fn, slip / bins, kh, rs, length, k_c, c, int(W[j].max() > 0))
            out[j] = _dw.to_numpy()[0]
        return out, [dict(status="finished")] * len(active)
    per_cycle = archard_rotating_load_depth(1.0, fn=fn, slip=slip, k_over_h=kh, rs=rs, length=length)
    cycles = float(round(0.5 * c / per_cycle))              # the sleeve wears half a clearance
    recs = []
    errs = {}
    for beta in (0.01, 0.005):
        st = extrapolate_wear(cycle, np.array([c]), bins, LifeSettings(cycles=cycles, max_update_fraction=beta,
                                                                        max_updates=1000))
        depth = float(st["W"].max())
        ref = archard_rotating_load_depth(cycles, fn=fn, slip=slip, k_over_h=kh, rs=rs, length=length)
        errs[beta] = (depth - ref) / ref
        if beta == 0.01:
            recs.append(Record("life_archard_rotating_load", depth, ref, beta * c / rs, "m",
                               f"uniform sleeve wear after {cycles:.4g} cycles of a 1 N load turning once per cycle "
                               f"with {slip} m of slip (depth ½ c): Archard's volume on the sleeve's growing "
                               f"radius, in closed form ({int(st['updates'][0])} updates of ≤ {beta:.0%} c)",
                               "explicit Euler in the cycle count (updates of Δh ≤ β c in depth): relative error "
                               "Δh/(2 (R_s + h)) ≈ 9.7e-5 predicted; tolerance β c/R_s, twice that"))
    recs.append(Record("life_archard_first_order", errs[0.01] / errs[0.005], 2.0, 0.05, "-",
                       "ratio of the extrapolation errors at β = 1 % and 0.5 % of c: the scheme is first order",
                       "Euler's error ∝ β; the 5 % allows the O(β²) term"))
    ctx["life_archard"] = errs
    return recs


def _life_cj(beta, members, cycles, wear_coefficient=None, t_end=1.0):
    import pandas as pd

    from ..life.mission import LifeSettings, run_life
    from ..study.spec import EnsembleStudy
    table = pd.DataFrame({"joint.friction_coefficient": 0.15 * (1 + 1e-6 * np.arange(members))})
    over = {} if wear_coefficient is None else {"wear.wear_coefficient": wear_coefficient}
    study = EnsembleStudy(params=table, base="CJ-M", t_end=t_end, output_dt=0.05, overrides=over, name="life_record")
    return run_life(study, LifeSettings(cycles=cycles, max_update_fraction=beta), progress=False)


def case_life_extrapolation_convergence(ctx):
    """(b) The simulated duty cycle (CJ-M, 1 s) extrapolated over 2e6 cycles (the wear record's
    peak ~6 % of the clearance), with β = 2 % and 1 %: the mean final depth over 4 members
    changes by less than the bound (measured 0.69 %, 2026-12-17)."""
    cycles, members = 2.0e6, 4
    a = _life_cj(0.02, members, cycles).summary["life_wear_depth"].to_numpy()
    b = _life_cj(0.01, members, cycles).summary["life_wear_depth"].to_numpy()
    ctx["life_convergence"] = (a, b)
    return [Record("life_extrapolation_convergence", float(a.mean()), float(b.mean()), 0.05, "m",
                   f"mean over {members} CJ-M members of the sleeve's wear depth after {cycles:.0e} one-second "
                   "duty cycles (manoeuvre), β = 2 % vs 1 % of the clearance per update",
                   "Euler's error ≈ β/4 ≈ 0.5 % plus the cycle-to-cycle scatter of a chaotic cycle's wear "
                   "(±10 % per cycle, averaged over the updates and members): 5 %")]


def case_life_zero_wear(ctx):
    """(c) A zero wear coefficient leaves the sleeve unworn: the life study's duty cycle is
    the unworn joint's run bit for bit."""
    from ..params import preset
    from ..sim.runner import simulate
    res = _life_cj(0.01, 2, 1e6, wear_coefficient=0.0)
    plain = simulate([preset("CJ-M", {"wear.wear_coefficient": 0.0, "joint.friction_coefficient": 0.15 * (1 + 1e-6 * k)})
                      for k in range(2)], t_end=1.0, output_dt=0.05).summary
    cols = ["max_abs_contact_force", "max_abs_body_theta", "impacts", "slip_distance"]
    u = res.updates.sort_values("instance")
    diff = max(float(np.max(np.abs(u[c].to_numpy() - plain[c].to_numpy()))) for c in cols)
    worn = float(res.summary["life_wear_depth"].max())
    return [Record("life_zero_wear_bit_for_bit", diff + worn, 0.0, 0.0, "-",
                   "max difference of the life cycle's contact force, attitude, impacts and slip from the plain "
                   "unworn run, plus the life wear depth, with K_W = 0 (one update covers the mission)",
                   "no wear, no geometry change: the unworn code path, exactly")]


WEAR_CASES.update({
    "life_archard": case_life_archard,
    "life_extrapolation_convergence": case_life_extrapolation_convergence,
    "life_zero_wear": case_life_zero_wear,
})
