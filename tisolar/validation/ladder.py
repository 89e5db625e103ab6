"""The validation ladder (docs/validation.md): each rung a named record with a stated reference.

``run_ladder(out_dir)`` writes ``validation.json`` (a list of records), ``report.md`` and
plots. Every tolerance says why it is what it is (method order, mesh, step size).
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Callable

import numpy as np

from ..sim.dims import Dims
from ..params import InstanceParams, preset
from ..io.files import write_text
from ..sim.thermal import steady_curvature
from .contact_cases import CONTACT_CASES
from .energy_cases import ENERGY_CASES
from .peer_clearance import PEER_CASES
from .wear_cases import WEAR_CASES
from .instances import cantilever_params, free_floating_params
from .records import Record
from .references import arc_tip, cantilever_frequencies, elastica_tip, thermal_column_reference

__all__ = ["run_ladder", "CASES", "cantilever_params", "free_floating_params",
           "cantilever_modes"]


def _tip_static(p: InstanceParams, *, load_steps=1, t_eval=0.0):
    from ..sim.engine import get_engine
    eng = get_engine([p])
    eng.integrator.initialize()
    eng.statics.static_solve(t_eval=t_eval, load_steps=load_steps, require=True)
    q = eng.state.q.to_numpy()[0]
    tip = Dims.node_base(p.panel.elem_count)
    return q[tip] - p.body.hinge_x, q[tip + 1] - p.body.hinge_y, q


def case_cantilever_tip_small_load(ctx) -> list[Record]:
    p0 = cantilever_params()
    ei, length = p0.section.ei, p0.panel.length
    w_ref = 1e-3 * length / 8                    # tiny: geometric nonlinearity ~ (w/L)² ≈ 1.6e-8
    load = 3.0 * ei * w_ref / length ** 3
    _, w, _ = _tip_static(cantilever_params(**{"tip_load.force_y": load}))
    return [Record("cantilever_tip_small_load", w, load * length ** 3 / (3 * ei), 1e-6, "m",
                   "P L³ / (3 EI), Euler–Bernoulli",
                   "cubic Hermite elements are exact for this load; the remaining error is the "
                   "geometric nonlinearity O((w/L)²) ≈ 2e-8")]


def case_cantilever_tip_large_load(ctx) -> list[Record]:
    p0 = cantilever_params()
    ei, length = p0.section.ei, p0.panel.length
    k = 2.0                                       # P L² / EI: tip rotation ≈ 40°
    u_ref, w_ref = elastica_tip(k)
    u, w, q = _tip_static(cantilever_params(**{"tip_load.force_y": k * ei / length ** 2}), load_steps=10)
    ctx["elastica"] = (q, p0, k)
    mesh = ("mesh error of 8 cubic elements at a 40° tip rotation: measured 1.0e-3 in w and "
            "2.9e-4 in x, falling to 1.4e-5 and 8.8e-6 with 16 elements (docs/validation.md), so "
            "it is discretisation error; the axial stretch P/EA = 5e-6 is negligible; 2× margin")
    return [Record("cantilever_tip_large_load", w / length, w_ref, 2e-3, "-",
                   "inextensible elastica, scipy solve_bvp (tol 1e-10), tip w/L at P L²/EI = 2", mesh),
            Record("cantilever_tip_large_load_axial", u / length, 1.0 - u_ref, 1e-3, "-",
                   "elastica tip x/L at P L²/EI = 2", mesh)]


def cantilever_modes(p: InstanceParams, count: int = 3) -> np.ndarray:
    """Lowest natural frequencies [rad/s] of the linearisation at the reference configuration."""
    from scipy.linalg import eigh, null_space

    from ..sim.engine import get_engine
    eng = get_engine([p])
    ig = eng.integrator
    ig.initialize()
    nq = eng.dims.q_count
    mmat, _ = eng.statics.assemble_all(0.0, 1.0, 0.0, 0.0, 1.0)
    kmat, _ = eng.statics.assemble_all(0.0, 0.0, 0.0, 1.0, 1.0)
    m, k = mmat[0][:nq, :nq], kmat[0][:nq, :nq]
    g = kmat[0][nq:nq + 3, :nq]
    if p.joint.kind != "fixed":
        g = g[:2]
    if p.body.fixed:
        g = np.vstack([g, np.eye(nq)[:3]])
    z = null_space(g)
    w2 = eigh(z.T @ k @ z, z.T @ m @ z, eigvals_only=True)
    w2 = np.sort(w2[w2 > 1e-9 * np.max(w2)])
    return np.sqrt(w2[:count])


def case_cantilever_freqs(ctx) -> list[Record]:
    p = cantilever_params()
    sp = p.section
    ref = cantilever_frequencies(sp.ei, sp.rho_a, p.panel.length)
    got = cantilever_modes(p)
    return [Record(f"cantilever_freq_{k + 1}", got[k] / (2 * math.pi), ref[k] / (2 * math.pi), 1e-3, "Hz",
                   f"Euler–Bernoulli clamped–free, βL = {['1.8751', '4.6941', '7.8548'][k]}",
                   "8 cubic Hermite elements converge as l⁴: measured errors 2.1e-6, 8.0e-5, 6.1e-4 "
                   "(16 elements: 1.3e-7, 5.1e-6, 4.0e-5); the issue asks 1 %, we hold 0.1 %")
            for k in range(3)]


def case_thermal_curvature_tip(ctx) -> list[Record]:
    p = cantilever_params(**{"thermal.load": "prescribed", "thermal.sunrise_time": 0.0,
                             "thermal.time_constant": 1e-3})
    kappa = steady_curvature(p)
    length = p.panel.length
    _, w, _ = _tip_static(p, t_eval=1e6, load_steps=4)
    _, w_arc = arc_tip(kappa, length)
    ctx["thermal_arc"] = (kappa, w, kappa * length ** 2 / 2)
    return [Record("thermal_curvature_tip", w, w_arc, 1e-5, "m",
                   f"circular arc (1 − cos κL)/κ for the closed-form steady κ = {kappa:.5g} 1/m "
                   f"(κL²/2 = {kappa * length ** 2 / 2:.5g} m is its small-κ limit)",
                   "cubic Hermite interpolation of an arc errs by O((κ l)⁴) ≈ 1e-8")]


def _free_floating_history(h: float, t_end: float, *, omega=0.02, load=40.0):
    """Release a pre-bent, spinning free spacecraft and sample its invariants."""
    from ..sim.engine import get_engine
    bent = free_floating_params(**{"body.fixed": True, "tip_load.force_y": load, "integrator.dt": h})
    eng = get_engine([bent])
    ig, st = eng.integrator, eng.state
    ig.initialize()
    eng.statics.static_solve(load_steps=2, max_iter=200, require=True)   # the first load step needs ~52 iterations
    free = free_floating_params(**{"integrator.dt": h})
    eng.model.load([free])
    q = st.q.to_numpy()
    v = np.zeros_like(q)
    nodes = (q.shape[1] - 3) // 4
    v[0, 2] = omega                                # rigid spin about the origin (body centre)
    for k in range(nodes):
        b = Dims.node_base(k)
        v[0, b], v[0, b + 1] = -omega * q[0, b + 1], omega * q[0, b]
        v[0, b + 2], v[0, b + 3] = -omega * q[0, b + 3], omega * q[0, b + 2]
    st.v.from_numpy(v)
    ig.consistent_accelerations()
    ts, inv = [0.0], [ig.invariants()[0]]
    for t in np.arange(0.1, t_end + 1e-9, 0.1):
        ig.advance(t)
        ts.append(t)
        inv.append(ig.invariants()[0])
    return np.array(ts), np.array(inv), int(st.status.to_numpy()[0])


def case_free_floating(ctx) -> list[Record]:
    t_end = 20.0
    ts, inv, status = _free_floating_history(1e-3, t_end)
    _, inv_half, _ = _free_floating_history(5e-4, t_end)
    energy = inv[:, 0] + inv[:, 1]
    energy_half = inv_half[:, 0] + inv_half[:, 1]
    drift = np.max(np.abs(energy - energy[0])) / energy[0]
    drift_half = np.max(np.abs(energy_half - energy_half[0])) / energy_half[0]
    p_scale = np.hypot(inv[0, 2], inv[0, 3])
    dp = np.max(np.hypot(inv[:, 2] - inv[0, 2], inv[:, 3] - inv[0, 3])) / p_scale
    dl = np.max(np.abs(inv[:, 4] - inv[0, 4])) / abs(inv[0, 4])
    ctx["free_floating"] = (ts, inv)
    return [
        Record("energy_drift_free_floating", drift, 0.0, 1e-6, "-",
               "exact conservation of T + U (ρ∞ = 1, no dissipation, no external force)",
               "ρ∞ = 1 generalized-α is the trapezoidal rule: energy error is bounded and O(h²) "
               f"for this nonlinear, constrained system (measured {drift:.2e} at h = 1e-3, "
               f"{drift_half:.2e} at h = 5e-4)"),
        Record("energy_drift_order", drift / max(drift_half, 1e-300), 4.0, 0.5, "-",
               "second order: halving h divides the energy error by 4",
               "asymptotic ratio 4 within ±50 % (the error is a bounded oscillation, not a trend)"),
        Record("momentum_free_floating", dp, 0.0, 1e-12, "-",
               "exact conservation of linear momentum |P| (max relative change)",
               "internal and constraint forces cancel in pairs, and the generalized-α update is "
               "linear in the accelerations: only round-off remains (measured 6e-15)"),
        Record("angular_momentum_free_floating", dl, 0.0, 1e-6, "-",
               "conservation of angular momentum L_z about the origin (max relative change)",
               "the trapezoidal rule (ρ∞ = 1) does not conserve L_z exactly for a rotating "
               f"nonlinear system: the error is O(h²), measured {dl:.2e} at h = 1e-3 and 3.5e-8 at "
               "h = 5e-4 (independent of the Newton tolerance)"),
    ]


def case_batch_equivalence(ctx) -> list[Record]:
    from ..sim.runner import simulate
    probe = preset("IJ-T-M", {"spring.preload_angle": 0.7 * math.pi, "thermal.sunrise_time": 0.5})
    names = ["I", "II", "III", "IJ-T", "IJ-M", "IJ-T-M", "CJ-T", "CJ-M", "CJ-T-M"]
    batch = []
    for k in range(64):
        batch.append(preset(names[k % 9], {"spring.preload_angle": (0.5 + 0.005 * k) * math.pi,
                                            "thermal.sunrise_time": 0.1 * (k % 5)}))
    slot = 37
    batch[slot] = probe
    t_end = 2.0
    alone = simulate(probe, t_end=t_end, output_dt=0.05).instance(0)
    inside = simulate(batch, t_end=t_end, output_dt=0.05).instance(slot)
    cols = [c for c in alone.columns if c != "instance"]
    a, b = alone[cols].to_numpy(), inside[cols].to_numpy()
    same_nan = np.array_equal(np.isnan(a), np.isnan(b))     # channels a joint/load lacks are NaN
    diff = float(np.max(np.abs(np.nan_to_num(a) - np.nan_to_num(b)))) if same_nan else float("inf")
    return [Record("batch_equivalence", diff, 0.0, 0.0, "various",
                   "the same instance simulated alone (slot 0) and in slot 37 of a batch of 64 mixing all "
                   "nine presets (fixed, ideal and clearance joints, thermal FEM, drive)",
                   "every instance runs serially in its own thread with no cross-instance "
                   "operation: results must agree bit for bit")]


def thermal_history(p: InstanceParams, times, dt: float):
    """ΔT (top − bottom face) of a flat, frozen panel's columns at ``times`` (thermal only)."""
    from ..sim.engine import get_engine
    eng = get_engine([p])
    eng.integrator.initialize()
    out = []
    for t in times:
        if t > 0:
            eng.statics.thermal_only(t, dt)
        temp = eng.state.temp.to_numpy()[0, 0]
        out.append(temp[-1] - temp[0])
    return np.array(out)


