"""How well a batch keeps the CPU's threads busy: two checkouts on the same batches, alternated.

Each run is a process of its own (PYTHONPATH = the checkout, every thread of the machine):
it loads or compiles the kernels on one instance, then times ``simulate`` on the batch, and
reports the wall time, the process's CPU time and their ratio per thread (the utilisation:
1.0 when every thread stepped all the time; Taichi's idle workers sleep, they do not spin).
The two codes' summary tables must be equal, bit for bit: scheduling changes who steps an
instance, never its arithmetic.

Batches (CJ-T-M, the clearance joint's adaptive step):
- ``grid``: the stability map's 32 members (kp × kd × clearance, studies/stability_map.toml),
  in the grid's order — neighbouring members do similar work, so a fixed half per thread is
  a biased share;
- ``mc``: 64 members of the Monte Carlo's ranges (clearance 0.1–0.4 mm, friction 0.1–0.2,
  sunrise 0–15 s) in random order.

Command:
    python benchmarks/load_balance.py CHECKOUT_A CHECKOUT_B [--rounds 3] [--cases grid,mc]
        [--t-end 10] [--compile fast]
"""
import argparse
import itertools
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


def _members(case: str):
    from tisolar import preset
    if case == "grid":
        return [preset("CJ-T-M", {"controller.kp": kp, "controller.kd": kd, "joint.clearance": c})
                for kp, kd, c in itertools.product([250.0, 500.0, 1000.0, 2000.0], [50.0, 100.0, 200.0, 400.0],
                                                   [1e-4, 4e-4])]
    import numpy as np
    u = np.random.default_rng(2026).random((64, 3))
    return [preset("CJ-T-M", {"joint.clearance": 1e-4 + 3e-4 * a, "joint.friction_coefficient": 0.1 + 0.1 * b,
                              "thermal.sunrise_time": 15.0 * c}) for a, b, c in u]


def _child(case: str, t_end: float, out: str) -> None:
    import resource
    import time

    import tisolar  # noqa: F401  (before Taichi: the install's Taichi choice)
    from tisolar import simulate
    members = _members(case)
    simulate(members[:1], t_end=0.02, output_dt=0.01)          # compile or load the kernels

    def cpu():
        r = resource.getrusage(resource.RUSAGE_SELF)
        return r.ru_utime + r.ru_stime

    from taichi.lang import impl
    threads = int(impl.current_cfg().cpu_max_num_threads)
    c0, w0 = cpu(), time.perf_counter()
    summary = simulate(members, t_end=t_end, output_dt=0.1).summary
    wall, used = time.perf_counter() - w0, cpu() - c0
    summary.to_parquet(out)
    print(json.dumps({"wall_s": wall, "cpu_s": used, "threads": threads, "utilisation": used / (threads * wall),
                      "attempted_steps": int((summary.steps + summary.rejected_steps).sum())}))


def _run(checkout: Path, case: str, a, out: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(checkout), TISOLAR_COMPILE=a.compile, TISOLAR_SERVER="0")
    cmd = [sys.executable, __file__, "--child", case, "--t-end", str(a.t_end), "--out", out]
    p = subprocess.run(cmd, cwd=checkout, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"the run in {checkout} failed ({p.returncode}):\n{p.stderr[-3000:]}")
    return json.loads([line for line in p.stdout.splitlines() if line.startswith("{")][-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", nargs="?", type=Path)
    ap.add_argument("b", nargs="?", type=Path)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cases", default="grid,mc")
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--compile", default="fast")
    ap.add_argument("--child")
    ap.add_argument("--out")
    a = ap.parse_args()
    if a.child:
        return _child(a.child, a.t_end, a.out)
    if a.a is None or a.b is None:
        ap.error("two checkouts, A and B")
    import pandas as pd
    with tempfile.TemporaryDirectory() as tmp:
        for case in a.cases.split(","):
            rows = {"A": [], "B": []}
            for r in range(a.rounds):
                for name, checkout in (("A", a.a), ("B", a.b)) if r % 2 == 0 else (("B", a.b), ("A", a.a)):
                    rows[name].append(_run(checkout.resolve(), case, a, f"{tmp}/{case}_{name}.parquet"))
                    x = rows[name][-1]
                    print(f"{case} round {r + 1} {name}: wall {x['wall_s']:.2f} s, CPU {x['cpu_s']:.2f} s, "
                          f"utilisation {x['utilisation']:.3f}", flush=True)
            same = pd.read_parquet(f"{tmp}/{case}_A.parquet").equals(pd.read_parquet(f"{tmp}/{case}_B.parquet"))
            med = {k: {m: statistics.median(x[m] for x in v) for m in ("wall_s", "cpu_s", "utilisation")}
                   for k, v in rows.items()}
            print(f"{case}: A wall {med['A']['wall_s']:.2f} s, utilisation {med['A']['utilisation']:.3f}; "
                  f"B wall {med['B']['wall_s']:.2f} s, utilisation {med['B']['utilisation']:.3f}; "
                  f"A/B wall {med['A']['wall_s'] / med['B']['wall_s']:.3f} (medians of {a.rounds}); "
                  f"{rows['A'][0]['attempted_steps']} attempted steps; summaries equal: {same}", flush=True)


if __name__ == "__main__":
    main()
