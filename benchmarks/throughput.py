"""Throughput of the batched integrator: scaling, levers, clearance step control, roofline.

Shows, in one run (ratios measured side by side; these 2-core machines are noisy, so each
figure is the median of --repeat runs):

1. **Scaling** — instance-steps/s of the IJ-T-M preset (ideal hinge, spring, latch, PD,
   drive manoeuvre, through-thickness thermal FEM; h = 1e-3 s) from N = 256 to 8192, the
   efficiency against the smallest N, Newton iterations and matrix factorisations per step,
   memory per instance (all Taichi fields of the engine / capacity), and the compile/load
   time of each engine size (Taichi's offline cache makes it seconds after the first run).
2. **Levers** at N = --lever-n: the dense LU with full Newton (the reference path), the
   structured bordered block-tridiagonal solve with full Newton, and the structured solve
   with Jacobian reuse (modified Newton, the default).
3. **Clearance** — CJ-T-M at N = --clearance-n: simulated instance-seconds per
   wall-second with the adaptive step, and with the batch forced to a fixed step equal to
   the smallest step the adaptive run was seen to take (its step sizes sampled every 10 ms;
   the fixed-step run is timed over a shorter span, its cost per simulated second being
   constant).
4. **Roofline** — estimated flops per instance-step (from the operation counts of the
   formulae, see FLOPS below) and the achieved fraction of this machine's DGEMM rate,
   measured with numpy in the same run.
5. **Monte Carlo** — a study file's members (default ``studies/monte_carlo_clearance.toml``,
   the CJ-T-M Monte Carlo of issue 12's target 1) run as ``tisolar ensemble`` runs them, shard
   by shard (``chunk_size``), less the tables: the wall time with the compile, instance-s
   per wall-s, steps, rejections, Newton iterations and impacts per instance, and the cost
   per phase from the wall time of each launch (``SimulationResult.interval_walls``: one or
   more output intervals): the drive manoeuvre (t ≤ ``drive.hold_end + drive.ramp_time``),
   bursts (launches costing more than 3× the shard's median wall per simulated second) and
   the rest. The default is the first
   --mc-n 64 members over --mc-t-end 5 s; the full target-1 run is
   ``--skip scaling,levers,clearance --mc-n 1024 --mc-t-end 120`` (about an hour on 2 cores).
6. **Compile** — ``benchmarks/compile_time.py`` for --compile-modes: cold (an empty Taichi
   cache), warm in a new process, and N = 1, 64, 1000 in one process (one compilation for
   every batch size: the engine has one capacity).

Command:
    python benchmarks/throughput.py [--sizes 256,1024,4096,8192] [--t-sim 0.3] [--repeat 3]
        [--mc-study FILE] [--mc-n 64] [--mc-t-end 5] [--compile-modes fast]
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import time

from pathlib import Path

import numpy as np

# Flop estimates for 8 elements, from the operation counts of the code (multiply + add = 2):
# a full assembly (5 Gauss points × (force ≈ 120 + tangent: three 8×8 outer products and
# two 4×4 pattern updates ≈ 550) per element, plus mass/assembly ≈ 350 per element and the
# hinge/controller/constraint rows ≈ 300), a residual-only assembly (forces and M q̈ only),
# the structured factorisation (8 node blocks: 4×4 LU with 5 right-hand sides and the fold
# ≈ 350 each; 10×10 root LU ≈ 700), a re-solve with stored factors, and one thermal step of
# the 8 columns (θ-method Newton on T⁴, ≈ 2 iterations × 14 nodes × ≈ 40 per column).
FLOPS = {"assembly_full": 8 * (5 * 670 + 350) + 300, "assembly_residual": 8 * (5 * 120 + 100) + 200,
         "factor_structured": 8 * 350 + 700, "resolve_structured": 8 * 96 + 300,
         "factor_dense": int(2 / 3 * 42 ** 3 + 2 * 42 ** 2), "thermal_step": 8 * 2 * 14 * 40}


def field_bytes(obj) -> int:
    import taichi as ti
    total = 0
    for v in vars(obj).values():
        if isinstance(v, ti.Field) or hasattr(v, "shape") and hasattr(v, "dtype") and hasattr(v, "to_numpy"):
            try:
                arr = v.to_numpy()
                total += sum(a.nbytes for a in arr.values()) if isinstance(arr, dict) else arr.nbytes
            except Exception:
                pass
    return total


def _params(model: str, n: int, over: dict | None = None):
    from tisolar import preset
    # varied preload and sunrise time, as in the ensemble
    return [preset(model, {"thermal.sunrise_time": 0.03 * (k % 10),
                           "spring.preload_angle": (0.7 + 0.1 * (k % 7) / 7) * math.pi, **(over or {})})
            for k in range(n)]


def _measure(params, t_sim: float, repeat: int, arch: str):
    """(instance-steps/s, Newton/step, factorisations/step, steps, wall, compile_s, engine)."""
    from tisolar.sim.engine import get_engine
    n = len(params)
    t0 = time.perf_counter()
    eng = get_engine(params, arch=arch)
    eng.integrator.initialize()
    eng.integrator.advance(0.005)
    _ = eng.state.t.to_numpy()
    compile_s = time.perf_counter() - t0
    walls = []
    for _ in range(repeat):
        eng.model.load(params)
        eng.integrator.initialize()
        t1 = time.perf_counter()
        eng.integrator.advance(t_sim)
        _ = eng.state.t.to_numpy()   # synchronise
        walls.append(time.perf_counter() - t1)
    st = eng.state
    steps = st.step_count.to_numpy()[:n].sum()
    newton = st.newton_count.to_numpy()[:n].sum() / steps
    facts = st.jac_count.to_numpy()[:n].sum() / steps
    wall = statistics.median(walls)
    return steps / wall, newton, facts, steps, wall, compile_s, eng


def _flops_per_step(newton: float, facts: float, structured: bool, thermal: bool) -> float:
    f = FLOPS
    if structured:
        per = facts * (f["assembly_full"] + f["factor_structured"]) \
            + (newton - facts) * (f["assembly_residual"] + f["resolve_structured"])
    else:
        per = newton * (f["assembly_full"] + f["factor_dense"])
    return per + (f["thermal_step"] if thermal else 0.0)


def _dgemm_rate() -> float:
    a = np.random.default_rng(0).standard_normal((2000, 2000))
    a @ a
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        a @ a
        best = min(best, time.perf_counter() - t0)
    return 2 * 2000 ** 3 / best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="256,1024,4096,8192")
    ap.add_argument("--model", default="IJ-T-M")
    ap.add_argument("--t-sim", type=float, default=0.3, help="simulated seconds per measurement")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--lever-n", type=int, default=1024)
    ap.add_argument("--clearance-n", type=int, default=256)
    ap.add_argument("--clearance-t-sim", type=float, default=0.3)
    ap.add_argument("--mc-study", default=str(Path(__file__).parents[1] / "studies" / "monte_carlo_clearance.toml"))
    ap.add_argument("--mc-n", type=int, default=64, help="members of the Monte Carlo section (0: the study's own)")
    ap.add_argument("--mc-t-end", type=float, default=5.0, help="simulated span of the Monte Carlo section "
                    "(0: the study's own) [s]")
    ap.add_argument("--compile-modes", default="fast", help="compile modes of section 6 (fast,optimized)")
    ap.add_argument("--skip", default="", help="comma-separated sections to skip: "
                    "scaling,levers,clearance,montecarlo,compile")
    ap.add_argument("--arch", default="cpu")
    args = ap.parse_args(argv)
    skip = set(filter(None, args.skip.split(",")))
    cores = os.cpu_count()
    print(f"machine: {cores} cores; arch = {args.arch}; {args.model}, h = 1e-3 s, "
          f"{args.t_sim} s simulated per measurement, median of {args.repeat}")
    rate = _dgemm_rate()
    print(f"DGEMM (numpy 2000×2000, all cores): {rate / 1e9:.1f} GFLOP/s")

    if "scaling" not in skip:
        print("\n1. scaling")
        print(f"{'N':>6} {'inst-steps/s':>13} {'efficiency':>10} {'Newton/step':>11} {'factor/step':>11} "
              f"{'mem/inst':>9} {'compile':>8} {'GFLOP/s':>8} {'of DGEMM':>8}")
        base = None
        for n in [int(s) for s in args.sizes.split(",")]:
            r, newton, facts, _, _, comp, eng = _measure(_params(args.model, n), args.t_sim, args.repeat, args.arch)
            cap = eng.dims.instance_count
            mem = sum(field_bytes(o) for o in (eng.model, eng.state, eng.workspace, eng.integrator)) / cap
            base = base or r
            fl = _flops_per_step(newton, facts, True, True) * r
            print(f"{n:>6} {r:>13.0f} {r / base:>10.2f} {newton:>11.2f} {facts:>11.3f} {mem / 1024:>7.1f}KB "
                  f"{comp:>7.1f}s {fl / 1e9:>8.2f} {fl / rate:>8.1%}")

    if "levers" not in skip:
        print(f"\n2. levers (N = {args.lever_n})")
        rows = []
        for name, over in (("dense LU, full Newton (reference)", {"integrator.linear_solver": "dense"}),
                           ("structured solve, full Newton", {"integrator.jacobian_reuse": False}),
                           ("structured solve + Jacobian reuse", {})):
            r, newton, facts, _, _, _, _ = _measure(_params(args.model, args.lever_n, over), args.t_sim,
                                                    args.repeat, args.arch)
            structured = "dense" not in name
            fl = _flops_per_step(newton, facts, structured, True)
            rows.append((name, r, newton, facts, fl))
        print(f"{'path':36s} {'inst-steps/s':>13} {'vs dense':>9} {'Newton/step':>11} {'factor/step':>11} "
              f"{'flops/step':>10} {'of DGEMM':>8}")
        for name, r, newton, facts, fl in rows:
            print(f"{name:36s} {r:>13.0f} {r / rows[0][1]:>9.2f} {newton:>11.2f} {facts:>11.3f} {fl:>10.0f} "
                  f"{fl * r / rate:>8.1%}")

    if "clearance" not in skip:
        from tisolar.sim.engine import get_engine
        n, t_sim = args.clearance_n, args.clearance_t_sim
        print(f"\n3. clearance joint (CJ-T-M, N = {n}, {t_sim} s from rest)")
        params = _params("CJ-T-M", n)
        eng = get_engine(params, arch=args.arch)
        ig, st = eng.integrator, eng.state
        ig.initialize()
        ig.advance(0.005)
        ig.initialize()
        hmin = math.inf
        t0 = time.perf_counter()
        t = 0.0
        while t < t_sim - 1e-12:
            t = min(t + 0.01, t_sim)
            ig.advance(t)
            hmin = min(hmin, float(st.dt.to_numpy()[:n].min()))
        wall_ad = time.perf_counter() - t0
        steps_ad = st.step_count.to_numpy()[:n].sum()
        facts_ad = st.jac_count.to_numpy()[:n].sum() / st.newton_count.to_numpy()[:n].sum()
        # a fixed step costs the same per simulated second throughout: time a shorter span
        t_fix = min(t_sim, 400 * hmin)
        fixed = _params("CJ-T-M", n, {"integrator.adaptive": False, "integrator.dt": hmin,
                                      "integrator.dt_min": min(1e-7, hmin)})
        eng = get_engine(fixed, arch=args.arch)
        eng.integrator.initialize()
        eng.integrator.advance(min(t_fix, 10 * hmin))
        eng.integrator.initialize()
        t0 = time.perf_counter()
        eng.integrator.advance(t_fix)
        _ = eng.state.t.to_numpy()
        wall_fx = time.perf_counter() - t0
        steps_fx = eng.state.step_count.to_numpy()[:n].sum()
        print(f"{'step control':34s} {'instance-s per wall-s':>21} {'steps per sim-s':>15}")
        print(f"{'adaptive (Zienkiewicz–Xie)':34s} {t_sim * n / wall_ad:>21.3f} {steps_ad / n / t_sim:>15.0f}")
        print(f"{'fixed h = %.2e s (the smallest)' % hmin:34s} {t_fix * n / wall_fx:>21.3f} "
              f"{steps_fx / n / t_fix:>15.0f}   (timed over {t_fix:.3g} s)")
        print(f"adaptive / fixed smallest step: {(t_sim / wall_ad) / (t_fix / wall_fx):.1f}×; "
              f"adaptive run factorised the matrix in {facts_ad:.0%} of its Newton iterations")

    if "montecarlo" not in skip:
        _monte_carlo(args.mc_study, args.mc_n, args.mc_t_end, args.arch)

    if "compile" not in skip:
        import sys
        sys.path.insert(0, str(Path(__file__).parent))
        import compile_time
        print(f"\n6. compile ({args.compile_modes}; each row a new process)", flush=True)
        compile_time.main(["--modes", args.compile_modes, "--sizes", "1,64,1000"])


def _monte_carlo(path: str, n: int, t_end: float, arch: str):
    """Section 5: a study's members shard by shard as ``tisolar ensemble`` runs them."""
    from tisolar import simulate
    from tisolar.studyfile import load_study
    study = load_study(path, n=n or None).study
    t_end = t_end or study.t_end
    params = study.instances()
    n = len(params)
    print(f"\n5. Monte Carlo ({Path(path).name}: {n} members of {study.base}, {t_end:g} s, shards of "
          f"{study.chunk_size}; the compile mode is auto's pick for the first shard)")
    t0 = time.perf_counter()
    summ, phases = [], {"manoeuvre": 0.0, "bursts": 0.0, "rest": 0.0}
    for first in range(0, n, study.chunk_size):
        ps = params[first:first + study.chunk_size]
        t1 = time.perf_counter()
        res = simulate(ps, t_end=t_end, output_dt=study.output_dt, arch=arch)
        shard_wall = time.perf_counter() - t1
        summ.append(res.summary)
        iv = res.interval_walls
        drive = ps[0].drive
        manoeuvre = iv.t_end <= drive.hold_end + drive.ramp_time + 1e-9 if drive.enabled else iv.t_end < 0
        density = iv.wall / (iv.t_end - iv.t_start)      # a launch may span several output intervals
        burst = ~manoeuvre & (density > 3.0 * density[~manoeuvre].median())
        phases["manoeuvre"] += iv.wall[manoeuvre].sum()
        phases["bursts"] += iv.wall[burst].sum()
        phases["rest"] += iv.wall[~manoeuvre & ~burst].sum()
        if first == 0:
            compile_s, first_span = res.compile_time, iv.t_start.iloc[0] if len(iv) else t_end
        print(f"   shard {first // study.chunk_size}: {len(ps)} members, {shard_wall:.1f} s wall "
              f"(stepping {res.wall_time:.1f} s)", flush=True)
    wall = time.perf_counter() - t0
    import pandas as pd
    s = pd.concat(summ, ignore_index=True)
    steps, rej, newton = s.steps.sum(), s.rejected_steps.sum(), s.newton_iterations.sum()
    stepping = sum(phases.values())
    print(f"wall {wall:.1f} s ({wall / 3600:.2f} h) with the first shard's compile and first output interval "
          f"({compile_s:.1f} s, to t = {first_span:g} s): {n * t_end / wall:.1f} instance-s per wall-s; "
          f"{int((s.status == 'finished').sum())} of {n} finished")
    print(f"per instance: {steps / n:,.0f} accepted + {rej / n:,.0f} rejected steps, "
          f"{newton / (steps + rej):.2f} Newton iterations per attempted step, {s.impacts.mean():,.0f} impacts")
    print(f"{'phase':12s} {'share of stepping':>17s} {'wall [s]':>9s}")
    for k, v in phases.items():
        print(f"{k:12s} {v / stepping:>17.1%} {v:>9.1f}")


if __name__ == "__main__":
    main()
