"""Compile time of the default path (issue 12, target 4): one compilation serves every batch
size, cold (an empty Taichi offline cache) and warm (a new process, the cache filled).

Each row is a new Python process that imports tisolar, builds a batch of N instances of the
model and runs it for one output interval (the kernels a run needs are all compiled by
then); the process's wall time to that point is the time a user waits before the first
step. In the first process the cache is empty; the later ones find it filled by the
first, whatever their N. The last row runs N = 1, 64 and 1000 in one process: only the
first compiles. Each compile mode (tisolar.sim.backend.COMPILE_MODES: ``fast`` skips Taichi's
advanced IR optimisation, ``optimized`` runs it) has its own cache folder and rows.

``--rates``: after the compile rows, the cost of stepping in each mode from the filled
caches — CJ-T-M (64 instances, 1 s from rest) and IJ-T-M (256 instances, 2 s) — each mode
in its own process, alternated ``--repeats`` times, so a ratio compares runs under the same
load of the machine.

Command:
    python benchmarks/compile_time.py [--model III] [--sizes 1,64,1000] [--modes fast,optimized] [--rates]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from tisolar import preset, simulate
t_import = time.perf_counter() - t0
out = []
for n in json.loads(sys.argv[2]):
    t1 = time.perf_counter()
    res = simulate([preset(sys.argv[1])] * n, t_end=0.02, output_dt=0.01)
    out.append({"n": n, "first_result_s": time.perf_counter() - t1, "compile_s": res.compile_time})
print(json.dumps({"import_s": t_import, "runs": out, "total_s": time.perf_counter() - t0}))
"""


_RATES = r"""
import json, sys, time
from tisolar import preset, simulate
out = {}
for model, n, t_end in (("CJ-T-M", 64, 1.0), ("IJ-T-M", 256, 2.0)):
    simulate([preset(model)] * n, t_end=0.02, output_dt=0.01)        # compiled or loaded
    t0 = time.perf_counter()
    simulate([preset(model)] * n, t_end=t_end, output_dt=0.01)
    out[f"{model} {n} x {t_end:g} s"] = time.perf_counter() - t0
print(json.dumps(out))
"""


def _child(model, sizes, cache, mode, code=_CHILD):
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=cache, TISOLAR_COMPILE=mode)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", code, model, json.dumps(sizes)], env=env,
                       capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    return json.loads(r.stdout.strip().splitlines()[-1]), wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="III")
    ap.add_argument("--sizes", default="1,64,1000")
    ap.add_argument("--modes", default="fast,optimized")
    ap.add_argument("--rates", action="store_true", help="also the step cost in each mode")
    ap.add_argument("--repeats", type=int, default=2)
    a = ap.parse_args(argv)
    sizes = [int(s) for s in a.sizes.split(",")]
    modes = a.modes.split(",")
    print(f"model {a.model}; process wall = Python start + import + build + compile/load + one step interval")
    print(f"{'mode':10} {'cache':26} {'N':>14} {'process wall [s]':>17} {'import [s]':>11} "
          f"{'simulate → first result [s]':>29}", flush=True)
    caches = {m: tempfile.mkdtemp(prefix=f"tisolar-cache-{m}-") for m in modes}
    for mode in modes:
        cache = caches[mode]
        rows = [("cold cache", *_child(a.model, [sizes[0]], cache, mode))]
        for n in sizes:
            rows.append(("warm cache, new process", *_child(a.model, [n], cache, mode)))
        rows.append(("warm cache, one process", *_child(a.model, sizes, cache, mode)))
        for label, rep, wall in rows:
            ns = ",".join(str(r["n"]) for r in rep["runs"])
            firsts = ", ".join(f"{r['first_result_s']:.2f}" for r in rep["runs"])
            print(f"{mode:10} {label:26} {ns:>14} {wall:17.2f} {rep['import_s']:11.2f} {firsts:>29}", flush=True)
    if a.rates:
        walls = {m: [] for m in modes}
        for _ in range(a.repeats):
            for mode in modes:
                rep, _w = _child(a.model, [], caches[mode], mode, code=_RATES)
                walls[mode].append(rep)
        print("\nstepping wall [s], median of", a.repeats, "alternated runs per mode")
        for case in walls[modes[0]][0]:
            med = {m: sorted(r[case] for r in walls[m])[len(walls[m]) // 2] for m in modes}
            ratio = "  ".join(f"{m}/{modes[0]} {med[m] / med[modes[0]]:.3f}" for m in modes[1:])
            print(f"  {case:22} " + "  ".join(f"{m} {med[m]:7.2f}" for m in modes) + f"   {ratio}")
    for c in caches.values():
        shutil.rmtree(c, ignore_errors=True)


if __name__ == "__main__":
    main()
