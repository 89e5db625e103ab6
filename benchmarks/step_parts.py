"""What the parts of a Newton iteration cost with their data in cache, as inside a step.

``profile_step.py`` times each part over a batch of 1024 instances, whose matrices and
states stream from memory; inside a step one instance's data stays in its core's caches
between the parts, and the figures differ by up to 5× (the re-solve: 4.1 core-µs there,
≈ 0.8 µs by the step's own time in docs/performance.md). This benchmark runs each part on
**one instance in one thread, repeated** (a serialized loop whose inputs change by 1e-300
every repetition, so nothing is hoisted out of it): the cost of the part's arithmetic and
its loads and stores from cache. The instance is a CJ-T-M member in contact, 0.5 s into its
manoeuvre (``--model`` and ``--t`` change that).

Prints ns per call, the best of ``--rounds`` timed loops of ``--repeat`` calls.

Command:
    TISOLAR_CPU_THREADS=1 python benchmarks/step_parts.py [--model CJ-T-M] [--t 0.5] [--repeat 100000] [--rounds 3]
"""
import argparse
import time


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="CJ-T-M")
    ap.add_argument("--t", type=float, default=0.5, help="simulated time of the state the parts run on [s]")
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
    eng = get_engine([preset(a.model)])
    ig, st, ws = eng.integrator, eng.state, eng.workspace
    ig.initialize()
    ig.advance(a.t)
    ne, ns = eng.dims.elem_count, eng.dims.system_size
    h = float(st.dt.to_numpy()[0])
    s = 0.3 * h * h                       # of the order of h²β: only the cost matters here
    saved = ti.field(ti.f64, shape=(ns,))

    @ti.func
    def nudge():
        st.acc[0, 0] = st.acc[0, 0] + 1e-300      # the inputs change: nothing is hoisted

    @ti.kernel
    def residual(R: ti.i32) -> ti.f64:
        acc = 0.0
        ti.loop_config(serialize=True)
        for _ in range(R):
            nudge()
            ig.assembly.assemble(0, st.t[0], 1.0, h * 0.5, s, s, 1.0, MODE_STEP, 0)
            acc += ws.rhs[0, 5]
        return acc

    @ti.kernel
    def panel(R: ti.i32) -> ti.f64:
        acc = 0.0
        ti.loop_config(serialize=True)
        for _ in range(R):
            nudge()
            ig.assembly.panel_residual(0, s, 1.0)
            acc += ws.rhs[0, 5]
        return acc

    @ti.kernel
    def forces(R: ti.i32) -> ti.f64:
        acc = 0.0
        p = eng.model.par[0]
        gw, d1, d2 = gauss_tables(p.elem_length)
        xs = ti.Matrix([[st.q[0, node_base(c) + k] for c in range(ne)] for k in range(8)])
        et = ti.Vector([ws.elem_load[0, c, 0] for c in range(ne)])
        kt = ti.Vector([ws.elem_load[0, c, 1] for c in range(ne)])
        ti.loop_config(serialize=True)
        for rep in range(R):
            f = ancf_forces_lanes(xs + rep * 1e-300, gw, d1, d2, p.ea, p.ei, et, kt)
            acc += f.sum()
        return acc

    @ti.kernel
    def hinge(R: ti.i32) -> ti.f64:
        acc = 0.0
        ti.loop_config(serialize=True)
        for _ in range(R):
            nudge()
            ig.hinge.assemble(0, h * 0.5, s, s, 0)
            acc += ws.rhs[0, 2]
        return acc

    @ti.kernel
    def joint(R: ti.i32) -> ti.f64:
        acc = 0.0
        ti.loop_config(serialize=True)
        for _ in range(R):
            st.q[0, 3] = st.q[0, 3] + 1e-300
            ig.joint.assemble_rows(0, h * 0.5, s, s, 0)
            ig.joint.constraint_rhs(0, MODE_STEP)
            acc += ws.rhs[0, 3]
        return acc

    @ti.kernel
    def controller(R: ti.i32) -> ti.f64:
        acc = 0.0
        ti.loop_config(serialize=True)
        for _ in range(R):
            st.q[0, 0] = st.q[0, 0] + 1e-300
            ig.controller.assemble(0, st.t[0], h * 0.5, s, s, 0)
            acc += ws.rhs[0, 0]
        return acc

    @ti.kernel
    def checks(R: ti.i32) -> ti.f64:
        acc = 0.0
        ti.loop_config(serialize=True)
        for _ in range(R):
            ws.rhs[0, 1] = ws.rhs[0, 1] + 1e-300
            acc += ig.linear.rhs_finite(0)
        return acc

    @ti.kernel
    def prepare_factors():
        ig.assembly.assemble(0, st.t[0], 1.0, h * 0.5, s, s, 1.0, MODE_STEP, 1)
        ig.linear.factor(0)
        for r in range(ns):
            saved[r] = ws.rhs[0, r]

    @ti.kernel
    def copy_only(R: ti.i32) -> ti.f64:
        acc = 0.0
        ti.loop_config(serialize=True)
        for rep in range(R):
            for r in range(ns):
                ws.rhs[0, r] = saved[r] + rep * 1e-300
            acc += ws.rhs[0, 3]
        return acc

    @ti.kernel
    def resolve(R: ti.i32, by_inverses: ti.i32) -> ti.f64:
        acc = 0.0
        if by_inverses == 1:
            ig.linear.invert_blocks(0)
        else:
            st.factor_inverse_ready[0] = 0
        ti.loop_config(serialize=True)
        for rep in range(R):
            for r in range(ns):
                ws.rhs[0, r] = saved[r] + rep * 1e-300
            ig.linear.resolve(0)
            acc += ws.rhs[0, 3]
        return acc

    @ti.kernel
    def factorisation(R: ti.i32) -> ti.f64:
        acc = 0.0
        ti.loop_config(serialize=True)
        for _ in range(R):
            nudge()
            ig.assembly.assemble(0, st.t[0], 1.0, h * 0.5, s, s, 1.0, MODE_STEP, 1)
            ig.linear.factor(0)
            acc += st.mat[0, 3, 3]
        return acc

    def best_ns(fn, *args, repeat=a.repeat):
        fn(10, *args)                                   # compile or load
        best = float("inf")
        for _ in range(a.rounds):
            t0 = time.perf_counter()
            fn(repeat, *args)
            best = min(best, time.perf_counter() - t0)
        return best / repeat * 1e9

    print(f"{a.model} at t = {a.t} s (step {h:.3g} s), one instance, one thread, data in cache: ns per call",
          flush=True)
    rows = [("residual-only assembly (a reused-matrix iteration's)", best_ns(residual)),
            ("  the panel's part (Assembly.panel_residual)", best_ns(panel)),
            ("    its elastic forces alone (ancf_forces_lanes)", best_ns(forces)),
            ("  the hinge: spring and latch", best_ns(hinge)),
            ("  the joint: contact rows and constraint right-hand sides", best_ns(joint)),
            ("  the controller and drive", best_ns(controller)),
            ("the right-hand side's finiteness check", best_ns(checks))]
    prepare_factors()
    copy = best_ns(copy_only)
    rows += [("re-solve by substitution (less the rhs copy)", best_ns(resolve, 0) - copy),
             ("re-solve by the block inverses (less the rhs copy)", best_ns(resolve, 1) - copy),
             ("full assembly and factorisation", best_ns(factorisation, repeat=max(a.repeat // 10, 10)))]
    for name, v in rows:
        print(f"  {name:58s} {v:8.0f}", flush=True)


if __name__ == "__main__":
    main()
