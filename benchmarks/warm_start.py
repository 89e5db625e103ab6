"""A warm start in its own process against the same command run in `tisolar serve`.

    python benchmarks/warm_start.py [--rounds 5] [--compile fast]

Starts a server in a temporary folder (``TISOLAR_SERVER_DIR``), then alternates, round by round,
``tisolar run --model III --t-end 1`` in a new process from Taichi's warm offline cache
(``TISOLAR_SERVER=0``) and the same command through the server; each figure is the command's
wall time from the shell's side, Python's start included (the issue's measure: `python` to the
result written). Run it once before, or let its first round warm the cache; the first new-process
run of a cold cache is a cold start, not counted.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time


def _timed(cmd, env) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--compile", choices=("fast", "optimized"), default="fast")
    a = ap.parse_args()
    folder = tempfile.mkdtemp(prefix="tisolar-serve-")
    env = {**os.environ, "TISOLAR_SERVER_DIR": folder, "TISOLAR_COMPILE": a.compile}
    env.pop("TISOLAR_SERVER", None)
    run = [sys.executable, "-m", "tisolar.cli", "run", "--model", "III", "--t-end", "1", "--quiet", "--force",
           "--out", os.path.join(folder, "out")]
    _timed(run, {**env, "TISOLAR_SERVER": "0"})          # the offline cache warm, whatever it held
    t0 = time.perf_counter()
    server = subprocess.Popen([sys.executable, "-m", "tisolar.cli", "serve"], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    line = ""
    while "ready" not in line:
        line = server.stdout.readline()
        if not line and server.poll() is not None:
            sys.exit("the server ended before it was ready")
    ready = time.perf_counter() - t0
    own, served = [], []
    try:
        for r in range(a.rounds):
            own.append(_timed(run, {**env, "TISOLAR_SERVER": "0"}))
            served.append(_timed(run, env))
            print(f"round {r + 1}: own process {own[-1]:6.2f} s, through the server {served[-1]:5.2f} s", flush=True)
    finally:
        subprocess.run([sys.executable, "-m", "tisolar.cli", "serve", "--stop"], env=env, capture_output=True)
        server.wait(60)
    m_own, m_srv = statistics.median(own), statistics.median(served)
    print(f"\n`tisolar run --model III --t-end 1`, {a.compile} mode, warm cache, medians of {a.rounds} alternated rounds:")
    print(f"  in its own process       {m_own:6.2f} s  ({min(own):.2f}–{max(own):.2f})")
    print(f"  through `tisolar serve`  {m_srv:6.2f} s  ({min(served):.2f}–{max(served):.2f}), {m_own / m_srv:.1f}× sooner")
    print(f"  the server's own start to ready: {ready:.1f} s (once per session)")


if __name__ == "__main__":
    main()
