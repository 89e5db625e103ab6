"""Two checkouts of tisolar compared on the same simulated work, **at the same time**: each
round starts ``step_cost.py`` in both at once, one thread each (one per core of the 2-core
VM), so a slow spell of the VM falls on both; alternated runs, one after the other, met
spells of ±20 % that one code alone had to carry (docs/performance.md).

Reports per round and process repeat the CPU seconds of each code for the whole batch (not
per step: a change to the step control changes the step count), their ratio B/A, and the
median of the ratios. Each process compiles or loads its own kernels before it is timed.
Run a checkout against itself first to see the VM's floor: on 2026-12-18 (Xeon, forge,
16 × 3 s, two rounds) one code against itself gave B/A 0.797 … 1.024, median 0.901 — an
effect of 10 % needs longer runs and more rounds than that.

Command:
    python benchmarks/ab_pair.py CHECKOUT_A CHECKOUT_B [--rounds 3] [--model clearance|ideal]
        [--n 16] [--t-end 10] [--repeats 2] [--compile optimized]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path


def _start(checkout: Path, a) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(checkout), TISOLAR_CPU_THREADS="1", TISOLAR_COMPILE=a.compile)
    cmd = [sys.executable, str(checkout / "benchmarks" / "step_cost.py"), "--model", a.model, "--n", str(a.n),
           "--t-end", str(a.t_end), "--repeats", str(a.repeats)]
    return subprocess.Popen(cmd, cwd=checkout, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _cpu_seconds(proc: subprocess.Popen, name: str) -> list[dict]:
    out, err = proc.communicate()
    if proc.returncode != 0:
        raise SystemExit(f"step_cost.py in {name} failed ({proc.returncode}):\n{err[-3000:]}")
    runs = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    for r in runs:
        r["cpu_s"] = r["cpu_us_per_step"] * (r["steps"] + r["rejected"]) * 1e-6
    return runs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", type=Path, help="checkout A (the reference)")
    ap.add_argument("b", type=Path, help="checkout B")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--model", choices=("clearance", "ideal"), default="clearance")
    ap.add_argument("--n", type=int, default=16)
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=2, help="timed runs per process")
    ap.add_argument("--compile", choices=("fast", "optimized"), default="optimized")
    a = ap.parse_args(argv)
    for c in (a.a, a.b):
        if not (c / "benchmarks" / "step_cost.py").is_file():
            raise SystemExit(f"{c}: not a tisolar checkout (no benchmarks/step_cost.py)")
    ratios = []
    for r in range(1, a.rounds + 1):
        pa, pb = _start(a.a.resolve(), a), _start(a.b.resolve(), a)
        ra, rb = _cpu_seconds(pa, "A"), _cpu_seconds(pb, "B")
        for k, (x, y) in enumerate(zip(ra, rb)):
            ratios.append(y["cpu_s"] / x["cpu_s"])
            print(f"round {r} run {k + 1}: A {x['cpu_s']:.2f} s, B {y['cpu_s']:.2f} s, B/A {ratios[-1]:.3f}", flush=True)
        if r == 1:
            for name, x in (("A", ra[0]), ("B", rb[0])):
                print(f"  {name}: {x['steps']} steps + {x['rejected']} rejected, {x['newton']} Newton iterations, "
                      f"{x['factorizations']} factorisations", flush=True)
    print(f"B/A CPU time, median of {len(ratios)}: {statistics.median(ratios):.3f} "
          f"({min(ratios):.3f} … {max(ratios):.3f}); below 1: B is faster")


if __name__ == "__main__":
    main()
