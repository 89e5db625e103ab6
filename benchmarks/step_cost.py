"""Cost of a step in a real run: CPU-microseconds per attempted step (accepted + rejected) —
the whole step as a study pays it (assembly, factorisation, re-solves, error control, thermal
columns, outputs), unlike the parts that ``profile_step.py`` times alone. Two batches:

* ``--model clearance`` (the default): CJ-T-M stepped from rest, clearance 0.1–0.4 mm and
  sunrise 0–1.75 s across the batch;
* ``--model ideal``: the ideal-joint spacecraft of ``vs_exudyn.py`` (the Exudyn peer's case B,
  prescribed thermal curvature) at its largest accurate step h = 8e-3 s, sunrise 0.2–1 s.

CPU time of this process (``ru_utime``), not wall time: on a shared 2-core VM the wall time
of the same run varies by ±20 %; with ``TISOLAR_CPU_THREADS=1`` the CPU time varies less (a
few per cent on a quiet day, ±15 % on 2026-12-18). To compare two versions of the code, run
this in each checkout alternately (``PYTHONPATH=<checkout>``) and compare medians; the step
counts say whether the versions took the same steps.

Command:
    TISOLAR_CPU_THREADS=1 python benchmarks/step_cost.py [--model clearance|ideal] [--n 64] [--t-end 2] [--repeats 3]
        [--newton-stop correction|contraction] [--newton-tol 1e-8]
"""
import argparse
import json
import resource
import sys
import time
from pathlib import Path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", choices=("clearance", "ideal"), default="clearance")
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--newton-stop", choices=("correction", "contraction"), default=None,
                    help="integrator.newton_stop of every instance (default: the preset's)")
    ap.add_argument("--newton-tol", type=float, default=None, help="integrator.newton_tol of every instance")
    a = ap.parse_args(argv)
    from tisolar import preset, simulate
    n = a.n
    if a.model == "ideal":
        sys.path.insert(0, str(Path(__file__).parents[1] / "studies" / "validation"))
        import exudyn_peer as peer
        ps = [p.replace({"integrator.dt": 8e-3}) for p in peer.case_b_batch(n, a.t_end)]
    else:
        ps = [preset("CJ-T-M", {"joint.clearance": 1e-4 + 3e-4 * k / max(n - 1, 1),
                                "thermal.sunrise_time": 2.0 * (k % 8) / 8}) for k in range(n)]
    over = {k: v for k, v in (("integrator.newton_stop", a.newton_stop), ("integrator.newton_tol", a.newton_tol))
            if v is not None}
    ps = [p.replace(over) for p in ps] if over else ps
    simulate(ps[:1], t_end=0.02, output_dt=0.01)           # compiled or loaded
    for _ in range(a.repeats):
        c0 = resource.getrusage(resource.RUSAGE_SELF).ru_utime
        t0 = time.perf_counter()
        s = simulate(ps, t_end=a.t_end, output_dt=0.01).summary
        wall = time.perf_counter() - t0
        cpu = resource.getrusage(resource.RUSAGE_SELF).ru_utime - c0
        attempted = int(s.steps.sum() + s.rejected_steps.sum())
        print(json.dumps({"cpu_us_per_step": round(cpu * 1e6 / attempted, 2),
                          "wall_us_per_step": round(wall * 1e6 / attempted, 2),
                          "steps": int(s.steps.sum()), "rejected": int(s.rejected_steps.sum()),
                          "newton": int(s.newton_iterations.sum()),
                          "factorizations": int(s.jacobian_factorizations.sum())}), flush=True)


if __name__ == "__main__":
    main()