def t90(times, delta_t, target, t_sun):
    """First time after sunrise at which ΔT reaches 0.9·target (linear interpolation) [s]."""
    k = int(np.argmax(delta_t >= 0.9 * target))
    t0, t1, d0, d1 = times[k - 1], times[k], delta_t[k - 1], delta_t[k]
    return t0 + (0.9 * target - d0) * (t1 - t0) / (d1 - d0) - t_sun


def thermal_panel(**overrides) -> InstanceParams:
    """A clamped, flat panel carrying the thermal FEM load (the sun normal to it)."""
    return cantilever_params(**{"thermal.load": "fem", **overrides})


def case_thermal_steady(ctx) -> list[Record]:
    from ..sim.engine import get_engine
    from ..sim.thermal import section_thermal_loads, steady_state
    # backward Euler: Crank–Nicolson with 5 s steps leaves the stiff face modes ringing
    # (amplification → −1); the steady state itself does not depend on θ
    p = thermal_panel(**{"thermal.theta": 1.0})
    ss = steady_state(p.panel, p.thermal)
    eng = get_engine([p])
    ig = eng.integrator
    ig.initialize()
    eng.statics.thermal_only(40000.0, 5.0)           # ≫ the 160 s time constant of the mean temperature
    temp = eng.state.temp.to_numpy()[0, 0]
    eng.statics.static_solve(load_steps=4, require=True)
    length = p.panel.length
    tip_w = eng.state.q.to_numpy()[0][Dims.node_base(p.panel.elem_count) + 1] - p.body.hinge_y
    loads = section_thermal_loads(p.panel, ss.y, ss.temperature, p.thermal.initial_temperature)
    kappa = loads.curvature
    # the free thermal state: Green strain ε_T (stretch √(1 + 2ε_T)) and curvature κ_T
    stretch = math.sqrt(1.0 + 2.0 * loads.axial_strain)
    exact = "linear elements are nodally exact for steady 1-D conduction with layer-wise constant k"
    return [
        Record("thermal_steady_dT", temp[-1] - temp[0], ss.delta_t, 1e-9, "K",
               "closed-form radiation/conduction balance of the sandwich (tisolar.sim.thermal.steady_state)",
               exact + "; the rest is the Newton tolerance 1e-10 K"),
        Record("thermal_steady_T_up", temp[-1], ss.t_up, 1e-12, "K", "same closed form", exact),
        Record("thermal_tip_deflection", tip_w, arc_tip(kappa, length * stretch)[1], 1e-6, "m",
               f"clamped panel under the steady thermal load: arc (1 − cos κL′)/κ with κ = −M_T/EI = "
               f"{kappa:.6g} 1/m and the thermally stretched length L′ = L√(1 + 2ε_T), ε_T = "
               f"{loads.axial_strain:.4g} (M_T L²/(2EI) = {kappa * length ** 2 / 2:.6g} m is the "
               "small-κ, unstretched limit)",
               "the FEM column's resultants equal the closed form to 1e-12 and the arc is "
               "interpolated to O((κl)⁴) ≈ 1e-8"),
    ]


