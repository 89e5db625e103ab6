"""Compile time of the default path (issue 12, target 4): one compilation serves every batch
size, cold (an empty Taichi offline cache) and warm (a new process, the cache filled).

Each row is a new Python process that imports tisolar, builds a batch of N instances of the
model and runs it for one output interval (the kernels a run needs are all compiled by
then); the process's wall time to that point is the time a user waits before the first
step. In the first process the cache is empty; the later ones find it filled by the
first, whatever their N. The last row runs N = 1, 64 and 1000 in one process: only the
first compiles.

Command:
    python benchmarks/compile_time.py [--model III] [--sizes 1,64,1000]
"""
from __future__ import annotations

import argparse
import json
import os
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


def _child(model, sizes, cache):
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=cache)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", _CHILD, model, json.dumps(sizes)], env=env,
                       capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    return json.loads(r.stdout.strip().splitlines()[-1]), wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="III")
    ap.add_argument("--sizes", default="1,64,1000")
    a = ap.parse_args(argv)
    sizes = [int(s) for s in a.sizes.split(",")]
    with tempfile.TemporaryDirectory(prefix="tisolar-cache-") as cache:
        rows = [("cold cache", *_child(a.model, [sizes[0]], cache))]
        for n in sizes:
            rows.append(("warm cache, new process", *_child(a.model, [n], cache)))
        rows.append(("warm cache, one process", *_child(a.model, sizes, cache)))
    print(f"model {a.model}; process wall = Python start + import + build + compile/load + one step interval")
    print(f"{'cache':26} {'N':>14} {'process wall [s]':>17} {'import [s]':>11} {'simulate → first result [s]':>29}")
    for label, rep, wall in rows:
        ns = ",".join(str(r["n"]) for r in rep["runs"])
        firsts = ", ".join(f"{r['first_result_s']:.2f}" for r in rep["runs"])
        print(f"{label:26} {ns:>14} {wall:17.2f} {rep['import_s']:11.2f} {firsts:>29}")


if __name__ == "__main__":
    main()
