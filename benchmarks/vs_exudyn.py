"""tisolar batch vs Exudyn on the same ensemble, measured side by side in one run, each code
at its own largest accurate step and its fastest accurate settings.

The model is the ideal-joint spacecraft of the paper (8 ANCF elements, revolute joint +
torsional spring + BISTOP latch + PD controller, prescribed thermal curvature κ_T(t); ρ∞ =
0.9) — the peer-comparison case B of studies/validation/exudyn_peer.py — with varied sunrise
times. Exudyn is built as its users build a model to be fast, and both of its builds are
measured (``studies/validation/exudyn_peer.py``, ``BUILDS``): ``symbolic`` — no Python in the
time loop: spring + latch as one ObjectConnectorTorsionalSpringDamper whose torque is a symbolic
user function (``exudyn.symbolic``), the thermal curvature κ_T(t) as the equivalent couple
EI·κ_T(t) between the panel's root and tip nodes, a second such connector; ``fast`` — the same
connector with a Python torque user function and κ_T by a Python pre-step function setting each
cable's referenceCurvature. The PD controller as coordinate spring-dampers; Exudyn's module
without range checks (``sys.exudynFast = True``, as its performance examples load it); modified
Newton, absolute tolerance 1e-6, and each of the linear-solver settings of
``tisolar.validation.peer_common.SOLVERS`` (dense at a relative tolerance of 1e-10, Exudyn's
defaults, Eigen's sparse LU at 1e-8); serially and on a pool of as many processes as cores.
tisolar runs each of its Newton stopping tests (``integrator.newton_stop``: the last
correction, the default, and the contraction estimate) at each of the two relative Newton
tolerances Exudyn is measured at (``integrator.newton_tol``: 1e-10, the default, and 1e-8),
so that both codes choose among the same tolerances. The first build (spring and latch as
three LoadCoordinate user functions with a numerical load Jacobian) is kept as a row.

Each code runs at several steps; the accuracy of each run is its max |Δθ| and max |Δtip y|
against a step-converged run of the same code (h = 2.5e-4 s); a run counts when it keeps both
within 1e-5 rad and 1e-4 m. The figure of merit is simulated instance-seconds per wall-second,
and the ratio is taken between each code's fastest accurate run (Exudyn's over every setting);
then those two runs alternate over --rounds rounds, and the headline is the median of the
rounds' ratios (these VMs drift by tens of per cent within minutes: a scan that runs one code
in a slow spell moves only that code's rows — Exudyn's fastest was 70.7 in one scan and 113.9
in the next, 2026-12-17).

tisolar's kernels are compiled optimized, as a study's batch is (``TISOLAR_COMPILE`` overrides;
on Taichi 1.7.4 the first, cold compile takes minutes, on taichi-forge about half a minute).

Command (needs the peer extra: pip install -e ".[peer]"):
    python benchmarks/vs_exudyn.py [--n 256] [--t-sim 2.0] [--steps 1e-3,2e-3,4e-3,8e-3] [--exudyn-n 8] [--rounds 5]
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
H_REF = 2.5e-4
"""The step of each code's step-converged run of itself [s]."""
NEWTON_STOPS = ("correction", "contraction")
NEWTON_TOLS = (1e-10, 1e-8)
"""tisolar's settings, measured like Exudyn's solver settings: ``integrator.newton_stop`` ×
``integrator.newton_tol`` (Exudyn's two relative tolerances in ``SOLVERS``; tisolar's reference
run at H_REF stops on the correction at 1e-10, the tightest)."""


EXUDYN_BUILDS = ("symbolic", "fast")
"""The Exudyn builds the scan measures (the peer is the fastest accurate of all builds and solvers)."""


def _exudyn_fast_module():
    """Exudyn's module without range checks, as its performance examples load it; before the
    first ``import exudyn`` of the process (the pool's initializer, and the driver)."""
    sys.exudynFast = True