def case_thermal_transient(ctx) -> list[Record]:
    from ..sim.thermal import steady_state
    p = thermal_panel()
    times = np.round(np.arange(0.0, 120.0 + 1e-9, 0.25), 10)
    ours = thermal_history(p, times, 1e-3)
    ref_nodes = thermal_column_reference(p.panel, p.thermal, times)
    ref = ref_nodes[:, -1] - ref_nodes[:, 0]
    dss = steady_state(p.panel, p.thermal).delta_t
    err = float(np.max(np.abs(ours - ref)) / dss)
    t90_ours = t90(times, ours, dss, p.thermal.sunrise_time)
    t90_ref = t90(times, ref, dss, p.thermal.sunrise_time)
    ctx["thermal_transient"] = (times, ours, ref, dss)
    return [
        Record("thermal_transient_dT", err, 0.0, 1.5e-3, "-",
               "max |ΔT − ΔT_ref| / ΔT_ss over 0–120 s against a 248-element column integrated by "
               "scipy Radau (rtol 1e-10)",
               "the 12-element core's spatial error, which converges as h² (docs/thermal.md: 1.6e-3, "
               "7.2e-4, 1.8e-4 at 8, 12, 24 core elements; the step size 1e-2 vs 1e-3 s changes it "
               "by < 1e-6; the reference is converged to 1.4e-6): 2× margin"),
        Record("thermal_t90", t90_ours, t90_ref, 3e-3, "s",
               "time after sunrise until ΔT = 90 % of the steady ΔT, from the same reference",
               "follows the mesh error above: +0.034 s of 22.38 s (1.5e-3) at 12 core elements"),
    ]


