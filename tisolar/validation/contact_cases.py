"""Validation cases of the clearance joint: contact law, static penetration,
Archard wear, the zero-clearance limit and step convergence."""
import math

import numpy as np
import taichi as ti

from ..sim.dims import Dims
from ..sim.kernels.contact import ln_normal_force
from ..sim.kernels.wear import archard_deposit, strip_half_angle
from .records import Record

__all__ = ["CONTACT_CASES"]

_imp = _wear = _peak = _unworn = None   # probe fields, allocated after Taichi starts


def _ensure_fields():
    global _imp, _wear, _peak, _unworn
    if _imp is None:
        from ..sim import backend
        backend.init(backend.current_arch() or "cpu")
        _imp = ti.field(ti.f64, shape=4)
        _wear = ti.field(ti.f64, shape=(1, 360))
        _peak = ti.field(ti.f64, shape=2)
        _unworn = ti.field(ti.f64, shape=(1, 360))


@ti.kernel
def _impact(m: ti.f64, v0: ti.f64, k: ti.f64, n: ti.f64, ce: ti.f64, dt: ti.f64):
    """A mass m hits a wall at v0 through eq (55); classical RK4 until it separates."""
    x = 0.0
    v = v0
    t = 0.0
    while not (x < 0.0 and v < 0.0 and t > 0.0):
        k1x = v
        k1v = -ln_normal_force(x, v, v0, k, n, ce) / m
        k2x = v + 0.5 * dt * k1v
        k2v = -ln_normal_force(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v, v0, k, n, ce) / m
        k3x = v + 0.5 * dt * k2v
        k3v = -ln_normal_force(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v, v0, k, n, ce) / m
        k4x = v + dt * k3v
        k4v = -ln_normal_force(x + dt * k3x, v + dt * k3v, v0, k, n, ce) / m
        x += dt * (k1x + 2 * k2x + 2 * k3x + k4x) / 6.0
        v += dt * (k1v + 2 * k2v + 2 * k3v + k4v) / 6.0
        t += dt
    _imp[0] = -v / v0
    _imp[1] = t


def _scipy_restitution(m, v0, k, n, ce):
    from scipy.integrate import solve_ivp

    def rhs(t, y):
        x, v = y
        f = k * x ** n * (1 + 0.75 * (1 - ce ** 2) * v / v0) if x > 0 else 0.0
        return [v, -max(f, 0.0) / m]

    def out(t, y):
        return y[0]
    out.terminal, out.direction = True, -1
    t_c = 3.0 * (m / (k * math.sqrt(v0))) ** 0.4          # Hertz contact time scale
    sol = solve_ivp(rhs, (0, 100 * t_c), [1e-30, v0], events=out, rtol=1e-12, atol=1e-20, max_step=t_c / 200)
    return -sol.y_events[0][0][1] / v0, sol.t_events[0][0]


def case_ln_restitution(ctx):
    _ensure_fields()
    m, k, n = 35.0, 7.39e10, 1.5              # the panel's mass on the paper's contact law
    recs = []
    for ce in (0.9, 0.5):
        for v0 in (0.01, 0.1):
            e_ref, t_ref = _scipy_restitution(m, v0, k, n, ce)
            _impact(m, v0, k, n, ce, t_ref / 20000)
            recs.append(Record(f"ln_restitution_ce{ce}_v{v0}", float(_imp[0]), e_ref, 1e-6, "-",
                               f"effective restitution of eq (55) for nominal c_e = {ce} at {v0} m/s "
                               f"(scipy Radau-free RK45 to rtol 1e-12: {e_ref:.5f}; the LN law's effective "
                               f"value exceeds c_e at low c_e, a known property)",
                               "RK4 with 20000 steps over the contact: truncation ≪ 1e-6"))
    return recs


