"""Do the paper's claims depend on the readings it leaves open?

The paper's nine models run under each reading of a loose point of the text (DESIGN §3,
docs/paper-reproduction.md) — latch stiffness per degree instead of per radian, the hinge at
the face's corner, the controller on θ only, the contact stiffness from eq. (56), clearance
0.1 and 0.4 mm, a linear penumbra, a 4 s and a 17 s penumbra — each with two members
(friction 0.10 and 0.20), all as one batch. For every reading and member the claims table
of `tisolar paper` (tisolar.paper.claims_table) is evaluated; the output is one row per
(claim, reading) with the members' values and verdicts.

Command:
    python studies/paper/claims_robustness.py --out out/claims_robustness [--t-end 120] [--quick]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import pandas as pd

from tisolar import preset
from tisolar.files import write_csv
from tisolar.paper import MODELS, claims_table
from tisolar.results import SimulationResult
from tisolar.runner import simulate

READINGS = {
    "as shipped": {},
    "latch K per degree^1.5": {"latch.stiffness": 1e5 * (180 / math.pi) ** 1.5},
    "hinge at the face corner": {"body.hinge_y": 0.5},
    "controller on θ only": {"controller.control_x": False, "controller.control_y": False},
    "contact K from eq. (56)": {"joint.contact_stiffness_model": "hertz"},
    "clearance 0.1 mm": {"joint.clearance": 1e-4},
    "clearance 0.4 mm": {"joint.clearance": 4e-4},
    "linear penumbra": {"thermal.penumbra_shape": "linear"},
    "penumbra 4 s": {"thermal.penumbra_duration": 4.0},
    "penumbra 17 s": {"thermal.penumbra_duration": 17.0},
}
MEMBERS = {"friction 0.10": {"joint.friction_coefficient": 0.10},
           "friction 0.20": {"joint.friction_coefficient": 0.20}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/claims_robustness")
    ap.add_argument("--t-end", type=float, default=120.0)
    ap.add_argument("--quick", action="store_true", help="two readings, 5 s (a smoke run)")
    args = ap.parse_args(argv)
    readings = dict(list(READINGS.items())[:2]) if args.quick else READINGS
    t_end = 5.0 if args.quick else args.t_end
    groups, params = [], []
    for r, over in readings.items():
        for m, mo in MEMBERS.items():
            groups.append((r, m))
            params += [preset(model, {**over, **mo}) for model in MODELS]
    t0 = time.perf_counter()
    res = simulate(params, t_end=t_end, output_dt=0.02, progress=True,
                   names=[model for _ in groups for model in MODELS])
    wall = time.perf_counter() - t0
    rows = []
    k = len(MODELS)
    for g, (reading, member) in enumerate(groups):
        ids = range(g * k, (g + 1) * k)
        summ = res.summary[res.summary["instance"].isin(ids)].copy()
        summ["instance"] -= g * k
        ts = res.timeseries[res.timeseries["instance"].isin(ids)].copy()
        ts["instance"] -= g * k
        sub = SimulationResult(summary=summ.reset_index(drop=True), timeseries=ts.reset_index(drop=True))
        claims = claims_table(sub, t_end)
        claims.insert(0, "member", member)
        claims.insert(0, "reading", reading)
        rows.append(claims)
    table = pd.concat(rows, ignore_index=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(table, out / "claims_by_reading.csv")
    verdicts = table.pivot_table(index="claim", columns="reading", values="verdict",
                                 aggfunc=lambda v: " / ".join(x.split(" ")[0] for x in v))
    write_csv(verdicts.reset_index(), out / "verdicts.csv")
    print(f"{len(params)} instances ({len(groups)} groups × {k} models), t_end {t_end:g} s: wall {wall:.1f} s "
          f"(+ compile {res.compile_time:.1f} s); {out / 'claims_by_reading.csv'}")
    print(verdicts.to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
