"""Cost of the thermal FEM (issue 12, target 3): an IJ-T-M step with the columns advanced at
every mechanical step (single-rate, ``thermal.step = 0``), on their own step (multirate,
``thermal.step = H``) and with the prescribed κ_T history instead of the FEM — and the
clearance joint CJ-T-M single- vs multirate, whose steps are ~0.3 ms and where the FEM
weighs most. All variants are runtime parameters of one compiled engine, so they run in one
process, alternated, median of ``--repeat``.

Command:
    python benchmarks/multirate_thermal.py [--n 256] [--t-sim 2] [--clearance-n 64]
        [--clearance-t 3] [--step 0.01] [--repeat 3]
"""
from __future__ import annotations

import argparse
import statistics


def _variants(step):
    ij = {"thermal.sunrise_time": 0.0}
    return {
        "IJ-T-M single-rate FEM": ("IJ-T-M", {**ij, "thermal.step": 0.0}),
        f"IJ-T-M multirate FEM (H = {step:g} s)": ("IJ-T-M", {**ij, "thermal.step": step}),
        "IJ-T-M prescribed κ_T": ("IJ-T-M", {**ij, "thermal.load": "prescribed"}),
    }, {
        "CJ-T-M single-rate FEM": ("CJ-T-M", {**ij, "thermal.step": 0.0}),
        f"CJ-T-M multirate FEM (H = {step:g} s)": ("CJ-T-M", {**ij, "thermal.step": step}),
        "CJ-T-M prescribed κ_T": ("CJ-T-M", {**ij, "thermal.load": "prescribed"}),
    }


def _batch(name, overrides, n):
    from tisolar import preset
    # sunrise times spread over the batch as a study would; the span starts in the sun
    return [preset(name, {**overrides, "thermal.sunrise_time": 0.5 * k / max(n - 1, 1)}) for k in range(n)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--t-sim", type=float, default=2.0)
    ap.add_argument("--clearance-n", type=int, default=64)
    ap.add_argument("--clearance-t", type=float, default=3.0)
    ap.add_argument("--step", type=float, default=0.01, help="multirate thermal step H [s]")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    from tisolar import simulate
    ideal, clear = _variants(a.step)
    groups = ((ideal, a.n, a.t_sim), (clear, a.clearance_n, a.clearance_t))
    for variants, n, t_sim in groups:
        batches = {label: _batch(name, ov, n) for label, (name, ov) in variants.items()}
        simulate(next(iter(batches.values())), t_end=0.01, output_dt=0.01)   # compile
        rows = {label: [] for label in batches}
        for _ in range(a.repeat):
            for label, params in batches.items():
                res = simulate(params, t_end=t_sim, output_dt=0.1)
                s = res.summary
                rows[label].append((res.wall_time, int(s["steps"].sum()), int(s["rejected_steps"].sum())))
        print(f"\nN = {n}, {t_sim:g} s each, median of {a.repeat} (alternated)")
        print(f"{'variant':42} {'wall [s]':>9} {'steps':>10} {'µs/step':>8} {'inst-s/s':>9} {'vs prescribed':>13}")
        presc = [lbl for lbl in rows if "prescribed" in lbl][0]
        ref = statistics.median(r[0] for r in rows[presc])
        for label, r in rows.items():
            wall = statistics.median(x[0] for x in r)
            steps = statistics.median(x[1] + x[2] for x in r)
            print(f"{label:42} {wall:9.2f} {steps:10.0f} {wall / steps * 1e6 * 2:8.2f} "
                  f"{n * t_sim / wall:9.1f} {wall / ref:13.2f}")
    print("\nµs/step: core-µs per attempted instance-step (wall × 2 cores / steps)")


if __name__ == "__main__":
    main()
