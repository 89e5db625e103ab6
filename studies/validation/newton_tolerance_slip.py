"""Does Newton's stopping rule bias the slip and the Archard integral? (issue 24, found by peer case C)

A modified-Newton step stops when its last correction is below ``integrator.newton_tol`` of
max|q| (≈ 8 m, the panel tip); the velocity error it leaves is γ/(βh) times that, which at small
steps reaches the slip speeds of a sustained contact, whose |v_t| the slip and ∫F_N ds
integrate. This script measures it:

1. the deterministic phase (CJ-M, 0–3 s): fixed steps 2.5e-5 and 1e-4 s at Newton 1e-10, 1e-12,
   1e-14, and the default adaptive steps at 1e-10 and 1e-13 (``deterministic.csv``); the
   fixed 2.5e-5 s and the adaptive steps at 1e-10 again with Newton stopping on the
   contraction estimate (``integrator.newton_stop = "contraction"``);
2. the default adaptive steps over 20 s, 8 members (friction × (1 + 1e-6 k)), Newton 1e-10
   (the default), 1e-10 with the contraction stop, 1e-13 and full Newton: slip, ∫F_N ds and
   impacts per second and the peak force, member means with their standard errors
   (``adaptive.csv``).

Command:
    python studies/validation/newton_tolerance_slip.py --out out/newton_tolerance
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from tisolar import preset, simulate
from tisolar.io.files import write_csv

DETERMINISTIC = [(f"fixed h {h:g} s, Newton {tol:g}", {"integrator.adaptive": False, "integrator.dt": h,
                                                         "integrator.newton_tol": tol})
                 for h in (2.5e-5, 1e-4) for tol in (1e-10, 1e-12, 1e-14)]
DETERMINISTIC += [(f"adaptive, Newton {tol:g}", {"integrator.newton_tol": tol}) for tol in (1e-10, 1e-13)]
DETERMINISTIC += [(f"{run}, Newton 1e-10, contraction stop", {**over, "integrator.newton_stop": "contraction"})
                  for run, over in (("fixed h 2.5e-05 s", {"integrator.adaptive": False, "integrator.dt": 2.5e-5}),
                                    ("adaptive", {}))]
ADAPTIVE = {"Newton 1e-10 (default)": {}, "Newton 1e-10, contraction stop": {"integrator.newton_stop": "contraction"},
            "Newton 1e-13": {"integrator.newton_tol": 1e-13}, "full Newton": {"integrator.jacobian_reuse": False}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/newton_tolerance")
    ap.add_argument("--members", type=int, default=8)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    s = simulate([preset("CJ-M", over) for _, over in DETERMINISTIC], t_end=3.0, output_dt=0.05).summary
    det = pd.DataFrame({"run": [n for n, _ in DETERMINISTIC], "slip_distance": s["slip_distance"],
                        "normal_work": s["normal_work"], "impacts": s["impacts"],
                        "max_contact_force": s["max_abs_contact_force"], "newton_per_step": s["newton_per_step"],
                        "final_body_theta": s["final_body_theta"]})
    write_csv(det, out / "deterministic.csv")
    rows = []
    for name, over in ADAPTIVE.items():
        params = [preset("CJ-M", over) for _ in range(args.members)]
        params = [p.replace({"joint.friction_coefficient": p.joint.friction_coefficient * (1 + 1e-6 * k)})
                  for k, p in enumerate(params)]
        r = simulate(params, t_end=20.0, output_dt=0.05)
        m = r.summary
        row = dict(run=name, members=len(m), wall_s=r.wall_time)
        for col, per_s in (("slip_distance", True), ("normal_work", True), ("impacts", True),
                           ("max_abs_contact_force", False)):
            v = m[col].to_numpy(float) / (20.0 if per_s else 1.0)
            row[col + ("_per_s" if per_s else "")] = v.mean()
            row[col + ("_per_s" if per_s else "") + "_se"] = v.std(ddof=1) / np.sqrt(len(v))
        rows.append(row)
    ad = pd.DataFrame(rows)
    write_csv(ad, out / "adaptive.csv")
    with pd.option_context("display.width", 220, "display.max_columns", 20):
        print(det.to_string(index=False))
        print(ad.to_string(index=False))
    print(f"wall {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