def case_archard(ctx):
    """Constant load and sliding speed, the contact centred on a bin: the central bin's depth
    against the closed form of the continuous Winkler pressure (kernels/wear.py), which for the
    parabola p = p₀(1 − u²/u₀²), p₀ = 3F/(4 L R u₀), averages to p₀(1 − Δφ²/(12 u₀²)) over a bin
    of width Δφ: h = (K_W/H) s p₀ (1 − Δφ²/(12 u₀²))."""
    _ensure_fields()
    fn, v, t_total, steps = 200.0, 0.02, 10.0, 1000
    k_w, hard, rs, rp, length, k_c = 6e-4, 0.93e9, 0.0102, 0.01, 0.05, 7.39e10
    c = rs - rp
    delta = (fn / k_c) ** (1 / 1.5)
    width = 2 * math.pi / 360
    angle = -math.pi + 200.5 * width

    @ti.kernel
    def run():
        for _ in range(1):
            half = strip_half_angle(delta, c + delta, c)
            for s in range(steps):
                archard_deposit(_wear, 0, 360, angle, half, fn, v * t_total / steps, k_w / hard, length, 1.0, rs,
                                _unworn, 0)
            _peak[0] = half
    _wear.fill(0.0)
    _unworn.fill(0.0)
    run()
    u0 = float(_peak[0])
    p0 = 3 * fn / (4 * length * rs * u0)
    depth = float(_wear.to_numpy()[0].max())
    ref = k_w / hard * p0 * v * t_total * (1 - width ** 2 / (12 * u0 ** 2))
    return [Record("archard_constant_load", depth, ref, 1e-12, "m",
                   f"Archard h = (K_W/H) s p̄ with the Winkler pressure of the force law (peak p₀ = {p0:.4g} Pa, "
                   f"strip half-angle u₀ = √(2δ/|d|) = {math.degrees(u0):.2f}°) averaged over the centre bin, "
                   f"s = {v * t_total} m",
                   "exact arithmetic up to round-off of 1000 increments")]


def case_wear_volume(ctx):
    """Archard's volume is kept for every strip width: the deposit over the bins equals
    (K_W/H) F_N s to round-off for loads 0.1 N – 1 kN (the force law's own strip, 1.3–27 bins
    wide on the paper's joint) and for strips from 0.1 to 20 bins wide at any centre."""
    _ensure_fields()
    k_w, hard, rs, length, k_c, bins = 6e-4, 0.93e9, 0.0102, 0.05, 7.39e10, 360
    c = 2e-4
    width = 2 * math.pi / bins
    rng = np.random.default_rng(7)
    cases = [(f, math.sqrt(2 * (f / k_c) ** (1 / 1.5) / (c + (f / k_c) ** (1 / 1.5)))) for f in np.geomspace(0.1, 1e3, 9)]
    cases += [(50.0, nb * width / 2) for nb in (0.1, 0.3, 1.0, 2.5, 7.0, 20.0)]
    worst = 0.0
    widths = []
    for fn, half in cases:
        for centre in (-math.pi + 0.5 * width, rng.uniform(-math.pi, math.pi), math.pi - 1e-9):
            _wear.fill(0.0)
            _deposit_once(centre, half, fn, 0.01, k_w / hard, length, rs)
            vol = length * rs * width * float(_wear.to_numpy()[0].sum())
            ref = k_w / hard * fn * 0.01
            worst = max(worst, abs(vol - ref) / ref)
        widths.append(2 * half / width)
    ctx["wear_volume"] = (worst, min(widths), max(widths))
    return [Record("wear_volume_identity", worst, 0.0, 1e-12, "-",
                   f"max |V − (K_W/H) F_N s| / ((K_W/H) F_N s) over {len(cases)} strips × 3 centres (one on a bin "
                   f"edge at ±π): loads 0.1 N – 1 kN and strips {min(widths):.2g}–{max(widths):.3g} bins wide",
                   "the bins' shares telescope: round-off of a sum of ≤ 30 terms")]


def winkler_force(delta: float, *, k: float = 7.39e10, rs: float = 0.0102, rp: float = 0.01,
                  length: float = 0.05) -> tuple[float, float]:
    """The normal force [N] of a linear Winkler foundation over the exact overlap of a pin (R_p)
    at eccentricity c + δ in a round sleeve (R_s), and the overlap's half-angle [rad].

    The radial overlap along the ray at ψ from the pin's direction is g(ψ) = e cos ψ +
    √(R_p² − e² sin²ψ) − R_s; the pressure k′ g over the hinge length L projects onto the
    normal as F = 2 L R_s k′ ∫₀^ψ₀ g cos ψ dψ, with k′ = 3K √κ₀/(4√2 L R_s), κ₀ = c (1 + c/R_p), the
    foundation whose small-δ force is K δ^1.5 (kernels/wear.py)."""
    from scipy.integrate import quad
    from scipy.optimize import brentq
    c = rs - rp
    e = c + delta
    kp = 3 * k * math.sqrt(c * (1 + c / rp)) / (4 * math.sqrt(2) * length * rs)

    def g(ps):
        return e * math.cos(ps) + math.sqrt(rp * rp - (e * math.sin(ps)) ** 2) - rs
    psi0 = brentq(g, 0.0, 1.0, xtol=1e-15)
    val, _ = quad(lambda ps: g(ps) * math.cos(ps), 0.0, psi0, epsabs=0.0, epsrel=1e-12)
    return 2 * length * kp * rs * val, psi0


