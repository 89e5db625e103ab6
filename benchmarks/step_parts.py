"""What the parts of a Newton iteration cost with their data in cache, as inside a step.

``profile_step.py`` times each part over a batch of 1024 instances, whose matrices and
states stream from memory; inside a step one instance's data stays in its core's caches
between the parts, and the figures differ by up to 5× (the re-solve: 4.1 core-µs there,
≈ 0.9 µs when a step does it twice, docs/performance.md). This benchmark runs each part in **one
thread, repeated over a few instances in turn** (16 by default, whose data together stay in a
core's L2 cache; the instance changes at every repetition, so nothing is hoisted out of the
loop): the cost of the part's arithmetic and its loads and stores from cache. Consecutive
repetitions are independent, so the core overlaps them: these are throughputs, lower bounds
of what a part costs inside a step, where each waits for the one before (docs/performance.md
compares them with the step's own time). The instances are CJ-T-M members with clearances
0.1–0.4 mm, 0.5 s into their manoeuvre, all 16 pins in contact there (``--model``, ``--t`` and
``--n`` change that).

Prints ns per call, the best of ``--rounds`` timed loops of ``--repeat`` calls.

Command:
    TISOLAR_CPU_THREADS=1 python benchmarks/step_parts.py [--model CJ-T-M] [--t 0.5] [--n 16] [--repeat 100000]
        [--rounds 3]
"""
import argparse
import time


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="CJ-T-M")
    ap.add_argument("--t", type=float, default=0.5, help="simulated time of the state the parts run on [s]")
    ap.add_argument("--n", type=int, default=16, help="instances the repetitions go round")
    ap.add_argument("--repeat", type=int, default=100_000)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args(argv)
    import tisolar  # noqa: F401  (first: it names the Taichi in use, tisolar/sim/taichi_choice.py)
    import taichi as ti

    from tisolar import preset
    from tisolar.sim.engine import get_engine
    from tisolar.sim.integrator import MODE_STEP
    from tisolar.sim.kernels.ancf import ancf_forces_lanes, gauss_tables
    from tisolar.sim.kernels.layout import node_base
    m = a.n
    eng = get_engine([preset(a.model, {"joint.clearance": 1e-4 + 3e-4 * k / max(m - 1, 1)}) for k in range(m)])
    ig, st, ws = eng.integrator, eng.state, eng.workspace
    ig.initialize()
    ig.advance(a.t)
    ne, ns = eng.dims.elem_count, eng.dims.system_size
    h = float(st.dt.to_numpy()[:m].max())
    s = 0.3 * h * h                       # of the order of h²β: only the cost matters here
    saved = ti.field(ti.f64, shape=(m, ns))

    @ti.kernel
    def part(R: ti.i32, which: ti.template()) -> ti.f64:
        """``which`` part R times, on the instances in turn."""
        acc = 0.0
        ti.loop_config(serialize=True)
        for rep in range(R):
            i = rep % m
            if ti.static(which == "residual"):
                ig.assembly.assemble(i, st.t[i], 1.0, h * 0.5, s, s, 1.0, MODE_STEP, 0)
            elif ti.static(which == "panel"):
                ig.assembly.panel_residual(i, s, 1.0)
            elif ti.static(which == "hinge"):
                ig.hinge.assemble(i, h * 0.5, s, s, 0)
            elif ti.static(which == "joint"):
                ig.joint.assemble_rows(i, h * 0.5, s, s, 0)
                ig.joint.constraint_rhs(i, MODE_STEP)
            elif ti.static(which == "controller"):
                ig.controller.assemble(i, st.t[i], h * 0.5, s, s, 0)
            elif ti.static(which == "checks"):
                ws.rhs[i, 1] = ws.rhs[i, 1] + ig.linear.rhs_finite(i)
            elif ti.static(which == "forces"):
                p = eng.model.par[i]
                gw, d1, d2 = gauss_tables(p.elem_length)
                xs = ti.Matrix([[st.q[i, node_base(c) + k] for c in range(ne)] for k in range(8)])
                et = ti.Vector([ws.elem_load[i, c, 0] for c in range(ne)])
                kt = ti.Vector([ws.elem_load[i, c, 1] for c in range(ne)])
                ws.rhs[i, 1] = ancf_forces_lanes(xs, gw, d1, d2, p.ea, p.ei, et, kt).sum()
            elif ti.static(which in ("copy", "resolve")):
                for r in range(ns):
                    ws.rhs[i, r] = saved[i, r]
                if ti.static(which == "resolve"):
                    ig.linear.resolve(i)
            elif ti.static(which == "factorisation"):
                ig.assembly.assemble(i, st.t[i], 1.0, h * 0.5, s, s, 1.0, MODE_STEP, 1)
                ig.linear.factor(i)
                ws.rhs[i, 1] = st.mat[i, 3, 3]
            acc += ws.rhs[i, 3] + ws.rhs[i, 1]
        return acc

    @ti.kernel
    def prepare_factors():
        for i in range(m):
            ig.assembly.assemble(i, st.t[i], 1.0, h * 0.5, s, s, 1.0, MODE_STEP, 1)
            ig.linear.factor(i)
            for r in range(ns):
                saved[i, r] = ws.rhs[i, r]

    @ti.kernel
    def use_inverses(by_inverses: ti.i32):
        for i in range(m):
            if by_inverses == 1:
                ig.linear.invert_blocks(i)
            else:
                st.factor_inverse_ready[i] = 0

    def best_ns(fn, *args, repeat=a.repeat):
        fn(10, *args)                                   # compile or load
        best = float("inf")
        for _ in range(a.rounds):
            t0 = time.perf_counter()
            fn(repeat, *args)
            best = min(best, time.perf_counter() - t0)
        return best / repeat * 1e9

    print(f"{a.model} at t = {a.t} s, {m} instances in turn, one thread, data in cache: ns per call", flush=True)
    rows = [("residual-only assembly (a reused-matrix iteration's)", best_ns(part, "residual")),
            ("  the panel's part (Assembly.panel_residual)", best_ns(part, "panel")),
            ("    its elastic forces alone (ancf_forces_lanes)", best_ns(part, "forces")),
            ("  the hinge: spring and latch", best_ns(part, "hinge")),
            ("  the joint: contact rows and constraint right-hand sides", best_ns(part, "joint")),
            ("  the controller and drive", best_ns(part, "controller")),
            ("the right-hand side's finiteness check", best_ns(part, "checks"))]
    prepare_factors()
    copy = best_ns(part, "copy")
    use_inverses(0)
    by_substitution = best_ns(part, "resolve") - copy
    use_inverses(1)
    rows += [("re-solve by substitution (less the rhs copy)", by_substitution),
             ("re-solve by the block inverses (less the rhs copy)", best_ns(part, "resolve") - copy),
             ("full assembly and factorisation", best_ns(part, "factorisation", repeat=max(a.repeat // 10, 10)))]
    for name, v in rows:
        print(f"  {name:58s} {v:8.0f}", flush=True)


if __name__ == "__main__":
    main()