def _exudyn_one(sunrise: float, t_sim: float, h: float, build: str, solver: str = "dense"):
    import exudyn_peer as peer
    p = peer.case_params("B", t_sim).replace({"thermal.sunrise_time": sunrise})
    r = peer.run_exudyn(p, t_sim, h, build, solver)
    return r["t"], r["tip_y"], r["body_theta"]


def _exudyn_rate(pool, sunrise, t_sim, h, build, solver):
    """Instance-seconds per wall-second of the pool (model building included, as a user
    runs it) and the first instance's trajectory."""
    t0 = time.perf_counter()
    out = pool.starmap(_exudyn_one, [(s, t_sim, h, build, solver) for s in sunrise])
    return len(sunrise) * t_sim / (time.perf_counter() - t0), out[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=256, help="tisolar batch size")
    ap.add_argument("--t-sim", type=float, default=2.0, help="simulated seconds per instance")
    ap.add_argument("--exudyn-n", type=int, default=8, help="instances of each Exudyn measurement")
    ap.add_argument("--steps", default="1e-3,2e-3,4e-3,8e-3", help="step sizes each code runs at [s]")
    ap.add_argument("--rounds", type=int, default=5,
                    help="alternated rounds of the two codes' fastest accurate runs after the scan (the headline "
                         "ratio is their median: a machine that drifts during the scan moves one code's rows only)")
    args = ap.parse_args(argv)
    # tisolar at its fastest: the optimized kernels a study's batch gets (compile_mode "auto"
    # would take this script's first, tiny batch for a short run and compile fast)
    os.environ.setdefault("TISOLAR_COMPILE", "optimized")
    _exudyn_fast_module()
    import exudyn_peer as peer
    from tisolar import simulate
    from tisolar.validation.peer_common import SOLVERS
    t_sim, cores = args.t_sim, os.cpu_count() or 1
    steps = [float(x) for x in args.steps.split(",")]
    sunrise = peer.sunrise_times(args.exudyn_n)
    params = peer.case_b_batch(args.n, t_sim, args.exudyn_n)
    simulate(params[:1], t_end=0.01)                                        # compile / load
    mine_ref = simulate(params[0].replace({"integrator.dt": H_REF, "integrator.newton_stop": "correction"}),
                        t_end=t_sim, output_dt=0.01).instance(0)
    refs = {"tisolar": (mine_ref["t"], mine_ref["body_theta"], mine_ref["tip_y"])}
    t_ex, tip_ex, th_ex = _exudyn_one(sunrise[0], t_sim, H_REF, "symbolic", "dense")
    refs["Exudyn"] = (t_ex, th_ex, tip_ex)

    def error(t, th, tip, code):
        """max |Δθ|, max |Δtip y| against the code's own step-converged run."""
        rt, rth, rtip = refs[code]
        return (float(np.max(np.abs(np.interp(rt, t, th) - rth))), float(np.max(np.abs(np.interp(rt, t, tip) - rtip))))

    rows = []      # (runner, h, instance-s per wall-s, dθ, dtip)
    setting = {}   # runner → Exudyn's (build, linear solver) or tisolar's (Newton stop, tolerance)
    pool_label = f"Exudyn pool of {cores}"
    with mp.get_context("spawn").Pool(cores, initializer=_exudyn_fast_module) as pool:
        pool.starmap(_exudyn_one, [(sunrise[0], 0.05, 1e-3, "fast")] * cores)   # import Exudyn in the workers
        for h in steps:
            for build in EXUDYN_BUILDS:
                for solver in SOLVERS:
                    rate, (t, tip, th) = _exudyn_rate(pool, sunrise, t_sim, h, build, solver)
                    name = f"{pool_label}, {build}, {solver} ({SOLVERS[solver][0]}, {SOLVERS[solver][1]:g})"
                    setting[name] = (build, solver)
                    rows.append((name, h, rate, *error(t, th, tip, "Exudyn")))
            if h == steps[0]:
                rate, (t, tip, th) = _exudyn_rate(pool, sunrise, t_sim, h, "loads", "dense")
                rows.append((f"{pool_label}, first build (user loads)", h, rate, *error(t, th, tip, "Exudyn")))
        t0 = time.perf_counter()
        serial = [_exudyn_one(s, t_sim, steps[0], "symbolic") for s in sunrise[:2]]
        rows.insert(0, ("Exudyn serial, symbolic, dense", steps[0], 2 * t_sim / (time.perf_counter() - t0),
                        *error(serial[0][0], serial[0][2], serial[0][1], "Exudyn")))

        def tisolar_run(h, stop, tol):
            ps = [p.replace({"integrator.dt": h, "integrator.newton_stop": stop, "integrator.newton_tol": tol})
                  for p in params]
            res = simulate(ps, t_end=t_sim, output_dt=0.01)
            return args.n * t_sim / res.wall_time, res.instance(0)

        for h in steps:
            for stop in NEWTON_STOPS:
                for tol in NEWTON_TOLS:
                    rate, mine = tisolar_run(h, stop, tol)
                    name = f"tisolar, one batch of {args.n}, Newton stop: {stop}, {tol:g}"
                    setting[name] = (stop, tol)
                    rows.append((name, h, rate, *error(mine["t"], mine["body_theta"], mine["tip_y"], "tisolar")))

        def best(prefix):
            ok = [r for r in rows if r[0].startswith(prefix) and "first build" not in r[0]
                  and r[3] <= TARGET_THETA and r[4] <= TARGET_TIP]
            return max(ok, key=lambda r: r[2]) if ok else None

        ex_best, ti_best = best(pool_label), best(f"tisolar, one batch of {args.n}")
        paired = []    # (Exudyn, tisolar) instance-s per wall-s, round after round
        for _ in range(args.rounds if ex_best and ti_best else 0):
            ex_rate, _ = _exudyn_rate(pool, sunrise, t_sim, ex_best[1], *setting[ex_best[0]])
            paired.append((ex_rate, tisolar_run(ti_best[1], *setting[ti_best[0]])[0]))
    d_codes = error(t_ex, th_ex, tip_ex, "tisolar")
    print(f"ideal-joint spacecraft (case B), {t_sim} s simulated, {cores} cores; each code's accuracy against its "
          f"own run at h = {H_REF:g} s (targets: {TARGET_THETA:g} rad, {TARGET_TIP:g} m); the two converged runs "
          f"differ by {d_codes[0]:.1e} rad, {d_codes[1]:.1e} m")
    print(f"{'runner':64s} {'h [s]':>7s} {'inst-s/wall-s':>13s} {'vs Exudyn best':>14s} {'max|Δθ| rad':>12s} "
          f"{'max|Δtip y| m':>13s}")
    for name, h, v, dth, dtip in rows:
        ok = dth <= TARGET_THETA and dtip <= TARGET_TIP
        vs = f"{v / ex_best[2]:14.2f}" if ex_best else f"{'—':>14s}"
        print(f"{name:64s} {h:7.1e} {v:13.2f} {vs} {dth:12.2e} {dtip:13.2e}{'' if ok else '  (misses the targets)'}")
    if ex_best and ti_best:
        print(f"each at its fastest accurate setting in the scan: tisolar (h = {ti_best[1]:g} s) {ti_best[2]:.1f} vs "
              f"{ex_best[0]} (h = {ex_best[1]:g} s) {ex_best[2]:.1f} instance-s per wall-s: "
              f"{ti_best[2] / ex_best[2]:.2f}×")
    if paired:
        ratios = [m / e for e, m in paired]
        print(f"the two, alternated over {len(paired)} rounds (Exudyn / tisolar instance-s per wall-s): "
              + ", ".join(f"{e:.1f} / {m:.1f}" for e, m in paired))
        print(f"ratio per round {', '.join(f'{r:.2f}' for r in ratios)}; median {float(np.median(ratios)):.2f}× "
              f"(range {min(ratios):.2f}–{max(ratios):.2f})")


if __name__ == "__main__":
    main()