CASES: dict[str, Callable] = {
    "cantilever_tip_small_load": case_cantilever_tip_small_load,
    "cantilever_tip_large_load": case_cantilever_tip_large_load,
    "cantilever_freq": case_cantilever_freqs,
    "thermal_curvature_tip": case_thermal_curvature_tip,
    "free_floating": case_free_floating,
    "batch_equivalence": case_batch_equivalence,
    "thermal_steady": case_thermal_steady,
    "thermal_transient": case_thermal_transient,
}
CASES.update(CONTACT_CASES)
CASES.update(WEAR_CASES)
CASES.update(ENERGY_CASES)
CASES.update(PEER_CASES)


def _plots(ctx: dict, out: Path) -> list[str]:
    from ..io.plotting import figure, save
    files = []
    if "free_floating" in ctx:
        ts, inv = ctx["free_floating"]
        fig, ax = figure(1, 3, size=(4.2, 3.0))
        e = inv[:, 0] + inv[:, 1]
        ax[0, 0].plot(ts, (e - e[0]) / e[0])
        ax[0, 0].set_ylabel("(E − E₀)/E₀ [-]")
        ax[0, 1].plot(ts, inv[:, 0], label="kinetic")
        ax[0, 1].plot(ts, inv[:, 1], label="strain")
        ax[0, 1].set_ylabel("energy [J]")
        ax[0, 1].legend()
        ax[0, 2].plot(ts, inv[:, 4] - inv[0, 4])
        ax[0, 2].set_ylabel("L_z − L_z0 [N·m·s]")
        for a in ax.flat:
            a.set_xlabel("t [s]")
            a.grid(alpha=0.3)
        fig.suptitle("free-floating spacecraft, ρ∞ = 1, h = 1e-3 s")
        save(fig, out / "free_floating.png")
        files.append("free_floating.png")
    if "elastica" in ctx:
        q, p0, k = ctx["elastica"]
        fig, ax = figure(1, 1, size=(6, 3.2))
        nodes = (len(q) - 3) // 4
        x = np.array([q[Dims.node_base(j)] for j in range(nodes)]) - p0.body.hinge_x
        y = np.array([q[4 + 4 * j] for j in range(nodes)]) - p0.body.hinge_y
        u, w = elastica_tip(k)
        ax[0, 0].plot(x, y, "o-", label="tisolar, 8 ANCF elements (nodes)")
        ax[0, 0].plot([(1 - u) * p0.panel.length], [w * p0.panel.length], "kx", ms=10,
                      label="elastica tip (scipy BVP)")
        ax[0, 0].set_aspect("equal")
        ax[0, 0].set_xlabel("x [m]")
        ax[0, 0].set_ylabel("y [m]")
        ax[0, 0].legend()
        ax[0, 0].grid(alpha=0.3)
        save(fig, out / "cantilever_large_load.png")
        files.append("cantilever_large_load.png")
    if "thermal_transient" in ctx:
        times, ours, ref, dss = ctx["thermal_transient"]
        fig, ax = figure(1, 2, size=(5.0, 3.2))
        ax[0, 0].plot(times, ref, "k-", lw=2.0, label="fine-mesh reference (scipy Radau)")
        ax[0, 0].plot(times, ours, "--", lw=1.2, label="tisolar column (12 core elements)")
        ax[0, 0].axhline(dss, color="gray", lw=0.6, ls=":", label="closed-form steady ΔT")
        ax[0, 0].set_ylabel("T_up − T_low [K]")
        ax[0, 0].legend(fontsize=7)
        ax[0, 1].plot(times, ours - ref)
        ax[0, 1].set_ylabel("ΔT − ΔT_ref [K]")
        for a in ax.flat:
            a.set_xlabel("t [s]")
            a.grid(alpha=0.3)
        save(fig, out / "thermal_transient.png")
        files.append("thermal_transient.png")
    return files


