"""tisolar batch vs Exudyn on the same ensemble, measured side by side in one run, each code
at its own largest accurate step (issue 12, target 2).

The model is the ideal-joint spacecraft of the paper (8 ANCF elements, revolute joint +
torsional spring + BISTOP latch + PD controller, prescribed thermal curvature κ_T(t); ρ∞ =
0.9) — the peer-comparison case B of studies/validation/exudyn_peer.py — with varied sunrise
times. Exudyn is built as its users build it to be fast (``build = "fast"``): spring + latch
as one ObjectConnectorTorsionalSpringDamper whose springTorqueUserFunction returns their
torque, the PD controller as coordinate spring-dampers, κ_T by a pre-step function setting
each cable's referenceCurvature; modified Newton, dense solver, absolute tolerance 1e-6;
serially and on a pool of as many processes as cores. The first build (spring and latch as
three LoadCoordinate user functions with a numerical load Jacobian) is kept as a row.

Each code runs at several steps; the accuracy of each run is its max |Δθ| and max |Δtip y|
against a step-converged tisolar run (h = 2.5e-4 s); a step counts when it keeps both within
1e-5 rad and 1e-4 m. The figure of merit is simulated instance-seconds per wall-second, and
the ratio is taken between each code's fastest accurate run.

Command (needs the peer extra: pip install -e ".[peer]"):
    python benchmarks/vs_exudyn.py [--n 256] [--t-sim 2.0] [--steps 1e-3,2e-3,4e-3,8e-3] [--exudyn-n 8]
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "studies" / "validation"))

TARGET_THETA, TARGET_TIP = 1e-5, 1e-4


def _exudyn_one(sunrise: float, t_sim: float, h: float, build: str):
    import exudyn_peer as peer
    p = peer.case_params("B", t_sim).replace({"thermal.sunrise_time": sunrise})
    r = peer.run_exudyn(p, t_sim, h, build)
    return r["t"], r["tip_y"], r["body_theta"]


def _exudyn_rate(pool, sunrise, t_sim, h, build):
    """Instance-seconds per wall-second of the pool (model building included, as a user
    runs it) and the first instance's trajectory."""
    t0 = time.perf_counter()
    out = pool.starmap(_exudyn_one, [(s, t_sim, h, build) for s in sunrise])
    return len(sunrise) * t_sim / (time.perf_counter() - t0), out[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=256, help="tisolar batch size")
    ap.add_argument("--t-sim", type=float, default=2.0, help="simulated seconds per instance")
    ap.add_argument("--exudyn-n", type=int, default=8, help="instances of each Exudyn measurement")
    ap.add_argument("--steps", default="1e-3,2e-3,4e-3,8e-3", help="step sizes each code runs at [s]")
    args = ap.parse_args(argv)
    import exudyn_peer as peer
    from tisolar import simulate
    t_sim, cores = args.t_sim, os.cpu_count() or 1
    steps = [float(x) for x in args.steps.split(",")]
    sunrise = [0.2 + 0.8 * k / max(args.exudyn_n - 1, 1) for k in range(args.exudyn_n)]
    params = [peer.case_params("B", t_sim).replace({"thermal.sunrise_time": sunrise[k % len(sunrise)]})
              for k in range(args.n)]
    simulate(params[:1], t_end=0.01)                                        # compile / load
    ref = simulate(params[0].replace({"integrator.dt": 2.5e-4}), t_end=t_sim, output_dt=0.01).instance(0)

    def error(t, th, tip):
        return (float(np.max(np.abs(np.interp(ref["t"], t, th) - ref["body_theta"]))),
                float(np.max(np.abs(np.interp(ref["t"], t, tip) - ref["tip_y"]))))

    rows = []      # (runner, h, instance-s per wall-s, dθ, dtip)
    with mp.get_context("spawn").Pool(cores) as pool:
        pool.starmap(_exudyn_one, [(sunrise[0], 0.05, 1e-3, "fast")] * cores)   # import Exudyn in the workers
        for h in steps:
            for build in ("fast", "loads") if h == steps[0] else ("fast",):
                rate, (t, tip, th) = _exudyn_rate(pool, sunrise, t_sim, h, build)
                label = f"Exudyn pool of {cores}" + ("" if build == "fast" else ", first build (user loads)")
                rows.append((label, h, rate, *error(t, th, tip)))
    t0 = time.perf_counter()
    serial = [_exudyn_one(s, t_sim, steps[0], "fast") for s in sunrise[:2]]
    rows.insert(0, ("Exudyn serial", steps[0], 2 * t_sim / (time.perf_counter() - t0),
                    *error(serial[0][0], serial[0][2], serial[0][1])))
    for h in steps:
        ps = [p.replace({"integrator.dt": h}) for p in params]
        res = simulate(ps, t_end=t_sim, output_dt=0.01)
        mine = res.instance(0)
        rows.append((f"tisolar, one batch of {args.n}", h, args.n * t_sim / res.wall_time,
                     *error(mine["t"], mine["body_theta"], mine["tip_y"])))

    def best(prefix):
        ok = [r for r in rows if r[0] == prefix and r[3] <= TARGET_THETA and r[4] <= TARGET_TIP]
        return max(ok, key=lambda r: r[2]) if ok else None

    ex_best = best(f"Exudyn pool of {cores}")
    print(f"ideal-joint spacecraft (case B), {t_sim} s simulated, {cores} cores; accuracy against tisolar at "
          f"h = 2.5e-4 s (targets: {TARGET_THETA:g} rad, {TARGET_TIP:g} m)")
    print(f"{'runner':46s} {'h [s]':>7s} {'inst-s/wall-s':>13s} {'vs Exudyn best':>14s} {'max|Δθ| rad':>12s} "
          f"{'max|Δtip y| m':>13s}")
    for name, h, v, dth, dtip in rows:
        ok = dth <= TARGET_THETA and dtip <= TARGET_TIP
        vs = f"{v / ex_best[2]:14.2f}" if ex_best else f"{'—':>14s}"
        print(f"{name:46s} {h:7.1e} {v:13.2f} {vs} {dth:12.2e} {dtip:13.2e}{'' if ok else '  (misses the targets)'}")
    ti_best = best(f"tisolar, one batch of {args.n}")
    if ex_best and ti_best:
        print(f"each at its largest accurate step: tisolar (h = {ti_best[1]:g} s) {ti_best[2]:.1f} vs Exudyn's pool "
              f"(h = {ex_best[1]:g} s) {ex_best[2]:.1f} instance-s per wall-s: {ti_best[2] / ex_best[2]:.2f}×")


if __name__ == "__main__":
    main()
