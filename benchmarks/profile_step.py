"""Where a step's time goes: each part of the integrator timed alone on a batch.

Shows: core-microseconds per instance (wall × cores / N) of the parts of one generalized-α
step of the IJ-T-M preset at N = --n — full assembly (matrix + right-hand side), residual-
only assembly, structured factorisation, re-solve with stored factors (by substitution, as in
the step that factorises, and by the block inverses made for factors that outlive their step,
with the cost of making them), dense LU, one
thermal FEM step of the columns, the outputs and metrics every accepted step records — and, for comparison, one whole step as measured by
advance(). Each part runs in its own kernel over the batch, repeated --repeat times on a
state taken from a running simulation.

Command:
    python benchmarks/profile_step.py [--n 1024] [--repeat 50] [--blocks 1]
"""

import argparse
import math
import os
import time


def seconds_per_launch(fn, *a, repeat: int, before=None, blocks: int = 1) -> float:
    """Wall time [s] of ``fn(*a)``, a Taichi kernel: the mean over ``repeat`` launches, each
    after ``before()`` (untimed) and between two ``ti.sync()``; with ``blocks`` > 1 the
    median of that many such means (the VM's slow spells land in a few blocks)."""
    import statistics
    import taichi as ti
    if blocks > 1:
        return statistics.median(seconds_per_launch(fn, *a, repeat=repeat, before=before)
                                 for _ in range(blocks))
    total = 0.0
    for _ in range(repeat):
        if before:
            before()
        ti.sync()
        t0 = time.perf_counter()
        fn(*a)
        ti.sync()
        total += time.perf_counter() - t0
    return total / repeat


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--repeat", type=int, default=50)
    ap.add_argument("--blocks", type=int, default=1, help="median over this many blocks of --repeat launches")
    ap.add_argument("--model", default="IJ-T-M")
    args = ap.parse_args(argv)
    import tisolar  # noqa: F401  (first: it names the Taichi in use, tisolar/sim/taichi_choice.py)
    import taichi as ti

    from tisolar.sim.engine import get_engine
    from tisolar.sim.integrator import MODE_STEP
    from tisolar.sim.kernels.linalg import lu_solve_inplace
    from tisolar import preset
    n = args.n
    params = [preset(args.model, {"thermal.sunrise_time": 0.03 * (k % 10),
                                  "spring.preload_angle": (0.7 + 0.1 * (k % 7) / 7) * math.pi}) for k in range(n)]
    eng = get_engine(params)
    ig, st, ws = eng.integrator, eng.state, eng.workspace
    ig.initialize()
    ig.advance(0.3)                       # a state in the middle of the sunrise and the drive
    h, t = 1e-3, 0.3
    p0 = params[0]
    s = h * h * 0.25 * (1 + 0.0) ** 2     # order of h²β: only the cost matters here

    @ti.kernel
    def assemble(with_matrix: ti.i32):
        for i in range(n):
            ig.assembly.assemble(i, t, 1.0, h * 0.5, s, s, 1.0, MODE_STEP, with_matrix)

    @ti.kernel
    def factor():
        for i in range(n):
            ig.linear.factor(i)

    @ti.kernel
    def resolve():
        for i in range(n):
            ig.linear.resolve(i)

    @ti.kernel
    def invert_blocks():
        for i in range(n):
            st.factor_inverse_ready[i] = 0
            ig.linear.invert_blocks(i)

    @ti.kernel
    def dense_lu():
        for i in range(n):
            lu_solve_inplace(st.mat, ws.rhs, i, ig.ns)

    @ti.kernel
    def thermal():
        for i in range(n):
            ig.thermal.save_start(i)
            ig.thermal.advance(i, t, h)

    @ti.kernel
    def outputs():
        # what every accepted step records: the output channels and the running metrics
        for i in range(n):
            o = ig.recorder.outputs(i, st.t[i])
            vals = ig.recorder.metric_values(i, st.t[i], o)
            ws.rhs[i, 0] = o[1] + vals[0]

    def timed(fn, *a, before=None):
        if before:
            before()
        fn(*a)                            # compile
        return seconds_per_launch(fn, *a, repeat=args.repeat, before=before, blocks=args.blocks) * (os.cpu_count() or 1) / n * 1e6

    cores = os.cpu_count() or 1
    rows = [("full assembly (matrix + rhs)", timed(assemble, 1)),
            ("residual-only assembly", timed(assemble, 0)),
            ("structured factorisation", timed(factor, before=lambda: assemble(1))),
            ("re-solve with stored factors", timed(resolve, before=lambda: (assemble(1), factor(), assemble(0)))),
            ("their block inverses", timed(invert_blocks, before=lambda: (assemble(1), factor()))),
            ("re-solve by the block inverses", timed(resolve, before=lambda: (assemble(1), factor(), invert_blocks(),
                                                                             assemble(0)))),
            ("dense LU (reference path)", timed(dense_lu, before=lambda: eng.statics.assemble_all(t, 1.0, h * 0.5, s, s))),
            ("thermal FEM step (8 columns)", timed(thermal) if p0.thermal.load == "fem" else 0.0),
            ("outputs + metrics of a step", timed(outputs))]
    ig.initialize()
    ig.advance(0.3)
    s0 = st.step_count.to_numpy()[:n].sum() + st.reject_count.to_numpy()[:n].sum()
    n0 = st.newton_count.to_numpy()[:n].sum()
    t0 = time.perf_counter()
    ig.advance(0.5)
    _ = st.t.to_numpy()
    wall = time.perf_counter() - t0
    steps = st.step_count.to_numpy()[:n].sum() + st.reject_count.to_numpy()[:n].sum() - s0
    newton = st.newton_count.to_numpy()[:n].sum() - n0
    whole = wall * cores / steps * 1e6
    print(f"{args.model}, N = {n}, {cores} cores: core-µs per instance")
    for name, us in rows:
        print(f"  {name:32s} {us:8.2f}")
    print(f"  {'one whole step (advance)':32s} {whole:8.2f}   ({steps / wall:.0f} instance-steps/s, "
          f"accepted and rejected; {newton / steps:.2f} Newton iterations per step)")
    res = next(us for name, us in rows if name.startswith("residual"))
    rs = next(us for name, us in rows if name.startswith("re-solve"))
    th = next((us for name, us in rows if name.startswith("thermal")), 0.0)
    print(f"  model of a reused-matrix step: 2 × (residual + re-solve) + thermal = {2 * (res + rs) + th:.2f}")


if __name__ == "__main__":
    main()
