"""tisolar batch vs Exudyn on the same ensemble, measured side by side in one run.

Shows: instance-steps per second of (a) Exudyn 1.13 serially, (b) Exudyn on a pool of as
many processes as cores, and (c) one tisolar batch, for the ideal-joint spacecraft of the
paper (8 ANCF elements, revolute joint + torsional spring + BISTOP latch + PD controller,
prescribed thermal curvature; h = 1e-3 s, ρ∞ = 0.9) — the peer-comparison case B of
studies/validation/exudyn_peer.py — with varied sunrise times; plus the accuracy of both
against a step-converged tisolar reference (h = 2.5e-4 s).

Exudyn's spring and latch torques are Python user-function loads (there is no built-in
BISTOP on an ANCF slope angle), which makes its steps slower than a model without user
functions; the issue's reference figure for Exudyn (38,000 serial / 71,000 on 2 processes
instance-steps/s) is printed beside our measurement.

tisolar is also run at larger steps (--tisolar-h): the issue's criterion is the accuracy
of Exudyn's h = 1e-3 run (1e-5 rad, 1e-4 m), not the step size, and the figure of merit is
simulated instance-seconds per wall-second.

Command (needs the peer extra: pip install -e ".[peer]"):
    python benchmarks/vs_exudyn.py [--n 256] [--t-sim 2.0] [--tisolar-h 1e-3,2e-3,4e-3]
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


def _exudyn_one(sunrise: float, t_sim: float, h: float):
    import exudyn_peer as peer
    p = peer.case_params("B", t_sim).replace({"thermal.sunrise_time": sunrise})
    r = peer.run_exudyn(p, t_sim, h)
    return r["wall"], r["t"], r["tip_y"], r["body_theta"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=256, help="tisolar batch size")
    ap.add_argument("--t-sim", type=float, default=2.0, help="simulated seconds per instance")
    ap.add_argument("--exudyn-n", type=int, default=4, help="instances for the Exudyn measurements")
    ap.add_argument("--tisolar-h", default="1e-3,2e-3,4e-3", help="tisolar step sizes to measure")
    args = ap.parse_args(argv)
    import exudyn_peer as peer
    from tisolar.runner import simulate
    h, t_sim, cores = 1e-3, args.t_sim, os.cpu_count() or 1
    steps = int(round(t_sim / h))
    sunrise = [0.2 + 0.8 * k / max(args.exudyn_n - 1, 1) for k in range(args.exudyn_n)]

    # (a) Exudyn serial
    t0 = time.perf_counter()
    serial = [_exudyn_one(s, t_sim, h) for s in sunrise]
    ex_serial = args.exudyn_n * steps / (time.perf_counter() - t0)
    # (b) Exudyn on a process pool
    with mp.get_context("spawn").Pool(cores) as pool:
        pool.starmap(_exudyn_one, [(sunrise[0], 0.05, h)] * cores)          # warm the workers
        t0 = time.perf_counter()
        pool.starmap(_exudyn_one, [(s, t_sim, h) for s in sunrise])
        ex_pool = args.exudyn_n * steps / (time.perf_counter() - t0)
    # (c) tisolar, one batch (the same instances, repeated to n), at each step size asked for
    params = [peer.case_params("B", t_sim).replace({"thermal.sunrise_time": sunrise[k % len(sunrise)]})
              for k in range(args.n)]
    simulate(params[:1], t_end=0.01)                                        # compile / load
    ref = simulate(params[0].replace({"integrator.dt": 2.5e-4}), t_end=t_sim, output_dt=0.01).instance(0)

    def error(t, th, tip):
        return (np.max(np.abs(np.interp(ref["t"], t, th) - ref["body_theta"])),
                np.max(np.abs(np.interp(ref["t"], t, tip) - ref["tip_y"])))

    rows = []
    for ht in [float(x) for x in args.tisolar_h.split(",")]:
        ps = [p.replace({"integrator.dt": ht}) for p in params]
        simulate(ps[:1], t_end=0.01)
        res = simulate(ps, t_end=t_sim, output_dt=0.01)
        mine = res.instance(0)
        dth, dtip = error(mine["t"], mine["body_theta"], mine["tip_y"])
        rows.append((ht, args.n * t_sim / res.wall_time, dth, dtip))
    _, et, etip, eth = serial[0]
    ex_err = error(et, eth, etip)
    print(f"ideal-joint spacecraft (case B), {t_sim} s simulated, {cores} cores; accuracy against "
          f"tisolar at h = 2.5e-4 s (targets: 1e-5 rad, 1e-4 m)")
    print(f"{'runner':40s} {'h [s]':>7s} {'inst-s/wall-s':>13s} {'vs Exudyn pool':>15s} {'max|Δθ| rad':>12s} "
          f"{'max|Δtip y| m':>13s}")
    ex_pool_s = ex_pool * h
    for name, v in ((f"Exudyn serial ({args.exudyn_n} instances)", ex_serial * h),
                    (f"Exudyn pool of {cores} processes", ex_pool_s)):
        print(f"{name:40s} {h:7.0e} {v:13.2f} {v / ex_pool_s:15.2f} {ex_err[0]:12.2e} {ex_err[1]:13.2e}")
    print(f"{'issue #7 reference: Exudyn 2 procs':40s} {h:7.0e} {71000 * h:13.2f} {71000 * h / ex_pool_s:15.2f}")
    best = None
    for ht, v, dth, dtip in rows:
        ok = dth <= 1e-5 and dtip <= 1e-4
        if ok and (best is None or v > best[1]):
            best = (ht, v)
        print(f"{'tisolar batch of %d' % args.n:40s} {ht:7.0e} {v:13.2f} {v / ex_pool_s:15.2f} {dth:12.2e} "
              f"{dtip:13.2e}{'' if ok else '  (misses the accuracy target)'}")
    v1 = next((v for ht, v, _, _ in rows if abs(ht - h) < 1e-15), None)
    if v1 is not None:
        print(f"tisolar at h = {h:g} s vs the Exudyn pool measured here: {v1 / ex_pool_s:.2f}×; "
              f"vs the issue's 71,000 figure: {v1 / (71000 * h):.2f}×")
    if best is not None:
        print(f"tisolar at its largest step meeting the targets (h = {best[0]:g} s): {best[1] / ex_pool_s:.2f}× the "
              f"Exudyn pool measured here, {best[1] / (71000 * h):.2f}× the issue's 71,000 figure")


if __name__ == "__main__":
    main()
