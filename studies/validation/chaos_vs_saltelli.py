"""Polynomial chaos from a finished 128-member sample against the 512-run Saltelli study
(issue 26): do the chaos's Sobol indices, from runs already made, agree with the total indices
that a Saltelli design needs n (d + 2) runs for?

Reads a finished ``studies/sensitivity_clearance_first_order.toml`` folder (its design rows,
not the noise replicates), fits a chaos per output (:func:`tisolar.study.surrogate.chaos_indices`:
degrees 2–5 tried, the best 10-fold cross-validated Q2 used, 200 bootstrap refits for the
intervals) and a Gaussian process (:func:`tisolar.study.surrogate.kriging_indices`, 50 refits), and writes ``chaos_vs_saltelli.csv`` and the second-order indices ``chaos_pairs.csv``; with ``--saltelli`` (the Saltelli study's
``sobol_indices.csv``) its S_T and intervals are joined and each input marked where the two
intervals overlap.

Command:
    python studies/validation/chaos_vs_saltelli.py --sample out/first_order \\
        [--saltelli out/sensitivity/sobol_indices.csv] --out out/chaos
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

from tisolar import load
from tisolar.io.files import write_csv
from tisolar.study.reductions import design_rows
from tisolar.studyfile import load_study
from tisolar.study.surrogate import chaos_indices, kriging_indices

ROOT = Path(__file__).parents[2]
OUTPUTS = ["max_wear_depth", "max_abs_contact_force", "max_abs_late_body_theta"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", required=True, help="folder of the finished first-order study")
    ap.add_argument("--saltelli", help="sobol_indices.csv of the Saltelli study")
    ap.add_argument("--out", default="out/chaos")
    ap.add_argument("--n-boot", type=int, default=200, help="bootstrap refits of the chaos")
    ap.add_argument("--kriging-boot", type=int, default=50, help="bootstrap refits of the Gaussian process")
    args = ap.parse_args(argv)
    spec = load_study(ROOT / "studies" / "sensitivity_clearance_first_order.toml")
    s = design_rows(load(args.sample).summary)
    s = s[s["status"] == "finished"]
    rows, pairs = [], []
    for o in OUTPUTS:
        for method in ("chaos", "kriging"):
            t0 = time.perf_counter()
            if method == "chaos":
                r = chaos_indices(s, spec.sampled, o, spec.dists, degrees=(2, 3, 4, 5), n_boot=args.n_boot)
                pairs.append(r.pairs.assign(output=o, degree=r.degree, Q2=r.q2))
            else:
                r = kriging_indices(s, spec.sampled, o, spec.dists, n_boot=args.kriging_boot)
            wall = time.perf_counter() - t0
            rows.append(r.indices.assign(output=o, method=method, degree=r.degree, Q2=r.q2, rows=r.rows, wall_s=wall))
            print(f"{o}, {method}: degree {r.degree}, Q2 = {r.q2:.3f}, {r.rows} rows, {wall:.1f} s")
    tab = pd.concat(rows, ignore_index=True)
    if args.saltelli:
        sal = pd.read_csv(args.saltelli)[["output", "input", "ST", "ST_low", "ST_high"]]
        tab = tab.merge(sal.rename(columns={"ST": "saltelli_ST", "ST_low": "saltelli_ST_low",
                                            "ST_high": "saltelli_ST_high"}), on=["output", "input"], how="left")
        tab["intervals_overlap"] = (tab["ST_low"] <= tab["saltelli_ST_high"]) & (tab["saltelli_ST_low"] <= tab["ST_high"])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(tab.round(3).to_string())
    print(f"wrote {write_csv(tab, out / 'chaos_vs_saltelli.csv')}")
    pair_tab = pd.concat(pairs, ignore_index=True)
    print(pair_tab[pair_tab["S2_low"] > 0].round(3).to_string())
    print(f"wrote {write_csv(pair_tab, out / 'chaos_pairs.csv')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