def case_winkler_law(ctx):
    """The force law and the wear pressure are one law: a linear elastic foundation over the
    exact pin–sleeve overlap gives back eq (55)'s F = K δ^1.5 (the exponent, and the force at
    1 kN), and the strip half-angle √(2δ/κ) the wear deposit uses is the overlap's own."""
    k, rs, rp = 7.39e10, 0.0102, 0.01
    c = rs - rp
    deltas = np.geomspace((0.1 / k) ** (2 / 3), (100 / k) ** (2 / 3), 20)
    forces = [winkler_force(d)[0] for d in deltas]
    slope = float(np.polyfit(np.log(deltas), np.log(forces), 1)[0])
    d1k = (1e3 / k) ** (2 / 3)
    f1k, psi0 = winkler_force(d1k)
    kappa = (c + d1k) * (1 + (c + d1k) / rp)
    u0 = math.sqrt(2 * d1k / kappa)
    ctx["winkler"] = dict(slope=slope, force_ratio=f1k / (k * d1k ** 1.5), u0=u0, psi0=psi0)
    why = "the small-angle expansion's O(δ/c) term: δ/c = 2.8 % at 1 kN"
    return [Record("winkler_force_exponent", slope, 1.5, 1e-3, "-",
                   "d ln F/d ln δ of the Winkler foundation over the exact overlap, least squares over 0.1–100 N",
                   "the exponent falls as 1.5 − δ/(2c): 1.4993 measured; 1e-3 is that term at 100 N"),
            Record("winkler_force_1kN", f1k, k * d1k ** 1.5, 0.025, "N",
                   "Winkler force over the exact overlap vs K δ^1.5 at δ = (1 kN/K)^(2/3)",
                   f"{why} (measured 1.8 %)"),
            Record("winkler_strip_half_angle_1kN", u0, psi0, 5e-3, "rad",
                   "√(2δ/κ), κ = |d|(1 + |d|/R_p), against the exact overlap's root at 1 kN",
                   f"{why} (measured 2.4e-3)")]


@ti.kernel
def _deposit_once(centre: ti.f64, half: ti.f64, fn: ti.f64, slip: ti.f64, kh: ti.f64, length: ti.f64, rs: ti.f64):
    for _ in range(1):
        archard_deposit(_wear, 0, 360, centre, half, fn, slip, kh, length, 1.0, rs, _unworn, 0)


def case_pin_static(ctx):
    from ..sim.engine import get_engine
    from .instances import cantilever_params
    force = 1000.0
    p = cantilever_params(**{"joint.kind": "clearance", "tip_load.force_x": force})
    eng = get_engine([p])
    ig, st = eng.integrator, eng.state
    ig.initialize()
    q = st.q.to_numpy()
    nodes = (eng.dims.q_count - 3) // 4
    for k in range(nodes):        # start with the pin touching the sleeve (+x side), 0.1 µm in
        q[0, Dims.node_base(k)] += p.joint.clearance + 1e-7
    st.q.from_numpy(q)
    eng.statics.static_solve(load_steps=1, max_iter=100, require=True)
    q = st.q.to_numpy()[0]
    d = math.hypot(q[3] - p.body.hinge_x, q[4] - p.body.hinge_y)
    k = p.joint.effective_stiffness
    return [Record("pin_static_penetration", d - p.joint.clearance, (force / k) ** (1 / 1.5), 1e-8, "m",
                   f"Hertz penetration (F/K)^(1/n) under a {force:.0f} N pull along the panel "
                   f"(K = {k:.3g} N/m^1.5)",
                   "static Newton to 1e-12 m; friction is inactive at rest")]