def select_cases(only: list[str]) -> list[str]:
    """The case names that ``only`` (names or prefixes, either way round) selects."""
    return [name for name in CASES if any(name.startswith(o) or o.startswith(name) for o in only)]


def run_ladder(out_dir: Path, *, only: list[str] | None = None, progress: bool = True) -> list[Record]:
    """Run the selected cases (names or prefixes of CASES), write validation.json and report.md."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctx: dict = {}
    records: list[Record] = []
    timings = {}
    chosen = select_cases(only) if only else list(CASES)
    for name, case in CASES.items():
        if name not in chosen:
            continue
        t0 = time.perf_counter()
        if progress:
            print(f"validate: {name} …", flush=True)
        records.extend(case(ctx))
        timings[name] = time.perf_counter() - t0
    write_text(json.dumps([r.as_dict() for r in records], indent=2), out / "validation.json")
    plots = _plots(ctx, out)
    lines = ["# tisolar validation report", "",
             "| record | value | reference | rel. error | tolerance | passed |",
             "|---|---|---|---|---|---|"]
    for r in records:
        lines.append(f"| {r.name} | {r.value:.8g} {r.unit} | {r.reference:.8g} | {r.rel_error:.2e} | "
                     f"{r.tolerance:.1e} | {'yes' if r.passed else '**NO**'} |")
    lines += ["", "## References and tolerances", ""]
    for r in records:
        lines.append(f"- **{r.name}**: reference: {r.reference_source}. Tolerance: {r.tolerance_reason}.")
    lines += ["", "## Case run times", ""] + [f"- {k}: {v:.1f} s" for k, v in timings.items()]
    lines += [""] + [f"![{p}]({p})" for p in plots]
    write_text("\n".join(lines) + "\n", out / "report.md")
    return records
