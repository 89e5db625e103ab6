"""Taichi 1.7.4 and its two maintained forks on tisolar's own kernels, side by side in one run.

The forks: ``taichi-forge`` (import name ``taichi_forge``, LLVM 20, work aimed at cold- and
warm-start latency) and ``gstaichi`` (the Genesis simulator's fork, LLVM 20). Each runs in a
virtual environment of its own with the same NumPy, pandas, SciPy, Matplotlib and PyArrow as
this one; tisolar is taken from this checkout (``PYTHONPATH``). taichi-forge is reached as
users reach it, through tisolar's own choice (``TISOLAR_TAICHI=taichi-forge``,
``tisolar/sim/taichi_choice.py``); gstaichi, which tisolar does not offer, through the same
alias (``taichi_choice.alias``: every ``taichi.X`` is the fork's ``X``, one module object each)
named by a start-up file in its venv. The code under test is the same bytes for all three.

Measured for each Taichi, the three alternated so that they share the machine's load:
- **cold fast**: a new process with an empty offline cache, ``TISOLAR_COMPILE=fast``, Model III
  (the clearance joint, thermal FEM, latch and controller: every kernel), one instance for one
  output interval — the time a user waits from ``python`` to the first result;
- **warm fast**: the same in a new process with that cache filled;
- **cold / warm optimized** (``TISOLAR_COMPILE=optimized``, the studies' mode), unless skipped;
- **stepping**: CJ-T-M 64 × 1 s (adaptive) and IJ-T-M 256 × 2 s from the optimized cache,
  ``--repeats`` alternated rounds, the median;
- **golden**: ``pytest tests/regression`` under that Taichi (bit for bit where the platform,
  Taichi included, is the one that made the tables, within the measured tolerances elsewhere).

Command:
    python benchmarks/taichi_forks.py --setup [--venvs /tmp/tisolar-taichi-forks]
        [--only taichi,taichi-forge,gstaichi] [--skip optimized,rates,golden] [--repeats 3]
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
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

from compile_time import _CHILD, _RATES  # noqa: E402

from tisolar.sim.taichi_choice import CHOICES  # noqa: E402

DISTS = {  # name: (requirement, import name)
    "taichi": ("taichi==1.7.4", "taichi"),
    "taichi-forge": ("taichi-forge==0.7.0", "taichi_forge"),
    "gstaichi": ("gstaichi==4.6.0", "gstaichi"),
}
SAME_AS_HERE = ("numpy", "pandas", "scipy", "matplotlib", "pyarrow", "pytest")


def _python(venvs: Path, name: str) -> Path:
    return venvs / name / "bin" / "python"


def setup(venvs: Path, names) -> None:
    """A venv per Taichi with this environment's versions of the rest; the alias for a fork."""
    from importlib.metadata import version
    pins = [f"{p}=={version(p)}" for p in SAME_AS_HERE]
    for name in names:
        req, module = DISTS[name]
        py = _python(venvs, name)
        if not py.exists():
            subprocess.run([sys.executable, "-m", "venv", str(venvs / name)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", req, *pins], check=True)
        site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                              capture_output=True, text=True, check=True).stdout.strip()
        if module != "taichi" and name not in CHOICES:
            # tisolar's own alias, named by a start-up file (the checkout is on PYTHONPATH then)
            (Path(site) / "zz_tisolar_taichi_alias.pth").write_text(
                "import importlib.util as u; u.find_spec('tisolar') and "
                f"__import__('tisolar.sim.taichi_choice', fromlist=['alias']).alias({module!r})\n")
        print(f"{name}: {req} in {venvs / name}", flush=True)


def _env(cache: str, mode: str, name: str) -> dict:
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=cache, TISOLAR_COMPILE=mode,
               PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("TISOLAR_TAICHI", None)
    if name in CHOICES:
        env["TISOLAR_TAICHI"] = name
    return env


def _child(name: str, py: Path, code: str, model: str, sizes, cache: str, mode: str):
    t0 = time.perf_counter()
    r = subprocess.run([str(py), "-c", code, model, json.dumps(sizes)], env=_env(cache, mode, name),
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode:
        return None, wall, r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
    return json.loads(r.stdout.strip().splitlines()[-1]), wall, ""


def _golden(name: str, py: Path) -> str:
    t0 = time.perf_counter()
    r = subprocess.run([str(py), "-m", "pytest", "-q", "-p", "no:cacheprovider", str(REPO / "tests" / "regression")],
                       env=_env(tempfile.mkdtemp(prefix="tisolar-golden-"), "fast", name), capture_output=True,
                       text=True, cwd=REPO)
    last = [ln for ln in r.stdout.strip().splitlines() if "passed" in ln or "failed" in ln or "error" in ln]
    return f"{last[-1] if last else 'exit ' + str(r.returncode)} ({time.perf_counter() - t0:.0f} s)"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--venvs", default=os.path.join(tempfile.gettempdir(), "tisolar-taichi-forks"))
    ap.add_argument("--setup", action="store_true", help="create or update the venvs first")
    ap.add_argument("--only", default=",".join(DISTS))
    ap.add_argument("--skip", default="", help="any of optimized, rates, golden")
    ap.add_argument("--model", default="III")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    venvs, names, skip = Path(a.venvs), a.only.split(","), set(filter(None, a.skip.split(",")))
    if a.setup:
        setup(venvs, names)
    pys = {n: _python(venvs, n) for n in names}
    missing = [n for n, p in pys.items() if not p.exists()]
    if missing:
        sys.exit(f"error: no venv for {', '.join(missing)} under {venvs}: run with --setup")
    modes = ["fast"] + ([] if "optimized" in skip else ["optimized"])
    caches = {(n, m): tempfile.mkdtemp(prefix=f"tisolar-{n}-{m}-") for n in names for m in modes}
    t_start = time.perf_counter()
    print(f"model {a.model}, 1 instance, one output interval; process wall = start + import + build + "
          f"compile or load + the interval [s]", flush=True)
    print(f"{'taichi':14} {'mode':10} {'cache':6} {'process wall':>13} {'compile':>9}  note", flush=True)
    for mode in modes:
        for cache in ("cold", "warm"):
            for n in names:
                rep, wall, err = _child(n, pys[n], _CHILD, a.model, [1], caches[n, mode], mode)
                comp = f"{rep['runs'][0]['compile_s']:9.1f}" if rep else f"{'—':>9}"
                print(f"{n:14} {mode:10} {cache:6} {wall:13.1f} {comp}  {err}", flush=True)
    if "rates" not in skip:
        mode = modes[-1]
        walls = {n: [] for n in names}
        for _ in range(a.repeats):
            for n in names:
                rep, _w, err = _child(n, pys[n], _RATES, a.model, [], caches[n, mode], mode)
                if rep:
                    walls[n].append(rep)
                else:
                    print(f"{n}: stepping failed: {err}", flush=True)
        print(f"\nstepping wall [s] ({mode} kernels, from the filled cache), median of {a.repeats} "
              f"alternated rounds; the ratio is against {names[0]}")
        ref = names[0]
        for case in (walls[ref][0] if walls[ref] else {}):
            med = {n: sorted(r[case] for r in walls[n])[len(walls[n]) // 2] for n in names if walls[n]}
            print(f"  {case:22} " + "  ".join(f"{n} {med[n]:7.2f} ({med[ref] / med[n]:.2f}×)" for n in med))
    if "golden" not in skip:
        print("\ngolden regression cases (tests/regression) under each Taichi")
        for n in names:
            print(f"  {n:14} {_golden(n, pys[n])}", flush=True)
    for c in caches.values():
        shutil.rmtree(c, ignore_errors=True)
    print(f"\nwall time of this benchmark: {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
