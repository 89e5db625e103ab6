"""Cost of the worn-sleeve contact (issue 16): the clearance joint's step on a worn profile
against the same step on the round sleeve, measured side by side in one process.

The same N CJ-T-M instances run T seconds twice per repeat, alternately: (a) unworn, (b)
on the sleeve that a life study's extrapolation produces — a one-cycle wear profile of
these instances, smoothed (σ = 5°), scaled to ``--depth`` × clearance and kept within the
pin's curvature (``limit_curvature``, margin 0.5), as every life update does. The worn run's
dynamics differ (the contact meets another surface), so the figure of merit is the wall time
per accepted step (which is what the geometry costs) and, beside it, the wall time per
simulated second (which includes the changed step count). Median of ``--repeat`` pairs.

Command:
    python benchmarks/worn_contact.py [--n 64] [--t-sim 5] [--depth 0.05] [--repeat 3]
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--t-sim", type=float, default=5.0)
    ap.add_argument("--depth", type=float, default=0.05, help="deepest wear as a fraction of the clearance")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    from tisolar import preset, simulate
    from tisolar.life.mission import limit_curvature, smooth_profile
    params = [preset("CJ-T-M", {"joint.friction_coefficient": 0.15 * (1 + 1e-6 * k), "thermal.sunrise_time": 0.0})
              for k in range(a.n)]
    c = params[0].joint.clearance
    t0 = time.perf_counter()
    first = simulate(params, t_end=a.t_sim, output_dt=0.05)
    print(f"warm-up and the one-cycle profile: {time.perf_counter() - t0:.1f} s")
    prof = np.stack([g["wear_depth"].to_numpy() for _, g in first.wear_profiles.groupby("instance", sort=True)])
    prof = smooth_profile(prof, 5.0)
    worn = prof * (a.depth * c / prof.max(axis=1, keepdims=True))
    worn = np.stack([limit_curvature(w, c, 0.5)[0] for w in worn])
    print(f"worn depth after the curvature limit: {worn.max(axis=1).mean() / c:.2%} of c (mean)")
    rows = {"unworn": [], "worn": []}
    for _ in range(a.repeat):
        for label, sleeve in (("unworn", None), ("worn", worn)):
            res = simulate(params, t_end=a.t_sim, output_dt=0.05, sleeve_wear=sleeve)
            s = res.summary
            rows[label].append((res.wall_time, int(s["steps"].sum()), int(s["rejected_steps"].sum()),
                                int((s["status"] == "failed").sum())))
    print(f"\nN = {a.n} CJ-T-M instances, {a.t_sim:g} s each, worn depth {a.depth:.0%} of c = {c * 1e6:.0f} µm; "
          f"median of {a.repeat}")
    print(f"{'sleeve':8} {'wall [s]':>9} {'steps':>9} {'rejected':>9} {'failed':>6} {'µs/step':>9} {'inst-s/s':>9}")
    med = {}
    for label, r in rows.items():
        wall = statistics.median(x[0] for x in r)
        steps = statistics.median(x[1] for x in r)
        per_step = statistics.median(x[0] / (x[1] + x[2]) for x in r) * 1e6
        med[label] = (wall, per_step)
        print(f"{label:8} {wall:9.2f} {steps:9.0f} {statistics.median(x[2] for x in r):9.0f} "
              f"{max(x[3] for x in r):6d} {per_step:9.2f} {a.n * a.t_sim / wall:9.2f}")
    print(f"\nworn / unworn: {med['worn'][1] / med['unworn'][1]:.3f} × per step (accepted + rejected), "
          f"{med['worn'][0] / med['unworn'][0]:.3f} × per simulated second")


if __name__ == "__main__":
    main()
