"""The clearance joint's energy balance (issue 24): does E(t) − E(0) − ΣW(t) converge with the
step at the integrator's order, and how much energy does the integrator itself take at the
impacts?

1. Order: CJ-M without dissipation (c_e = 1, μ = 0, no latch damping, no controller, ρ∞ = 1),
   CJ-M and CJ-T-M (sunrise at 0) at fixed steps h = 1e-4 … 6.25e-6 s over 0–0.15 s (the
   deterministic first impacts), Newton to 1e-14: max |residual| against h (``order.csv``,
   ``energy_order.png``).
2. The integrator's own dissipation at the impacts: CJ-T over 20 s (sunrise at 0), default
   adaptive steps, at ρ∞ = 0.5 / 0.9 / 1 and error_tol 1e-8 / 1e-9: the residual (negative:
   the discrete solution loses energy the ledger does not account for) beside the work of the
   contact's Lankarani–Nikravesh damping (``dissipation.csv``).

Command:
    python studies/validation/energy_balance.py --out out/energy_balance
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from tisolar import preset, simulate
from tisolar.io.files import write_csv
from tisolar.validation.energy_cases import CONSERVATIVE, energy_order_runs

STEPS = (1e-4, 5e-5, 2.5e-5, 1.25e-5, 6.25e-6)
CASES = {"conservative CJ-M": ("CJ-M", CONSERVATIVE), "CJ-M": ("CJ-M", {}),
         "CJ-T-M (sunrise at 0)": ("CJ-T-M", {"thermal.sunrise_time": 0.0, "thermal.penumbra_duration": 1.0})}
DISSIPATION = [(0.5, 1e-8), (0.9, 1e-8), (1.0, 1e-8), (0.9, 1e-9), (1.0, 1e-9)]


def order_table(t_end: float = 0.15) -> pd.DataFrame:
    res, s = energy_order_runs(CASES, t_end, STEPS)
    rows = []
    for k, (name, r) in enumerate(res.items()):
        for j, h in enumerate(STEPS):
            row = s.iloc[k * len(STEPS) + j]
            rows.append(dict(case=name, h=h, max_abs_residual=r[j], impacts=int(row["impacts"]),
                             max_contact_force=row["max_abs_contact_force"],
                             contact_damping_work=row["contact_damping_work"], friction_work=row["friction_work"],
                             ratio_to_next=r[j] / r[j + 1] if j + 1 < len(STEPS) else np.nan))
    return pd.DataFrame(rows)


def dissipation_table(t_end: float = 20.0) -> pd.DataFrame:
    params = [preset("CJ-T", {"metrics.energy_balance": True, "thermal.sunrise_time": 0.0, "integrator.rho_inf": rho,
                              "integrator.error_tol": tol}) for rho, tol in DISSIPATION]
    s = simulate(params, t_end=t_end, output_dt=0.05).summary
    out = pd.DataFrame({"rho_inf": [r for r, _ in DISSIPATION], "error_tol": [t for _, t in DISSIPATION],
                        "steps": s["steps"], "impacts": s["impacts"], "final_residual": s["final_energy_residual"],
                        "contact_damping_work": s["contact_damping_work"], "friction_work": s["friction_work"],
                        "thermal_work": s["thermal_work"]})
    out["residual_over_contact_damping"] = out["final_residual"] / out["contact_damping_work"]
    return out


def plot_order(table: pd.DataFrame, path: Path) -> None:
    from tisolar.io.plotting import figure, save
    fig, ax = figure(1, 1, size=(5.2, 3.8))
    for name, g in table.groupby("case", sort=False):
        ax[0, 0].loglog(g["h"], g["max_abs_residual"], "o-", label=name)
    h = np.array(STEPS)
    ref = table["max_abs_residual"].min() * (h / h.min()) ** 2
    ax[0, 0].loglog(h, ref, "k--", lw=0.8, label="∝ h²")
    ax[0, 0].set_xlabel("fixed step h [s]")
    ax[0, 0].set_ylabel("max |E − E(0) − ΣW| over 0–0.15 s [J]")
    ax[0, 0].grid(alpha=0.3, which="both")
    ax[0, 0].legend(fontsize=8)
    save(fig, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/energy_balance")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    order = order_table()
    write_csv(order, out / "order.csv")
    plot_order(order, out / "energy_order.png")
    diss = dissipation_table()
    write_csv(diss, out / "dissipation.csv")
    print(order.to_string(index=False))
    print(diss.to_string(index=False))
    print(f"wall {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