def _cj_run(overrides, t_end, names=("CJ-M",)):
    from ..params import preset
    from ..sim.runner import simulate
    return simulate([preset(nm, ov) for nm, ov in zip(names, overrides)], t_end=t_end, output_dt=0.01)


def case_clearance_zero_limit(ctx):
    # CJ-M with a 1 µm clearance vs IJ-M: the body rotation and panel tip histories converge
    t_end = 5.0
    res = _cj_run([{"joint.sleeve_radius": 0.01 + 1e-6}, {}], t_end, names=("CJ-M", "IJ-M"))
    a, b = res.instance(0), res.instance(1)
    tb = b["t"].to_numpy()

    def on_b(col):   # the adaptive instance records at its own step times: interpolate
        return np.interp(tb, a["t"].to_numpy(), a[col].to_numpy())
    dth = np.max(np.abs(on_b("body_theta") - b["body_theta"])) / np.max(np.abs(b["body_theta"]))
    dtip = np.max(np.abs(on_b("tip_y_rel") - b["tip_y_rel"])) / np.max(np.abs(b["tip_y_rel"]))
    ctx["zero_limit"] = (dth, dtip)
    return [Record("clearance_zero_limit", max(dth, dtip), 0.0, 1e-3, "-",
                   "max relative difference of body rotation and tip deflection histories (0–5 s, "
                   "CJ-M with c = 1 µm vs IJ-M)",
                   "measured 4.7e-5: the residual is the 1 µm play plus the contact compliance "
                   "(penetration (F/K)^(2/3) ≈ 1e-7 m at 20 N); 20× margin")]


def case_clearance_dt_convergence(ctx):
    """Step convergence of CJ-M's peak contact force and wear depth, as ensemble means.

    The pin rattles between the sleeve walls: single impacts are chaotic, so a single peak
    changes with any change of the step sequence (even a reordering of floating-point
    operations; over members differing by 1e-6 in friction, σ/mean ≈ 10–12 %, docs/clearance.md).
    The record therefore compares means over 24 such members at dt_max = 1e-3 s and 5e-4 s: a
    difference of two 24-member means has σ ≈ 12 %·√(2/24) ≈ 3.5 %, and the 10 % bound is ~3σ.
    """
    from ..params import preset
    from ..sim.runner import simulate
    members = 24
    t_end = 5.0
    params = [preset("CJ-M", {"joint.friction_coefficient": 0.15 * (1 + 1e-6 * k), "integrator.dt": dt})
              for dt in (1e-3, 5e-4) for k in range(members)]
    s = simulate(params, t_end=t_end, output_dt=0.05).summary
    f = s["max_abs_contact_force"].to_numpy().reshape(2, members)
    w = s["max_wear_depth"].to_numpy().reshape(2, members)
    ctx["dt_convergence"] = dict(force=f, wear=w, steps=s["steps"].to_numpy().reshape(2, members))
    spread = f"member spread {f.min():.0f}–{f.max():.0f} N, σ/mean {f.std() / f.mean():.1%}"
    return [Record("clearance_dt_convergence_force", float(f[0].mean()), float(f[1].mean()), 0.10, "N",
                   f"mean over {members} members of CJ-M's peak contact force (every step, 0–5 s) with dt_max "
                   f"halved to 5e-4 s ({spread})",
                   "~3σ of the difference of two 24-member means of a chaotic peak"),
            Record("clearance_dt_convergence_wear", float(w[0].mean()), float(w[1].mean()), 0.02, "m",
                   f"mean over {members} members of CJ-M's max wear depth (0–5 s) with dt_max halved",
                   "the accumulated wear averages over the impacts: a single member spreads 2.7 % "
                   "(max − min) over five step refinements, a 24-member mean about √24 ≈ 5× less")]


CONTACT_CASES = {
    "ln_restitution": case_ln_restitution,
    "archard_constant_load": case_archard,
    "wear_volume_identity": case_wear_volume,
    "winkler_law": case_winkler_law,
    "pin_static_penetration": case_pin_static,
    "clearance_zero_limit": case_clearance_zero_limit,
    "clearance_dt_convergence": case_clearance_dt_convergence,
}
