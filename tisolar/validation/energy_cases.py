"""Validation of the energy ledger: the clearance joint's energy balance
E(t) − E(0) − ΣW(t) converges with the step at the integrator's order, with and without
dissipation, and closes on the default (adaptive) runs (tisolar.sim.system.energy)."""

import numpy as np

from .records import Record

__all__ = ["ENERGY_CASES", "energy_order_runs", "CONSERVATIVE"]

CONSERVATIVE = {"joint.restitution": 1.0, "joint.friction_coefficient": 0.0, "latch.damping": 0.0,
                "controller.enabled": False, "integrator.rho_inf": 1.0}
"""CJ-M without any dissipation: elastic contact (c_e = 1), no friction, no latch damping, no
controller, ρ∞ = 1 (generalized-α is then the trapezoidal rule); the drive's work is in the
ledger."""

ORDER_STEPS = (2.5e-5, 1.25e-5, 6.25e-6)
"""Fixed steps of the order records [s]: the impacts of CJ-M peak at ~40 N, a contact period of
~3 ms; coarser steps are not yet in the asymptotic range (docs/validation.md)."""


def energy_order_runs(cases: dict, t_end: float, steps=ORDER_STEPS):
    """Max |E − E(0) − ΣW| [J] over every step of each case (name → (preset, overrides)) at each
    fixed step h, from one batch: {name: array over steps}, and the summary."""
    from ..params import preset
    from ..sim.runner import simulate
    base = {"metrics.energy_balance": True, "integrator.adaptive": False, "integrator.newton_tol": 1e-14}
    params = [preset(model, {**base, **over, "integrator.dt": h}) for model, over in cases.values() for h in steps]
    s = simulate(params, t_end=t_end, output_dt=0.01).summary
    res = s["max_abs_energy_residual"].to_numpy().reshape(len(cases), len(steps))
    return {name: res[k] for k, name in enumerate(cases)}, s


def _order(h, r) -> float:
    """Least-squares slope of log r against log h."""
    return float(np.polyfit(np.log(h), np.log(r), 1)[0])


def case_energy_order(ctx):
    """The residual of the ledger falls as h² (the integrator's order) on the clearance joint:
    without any dissipation, and with the LN damping, friction, latch and controller of CJ-M and
    the sunrise's thermal work of CJ-T-M (sunrise at t = 0), fixed steps, Newton to 1e-14."""
    cases = {"conservative": ("CJ-M", CONSERVATIVE), "CJ-M": ("CJ-M", {}),
             "CJ-T-M": ("CJ-T-M", {"thermal.sunrise_time": 0.0, "thermal.penumbra_duration": 1.0})}
    res, s = energy_order_runs(cases, 0.15)
    ctx["energy_order"] = dict(res=res, steps=ORDER_STEPS, impacts=s["impacts"].to_numpy(),
                               summary=s)
    recs = []
    for name, r in res.items():
        recs.append(Record(f"energy_balance_order_{name.replace('-', '_')}", _order(ORDER_STEPS, r), 2.0, 0.25, "-",
                           f"slope of log max|E − E(0) − ΣW| over 0–0.15 s against log h, h = "
                           f"{', '.join(f'{h:g}' for h in ORDER_STEPS)} s ({name}; residuals "
                           f"{', '.join(f'{v:.2e}' for v in r)} J)",
                           "generalized-α and the trapezoidal power are second order where the loads are "
                           "smooth; the contact's onset (F ∝ δ^1.5) and the friction ramp's kinks are "
                           "higher-order events; ±0.5 allows the pre-asymptotic first step"))
    return recs


def case_energy_default(ctx):
    """On the default (adaptive) CJ-T-M run the ledger closes to a small fraction of the energy
    through it."""
    from ..params import preset
    from ..sim.runner import simulate
    from ..sim.dims import WORK_NAMES
    p = preset("CJ-T-M", {"metrics.energy_balance": True, "thermal.sunrise_time": 0.0})
    s = simulate(p, t_end=20.0, output_dt=0.05).summary.iloc[0]
    throughput = sum(abs(s[w]) for w in WORK_NAMES[1:])
    rel = float(s["max_abs_energy_residual"] / throughput)
    ctx["energy_default"] = dict(summary=s, throughput=throughput)
    return [Record("clearance_energy_balance_cjtm", rel, 0.0, 1e-6, "-",
                   f"max|E − E(0) − ΣW| over every step of CJ-T-M (sunrise at 0, default adaptive steps, "
                   f"20 s) / Σ|W| = {throughput:.4g} J (drive, controller, latch, contact, thermal)",
                   "the panel's own discretisation at dt = 1e-3 gives 2.4e-7 (IJ-T-M); the impacts' algorithmic "
                   "dissipation adds ~5e-8 (docs/validation.md); 1e-6 is 3× the measured 2.9e-7")]


ENERGY_CASES = {
    "energy_order": case_energy_order,
    "energy_default": case_energy_default,
}
